"""Kalman-type estimators ``akf``, ``akf-rts``, ``gplfm`` and their fast paths.

What is proven here:

- observability: the random-walk AKF is rank-deficient (2N of 2N+1) without
  the dummy measurement and full rank with it; the Matérn GPLFM is full rank
  without any dummy;
- the fast paths (steady state plus the closed-form correction for the wide
  prior of a record switched on in motion) equal filterpy's plain
  ``KalmanFilter`` predict/update loop and ``rts_smoother`` run from the same
  prior ``N(0, P0)`` to 1e-8 (absolute, force in N and states in SI units;
  variances relative where they exceed 1 N²)
  on every sample from the first (none skipped), with and without the
  sensor's anti-alias states (more in ``tests/test_kalman_start.py``);
- the LTI building blocks (modal and Schur recursions, doubling DARE, Van Loan,
  exact likelihood) against direct computations;
- nominal accuracy, the F0 prior (mean invisible, shift one for one),
  determinism and input validation.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate, linalg

from pantobench.estimators import _kalman
from pantobench.estimators.akf import AugmentedKalmanFilter, random_walk_model
from pantobench.estimators.akf_rts import AugmentedKalmanSmoother
from pantobench.estimators.gplfm import (
    TRAINING_SEED,
    GaussianProcessLatentForce,
    latent_force_model,
)
from pantobench.estimators.scoring import dynamic_nrmse as _scored_nrmse
from pantobench.estimators.training import synthetic_training
from pantobench.plant import Pantograph

DT = 1e-3
PRESETS = ("seed", "benchmark-3mass", "en50318-2mass")
#: Scoring records of this module: distinct from the gplfm training seed
#: (2019), the tuning seeds of the defaults (0, 1, 2) and the conformance seed.
SCORE_SEED = 101
#: Fast path vs filterpy loop: absolute tolerance (N on the force, SI on states).
TOL = 1e-8
#: Length of the records compared against the (slow) filterpy loops.
N_COMPARE = 4000

#: Dynamic NRMSE upper bounds on the SCORE_SEED records (switched on in motion,
#: after a 5 s warm-up; scored unfiltered after 2 s; trivial P̂ = F0: 1.0).
#: Measured with the wide prior (seed, benchmark-3mass, en50318-2mass):
#:   akf     0.051, 0.057, 0.052
#:   akf-rts 0.030, 0.026, 0.015
#:   gplfm   0.040, 0.024, 0.011
#: The bounds are about twice the largest figure (record-to-record spread).
MAX_NRMSE = {"akf": 0.12, "akf-rts": 0.07, "gplfm": 0.08}

CLASSES = {"akf": AugmentedKalmanFilter, "akf-rts": AugmentedKalmanSmoother,
           "gplfm": GaussianProcessLatentForce}


def dynamic_nrmse(truth, estimate, dt, run_in=2.0):
    """Dynamic NRMSE after ``run_in`` seconds, unfiltered (the records start in motion)."""
    return _scored_nrmse(truth, estimate, dt, window=slice(int(round(run_in / dt)), None),
                         cutoff_hz=None)


# ------------------------------------------------------------------ fixtures
@pytest.fixture(scope="module")
def records():
    """Scoring record per preset (20 s, seed SCORE_SEED)."""
    return {name: synthetic_training(Pantograph.preset(name), DT, seed=SCORE_SEED)
            for name in PRESETS}


@pytest.fixture(scope="module")
def fitted():
    """Default-fitted estimator per (name, preset); gplfm fits by ML once per preset."""
    cache = {}

    def get(name, preset):
        if (name, preset) not in cache:
            cache[name, preset] = CLASSES[name]().fit(Pantograph.preset(preset), DT)
        return cache[name, preset]

    return get


def _balanced_pbh_matrix(a, h, lam):
    """[λI - A; H] in the balanced, column-normalised form pbh_measures uses."""
    _, (scale, _) = linalg.matrix_balance(a, permute=False, separate=True)
    ab = a / scale[:, None] * scale[None, :]
    hb = h * scale[None, :]
    mat = np.vstack([lam * np.eye(a.shape[0]) - ab, hb])
    return mat / np.linalg.norm(mat, axis=0)


# ------------------------------------------------------------ observability
@pytest.mark.parametrize("preset", PRESETS)
def test_random_walk_force_unobservable_without_dummy(preset):
    """rank 2N of 2N+1 at s = 0: [x; p] = [-A^-1 B; 1] is an exact null vector."""
    model = Pantograph.preset(preset)
    aug = random_walk_model(model, DT, force_rw_std=50.0, acc_noise_std=0.05, dummy_std=None)
    n2 = 2 * model.n
    a, b, _, _ = model.matrices()
    v = np.append(-np.linalg.solve(a, b[:, 0]), 1.0)
    # the static response to a constant p: no state derivative, no acceleration
    assert np.abs(aug.a @ v).max() <= 1e-12 * np.abs(aug.a).max() * np.abs(v).max()
    assert np.abs(aug.h @ v).max() <= 1e-12 * np.abs(aug.h).max() * np.abs(v).max()
    mat = _balanced_pbh_matrix(aug.a, aug.h, 0.0)
    sv = np.linalg.svd(mat, compute_uv=False)
    assert np.linalg.matrix_rank(mat, tol=1e-12 * sv[0]) == n2  # 2N of 2N+1
    measures = dict(_kalman.pbh_measures(aug.a, aug.h))
    assert min(measures.values()) < 1e-14
    # discrete pair: the random walk's eigenvalue 1 is undetectable, the design refuses
    with pytest.raises(ValueError, match="not detectable"):
        _kalman.SteadyStateKalman.design(aug.f, aug.h, aug.q, aug.r)


@pytest.mark.parametrize("preset", PRESETS)
def test_dummy_measurement_makes_akf_observable(preset):
    model = Pantograph.preset(preset)
    est = AugmentedKalmanFilter().fit(model, DT)
    aug = est.augmented_
    mat = _balanced_pbh_matrix(aug.a, aug.h, 0.0)
    sv = np.linalg.svd(mat, compute_uv=False)
    assert np.linalg.matrix_rank(mat, tol=1e-12 * sv[0]) == 2 * model.n + 1
    # every mode, continuous and discrete: eight or more orders above round-off
    for a in (aug.a, aug.f):
        assert min(m for _, m in _kalman.pbh_measures(a, aug.h)) > 1e-8
    # and the steady-state filter is stable
    acl = aug.f @ (np.eye(aug.f.shape[0]) - est.kalman_.K @ aug.h)
    assert np.abs(np.linalg.eigvals(acl)).max() < 1.0


@pytest.mark.parametrize("nu", [1.5, 2.5])
@pytest.mark.parametrize("preset", PRESETS)
def test_matern_latent_force_observable_without_dummy(preset, nu):
    model = Pantograph.preset(preset)
    ell = 0.05
    aug = latent_force_model(model, DT, nu=nu, length_scale=ell, force_std=65.0,
                             acc_noise_std=0.05)
    assert aug.h.shape[0] == 2  # accelerations only
    lam = np.sqrt(2 * nu) / ell
    # exact eigenvalues (the Matérn block is a Jordan block, computed ones scatter)
    eig = np.concatenate([np.linalg.eigvals(model.matrices()[0]), [-lam]])
    assert np.all(eig.real < 0)  # mean-reverting: nothing on the imaginary axis
    measures = [m for _, m in _kalman.pbh_measures(aug.a, aug.h, eig)]
    assert min(measures) > 1e-8
    for lam_k in eig:
        mat = _balanced_pbh_matrix(aug.a, aug.h, lam_k)
        sv = np.linalg.svd(mat, compute_uv=False)
        assert np.linalg.matrix_rank(mat, tol=1e-12 * sv[0]) == aug.a.shape[0]
    _kalman.SteadyStateKalman.design(aug.f, aug.h, aug.q, aug.r)  # solvable


# -------------------------------------------------------- building blocks
def test_van_loan_matches_quadrature():
    model = Pantograph.preset("en50318-2mass")
    aug = random_walk_model(model, 0.01, force_rw_std=50.0, acc_noise_std=0.05, dummy_std=0.01)
    a, g, qc, dt = aug.a, aug.g, aug.qc, 0.01
    assert np.allclose(aug.f, linalg.expm(a * dt), rtol=0, atol=1e-14)
    q_num, _ = integrate.quad_vec(
        lambda s: linalg.expm(a * s) @ g @ qc @ g.T @ linalg.expm(a * s).T, 0.0, dt,
        epsabs=0.0, epsrel=1e-12)
    assert np.allclose(aug.q, q_num, rtol=1e-9, atol=1e-12 * np.abs(q_num).max())
    # the mean propagation is the zero-order hold of (A, B)
    amat, bmat, _, _ = model.matrices()
    n = amat.shape[0]
    zoh = linalg.expm(np.block([[amat, bmat], [np.zeros((1, n + 1))]]) * dt)
    assert np.allclose(aug.f[:n, n], zoh[:n, n], rtol=1e-12, atol=0)


@pytest.mark.parametrize("method", ["modal", "schur"])
def test_lti_simulate_equals_loop(method):
    rng = np.random.default_rng(5)
    n, q, p, t_len = 6, 2, 3, 3000
    m = rng.standard_normal((n, n))
    m *= 0.999 / np.abs(np.linalg.eigvals(m)).max()
    b, c, d = rng.standard_normal((n, q)), rng.standard_normal((p, n)), rng.standard_normal((p, q))
    u, s0 = rng.standard_normal((q, t_len)), rng.standard_normal(n)
    y = _kalman.lti_simulate(m, b, u, s0, c, d, method=method)
    s, ref = s0.copy(), np.empty((p, t_len))
    for k in range(t_len):
        ref[:, k] = c @ s + d @ u[:, k]
        s = m @ s + b @ u[:, k]
    assert np.abs(y - ref).max() < 1e-10 * np.abs(ref).max()


def test_lti_simulate_rejects_unknown_method():
    with pytest.raises(ValueError, match="method"):
        _kalman.lti_simulate(np.eye(2) * 0.5, None, 10, np.ones(2), method="fft")


def test_doubling_dare_equals_schur_dare():
    model = Pantograph.preset("seed")
    ss = AugmentedKalmanFilter().fit(model, DT).kalman_
    f, h, q, r = ss.F_w, ss.H_w, ss.Q_w, ss.R_w
    p_schur = linalg.solve_discrete_are(f.T, h.T, q, r)
    p_sda = _kalman._dare_doubling(f, h, q, r)
    assert np.abs(p_sda - p_schur).max() < 1e-8 * np.abs(p_schur).max()
    assert _kalman._dare_residual(f, h, q, r, ss.P_prior_w) < 1e-12


def test_correlated_noise_dare_equals_scipys_generalised_dare():
    """``dare(..., s=S)`` (reduced to the uncorrelated DARE, what jis uses) against scipy's
    solver of the DARE with the cross term, on a random joint noise covariance."""
    from pantobench.estimators._kalman_riccati import dare

    rng = np.random.default_rng(3)
    n, m = 6, 2
    f = rng.standard_normal((n, n))
    f *= 0.97 / np.abs(np.linalg.eigvals(f)).max()
    h = rng.standard_normal((m, n))
    g = rng.standard_normal((n + m, n + m))
    joint = g @ g.T + 0.1 * np.eye(n + m)  # [[Q, S], [S', R]], positive definite
    q, sc, r = joint[:n, :n], joint[:n, n:], joint[n:, n:]
    p = dare(f, h, q, r, s=sc)
    ref = linalg.solve_discrete_are(f.T, h.T, q, r, s=sc)
    assert np.abs(p - ref).max() < 1e-9 * np.abs(ref).max()
    k = f @ p @ h.T + sc
    res = f @ p @ f.T + q - k @ np.linalg.solve(h @ p @ h.T + r, k.T) - p
    assert np.abs(res).max() < 1e-12 * np.abs(p).max()


def test_log_likelihood_equals_filterpy():
    """The ML objective of gplfm is filterpy's summed innovation log-likelihood."""
    model = Pantograph.preset("benchmark-3mass")
    rec = synthetic_training(model, DT, seed=SCORE_SEED, duration=1.5)
    aug = latent_force_model(model, DT, nu=2.5, length_scale=0.05, force_std=60.0,
                             acc_noise_std=0.05)
    ss = _kalman.SteadyStateKalman.design(aug.f, aug.h, aug.q, aug.r, smoother=False)
    zw = rec.acc / ss.w
    _, _, ll_w = _kalman.filterpy_filter(ss.F_w, ss.H_w, ss.Q_w, ss.R_w, zw, p0=ss.P_prior_w,
                                         log_likelihood=True)
    ll_ref = ll_w - rec.acc.shape[0] * np.log(ss.w).sum()  # Jacobian of z = w * zw
    assert abs(ss.log_likelihood(rec.acc) - ll_ref) < 1e-9 * abs(ll_ref)


