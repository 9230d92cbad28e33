"""Observer-type estimators: ``luenberger-pso``, ``uio``, ``jis``.

The thresholds sit about 1.3x above the scores measured when they were set
(the figure stands in a comment beside each assertion). Records:
synthetic_training(model, 1e-3, seed=2024), switched on mid-run (5 s warm-up);
dynamic NRMSE = RMSE of P - P̂ with means removed after a 2 s run-in, divided by
the std of P; the trivial P̂ = F0 scores 1.0.
"""

from __future__ import annotations

import warnings

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from pantobench.estimators import luenberger_pso as lp
from pantobench.estimators import registry
from pantobench.estimators._decoupling import decoupled_system, marginal_chain
from pantobench.estimators._lti import zoh
from pantobench.estimators.checks import spy_training
from pantobench.estimators.jis import JointInputStateEstimator
from pantobench.estimators.luenberger_pso import LuenbergerPSO
from pantobench.estimators.training import synthetic_training
from pantobench.estimators.uio import UnknownInputObserver
from pantobench.plant import Pantograph

PRESETS = ["seed", "benchmark-3mass", "en50318-2mass"]
DT = 1e-3
SCORE_SEED = 2024  # never a training seed: training seeds are derived 32-bit numbers


def dynamic_nrmse(est, truth, run_in=2.0, dt=DT):
    k = int(round(run_in / dt))
    e, t = np.asarray(est)[k:], np.asarray(truth)[k:]
    err = (t - t.mean()) - (e - e.mean())
    return float(np.sqrt(np.mean(err**2)) / t.std())


def sine_record(model, freq, amp=20.0, duration=10.0):
    t = np.arange(0.0, duration, DT)
    force = model.static_force + amp * np.sin(2 * np.pi * freq * t)
    _, acc = model.replay(DT, force)
    return acc, force


@pytest.fixture(scope="module", params=PRESETS)
def preset(request):
    model = Pantograph.preset(request.param)
    return model, synthetic_training(model, DT, seed=SCORE_SEED)


@pytest.fixture(scope="module")
def models():
    return {name: Pantograph.preset(name) for name in PRESETS}


# ------------------------------------------------------------ registry
@pytest.mark.parametrize("name, cls", [("luenberger-pso", LuenbergerPSO),
                                       ("uio", UnknownInputObserver),
                                       ("jis", JointInputStateEstimator)])
def test_registered(name, cls):
    assert registry.get(name) is cls


def test_tags():
    assert LuenbergerPSO.get_tag("needs_training") and LuenbergerPSO.get_tag("stochastic")
    for cls in (UnknownInputObserver, JointInputStateEstimator):
        assert cls.get_tag("online") and not cls.get_tag("stochastic")


# ---------------------------------------------------- pole parameterisation
@settings(max_examples=200, deadline=None)
@given(theta=arrays(np.float64, 6, elements=st.floats(allow_nan=False, allow_infinity=False)),
       n_real=st.sampled_from([0, 2, 4, 6]))
def test_any_real_vector_maps_to_stable_conjugate_closed_poles(theta, n_real):
    p = lp.poles_from_vector(theta, n_real)
    assert p.size == 6
    assert np.all(p.real < 0)
    np.testing.assert_allclose(np.sort_complex(p), np.sort_complex(np.conj(p)), rtol=1e-12)


def test_parameterisation_round_trip():
    w, z, r = 2 * np.pi * 3.0, 0.3, 40.0
    p = lp.poles_from_vector([np.log(w), np.log(z), np.log(r), np.log(2 * r)], n_real=2)
    np.testing.assert_allclose(np.abs(p[0]), w)
    np.testing.assert_allclose(-p[0].real / abs(p[0]), z)
    np.testing.assert_allclose(p[2:], [-r, -2 * r])
    over = lp.poles_from_vector([np.log(w), np.log(2.0)], n_real=0)  # ζ > 1: two reals
    assert np.all(over.imag == 0)
    np.testing.assert_allclose(np.prod(over).real, w**2)


