"""The Kalman family with the sensor in its model and a record switched on in motion.

What is proven here:

- with a sensor, the model carries the anti-alias filter's states of both
  channels (2N + 1 + 2·order states for the AKF) and the measurement noise
  of the data sheet; an explicit ``acc_noise_std`` overrides it;
- the wide prior ``P0`` is at least the steady state (``ΔP0 >= 0``) and, for
  the GPLFM, the stationary covariance of its own model;
- the fast paths from that prior equal filterpy's ``KalmanFilter`` loop (and
  ``rts_smoother``) run from the same prior, on every sample, with the sensor
  states (force in N and states in SI units to 1e-8; variances to 1e-8
  relative where they exceed 1 N², the wide prior's reach 2.4e3 N²), and the
  filter's two implementations of the prior correction agree;
- both implementations, the compiled loops (default) and the vectorised
  numpy one, equal filterpy's loop and ``rts_smoother`` on every sample and
  every state, for akf, akf-rts and gplfm and on a generic 4-state model
  whose modes all decay within the record; the compiled loop equals its own
  Python source; an ill-conditioned modal basis falls back to numpy;
- the closed-form likelihood under the wide prior equals filterpy's summed
  per-sample log-likelihood from that prior;
- physics: on a record that starts in motion the wide prior removes the
  start-up error the steady-state prior leaves; on data through the sensor,
  being told the sensor makes the smoother more accurate.
"""

from __future__ import annotations

import numpy as np
import pytest

from pantobench.estimators import _kalman
from pantobench.estimators.akf import AugmentedKalmanFilter
from pantobench.estimators.akf_rts import AugmentedKalmanSmoother
from pantobench.estimators.gplfm import GaussianProcessLatentForce, latent_force_model
from pantobench.estimators.scoring import dynamic_nrmse
from pantobench.estimators.training import synthetic_training
from pantobench.plant import Pantograph
from pantobench.plant.sensors import Accelerometer

DT = 1e-3
SCORE_SEED = 101  # not a tuning seed (0, 1, 2), not gplfm's 2019, not the conformance seed
TOL = 1e-8
N_COMPARE = 3000


@pytest.fixture(scope="module")
def sensor():
    return Accelerometer()


def test_sensor_states_and_noise_in_the_model(sensor):
    model = Pantograph.preset("seed")
    plain = AugmentedKalmanFilter().fit(model, DT)
    told = AugmentedKalmanFilter().fit(model, DT, sensor=sensor)
    assert plain.kalman_.dim == 2 * model.n + 1
    assert told.kalman_.dim == 2 * model.n + 1 + 2 * sensor.aa_order
    assert told.augmented_.n_filter == 2 * sensor.aa_order
    assert np.allclose(told.acc_noise_var_, sensor.noise_rms ** 2)
    quant = Accelerometer(quantisation=0.02)
    q_est = AugmentedKalmanFilter().fit(model, DT, sensor=quant)
    assert np.allclose(q_est.acc_noise_var_, 0.05 ** 2 + 0.02 ** 2 / 12)
    over = AugmentedKalmanFilter(acc_noise_std=0.2).fit(model, DT, sensor=sensor)
    assert np.allclose(over.acc_noise_var_, 0.04)
    # the dummy row stays on the pantograph's head-suspension deflection
    row = told.augmented_.h[2]
    assert row[model.n - 1] == 1.0 and row[model.n - 2] == -1.0
    assert np.count_nonzero(row) == 2
    for cls in (AugmentedKalmanFilter, AugmentedKalmanSmoother, GaussianProcessLatentForce):
        assert cls.get_tag("uses_sensor") is True
    assert set(AugmentedKalmanSmoother.__dict__["tags"]) == {"online", "reference"}


