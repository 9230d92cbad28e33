"""Numerical checks of an estimator's output and its handling of bad input.

Output shape and finiteness, repeatability, determinism, pickling, bad
input, causality and the F0 prior.

The output checks run on both contract fits, without and with the default
sensor, so the sensor-aware path of an estimator is held to the same
contract.
"""

from __future__ import annotations

import pickle

import numpy as np

from pantobench.estimators.base import Estimate
from pantobench.estimators.checks._harness import (
    Harness,
    SkipCheck,
    expect_error,
    outputs_equal,
    same,
)

_PATHS = ((False, "fit(model, dt)"), (True, "fit(model, dt, sensor)"))


def check_output_length_finite(h: Harness) -> None:
    """estimate() returns an Estimate with n finite forces (and well-formed extras)."""
    for sensor, what in _PATHS:
        fitted = h.fitted(sensor)
        for n, out in ((len(h.acc), h.reference(sensor)),
                       (257, fitted.estimate(h.acc[:257], h.f0))):
            _check_output(out, n, what)


def _check_output(out, n: int, what: str) -> None:
    assert isinstance(out, Estimate), f"{what}: estimate() returned {type(out).__name__}"
    force = out.force
    assert isinstance(force, np.ndarray) and force.dtype.kind == "f", \
        f"{what}: force must be a float ndarray, got {type(force).__name__} " \
        f"{getattr(force, 'dtype', '')}"
    assert force.shape == (n,), f"{what}: force has shape {force.shape} for {n} samples"
    assert np.isfinite(force).all(), \
        f"{what}: force is not finite at sample {int(np.flatnonzero(~np.isfinite(force))[0])}"
    if out.states is not None:
        states = np.asarray(out.states)
        assert states.ndim == 2 and states.shape[0] == n, \
            f"{what}: states has shape {states.shape}, expected ({n}, k)"
        assert np.isfinite(states).all(), f"{what}: states are not finite"
    if out.variance is not None:
        var = np.asarray(out.variance)
        assert var.shape == (n,), f"{what}: variance has shape {var.shape}, expected ({n},)"
        assert np.isfinite(var).all() and (var >= 0).all(), \
            f"{what}: variance not finite and >= 0"


def check_estimate_is_repeatable(h: Harness) -> None:
    """Estimating twice with one fitted instance gives identical output (no carried state)."""
    first = h.reference()
    h.fitted().estimate(h.acc[::-1], h.f0 + 5.0)  # something else in between
    again = h.fitted().estimate(h.acc, h.f0)
    diff = outputs_equal(first, again)
    assert diff is None, f"second estimate() on the same record: {diff}"


def check_deterministic(h: Harness) -> None:
    """Two fresh fits with the same parameters give bit-identical output.

    The same parameters include ``random_state``; checked with and without
    the sensor.

    Parameters
    ----------
    h : Harness
        The estimator class under test, with its cached fits and records.
    """
    for sensor, what in _PATHS:
        est = h.new()
        est.fit(h.model, h.dt, sensor=h.sensor if sensor else None)
        diff = outputs_equal(h.reference(sensor), est.estimate(h.acc, h.f0))
        assert diff is None, f"two fresh {what} with params {h.params!r}: {diff}"


def check_pickle_round_trip(h: Harness) -> None:
    """A fitted estimator pickles (Dask workers) and gives identical output after."""
    for est, label in ((h.new(), "unfitted"), (h.fitted(), "fitted"),
                       (h.fitted(True), "sensor-fitted")):
        try:
            twin = pickle.loads(pickle.dumps(est))
        except Exception as exc:
            raise AssertionError(f"pickling a {label} estimator failed: "
                                 f"{type(exc).__name__}: {exc}") from exc
        assert type(twin) is type(est), f"unpickled {label} estimator has type {type(twin)}"
        assert same(twin.get_params(), est.get_params()), f"{label} params changed by pickling"
        if label != "unfitted":
            ref = h.reference(label == "sensor-fitted")
            diff = outputs_equal(ref, twin.estimate(h.acc, h.f0))
            assert diff is None, f"unpickled {label} estimator: {diff}"