# ----------------------------------------------------------- placement
def random_poles(rng, n_pairs, n_real=0):
    w = 2 * np.pi * np.exp(rng.uniform(np.log(0.1), np.log(150.0), n_pairs))
    z = rng.uniform(0.05, 0.95, n_pairs)
    pairs = [[-zi * wi + 1j * wi * np.sqrt(1 - zi**2), -zi * wi - 1j * wi * np.sqrt(1 - zi**2)]
             for wi, zi in zip(w, z, strict=True)]
    p = np.concatenate(pairs + [[]])
    return np.concatenate([p, -2 * np.pi * rng.uniform(0.1, 100.0, n_real)])


@pytest.mark.parametrize("name", PRESETS)
def test_placed_gains_are_verified(models, name):
    a, _, c, _ = models[name].matrices()
    rng = np.random.default_rng(5)
    for n_real in (0, 2):
        for _ in range(5):
            p = random_poles(rng, (a.shape[0] - n_real) // 2, n_real)
            gain = lp.place_observer(a, c, p)
            lam = np.sort_complex(np.linalg.eigvals(a - gain @ c))
            np.testing.assert_allclose(lam, np.sort_complex(p), rtol=1e-5)


def test_double_poles_allowed_triple_rejected(models):
    a, _, c, _ = models["benchmark-3mass"].matrices()
    double = [-5.0, -5.0, -20 + 30j, -20 - 30j, -60.0, -80.0]
    gain = lp.place_observer(a, c, double)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(a - gain @ c)),
                               np.sort_complex(np.array(double, dtype=complex)), rtol=1e-5)
    with pytest.raises(ValueError, match="repeat at most 2"):
        lp.place_observer(a, c, [-5.0, -5.0, -5.0, -20 + 30j, -20 - 30j, -60.0])


@pytest.mark.parametrize("poles, match", [
    ([-5.0, 1.0, -20 + 30j, -20 - 30j, -60.0, -80.0], "negative real parts"),
    ([-5.0, 0.0, -20 + 30j, -20 - 30j, -60.0, -80.0], "negative real parts"),
    ([-5.0, -5.0, -5.0, -20 + 30j, -20 - 30j, -60.0], "repeat at most 2"),
    ([-5.0, -6.0, -20 + 30j, -20 - 31j, -60.0, -80.0], "conjugate"),
    ([-5.0, -6.0], "6 poles"),
])
def test_explicit_bad_poles_raise(models, poles, match):
    est = LuenbergerPSO(poles=poles)
    with pytest.raises(ValueError, match=match):
        est.fit(models["benchmark-3mass"], DT)


def test_ill_conditioned_gain_rejected(models):
    a, _, c, _ = models["seed"].matrices()
    # poles far beyond the model's dynamics need a huge gain
    far = [-1e7 + 1e7j, -1e7 - 1e7j, -2e7 + 1e7j, -2e7 - 1e7j, -3e7, -4e7]
    with pytest.raises(ValueError, match="cannot be placed reliably"):
        lp.place_observer(a, c, far)


