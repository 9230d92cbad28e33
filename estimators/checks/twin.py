"""Oracle-twin checks: ``with_model`` keeps what was learned and re-designs the rest.

A study scores every estimator's twin ``fitted.with_model(true_pantograph)``
beside it, to measure how much of its error the model error costs. These
checks hold the contract of :meth:`estimators.base.ForceEstimator.with_model`:

* ``with_model_reproduces``: ``with_model(nominal)`` gives the fitted
  estimator's estimates bit for bit (force, states, variance), on both fits
  (with and without the sensor), and the twin's ``model_`` is the new model;
* ``with_model_leaves_original``: re-designing a copy on another model
  changes nothing of the original (its attributes and its estimates);
* ``with_model_redesigns``: on the all-+10 % corner of the nominal model, an
  estimator that learns nothing from data (``needs_training`` and
  ``stochastic`` both False) gives exactly what a fresh fit on that model
  gives; one that learns (whose twin has no independent reference) must give
  a finite estimate of the right length.

A class without a ``_design_on`` step raises ``NotImplementedError`` from
``with_model`` (the documented default for third-party estimators): these
checks are then skipped, and a study records its twin columns as NaN. That
``with_model`` of a not-fitted estimator raises ``NotFittedError`` is part
of the ``not_fitted_error`` check.
"""

from __future__ import annotations

import copy
import pickle

import numpy as np

from pantobench.estimators.checks._harness import Harness, SkipCheck, outputs_equal

#: Relative perturbation of every parameter of the model of ``with_model_redesigns``.
TWIN_PERTURBATION = 0.10


def _snapshot(est) -> dict:
    """Each attribute's pickle: equal bytes for equal contents, so in-place changes show.

    An attribute that does not pickle (``pickle_round_trip`` reports it) is
    kept by identity.
    """
    out = {}
    for k, v in vars(est).items():
        try:
            out[k] = pickle.dumps(v)
        except Exception:
            out[k] = ("not picklable", id(v))
    return out


def _twin(h: Harness, est, model):
    try:
        return est.with_model(model)
    except NotImplementedError as exc:
        raise SkipCheck(f"with_model is not implemented ({exc}); studies score no twin") \
            from exc


def check_with_model_reproduces(h: Harness) -> None:
    """``with_model(nominal)`` reproduces the fitted estimator's estimates bit for bit."""
    for sensor in (False, True):
        est = h.fitted(sensor)
        what = "with_model(nominal)" + (" of the fit with the sensor" if sensor else "")
        twin = _twin(h, est, h.model)
        assert twin is not est, f"{what} returned the estimator itself, not a copy"
        assert twin.model_ is h.model, f"{what}: the twin's model_ is not the model given"
        diff = outputs_equal(twin.estimate(h.acc, h.f0), h.reference(sensor))
        assert diff is None, f"{what} does not reproduce the fitted estimate: {diff}"


def check_with_model_leaves_original(h: Harness) -> None:
    """Re-designing on another model leaves the original estimator unchanged."""
    est = copy.deepcopy(h.fitted(True))  # a copy: a failing class must not spoil the cache
    before = _snapshot(est)
    twin = _twin(h, est, h.model.perturbed(TWIN_PERTURBATION, corner=True))
    twin.estimate(h.acc, h.f0)
    after = _snapshot(est)
    changed = sorted(k for k in set(before) | set(after) if before.get(k) != after.get(k))
    assert not changed, f"with_model(other model) changed the original's attributes: {changed}"
    diff = outputs_equal(est.estimate(h.acc, h.f0), h.reference(True))
    assert diff is None, f"after with_model(other model) the original's estimate changed: {diff}"


def check_with_model_redesigns(h: Harness) -> None:
    """The twin is designed on the new model: a fresh fit's design when nothing is learned."""
    other = h.model.perturbed(TWIN_PERTURBATION, corner=True)
    twin = _twin(h, copy.deepcopy(h.fitted(True)), other)
    assert twin.model_ is other, "with_model(m): the twin's model_ is not m"
    got = twin.estimate(h.acc, h.f0)
    tags = h.cls.all_tags()
    if tags["needs_training"] or tags["stochastic"]:
        # what it learned is kept, so there is no independent reference to compare with
        assert np.isfinite(got.force).all() and got.force.shape == (h.acc.shape[0],), \
            "with_model(+10 % model) gives a wrong-shaped or non-finite estimate"
        return
    fresh = h.new()
    fresh.fit(other, h.dt, sensor=h.sensor)
    diff = outputs_equal(got, fresh.estimate(h.acc, h.f0))
    assert diff is None, f"learns nothing from data, yet with_model(m) differs from fit(m): {diff}"