@pytest.mark.parametrize("preset", ["seed", "en50318-2mass"])
def test_wide_prior_is_above_the_steady_state(preset, sensor):
    model = Pantograph.preset(preset)
    est = AugmentedKalmanFilter().fit(model, DT, sensor=sensor)
    ss = est.kalman_
    assert np.linalg.eigvalsh(ss.dP0_w).min() >= -1e-12 * np.abs(ss.dP0_w).max()
    assert ss.wide_prior
    # the force's prior std is the documented 50 N (plus the steady-state part)
    i = est.augmented_.force_index
    assert 50.0 <= np.sqrt(ss.P0[i, i]) <= 50.0 * 1.01
    aug = latent_force_model(model, DT, nu=2.5, length_scale=0.05, force_std=65.0,
                             acc_noise_std=None, sensor=sensor, prior=True)
    gp = _kalman.SteadyStateKalman.design(aug.f, aug.h, aug.q, aug.r, prior=aug.prior)
    # the stationary covariance is above the steady state: P0 is that covariance
    scale = np.sqrt(np.outer(np.diag(aug.prior), np.diag(aug.prior)))
    assert np.abs((gp.P0 - aug.prior) / scale).max() < 1e-6


@pytest.mark.parametrize("name", ["akf", "akf-rts"])
@pytest.mark.parametrize("preset", ["seed", "benchmark-3mass"])
def test_fast_path_equals_filterpy_with_sensor(name, preset, sensor):
    """Exact filter/smoother from the wide prior, sensor states in the model:
    fast == filterpy KalmanFilter loop (+ rts_smoother) on every sample."""
    cls = {"akf": AugmentedKalmanFilter, "akf-rts": AugmentedKalmanSmoother}[name]
    model = Pantograph.preset(preset)
    rec = synthetic_training(model, DT, seed=SCORE_SEED, sensor=sensor, duration=3.0)
    acc = rec.acc[:N_COMPARE]
    off = {"bias_corner": None}  # offset states: their filterpy agreement is in test_bias.py
    fast = cls(**off).fit(model, DT, sensor=sensor).estimate(acc, rec.static_force)
    slow = cls(method="filterpy", **off).fit(model, DT, sensor=sensor).estimate(
        acc, rec.static_force)
    for field in ("force", "states", "variance"):
        a, b = getattr(fast, field), getattr(slow, field)
        scale = np.maximum(1.0, np.abs(b)) if field == "variance" else 1.0
        err = (np.abs(a - b) / scale).max()
        assert err <= TOL, f"{name} on {preset}: {field} differs by {err:.3g}"
    # the wide prior shows: the start is the least certain sample
    assert slow.variance[0] > slow.variance[N_COMPARE // 2]


def test_gplfm_fast_path_equals_filterpy_with_sensor(sensor):
    model = Pantograph.preset("seed")
    params = {"length_scale": 0.05, "force_std": 65.0, "bias_corner": None}
    rec = synthetic_training(model, DT, seed=SCORE_SEED, sensor=sensor, duration=3.0)
    fast = GaussianProcessLatentForce(**params).fit(model, DT, sensor=sensor).estimate(
        rec.acc, rec.static_force)
    slow = GaussianProcessLatentForce(**params, method="filterpy").fit(
        model, DT, sensor=sensor).estimate(rec.acc, rec.static_force)
    for field in ("force", "states", "variance"):
        assert np.abs(getattr(fast, field) - getattr(slow, field)).max() <= TOL


def test_wide_prior_likelihood_equals_filterpy():
    model = Pantograph.preset("benchmark-3mass")
    rec = synthetic_training(model, DT, seed=SCORE_SEED, duration=1.5)
    aug = latent_force_model(model, DT, nu=2.5, length_scale=0.05, force_std=60.0,
                             acc_noise_std=0.05, prior=True)
    ss = _kalman.SteadyStateKalman.design(aug.f, aug.h, aug.q, aug.r, prior=aug.prior,
                                          smoother=False)
    assert ss.wide_prior
    zw = rec.acc / ss.w
    _, _, ll_w = _kalman.filterpy_filter(ss.F_w, ss.H_w, ss.Q_w, ss.R_w, zw,
                                         p0=ss.P_prior_w + ss.dP0_w, log_likelihood=True)
    ll_ref = ll_w - rec.acc.shape[0] * np.log(ss.w).sum()
    assert abs(ss.log_likelihood(rec.acc) - ll_ref) < 1e-9 * abs(ll_ref)


def test_wide_prior_removes_the_start_up_error():
    """Switched on in motion: from the steady-state prior (narrow, centred on
    rest) the smoother keeps a start-up error; from the wide prior it does not."""
    model = Pantograph.preset("seed")
    rec = synthetic_training(model, DT, seed=SCORE_SEED, duration=6.0)
    est = AugmentedKalmanSmoother().fit(model, DT)
    z = np.column_stack([rec.acc, np.zeros(rec.acc.shape[0])])
    ss, i = est.kalman_, est.augmented_.force_index
    narrow = _kalman.SteadyStateKalman.design(ss.F, ss.H, ss.Q, ss.R)
    k = int(1.0 / DT)
    wide_err = est.estimate(rec.acc, rec.static_force).force[:k] - rec.force[:k]
    narrow_err = rec.static_force + narrow.smooth(z)[0][:k, i] - rec.force[:k]
    rms = [float(np.sqrt(np.mean(e ** 2))) for e in (wide_err, narrow_err)]
    # measured 2.14 N against 3.24 N (seed, SCORE_SEED)
    assert rms[0] < 0.75 * rms[1], f"first second: wide {rms[0]:.3g} N, narrow {rms[1]:.3g} N"


def test_told_the_sensor_the_smoother_undoes_its_lag(sensor):
    model = Pantograph.preset("benchmark-3mass")
    rec = synthetic_training(model, DT, seed=SCORE_SEED, sensor=sensor, duration=8.0)
    scores = {}
    for told in (True, False):
        # the lag alone: offset states (the default) cost both alike on this 8 s record
        est = AugmentedKalmanSmoother(bias_corner=None).fit(model, DT,
                                                            sensor=sensor if told else None)
        out = est.estimate(rec.acc, rec.static_force)
        scores[told] = dynamic_nrmse(rec.force, out.force, DT, window=slice(2000, None))
    assert scores[True] < 0.7 * scores[False], scores


@pytest.mark.parametrize("preset", ["seed", "en50318-2mass"])
def test_modal_and_blocked_prior_corrections_agree(preset, sensor):
    """The two implementations of the filter's prior correction (eigenbasis with
    the decayed modes dropped, and plain batched algebra) give the same numbers."""
    from pantobench.estimators import _kalman_filter as kf

    model = Pantograph.preset(preset)
    est = AugmentedKalmanFilter().fit(model, DT, sensor=sensor)
    ss, i = est.kalman_, est.augmented_.force_index
    rec = synthetic_training(model, DT, seed=SCORE_SEED, sensor=sensor, duration=6.0)
    zw, x0w = kf._scaled(ss, np.column_stack([rec.acc, np.zeros(rec.acc.shape[0])]), None)
    _, nu = kf.steady_filter_w(ss, zw, x0w)
    c1, v1 = kf.prior_correction_w(ss, nu, i, modal=True)
    c2, v2 = kf.prior_correction_w(ss, nu, i, modal=False)
    assert np.abs(ss.T[i] @ (c1 - c2)).max() < TOL
    assert (np.abs(v1 - v2) / np.maximum(1.0, v2)).max() < TOL
    assert np.abs(ss.T[i] @ c2).max() > 1.0  # the correction is not trivially zero


def test_steady_state_prior_keeps_the_previous_fast_path():
    """With ``prior=None`` (``P0 = P_inf``, the previous design) there is no
    correction, and filter and smoother are filterpy's from ``P_inf``."""
    model = Pantograph.preset("benchmark-3mass")
    est = AugmentedKalmanSmoother().fit(model, DT)
    ss, i = est.kalman_, est.augmented_.force_index
    narrow = _kalman.SteadyStateKalman.design(ss.F, ss.H, ss.Q, ss.R)
    assert not narrow.wide_prior and np.array_equal(narrow.P0, narrow.P_prior)
    rec = synthetic_training(model, DT, seed=SCORE_SEED, duration=2.0)
    z = np.column_stack([rec.acc, np.zeros(rec.acc.shape[0])])
    x_f, v_f = narrow.filter(z, index=i)
    x_s, v_s = narrow.smooth(z, index=i)
    x_post, p_post, x_ref, p_ref = narrow.reference(z)
    assert np.abs(x_f - x_post).max() < TOL and np.abs(x_s - x_ref).max() < TOL
    assert np.abs(v_f - p_post[:, i, i]).max() < TOL
    assert np.abs(v_s - p_ref[:, i, i]).max() < TOL
    assert np.all(v_f == narrow.P_post[i, i])  # constant: the steady state from sample 0


# ------------------------------------------------ the compiled loops (kernels)
def _designs(sensor):
    """The three Kalman designs of the family on ``seed`` with the sensor, and their z."""
    model = Pantograph.preset("seed")
    rec = synthetic_training(model, DT, seed=SCORE_SEED, sensor=sensor, duration=3.0)
    # offset states off: their round-off against filterpy's loop is above 1e-8 N and
    # their agreement is tested in test_bias.py
    off = {"bias_corner": None}
    akf = AugmentedKalmanFilter(**off).fit(model, DT, sensor=sensor)
    rts = AugmentedKalmanSmoother(**off).fit(model, DT, sensor=sensor)
    gp = GaussianProcessLatentForce(length_scale=0.05, force_std=65.0, **off).fit(
        model, DT, sensor=sensor)

    def measured(est):  # the accelerations plus the zero dummy rows the design has
        extra = est.kalman_.H.shape[0] - rec.acc.shape[1]
        return np.column_stack([rec.acc, np.zeros((rec.acc.shape[0], extra))])

    return {name: (est, measured(est)) for name, est in
            (("akf", akf), ("akf-rts", rts), ("gplfm", gp))}


def _state_scale(x):
    """Per-state scale for comparing means: at least 1 (N for the force, SI units)."""
    return np.maximum(1.0, np.abs(x).max(axis=0))


@pytest.mark.parametrize("name", ["akf", "akf-rts", "gplfm"])
def test_kernel_and_numpy_paths_equal_filterpy(name, sensor):
    """Both implementations, the compiled loops and the vectorised numpy one, equal
    filterpy's loop (filter) and rts_smoother (smoother) from the wide prior on every
    sample: every state (force to 1e-8 N), and the variance."""
    est, z = _designs(sensor)[name]
    ss, i = est.kalman_, est.augmented_.force_index
    z = z[:N_COMPARE]
    x_post, p_post, x_sm, p_sm = ss.reference(z, smoother=name != "akf")
    runs = [("filter", ss.filter, x_post, p_post)]
    if name != "akf":  # akf's design has no RTS gain, which the numpy smoother needs
        runs.append(("smoother", ss.smooth, x_sm, p_sm))
    out = {}
    for method in ("kernel", "numpy"):
        for what, run, x_ref, p_ref in runs:
            x, var = run(z, index=i, method=method)
            out[method, what] = x
            assert np.abs(x[:, i] - x_ref[:, i]).max() <= TOL, (method, what)
            assert (np.abs(x - x_ref) / _state_scale(x_ref)).max() <= TOL, (method, what)
            rel = np.abs(var - p_ref[:, i, i]) / np.maximum(1.0, p_ref[:, i, i])
            assert rel.max() <= TOL, (method, what)
    for what, *_ in runs:  # and the two implementations agree as closely
        diff = np.abs(out["kernel", what] - out["numpy", what]) / _state_scale(x_post)
        assert diff.max() <= TOL, what


def test_kernel_columns_and_fallback(sensor, monkeypatch):
    """``columns`` picks states (the same numbers); with an ill-conditioned modal basis
    ``auto`` falls back to the numpy path and ``kernel`` refuses."""
    from pantobench.estimators import _kalman_filter as kf
    from pantobench.estimators import _kalman_kernels as kk

    est, z = _designs(sensor)["akf-rts"]
    ss, i = est.kalman_, est.augmented_.force_index
    cols = [i, 0, 3]
    for run in (ss.filter, ss.smooth):
        full, v_full = run(z, index=i)
        part, v_part = run(z, index=i, columns=cols)
        # to round-off: BLAS may order the sums of a 3-row product differently
        assert (np.abs(part - full[:, cols]) / _state_scale(full[:, cols])).max() < 1e-12
        assert np.array_equal(v_part, v_full)
    narrow = _kalman.SteadyStateKalman.design(ss.F, ss.H, ss.Q, ss.R, prior=ss.P0)
    monkeypatch.setattr(kk, "KERNEL_COND_MAX", 0.0)
    assert kf.kernel_setup(narrow) is None
    with pytest.raises(ValueError, match="ill conditioned"):
        narrow.filter(z, method="kernel")
    x_auto, _ = narrow.smooth(z, index=i)
    x_np, _ = narrow.smooth(z, index=i, method="numpy")
    assert np.array_equal(x_auto, x_np)


def test_compiled_kernel_is_its_python_source(sensor):
    """The numba-compiled forward loop and the same function run as plain Python agree
    (to round-off: the compiler may fuse multiply-adds)."""
    from pantobench.estimators import _kalman_filter as kf
    from pantobench.estimators import _kalman_kernels as kk

    est, z = _designs(sensor)["akf"]
    ss, i = est.kalman_, est.augmented_.force_index
    st = kf.kernel_setup(ss)
    zw = np.ascontiguousarray(z[:300] / ss.w)
    n, t_len = ss.dim, zw.shape[0]
    args = (zw, np.zeros(n), st["d"], st["o"], st["bm"], st["hv"], st["linv"], st["hvt"],
            ss.T @ st["ikh_v"], ss.T @ ss.K_w, st["pe0"], st["life"], ss.T[i] @ st["ikh_v"])
    outs = []
    for fn in (kk.forward, kk.forward.py_func):
        y, var, nu = np.empty((t_len, n)), np.zeros(t_len), np.empty_like(zw)
        fn(*args, y, var, nu)
        outs.append((y, var, nu))
    for a, b in zip(outs[0], outs[1], strict=True):
        assert np.abs(a - b).max() <= 1e-9 * max(1.0, np.abs(b).max())


def test_kernels_on_a_small_generic_model():
    """Any state dimension and measurement count: a 4-state, 2-channel model whose
    modes all decay within the record (so every mode is dropped from the free
    responses before the end), filter and smoother from a wide prior and a prior mean
    equal filterpy's, on that record and on records of one and two samples."""
    from pantobench.estimators import _kalman_filter as kf

    rng = np.random.default_rng(5)
    a = np.array([[0.0, 1.0, 0.0, 0.0], [-40.0, -1.5, 5.0, 0.0],
                  [0.0, 0.0, 0.0, 1.0], [3.0, 0.0, -90.0, -4.0]])
    f, q = _kalman.van_loan(a, np.eye(4)[:, [1, 3]], np.diag([2.0, 5.0]), 0.01)
    h = rng.normal(size=(2, 4))
    r = np.diag([0.05, 0.2])
    ss = _kalman.SteadyStateKalman.design(f, h, q, r, prior=25.0 * np.eye(4))
    assert ss.wide_prior and kf.kernel_setup(ss) is not None
    life = kf.kernel_setup(ss)["life_free"]
    x0 = rng.normal(size=4)  # a prior mean too
    for t_len in (1, 2, int(life.max()) + 400):  # and records shorter than any decay
        z = rng.normal(size=(t_len, 2))
        x_post, p_post, x_sm, p_sm = ss.reference(z, x0=x0)
        for run, x_ref, p_ref in ((ss.filter, x_post, p_post), (ss.smooth, x_sm, p_sm)):
            for index in range(4):
                x, var = run(z, x0, index=index, method="kernel")
                assert (np.abs(x - x_ref) / _state_scale(x_ref)).max() <= TOL
                assert (np.abs(var - p_ref[:, index, index])
                        / np.maximum(1.0, p_ref[:, index, index])).max() <= TOL