def test_capped_tits_yang_matches_control_place(models):
    """The documented claim: YT_MAXITER iterations give control.place's gain to < 1e-3."""
    rng = np.random.default_rng(11)
    for name in PRESETS:
        a, _, c, _ = models[name].matrices()
        for _ in range(3):
            p = random_poles(rng, a.shape[0] // 2)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                ref = control.place(a.T, c.T, p).T
            gain = lp.place_observer(a, c, p)
            assert np.linalg.norm(gain - ref) <= 1e-3 * np.linalg.norm(ref)


def test_linear_filter_modal_equals_loop(models):
    a, _, c, _ = models["en50318-2mass"].matrices()
    gain = lp.place_observer(a, c, [-3 + 20j, -3 - 20j, -1.0, -50.0])
    h, j = lp.force_readout(models["en50318-2mass"])
    u = np.random.default_rng(0).standard_normal((3000, 2))
    fast = lp.LinearFilter.from_continuous(a - gain @ c, gain, h, j, DT)
    slow = lp.LinearFilter.from_continuous(a - gain @ c, gain, h, j, DT, max_cond=0.0)
    assert fast._loop is None and slow._loop is not None
    np.testing.assert_allclose(fast.run(u), slow.run(u), rtol=1e-9, atol=1e-9)


# ------------------------------------------------------- luenberger-pso
def test_pso_fit_is_deterministic_and_keeps_its_record(models):
    kw = dict(n_particles=4, n_iter=3, random_state=3)
    a = LuenbergerPSO(**kw).fit(models["en50318-2mass"], DT)
    b = LuenbergerPSO(**kw).fit(models["en50318-2mass"], DT)
    np.testing.assert_array_equal(a.poles_, b.poles_)
    np.testing.assert_array_equal(a.gain_, b.gain_)
    assert a.history_.shape == (3,) and np.all(np.diff(a.history_) <= 0)
    assert a.cost_ == a.history_[-1] and a.nfev_ == 12
    assert np.all(a.poles_.real < 0)
    amat, _, cmat, _ = a.model_.matrices()
    lam = np.sort_complex(np.linalg.eigvals(amat - a.gain_ @ cmat))
    np.testing.assert_allclose(lam, np.sort_complex(a.poles_), rtol=1e-5)


def test_explicit_poles_skip_pso(models):
    p = [-3 + 20j, -3 - 20j, -1.0, -50.0]
    model = models["en50318-2mass"]
    with spy_training() as seeds:  # no record is simulated for given poles
        est = LuenbergerPSO(poles=p).fit(model, DT)
    assert seeds == []
    assert est.history_.size == 0 and est.nfev_ == 0 and np.isnan(est.cost_)
    out = est.estimate(np.zeros((100, 2)), 120.0)
    np.testing.assert_array_equal(out.force, 120.0)  # equilibrium stays put
    # with a training record the cost is measured on it, as the PSO would
    rec = synthetic_training(model, DT, seed=5, duration=4.0)
    trained = LuenbergerPSO(poles=p).fit(model, DT, training=rec)
    np.testing.assert_array_equal(trained.gain_, est.gain_)
    problem = LuenbergerPSO().tuning_problem(model, DT, rec)
    assert trained.cost_ == problem.cost_of_gain(trained.gain_) and trained.cost_ > 0
    # the PSO-only parameters are not used (but checked against their declared constraints)
    odd = LuenbergerPSO(poles=p, n_real=4, n_particles=2, n_iter=1,
                        freq_range=(1.0, 2.0)).fit(model, DT)
    np.testing.assert_array_equal(odd.gain_, est.gain_)
    with pytest.raises(ValueError, match="n_particles must be an integer >= 2, got 0"):
        LuenbergerPSO(poles=p, n_particles=0).fit(model, DT)


@pytest.mark.parametrize("params, match", [
    ({"run_in": None}, "run_in must be a number >= 0, got None"),
    ({"run_in": -1.0}, "run_in must be a number >= 0, got -1.0"),
    ({"run_in": 19.999}, "run_in must leave at least 10 training samples"),
    ({"n_real": 3}, "n_real must be even"),
    ({"n_real": 2.0}, "n_real must be an integer"),
    ({"freq_range": (10.0, 1.0)}, "freq_range must satisfy"),
    ({"damping_range": None}, "damping_range must be a list or array, got None"),
    ({"n_particles": 1}, "n_particles must be an integer >= 2"),
    ({"random_state": "zero"}, "random_state must be None or an integer >= 0"),
])
def test_pso_bad_parameters_raise_value_error(models, params, match):
    est = LuenbergerPSO(**{"n_particles": 2, "n_iter": 1, **params})
    with pytest.raises(ValueError, match=match) as info:
        est.fit(models["en50318-2mass"], DT)
    assert "\n" not in str(info.value)


def test_pso_nominal_accuracy_small_budget_seed():
    model = Pantograph.preset("seed")
    rec = synthetic_training(model, DT, seed=SCORE_SEED)
    est = LuenbergerPSO(n_particles=12, n_iter=10).fit(model, DT)
    score = dynamic_nrmse(est.estimate(rec.acc, model.static_force).force, rec.force)
    assert score < 0.2, score  # measured 0.147 (random_state 0; 0.182, 0.212 for 1, 2)


@pytest.mark.slow
@pytest.mark.parametrize("name, limit", [("seed", 0.2), ("benchmark-3mass", 0.5),
                                         ("en50318-2mass", 0.25)])
def test_pso_nominal_accuracy_default_budget(name, limit):
    model = Pantograph.preset(name)
    rec = synthetic_training(model, DT, seed=SCORE_SEED)
    est = LuenbergerPSO().fit(model, DT)  # measured 0.157 / 0.197 / 0.084
    assert dynamic_nrmse(est.estimate(rec.acc, model.static_force).force, rec.force) < limit


@pytest.mark.slow
def test_pso_against_differential_evolution_same_budget():
    """Both optimisers on the same objective and the same budget; reports both."""
    from scipy.optimize import differential_evolution

    model = Pantograph.preset("benchmark-3mass")
    est = LuenbergerPSO(random_state=0).fit(model, DT)
    problem = est.tuning_problem(model, DT)
    assert problem.cost_of_gain(est.gain_) == pytest.approx(est.cost_, rel=1e-12)
    popsize = 5  # 5 x 6 dims = 30 per generation
    maxiter = est.nfev_ // (popsize * len(problem.bounds)) - 1
    de = differential_evolution(problem.objective, problem.bounds, popsize=popsize,
                                maxiter=maxiter, tol=0, seed=0, polish=False,
                                init="latinhypercube")
    print(f"PSO {est.cost_:.3f} N ({est.nfev_} evals) vs DE {de.fun:.3f} N ({de.nfev} evals)")
    assert de.nfev == est.nfev_
    # measured: PSO 3.915 N vs DE 4.720 N (mid-run training record)
    assert np.isfinite(de.fun) and est.cost_ < 1.5 * de.fun


# ------------------------------------------------------ invariant zeros
@pytest.mark.parametrize("name", PRESETS)
def test_invariant_zeros_double_at_origin(models, name):
    model = models[name]
    a, b, c, d = model.matrices()
    ns = a.shape[0]

    def system_matrix(s):
        return np.block([[s * np.eye(ns) - a, -b], [c, d]])

    # rank of the Rosenbrock matrix drops at s = 0 (normal rank 2N + 1)
    sv0 = np.linalg.svd(system_matrix(0.0), compute_uv=False)
    sv1 = np.linalg.svd(system_matrix(0.7 + 3.1j), compute_uv=False)
    assert sv0[-1] < 1e-12 * sv0[0] and sv1[-1] > 1e-6 * sv1[0]
    # both channels vanish like s² (double zero)
    g = [np.abs(c @ np.linalg.solve(1j * w * np.eye(ns) - a, b) + d)[:, 0] for w in (1e-3, 1e-2)]
    np.testing.assert_allclose(g[1] / g[0], 100.0, rtol=1e-3)
    # decoupled system: the two zero eigenvalues are an unobservable Jordan chain
    abar, _, _, cbar = decoupled_system(a, b, c, d)
    v1, v2 = marginal_chain(abar, cbar, head=model.n - 1, n_masses=model.n)
    assert np.sum(np.abs(np.linalg.eigvals(abar)) < 1e-6) == 2
    np.testing.assert_allclose(abar @ v1, 0.0, atol=1e-9)
    np.testing.assert_allclose(abar @ v2, v1, atol=1e-9)
    static = model.static_equilibrium(model.static_force + 1.0) - model.static_equilibrium()
    np.testing.assert_allclose(v1[:model.n], static / static[-1], rtol=1e-9)
    np.testing.assert_allclose(cbar @ np.column_stack([v1, v2]), 0.0, atol=1e-9)


@pytest.mark.parametrize("name", PRESETS)
def test_sampled_model_keeps_one_zero_at_one(models, name):
    a, b, c, d = models[name].matrices()
    eps = []
    for dt in (1e-3, 1e-4):
        phi, gam = zoh(a, b, dt)
        dist = np.sort(np.abs(np.linalg.eigvals(decoupled_system(phi, gam, c, d)[0]) - 1.0))
        assert dist[0] < 1e-10 and dist[1] < 1e-4 < dist[2]
        eps.append(dist[1])
    np.testing.assert_allclose(eps[1] / eps[0], 0.01, rtol=0.05)  # the second one is O(dt²)


@pytest.mark.parametrize("name", PRESETS)
def test_marginal_pair_isolated_at_coarse_sample_times(models, name):
    """The sampled pair (1 and 1 - O(dt²)) is found at 2, 5 and 10 ms, with its chain."""
    from pantobench.estimators._decoupling import ISOLATION_RATIO

    model = models[name]
    a, b, c, d = model.matrices()
    for dt in (2e-3, 5e-3, 1e-2):
        atil, _, _, cbar = decoupled_system(*zoh(a, b, dt), c, d)
        dist = np.sort(np.abs(np.linalg.eigvals(atil) - 1.0))
        assert dist[1] < 0.1 * ISOLATION_RATIO * dist[2]  # measured <= 6.5e-3 at 10 ms
        v1, v2 = marginal_chain(atil, cbar, head=model.n - 1, n_masses=model.n, eig=1.0,
                                unit=dt, obs_rtol=1e-4)
        np.testing.assert_allclose(atil @ v1, v1, atol=1e-9)
        resid = atil @ v2 - v2 - dt * v1  # (Ã - I) v2 = dt v1 - ε v2, ε = O(dt²)
        assert np.linalg.norm(resid) <= 2 * dist[1] * np.linalg.norm(v2)


def test_marginal_chain_refuses_a_pair_that_is_not_isolated():
    # three eigenvalues at 0: no isolated pair
    with pytest.raises(RuntimeError, match="no isolated marginal eigenvalue pair"):
        marginal_chain(np.zeros((4, 4)), np.ones((1, 4)), head=1, n_masses=2)
    # a pair at 0 and the next eigenvalue only 5x farther than the second: refused
    abar = np.diag([0.0, -1e-2, -5e-2, -3.0])
    with pytest.raises(RuntimeError, match="no isolated marginal eigenvalue pair"):
        marginal_chain(abar, np.ones((1, 4)), head=1, n_masses=2)


@pytest.mark.parametrize("dt", [2e-3, 5e-3])
@pytest.mark.parametrize("name", PRESETS)
def test_uio_and_jis_fit_and_score_at_coarser_sample_times(models, name, dt):
    """500 Hz and 200 Hz loggers: both fit, and keep their 1 kHz nominal accuracy."""
    model = models[name]
    rec = synthetic_training(model, dt, seed=SCORE_SEED)
    for cls in (UnknownInputObserver, JointInputStateEstimator):
        est = cls().fit(model, dt)
        out = est.estimate(rec.acc, model.static_force, dt=dt)
        score = dynamic_nrmse(out.force, rec.force, dt=dt)
        assert score < 0.2, (cls.__name__, score)  # measured 0.049-0.078 (1 ms: 0.073-0.081)


# ------------------------------------------------------------------ uio
@pytest.mark.parametrize("name", PRESETS)
def test_uio_decoupling_is_exact_without_regularisation(models, name):
    model = models[name]
    acc, force = sine_record(model, 3.0)
    # the decoupling alone: no leak, no offset estimate on the samples
    est = UnknownInputObserver(corner=0.0, bias_corner=None).fit(model, DT)
    p = est.estimate(acc, model.static_force).force
    err = np.sqrt(np.mean((p[2000:] - force[2000:]) ** 2)) / (20.0 / np.sqrt(2))
    assert err < 1e-3, err  # measured 1.4e-5 to 6.6e-5


@pytest.mark.parametrize("name", PRESETS)
def test_uio_poles_and_high_pass_price(models, name):
    model = models[name]
    est = UnknownInputObserver().fit(model, DT)
    f, g = est.system_
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(f)),
                               np.sort_complex(est.poles_), rtol=1e-6)
    wc = 2 * np.pi * est.corner
    assert np.any(np.isclose(np.abs(est.poles_), wc, rtol=1e-9))
    a, b, c, d = model.matrices()
    h, j = lp.force_readout(model)

    def transfer(freq):
        s = 2j * np.pi * freq
        plant = c @ np.linalg.solve(s * np.eye(a.shape[0]) - a, b) + d
        obs = h @ np.linalg.solve(s * np.eye(f.shape[0]) - f, g) + j
        return (obs @ plant)[0, 0]

    assert abs(transfer(est.corner / 5)) < 0.1  # the low band is lost (measured ~0.04)
    assert abs(transfer(1.0) - 1) < 0.15  # measured 0.04-0.08
    assert abs(transfer(5.0) - 1) < 0.02  # measured <= 0.007