def check_rejects_non_finite(h: Harness) -> None:
    """NaN/inf in acc (or a non-finite F0) raises ValueError naming the first bad sample."""
    est = h.fitted()
    acc = h.acc
    acc[456, 0] = np.inf
    acc[123, 1] = np.nan
    expect_error(ValueError, lambda: est.estimate(acc, h.f0),
                 "acc with NaN at sample 123 and inf at 456", match=r"\b123\b")
    acc = h.acc
    acc[77, 0] = -np.inf
    expect_error(ValueError, lambda: est.estimate(acc, h.f0),
                 "acc with -inf at sample 77", match=r"\b77\b")
    expect_error(ValueError, lambda: est.estimate(h.acc, float("nan")), "static_force=nan")


def check_rejects_wrong_shape(h: Harness) -> None:
    """An ``acc`` of any shape but (n >= 2, 2) raises ValueError."""
    acc = h.acc
    bad = {
        "(n,)": acc[:, 1].copy(),
        "(n, 1)": acc[:, :1].copy(),
        "(n, 3)": np.column_stack([acc, acc[:, :1]]),
        "(2, n)": acc.T.copy(),
        "(1, n, 2)": acc[None].copy(),
        "(0, 2)": acc[:0].copy(),
        "(1, 2)": acc[:1].copy(),
    }
    for label, arr in bad.items():
        expect_error(ValueError, lambda a=arr: h.fitted().estimate(a, h.f0),
                     f"acc of shape {label}")


def check_rejects_bad_arguments(h: Harness) -> None:
    """``fit`` and ``estimate`` reject bad arguments.

    ``fit()`` rejects a non-model and a bad ``dt`` (TypeError, ValueError);
    ``estimate()`` rejects a ``dt`` other than the fitted one and a
    ``static_force`` that is not a number (ValueError).

    Parameters
    ----------
    h : Harness
        The estimator class under test, with its cached fits and records.
    """
    expect_error(TypeError, lambda: h.new().fit("seed", h.dt), "fit(model='seed')")
    for bad_dt in (0.0, -h.dt, float("nan"), None):
        expect_error(ValueError, lambda d=bad_dt: h.new().fit(h.model, d), f"fit(dt={bad_dt!r})")
    expect_error(ValueError, lambda: h.fitted().estimate(h.acc, h.f0, dt=2 * h.dt),
                 "estimate(dt=2*fitted dt)")
    expect_error(ValueError, lambda: h.fitted().estimate(h.acc, None),
                 "estimate(static_force=None)")


def check_online_is_causal(h: Harness) -> None:
    """An estimator tagged online gives the same past when the future changes (both fits)."""
    if not h.cls.all_tags()["online"]:
        raise SkipCheck("offline estimator (tag online=False)")
    m = len(h.acc) // 2
    for sensor, what in _PATHS:
        ref = h.reference(sensor).force[:m]
        tol = 1e-9 * (1.0 + np.abs(ref).max())
        changed = h.acc
        changed[m:] += 1.0
        past = h.fitted(sensor).estimate(changed, h.f0).force[:m]
        err = np.abs(past - ref).max()
        assert err <= tol, \
            f"{what}: changing samples >= {m} changed the estimate before {m} by {err:.3g} N"
        short = h.fitted(sensor).estimate(h.acc[:m], h.f0).force
        err = np.abs(short - ref).max()
        assert err <= tol, f"{what}: truncating the record at {m} changed the estimate " \
                           f"by {err:.3g} N"


def check_prior_shift(h: Harness) -> None:
    """An estimator tagged uses_prior moves its mean with the F0 prior, one for one."""
    if not h.cls.all_tags()["uses_prior"]:
        raise SkipCheck("estimator does not use the F0 prior (tag uses_prior=False)")
    delta = 17.0
    shifted = h.fitted().estimate(h.acc, h.f0 + delta).force
    moved = float(np.mean(shifted - h.reference().force))
    assert abs(moved - delta) <= 0.02 * delta, \
        f"raising static_force by {delta} N moved the mean estimate by {moved:.4g} N"