# ------------------------------------------------- fast path == filterpy
def _assert_close(fast, ref, what):
    for field in ("force", "states", "variance"):
        a, b = getattr(fast, field), getattr(ref, field)
        # variances: relative to their size (the wide prior's reach 2.4e3 N²)
        scale = np.maximum(1.0, np.abs(b)) if field == "variance" else 1.0
        err = (np.abs(a - b) / scale).max()
        assert err <= TOL, f"{what}: {field} differs from filterpy by {err:.3g}"


@pytest.mark.parametrize("preset", PRESETS)
@pytest.mark.parametrize("name", ["akf", "akf-rts"])
def test_fast_path_equals_filterpy(name, preset, records, fitted):
    """Steady-state filter/smoother == filterpy KalmanFilter loop (+ rts_smoother),
    every sample from the first (0 skipped), force, states and variance."""
    fast_est = fitted(name, preset)
    rec = records[preset]
    acc = rec.acc[:N_COMPARE]
    slow_est = CLASSES[name](method="filterpy", bias_corner=fast_est.bias_corner).fit(
        Pantograph.preset(preset), DT)
    fast = fast_est.estimate(acc, rec.static_force)
    slow = slow_est.estimate(acc, rec.static_force)
    _assert_close(fast, slow, f"{name} on {preset}")
    if name == "akf-rts":  # the smoothed variance rises to the filtered one at the end
        # the filter of the same model (its offset states: akf removes offsets from the samples)
        z = np.zeros((acc.shape[0], 3))
        z[:, :2] = acc
        i = fast_est.augmented_.force_index
        _, filt_var = fast_est.kalman_.filter(z, index=i, columns=[i])
        assert slow.variance[-1] == pytest.approx(filt_var[-1], rel=1e-9)
        assert slow.variance[N_COMPARE // 2] < 0.9 * slow.variance[-1]


def test_gplfm_fast_path_equals_filterpy(records):
    preset = "seed"
    # fixed: no ML fit needed here; offset states off: their exactness is in test_bias.py
    params = {"length_scale": 0.05, "force_std": 65.0, "bias_corner": None}
    model = Pantograph.preset(preset)
    rec = records[preset]
    acc = rec.acc[:N_COMPARE]
    fast = GaussianProcessLatentForce(**params).fit(model, DT).estimate(acc, rec.static_force)
    slow = GaussianProcessLatentForce(**params, method="filterpy").fit(model, DT).estimate(
        acc, rec.static_force)
    _assert_close(fast, slow, "gplfm on seed")


def test_schur_path_equals_modal_path(records, fitted):
    """The two LTI implementations agree on the real filter (not only on random data)."""
    ss = fitted("akf-rts", "benchmark-3mass").kalman_
    z = np.column_stack([records["benchmark-3mass"].acc, np.zeros(20000)])
    xp_m, _ = ss.filter(z, method="modal")
    xp_s, _ = ss.filter(z, method="schur")
    xs_m, _ = ss.smooth(z, method="modal")
    xs_s, _ = ss.smooth(z, method="schur")
    assert np.abs(xp_m - xp_s).max() < TOL
    assert np.abs(xs_m - xs_s).max() < TOL


# ------------------------------------------------------------- accuracy
@pytest.mark.parametrize("preset", PRESETS)
@pytest.mark.parametrize("name", list(CLASSES))
def test_nominal_accuracy(name, preset, records, fitted):
    rec = records[preset]
    out = fitted(name, preset).estimate(rec.acc, rec.static_force, dt=DT)
    score = dynamic_nrmse(rec.force, out.force, DT, run_in=2.0)
    assert score < MAX_NRMSE[name], f"{name} on {preset}: dynamic NRMSE {score:.4f}"


@pytest.mark.parametrize("name", list(CLASSES))
def test_mean_is_the_prior(name, fitted):
    """The accelerations of a record with mean 150 N are those of one with mean
    120 N: with the prior F0 = 120 N the estimate's mean is 120 N, not 150 N."""
    model = Pantograph.preset("benchmark-3mass")
    rec = synthetic_training(model, DT, seed=SCORE_SEED, static_force=150.0)
    low = synthetic_training(model, DT, seed=SCORE_SEED, static_force=120.0)
    # the record starts after a warm-up, so its force mean is 150 N to within a newton
    assert np.abs(rec.acc - low.acc).max() < 1e-9 and abs(rec.force.mean() - 150.0) < 1.0
    out = fitted(name, "benchmark-3mass").estimate(rec.acc, 120.0)
    k = int(2.0 / DT)
    assert abs(out.force[k:].mean() - 120.0) < 1.0


@pytest.mark.parametrize("name", list(CLASSES))
def test_wrong_prior_shifts_by_exactly_the_offset(name, records, fitted):
    rec = records["seed"]
    est = fitted(name, "seed")
    base = est.estimate(rec.acc[:5000], rec.static_force)
    shifted = est.estimate(rec.acc[:5000], rec.static_force + 13.5)
    assert np.abs(shifted.force - base.force - 13.5).max() < 1e-9
    assert np.array_equal(shifted.states, base.states)
    assert np.array_equal(shifted.variance, base.variance)


def test_akf_is_causal(records, fitted):
    rec = records["en50318-2mass"]
    est = fitted("akf", "en50318-2mass")
    full = est.estimate(rec.acc, 120.0).force
    changed = rec.acc.copy()
    changed[10000:] += 1.0
    assert np.abs(est.estimate(changed, 120.0).force[:10000] - full[:10000]).max() < 1e-9
    assert np.abs(est.estimate(rec.acc[:10000], 120.0).force - full[:10000]).max() < 1e-9


# --------------------------------------------------------- gplfm training
def test_gplfm_fit_is_a_likelihood_maximum(fitted):
    model = Pantograph.preset("seed")
    est = fitted("gplfm", "seed")
    acc = synthetic_training(model, DT, seed=TRAINING_SEED).acc

    def ll(ell, sig):
        _, ss = est._design(model, DT, ell, sig, smoother=False)
        return ss.log_likelihood(acc)

    best = ll(est.length_scale_, est.force_std_)
    assert best == pytest.approx(est.log_likelihood_, rel=1e-12, abs=1e-6)
    for f_l, f_s in ((1.05, 1), (1 / 1.05, 1), (1, 1.05), (1, 1 / 1.05)):
        assert ll(est.length_scale_ * f_l, est.force_std_ * f_s) < best
    assert 2 * DT < est.length_scale_ < 10.0 and 0.1 < est.force_std_ < 1e4


def test_gplfm_fit_through_the_sensor_leaves_the_start_grid():
    """The training fit through the default sensor on benchmark-3mass is a likelihood maximum.

    A plain L-BFGS-B from the grid's best point took its first step to a bound the design
    refuses and came back with the grid point (ℓ, σ_f) = (0.03 s, 20 N); the fit is
    estimators._tuning.maximise now (grid-scaled steps).
    """
    from pantobench.plant.sensors import Accelerometer

    model, sensor = Pantograph.preset("benchmark-3mass"), Accelerometer()
    est = GaussianProcessLatentForce().fit(model, DT, sensor=sensor)
    acc = synthetic_training(model, DT, seed=TRAINING_SEED, sensor=sensor).acc

    def ll(ell, sig):
        return est._design(model, DT, ell, sig, smoother=False, sensor=sensor)[1] \
            .log_likelihood(acc)

    best = ll(est.length_scale_, est.force_std_)
    assert best == pytest.approx(est.log_likelihood_, rel=1e-12, abs=1e-6)
    for f_l, f_s in ((1.05, 1), (1 / 1.05, 1), (1, 1.05), (1, 1 / 1.05)):
        assert ll(est.length_scale_ * f_l, est.force_std_ * f_s) < best


def test_gplfm_default_training_is_its_own_seed_and_deterministic(fitted):
    model = Pantograph.preset("seed")
    first = fitted("gplfm", "seed")
    explicit = GaussianProcessLatentForce().fit(
        model, DT, training=synthetic_training(model, DT, seed=TRAINING_SEED))
    assert explicit.length_scale_ == first.length_scale_
    assert explicit.force_std_ == first.force_std_
    assert TRAINING_SEED != SCORE_SEED
    rec = synthetic_training(model, DT, seed=SCORE_SEED, duration=3.0)
    a, b = first.estimate(rec.acc, 120.0), explicit.estimate(rec.acc, 120.0)
    assert np.array_equal(a.force, b.force) and np.array_equal(a.variance, b.variance)


def test_gplfm_fixed_hyperparameters_skip_training():
    est = GaussianProcessLatentForce(length_scale=0.05, force_std=60.0).fit(
        Pantograph.preset("seed"), DT)
    assert est.n_evaluations_ == 0 and np.isnan(est.log_likelihood_)
    assert (est.length_scale_, est.force_std_) == (0.05, 60.0)


def test_akf_deterministic():
    model = Pantograph.preset("seed")
    rec = synthetic_training(model, DT, seed=SCORE_SEED, duration=3.0)
    a = AugmentedKalmanSmoother().fit(model, DT).estimate(rec.acc, 120.0)
    b = AugmentedKalmanSmoother().fit(model, DT).estimate(rec.acc, 120.0)
    assert np.array_equal(a.force, b.force) and np.array_equal(a.states, b.states)


# ------------------------------------------------------------ validation
@pytest.mark.parametrize(("cls", "params", "name"), [
    (AugmentedKalmanFilter, {"force_rw_std": -1.0}, "force_rw_std"),
    (AugmentedKalmanFilter, {"acc_noise_std": 0.0}, "acc_noise_std"),
    (AugmentedKalmanFilter, {"dummy_std": float("nan")}, "dummy_std"),
    (AugmentedKalmanSmoother, {"method": "loop"}, "method"),
    (GaussianProcessLatentForce, {"nu": 2.0}, "nu"),
    (GaussianProcessLatentForce, {"length_scale": 0.0}, "length_scale"),
    (GaussianProcessLatentForce, {"force_std": -5.0, "length_scale": 0.1}, "force_std"),
    (GaussianProcessLatentForce, {"training_seed": 1.5}, "training_seed"),
])
def test_bad_parameters_raise_value_error(cls, params, name):
    with pytest.raises(ValueError, match=name):
        cls(**params).fit(Pantograph.preset("seed"), DT)


def test_default_dummy_std_is_200_newton_deflection():
    for preset in PRESETS:
        model = Pantograph.preset(preset)
        est = AugmentedKalmanFilter().fit(model, DT)
        assert est.dummy_std_ == pytest.approx(200.0 / model.stiffness[-1])