def test_uio_bad_parameters(models):
    with pytest.raises(ValueError, match="corner"):
        UnknownInputObserver(corner=-1.0).fit(models["seed"], DT)
    for corner in (500.0, 800.0):  # at or above the Nyquist rate of 1 kHz
        with pytest.raises(ValueError, match="corner must be below the Nyquist rate 500 Hz"):
            UnknownInputObserver(corner=corner).fit(models["seed"], DT)
    for bad in (None, "0.05", [0.05]):
        with pytest.raises(ValueError, match="corner must be a number >= 0, got"):
            UnknownInputObserver(corner=bad).fit(models["seed"], DT)
    with pytest.raises(ValueError, match="min_damping"):
        UnknownInputObserver(min_damping=1.0).fit(models["seed"], DT)
    with pytest.raises(ValueError, match="poles"):
        UnknownInputObserver(poles=[-1.0]).fit(models["seed"], DT)
    with pytest.raises(ValueError, match="negative real parts"):
        UnknownInputObserver(poles=[-1.0, 2.0]).fit(models["en50318-2mass"], DT)


# ------------------------------------------------------------------ jis
@pytest.fixture(scope="module")
def jis_fitted(models):
    return {name: JointInputStateEstimator().fit(m, DT) for name, m in models.items()}


@pytest.mark.parametrize("name", PRESETS)
def test_jis_recovers_a_sinusoid_and_is_stable(models, jis_fitted, name):
    model, est = models[name], jis_fitted[name]
    acc, force = sine_record(model, 3.0)
    out = est.estimate(acc, model.static_force)
    err = np.sqrt(np.mean((out.force[2000:] - force[2000:]) ** 2)) / (20.0 / np.sqrt(2))
    # the least-squares start and the offset estimate absorb a little of the sine
    # over the first seconds (their price on a record that really starts at
    # rest): measured 0.041-0.065
    assert err < 0.1, err
    known = JointInputStateEstimator(unknown_start=False, bias_corner=None).fit(model, DT)
    out0 = known.estimate(acc, model.static_force)
    err0 = np.sqrt(np.mean((out0.force[2000:] - force[2000:]) ** 2)) / (20.0 / np.sqrt(2))
    assert err0 < 0.05, err0  # measured 0.013-0.017 (ZOH model of an FOH force + leak)
    f = est.system_[0]
    assert np.max(np.abs(np.linalg.eigvals(f))) < 1.0
    assert out.states.shape == (acc.shape[0], 2 * model.n)
    # no band: P^d owns only the noise part of the error (jis module docstring)
    assert out.variance is None and 0 < est.force_variance_ < np.inf


def test_jis_riccati_start_equals_plain_recursion(models, jis_fitted):
    """fit starts the GDM recursion at the decoupled DARE; from P⁻ = 0 it lands on the same."""
    from scipy.linalg import expm

    from pantobench.estimators import jis
    from pantobench.estimators._decoupling import kalman_split, leak_target

    model, est = models["en50318-2mass"], jis_fitted["en50318-2mass"]
    a, b, c, d = model.matrices()
    phi, gam = zoh(a, b, DT)
    atil, _, _, cbar = decoupled_system(phi, gam, c, d)
    v1, v2 = marginal_chain(atil, cbar, head=1, n_masses=2, eig=1.0, unit=DT, obs_rtol=1e-4)
    t, tinv, no = kalman_split(atil, v1, v2)
    target = expm(leak_target(2 * np.pi * est.corner, est.leak_damping) * DT)
    phi_r = phi - t[:, no:] @ ((tinv @ atil @ t)[no:, no:] - target) @ tinv[no:, :]
    r = 0.05**2 * np.eye(2)  # acc_noise_std=None without a sensor: 0.05 m/s²
    m_gain, k_gain, p_d, n_iter = jis.gdm_steady_state(phi_r, gam, c, d, np.zeros((4, 4)), r)
    assert n_iter > 1000 and est.n_iter_ < 10
    np.testing.assert_allclose(est.input_gain_, m_gain, rtol=1e-8)
    np.testing.assert_allclose(est.state_gain_, k_gain, rtol=1e-4)
    np.testing.assert_allclose(est.force_variance_, p_d[0, 0], rtol=1e-5)


def test_jis_process_noise_changes_gain(models):
    a = JointInputStateEstimator().fit(models["en50318-2mass"], DT)
    b = JointInputStateEstimator(process_noise=0.5).fit(models["en50318-2mass"], DT)
    assert not np.allclose(a.state_gain_, b.state_gain_)
    with pytest.raises(ValueError, match="corner"):
        JointInputStateEstimator(corner=0.0).fit(models["seed"], DT)
    with pytest.raises(ValueError, match="corner must be below the Nyquist rate 500 Hz"):
        JointInputStateEstimator(corner=500.0).fit(models["seed"], DT)


def test_jis_noise_parameter_is_acc_noise_std_as_in_the_kalman_estimators(models):
    from pantobench.estimators.akf import AugmentedKalmanFilter
    from pantobench.estimators.gplfm import GaussianProcessLatentForce

    for cls in (JointInputStateEstimator, AugmentedKalmanFilter):
        assert cls().get_params()["acc_noise_std"] is None  # None: the sensor's data sheet
    assert "acc_noise_std" in GaussianProcessLatentForce().get_params()
    with pytest.raises(ValueError, match="no parameter 'noise_rms'"):
        JointInputStateEstimator().set_params(noise_rms=0.1)
    with pytest.raises(ValueError, match="acc_noise_std"):
        JointInputStateEstimator(acc_noise_std=0.0).fit(models["seed"], DT)
    # it is the filter's R: without process noise the gains do not depend on its
    # scale, and the model-based force variance scales with it
    lo = JointInputStateEstimator().fit(models["en50318-2mass"], DT)
    hi = JointInputStateEstimator(acc_noise_std=0.5).fit(models["en50318-2mass"], DT)
    assert hi.force_variance_ == pytest.approx(100 * lo.force_variance_, rel=1e-6)
    np.testing.assert_allclose(hi.input_gain_, lo.input_gain_, rtol=1e-6)


# ---------------------------------------------------- nominal accuracy
def test_uio_and_jis_nominal_accuracy(preset, jis_fitted):
    model, rec = preset
    uio = UnknownInputObserver().fit(model, DT)
    for est, limit in ((uio, 0.25), (jis_fitted[model.name], 0.25)):  # measured 0.073-0.081
        score = dynamic_nrmse(est.estimate(rec.acc, model.static_force).force, rec.force)
        assert score < limit, (type(est).__name__, model.name, score)
