"""Accelerometer offsets and AC coupling: plant, sensor model, estimator models."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from pantobench import estimators
from pantobench.estimators._kalman import SteadyStateKalman, pbh_measures
from pantobench.estimators._kalman_model import offset_walk
from pantobench.estimators._sensor import front_end_ss, sensor_chain
from pantobench.estimators.akf import random_walk_model
from pantobench.estimators.training import synthetic_training
from pantobench.plant import Pantograph
from pantobench.plant.sensors import Accelerometer
from pantobench.plant.validate import InputError

IEPE = Accelerometer(ac_order=1, ac_corner_hz=0.3)


# ------------------------------------------------------------------ plant side
def test_ac_coupling_gain_and_phase_match_the_analogue_high_pass():
    # a 2 Hz sine at 10 kHz through a 1st-order 0.3 Hz coupling (no anti-alias
    # filter): after the transient, gain and phase of s/(s + wc) at 2 Hz; the
    # FOH discretisation is exact for a piecewise-linear input, and a 2 Hz sine
    # sampled at 10 kHz is linear between samples to 2e-7 relative
    fs, f, fc = 10_000.0, 2.0, 0.3
    t = np.arange(0, 40.0, 1 / fs)
    x = np.sin(2 * np.pi * f * t)
    sensor = Accelerometer(rate_hz=fs, aa_order=0, noise_rms=0.0, ac_order=1,
                           ac_corner_hz=fc)
    y = sensor.antialias(t, x)
    h = 1j * f / (1j * f + fc)
    want = np.abs(h) * np.sin(2 * np.pi * f * t + np.angle(h))
    tail = t > 30.0  # transient exp(-2π fc t) < 1e-24
    np.testing.assert_allclose(y[tail], want[tail], atol=1e-6)


def test_ac_coupling_blocks_a_constant_offset_but_not_its_walk():
    t = np.arange(0, 20.0, 1e-3)
    zero = np.zeros((t.size, 2))
    dc = Accelerometer(aa_order=0, noise_rms=0.0, bias=0.5)
    ac = Accelerometer(aa_order=0, noise_rms=0.0, bias=0.5, ac_order=1, ac_corner_hz=0.3)
    np.testing.assert_array_equal(dc.measure(t, zero, 1).acc, 0.5)
    np.testing.assert_array_equal(ac.measure(t, zero, 1).acc, 0.0)
    walk = Accelerometer(aa_order=0, noise_rms=0.0, bias_walk=0.05)
    walk_ac = Accelerometer(aa_order=0, noise_rms=0.0, bias_walk=0.05, ac_order=1,
                            ac_corner_hz=0.3)
    w, w_ac = walk.measure(t, zero, 3).acc, walk_ac.measure(t, zero, 3).acc
    sos = signal.zpk2sos(*signal.ss2zpk(*signal.cont2discrete(
        signal.zpk2ss(*signal.butter(1, 2 * np.pi * 0.3, "highpass", analog=True,
                                     output="zpk")), 1e-3, method="foh")[:4]))
    np.testing.assert_allclose(w_ac, signal.sosfilt(sos, w, axis=0), atol=1e-15)
    assert np.abs(w).max() > 0.05  # the walk is there (std 0.05·√20 = 0.22 m/s² at 20 s)


@pytest.mark.parametrize("kw, match", [
    ({"ac_order": 1}, "needs ac_corner_hz"),
    ({"ac_corner_hz": 0.3}, "needs ac_order"),
    ({"ac_order": 5, "ac_corner_hz": 0.3}, "ac_order must be"),
    ({"ac_order": 1, "ac_corner_hz": 300.0}, "ac_corner_hz must be below 250"),
    ({"ac_order": 1, "ac_corner_hz": -1.0}, "ac_corner_hz"),
])
def test_ac_coupling_bad_input_is_one_line(kw, match):
    with pytest.raises(InputError, match=match):
        Accelerometer(**kw)


def test_sensor_toml_reads_the_ac_coupling(tmp_path):
    from pantobench.userfiles import load_sensor

    path = tmp_path / "iepe.toml"
    path.write_text('rate_hz = 1000\nnoise_rms = 0.05\n[antialias]\ntype = "butterworth"\n'
                    'order = 4\ncutoff_hz = 250\n[ac_coupling]\norder = 1\ncorner_hz = 0.3\n')
    s = load_sensor(path)
    assert (s.ac_order, s.ac_corner_hz) == (1, 0.3)
    path.write_text(path.read_text().replace("order = 1\n", "order = 0\n"))
    with pytest.raises(InputError, match=r"\[ac_coupling\]: order must be an integer >= 1"):
        load_sensor(path)


# ------------------------------------------------------------------ model side
@pytest.mark.parametrize("sensor", [IEPE, Accelerometer(aa_order=0, ac_order=2,
                                                        ac_corner_hz=0.4)])
def test_front_end_equals_the_product_of_the_analogue_filters(sensor):
    a, b, c, d = front_end_ss(sensor)
    w = 2 * np.pi * np.array([0.05, 0.3, 2.0, 20.0, 200.0])
    num, den = signal.ss2tf(a, b, c, d)
    _, h = signal.freqs(num[0], den, worN=w)
    want = np.ones_like(w, dtype=complex)
    if sensor.aa_order:
        want *= signal.freqs(*signal.butter(sensor.aa_order, 2 * np.pi * sensor.cutoff_hz,
                                            analog=True), worN=w)[1]
    want *= signal.freqs(*signal.butter(sensor.ac_order, 2 * np.pi * sensor.ac_corner_hz,
                                        "highpass", analog=True), worN=w)[1]
    np.testing.assert_allclose(h, want, rtol=1e-9, atol=1e-12)


def test_sensor_chain_with_coupling_only_keeps_the_feedthrough():
    model = Pantograph.preset("seed")
    a, b, c, d = model.matrices()
    a2, b2, c2, d2 = sensor_chain(a, b, c, d, Accelerometer(aa_order=0, ac_order=1,
                                                            ac_corner_hz=0.3))
    np.testing.assert_array_equal(d2, d)
    # at high frequency the coupled chain is the pantograph itself
    s = 2j * np.pi * 200.0
    h = c2 @ np.linalg.solve(s * np.eye(a2.shape[0]) - a2, b2) + d2
    h0 = c @ np.linalg.solve(s * np.eye(a.shape[0]) - a, b) + d
    np.testing.assert_allclose(h, h0 * s / (s + 2 * np.pi * 0.3), rtol=1e-9)


def test_offset_walk_sets_the_tracking_bandwidth():
    # scalar random walk in white noise: steady-state Kalman pole at exp(-ω dt)
    # with ω = sqrt(q / (var dt)) for ω dt << 1
    var, dt, corner = 2.5e-3, 1e-3, 0.03
    q = offset_walk(corner, [var], dt)[0] ** 2 * dt
    p = (q + np.sqrt(q * q + 4 * q * var)) / 2  # scalar DARE (prior covariance)
    pole = 1 - p / (p + var)
    np.testing.assert_allclose(-np.log(pole) / dt, 2 * np.pi * corner, rtol=1e-3)


def test_a_force_parabola_gives_constant_accelerations_along_the_static_compliances():
    # The identifiability statement of estimators._kalman_model: p = t²/2 has the
    # polynomial response x = α + β t + γ t²/2 with γ = -A⁻¹B (the static
    # deflection per unit force), β = A⁻¹γ, α = A⁻¹β; the accelerations are the
    # constant C α + ... and equal the static compliances of the two masses.
    for name in ("seed", "benchmark-3mass", "en50318-2mass"):
        model = Pantograph.preset(name)
        a, b, c, d = model.matrices()
        gamma = -np.linalg.solve(a, b)
        beta = np.linalg.solve(a, gamma)
        alpha = np.linalg.solve(a, beta)
        n = model.n
        np.testing.assert_allclose((c @ gamma + d).ravel(), 0, atol=1e-12)  # t² term
        np.testing.assert_allclose((c @ beta).ravel(), 0, atol=1e-12)  # t term
        np.testing.assert_allclose((c @ alpha).ravel(), gamma[[n - 2, n - 1], 0],
                                   rtol=1e-9)


def test_a_head_offset_walk_passes_for_a_slow_force():
    # The walk confound of docs/estimation.md section 6: the force whose head
    # acceleration is exactly a slow head offset (the head channel inverted) moves
    # the frame channel by the ratio of the static compliances only (0.03 on seed),
    # so a slow head walk and a slow force are told apart by the frame channel's
    # small share, far below the noise, and otherwise by the force prior alone.
    model = Pantograph.preset("seed")
    a, b, c, d = model.matrices()
    dh = d[1, 0]
    inverse = signal.StateSpace(a - b @ c[1:2] / dh, b / dh, -c[1:2] / dh, [[1.0 / dh]])
    t = np.arange(0.0, 120.0, 1e-3)
    walk = 0.01 * np.sin(2 * np.pi * 0.05 * t) * (1 - np.exp(-t / 10.0))  # slow, from rest
    _, force, _ = signal.lsim(inverse, walk, t)
    _, acc, _ = signal.lsim(signal.StateSpace(a, b, c, d), force, t)
    # the head sees the walk, to the simulation's discretisation (1e-5 of its amplitude)
    np.testing.assert_allclose(acc[:, 1], walk, atol=1e-7)
    gamma = -np.linalg.solve(a, b)[:, 0]  # static deflections per unit force
    late = t > 60.0
    ratio = np.std(acc[late, 0]) / np.std(walk[late])
    np.testing.assert_allclose(ratio, gamma[model.n - 2] / gamma[model.n - 1], rtol=0.02)
    assert ratio < 0.04
    # quasi-static: the force is the walk twice integrated over the head compliance,
    # |δp| = |w| / (|c_N| ω²), 15.7 N for 0.01 m/s² at 0.05 Hz (a line from the
    # switch-on, which the inverse's double integrator keeps, taken out)
    slow = force[late] - np.polyval(np.polyfit(t[late], force[late], 1), t[late])
    omega = 2 * np.pi * 0.05
    np.testing.assert_allclose(np.std(slow), np.std(walk[late]) / (abs(gamma[model.n - 1])
                                                                   * omega ** 2), rtol=0.03)


def _head_sine_gain(est, f, amplitude=0.01):
    # the estimate's amplitude at f, over whole periods in the middle of the record,
    # against the force whose head acceleration is the sinusoid (head channel inverted)
    a, b, c, d = est.model_.matrices()
    w = 2 * np.pi * f
    head = c[1] @ np.linalg.solve(1j * w * np.eye(a.shape[0]) - a, b[:, 0]) + d[1, 0]
    span = int(round(np.ceil(10 * f) / f / est.dt_))
    t = np.arange(2 * span) * est.dt_
    acc = np.zeros((t.size, 2))
    acc[:, 1] = amplitude * np.sin(w * t)
    p = est.estimate(acc, 120.0).force - 120.0
    mid = slice(span // 2, span // 2 + span)
    return abs(2 * np.mean(p[mid] * np.exp(-1j * w * t[mid])) * head / (-1j * amplitude))


@pytest.mark.parametrize("name, params", [
    ("gplfm", {"dummy_force": 100.0}), ("gplfm", {"dummy_force": 300.0}),
    ("gplfm", {"dummy_force": 200.0, "nu": 1.5}), ("akf-rts", {})])
def test_smoothers_take_a_head_motion_above_the_offset_crossover_as_force(name, params):
    # What a head-channel walk costs, whatever the prior (docs/estimation.md section 6):
    # the offset states take the head channel's content only below a crossover of a
    # few hundredths of a hertz (the walk's power falls as 1/ω², the head's answer to
    # a force rises as ω⁴); above it the smoothers take a head motion alone as the
    # force that makes it, gain one, for every dummy and Matérn order. Their walk
    # cost is the walk's content above the crossover, the same for all of them.
    fixed = {"length_scale": 0.057, "force_std": 78.0} if name == "gplfm" else {}
    est = estimators.get(name)(bias_corner=0.03, **fixed, **params).fit(
        Pantograph.preset("seed"), 1e-3, sensor=Accelerometer())
    assert _head_sine_gain(est, 0.01) < 0.02
    for f in (0.1, 0.3, 1.0):
        assert abs(_head_sine_gain(est, f) - 1.0) < 0.12, f


def _offset_model(dummy, sensor=None):
    model = Pantograph.preset("seed")
    return random_walk_model(model, 1e-3, force_rw_std=50.0, acc_noise_std=None,
                             dummy_std=dummy, sensor=sensor, prior=True, bias_corner=0.03)


def test_offsets_are_observable_and_the_force_mean_is_not_without_the_dummy():
    aug = _offset_model(None, Accelerometer())
    assert aug.n_bias == 2 and aug.h[:, aug.bias_slice].tolist() == [[1, 0], [0, 1]]
    # PBH at z = 1 (triple: the force's random walk and the two offsets): exactly
    # one singular value of [I - F; H] vanishes (relative to the largest)
    sv = np.linalg.svd(np.vstack([np.eye(aug.f.shape[0]) - aug.f, aug.h]), compute_uv=False)
    assert sv[-1] < 1e-12 * sv[0] and sv[-2] > 1e-9 * sv[0], sv[-3:] / sv[0]
    assert min(m for lam, m in pbh_measures(aug.f, aug.h) if abs(lam - 1) < 1e-9) < 1e-10
    # the one unobservable direction at z = 1 has no offset component
    lam, vec = np.linalg.eig(aug.f)
    null = [v for k, v in zip(lam, vec.T, strict=True) if abs(k - 1) < 1e-9
            and np.linalg.norm(aug.h @ v) < 1e-9 * np.linalg.norm(v)]
    assert len(null) == 1
    v = np.real_if_close(null[0])
    assert np.abs(v[aug.bias_slice]).max() < 1e-9 * np.abs(v).max()
    assert abs(v[aug.force_index]) > 0.1 * np.abs(v).max()
    SteadyStateKalman.design(*(getattr(_offset_model(1.25, Accelerometer()), k)
                               for k in "fhqr"))


def test_offset_states_fast_path_equals_filterpy():
    # tolerance 5e-7 N, not the 1e-8 N of the models without offsets: filterpy's
    # loop runs in SI units, where the offsets' 1 (m/s²)² prior sits beside
    # deflection variances of 1e-12 m²; measured 1.3e-8 to 1.6e-7 N with a sensor
    model = Pantograph.preset("seed")
    tr = synthetic_training(model, 1e-3, seed=5, duration=1.5, sensor=Accelerometer())
    acc = tr.acc + np.array([0.2, -0.3])
    for name in ("akf", "akf-rts"):
        est = estimators.get(name)(bias_corner=0.03).fit(model, 1e-3, sensor=Accelerometer())
        ref = estimators.get(name)(bias_corner=0.03, method="filterpy").fit(
            model, 1e-3, sensor=Accelerometer())
        np.testing.assert_allclose(est.estimate(acc, 120.0).force,
                                   ref.estimate(acc, 120.0).force, atol=5e-7)


@pytest.mark.parametrize("name, bound", [
    # the smoother's offset states learn it from the record (2 % of the force std)
    ("akf-rts", 0.02),
    # the causal estimators remove a constant from the samples exactly (rounding)
    ("akf", 1e-9), ("uio", 1e-9), ("jis", 1e-9)])
def test_offset_handling_makes_an_offset_nearly_invisible(name, bound):
    # a constant offset of (0.5, -0.5) m/s² moves the estimate (after 2 s) by less
    # than the bound (a fraction of the force std) once the estimator estimates
    # offsets; without, by 10-300 %
    model = Pantograph.preset("seed")
    tr = synthetic_training(model, 1e-3, seed=5, duration=6.0, sensor=Accelerometer())
    acc, off = tr.acc, tr.acc + np.array([0.5, -0.5])
    sd = np.std(tr.force)
    moved = {}
    for corner in (None, 0.03):
        est = estimators.get(name)(bias_corner=corner).fit(model, 1e-3,
                                                          sensor=Accelerometer())
        d = est.estimate(off, 120.0).force - est.estimate(acc, 120.0).force
        moved[corner] = np.std(d[2000:]) / sd
    assert moved[0.03] < bound and moved[None] > 0.1, moved


def test_ac_coupled_sensor_gets_no_offset_states():
    aug = _offset_model(1.25, IEPE)
    assert aug.n_bias == 0
    assert aug.n_filter == 2 * (IEPE.aa_order + IEPE.ac_order)


@pytest.mark.parametrize("form", ["mean", "line"])
def test_offset_estimate_reproduces_a_constant_and_is_causal(form):
    # linear and exact on a constant (b̂(a + b) = b̂(a) + b), so the corrected
    # samples do not see the offset at all; sample k uses samples <= k only
    from pantobench.estimators._offsets import offset_estimate, remove_offsets

    rng = np.random.default_rng(3)
    dt, n = 1e-3, 6000
    a = rng.normal(size=(n, 2))
    b = np.array([0.5, -0.1])
    np.testing.assert_allclose(offset_estimate(a + b, dt, 0.03, form) - b,
                               offset_estimate(a, dt, 0.03, form), rtol=0, atol=1e-10)
    np.testing.assert_allclose(remove_offsets(a + b, dt, 0.03, form),
                               remove_offsets(a, dt, 0.03, form), rtol=0, atol=1e-10)
    changed = a.copy()
    changed[3000:] += 1.0
    np.testing.assert_array_equal(offset_estimate(changed, dt, 0.03, form)[:3000],
                                  offset_estimate(a, dt, 0.03, form)[:3000])
    np.testing.assert_array_equal(remove_offsets(a, dt, None, form), a)
    # one sample explains itself (the line through two points as well)
    first = 2 if form == "line" else 1
    np.testing.assert_allclose(remove_offsets(a, dt, 0.03, form)[:first], 0.0, atol=1e-12)
    with pytest.raises(ValueError, match="samples, channels"):
        offset_estimate(a[:, 0], dt, 0.03, form)
    with pytest.raises(ValueError, match="form"):
        remove_offsets(a, dt, None, "median")


def test_offset_estimates_on_a_sine_motion_match_their_analytic_error():
    # a = cos(ωt) (velocity sin(ωt)/ω, bounded) + b: the weighted mean's error
    # settles to the first-order low-pass of the cosine, amplitude
    # 1/sqrt(1 + (ωτ)²); the line through the integral fits the unknown start
    # velocity too, and its error is smaller by about ωτ again
    from pantobench.estimators._offsets import offset_estimate

    dt, f, corner = 1e-3, 0.46, 0.03
    t = np.arange(0, 120.0, dt)
    w, tau = 2 * np.pi * f, 1 / (2 * np.pi * corner)
    a = (np.cos(w * t) + 0.2)[:, None]
    late = t > 10 * tau  # the start forgotten to exp(-10)
    err_mean = offset_estimate(a, dt, corner, "mean")[late, 0] - 0.2
    err_line = offset_estimate(a, dt, corner, "line")[late, 0] - 0.2
    amp_mean = np.sqrt(2) * np.std(err_mean)
    np.testing.assert_allclose(amp_mean, 1 / np.sqrt(1 + (w * tau) ** 2), rtol=0.01)
    assert np.sqrt(2) * np.std(err_line) < 2 * amp_mean / (w * tau)
    assert abs(err_line.mean()) < 1e-3 and abs(err_mean.mean()) < 1e-3


MEMS = Accelerometer(zero_g_offset=0.5)  # a data sheet stating a ±50 mg zero-g offset


#: A small PSO for the luenberger-pso cases (its search is not what is tested).
SMALL_PSO = {"n_particles": 4, "n_iter": 2}


def _quick(name):
    return SMALL_PSO if name == "luenberger-pso" else {}


@pytest.mark.parametrize("name", ["akf", "uio", "jis", "luenberger-pso"])
def test_causal_estimators_do_not_see_a_constant_offset(name):
    # told a sensor whose data sheet states a zero-g offset, the default estimators
    # remove the offsets' causal estimate from the samples, which reproduces a
    # constant exactly: a constant offset moves the estimate by rounding only,
    # from the first sample (force std 25 N)
    model = Pantograph.preset("seed")
    tr = synthetic_training(model, 1e-3, seed=5, duration=3.0, sensor=Accelerometer())
    est = estimators.get(name)(**_quick(name)).fit(model, 1e-3, sensor=MEMS)
    moved = (est.estimate(tr.acc + np.array([0.5, -0.5]), 120.0).force
             - est.estimate(tr.acc, 120.0).force)
    assert np.abs(moved).max() < 1e-6 * np.std(tr.force)


@pytest.mark.parametrize("name", ["akf", "akf-rts", "gplfm", "uio", "jis", "luenberger-pso"])
def test_auto_offsets_follow_the_data_sheet(name):
    # bias_corner="auto" (the default of every estimator with offsets) is the offset
    # estimate (or states) at BIAS_CORNER on a sensor stating a zero-g offset and
    # none on one that states none, bit for bit
    from pantobench.estimators._offsets import BIAS_CORNER

    model = Pantograph.preset("seed")
    tr = synthetic_training(model, 1e-3, seed=5, duration=3.0, sensor=Accelerometer())
    acc = tr.acc + np.array([0.1, -0.1])
    cls = estimators.get(name)
    assert cls().bias_corner == "auto"

    def force(sensor, **params):
        est = cls(**_quick(name), **params).fit(model, 1e-3, sensor=sensor)
        return est.estimate(acc, 120.0).force

    np.testing.assert_array_equal(force(MEMS), force(MEMS, bias_corner=BIAS_CORNER))
    clean = force(Accelerometer())
    np.testing.assert_array_equal(clean, force(Accelerometer(), bias_corner=None))
    assert np.abs(clean - force(MEMS)).max() > 1.0  # the 0.1 m/s² offset, left in


def test_declared_corner():
    from pantobench.estimators._offsets import BIAS_CORNER, declared_corner

    assert declared_corner("auto", MEMS) == BIAS_CORNER
    assert declared_corner("auto", Accelerometer()) is None
    assert declared_corner("auto", None) is None
    assert declared_corner(0.1, None) == 0.1 and declared_corner(None, MEMS) is None
    with pytest.raises(ValueError, match="auto"):
        declared_corner("on", MEMS)


@pytest.mark.parametrize("sheet", [MEMS, Accelerometer(ac_order=1, ac_corner_hz=0.3)],
                         ids=["zero-g offset", "AC coupling"])
def test_training_through_another_data_sheet_is_refused(sheet):
    # the zero-g bound decides the offset handling and the AC coupling changes the
    # record: a training record measured through the clean sheet would tune the
    # estimator for another front end
    from pantobench.estimators.base import datasheet

    model = Pantograph.preset("seed")
    tr = synthetic_training(model, 1e-3, seed=5, duration=3.0, sensor=Accelerometer())
    assert datasheet(sheet) != datasheet(Accelerometer())
    with pytest.raises(ValueError, match="tune on records of the sensor"):
        estimators.get("akf")().fit(model, 1e-3, training=tr, sensor=sheet)


def test_undo_ac_coupling_inverts_the_sensor_up_to_a_constant():
    # the coupling discretised (FOH) at the sampling rate, inverted exactly: what is
    # left is the coupling's unknown state at the switch-on, a constant for order 1
    from pantobench.estimators._sensor import undo_ac_coupling, without_ac_coupling

    dt = 1e-3
    t = np.arange(0, 6.0, dt)
    x = np.column_stack([np.sin(2 * np.pi * 1.7 * t) + 0.3, 0.5 * np.cos(2 * np.pi * 0.4 * t)])
    sensor = Accelerometer(aa_order=0, noise_rms=0.0, ac_order=1, ac_corner_hz=0.3)
    y = sensor.antialias(t, x)
    assert np.abs(y - x).max() > 0.3  # the coupling is there (the 0.3 DC is gone)
    left = undo_ac_coupling(y, sensor, dt) - x
    np.testing.assert_allclose(left - left[0], 0.0, atol=1e-9)
    np.testing.assert_array_equal(undo_ac_coupling(y, Accelerometer(), dt), y)
    assert without_ac_coupling(sensor).ac_order == 0 and without_ac_coupling(None) is None


@pytest.mark.parametrize("name", ["akf", "uio", "jis"])
def test_told_an_ac_coupled_sensor_the_causal_estimators_undo_it_and_remove_its_state(name):
    # a record through the IEPE front end (here: the DC record high-passed by the
    # coupling discretised at dt, started at rest): told the coupling, the
    # estimate is the DC-coupled estimator's with its offset estimate at the
    # default corner (the undone coupling leaves a constant per channel, which
    # the estimate removes as exactly as it removes an offset)
    from dataclasses import replace

    from pantobench.estimators._offsets import BIAS_CORNER
    from pantobench.estimators._sensor import ac_coupling_ss

    model = Pantograph.preset("seed")
    dc = Accelerometer()
    iepe = replace(dc, ac_order=1, ac_corner_hz=0.3)
    tr = synthetic_training(model, 1e-3, seed=5, duration=3.0, sensor=dc)
    ad, bd, cd, dd, _ = signal.cont2discrete(ac_coupling_ss(iepe), 1e-3, method="foh")
    hp = signal.zpk2sos(*signal.ss2zpk(ad, bd, cd, dd))
    # the coupling switched on in a state of its own (its memory of the past)
    acc = np.column_stack([signal.sosfilt(hp, tr.acc[:, i], zi=[[z, 0.0]])[0]
                           for i, z in enumerate((0.05, -0.1))])
    told = estimators.get(name)().fit(model, 1e-3, sensor=iepe)
    ref = estimators.get(name)(bias_corner=BIAS_CORNER).fit(model, 1e-3, sensor=dc)
    want = ref.estimate(tr.acc, 120.0).force
    got = told.estimate(acc, 120.0).force
    assert np.abs(signal.sosfilt(hp, tr.acc, axis=0) - tr.acc).max() > 0.05  # a real high-pass
    # the undone coupling leaves an exact constant, which the offset estimate
    # reproduces: the two agree to rounding from the first sample
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-6)


def _coupled_record(duration=6.0):
    # a record through the IEPE front end: the DC record high-passed by the coupling
    # discretised at dt, switched on in a state of its own (its memory of the past)
    from dataclasses import replace

    from pantobench.estimators._sensor import ac_coupling_ss

    model = Pantograph.preset("seed")
    dc = Accelerometer()
    iepe = replace(dc, ac_order=1, ac_corner_hz=0.3)
    tr = synthetic_training(model, 1e-3, seed=5, duration=duration, sensor=dc)
    ad, bd, cd, dd, _ = signal.cont2discrete(ac_coupling_ss(iepe), 1e-3, method="foh")
    hp = signal.zpk2sos(*signal.ss2zpk(ad, bd, cd, dd))
    acc = np.column_stack([signal.sosfilt(hp, tr.acc[:, i], zi=[[z, 0.0]])[0]
                           for i, z in enumerate((0.05, -0.1))])
    return model, dc, iepe, tr, acc


#: Fixed designs (no training fit, no PSO) of the two estimators that now undo
#: the coupling; the poles: a slow pair, a mid pair, a slow and a fast real.
#: gplfm's offset states forced on: the IEPE design always carries them (for the
#: constant the undo leaves), the clean DC sheet's "auto" none.
_FIXED = {"gplfm": {"length_scale": 0.05, "force_std": 40.0, "bias_corner": 0.03},
          "luenberger-pso": {"poles": [-3 + 20j, -3 - 20j, -8 + 40j, -8 - 40j, -1.0, -50.0]}}


@pytest.mark.parametrize("name, start, atol", [
    # gplfm: its offset states take the constant the undo leaves; measured at most
    # 6.9e-3 N from the first sample (22.8 N when the coupled record is given to the
    # DC design)
    ("gplfm", 0, 0.02),
    # luenberger-pso: no offset handling, so the constant gives a constant force
    # error (0.32 N here, the mean the dynamic scores remove) and a transient that
    # decays with the observer's poles: measured 2.5e-3 N after 3 s (2.0 N when the
    # coupled record is given to the DC design)
    ("luenberger-pso", 3000, 0.01),
])
def test_told_an_ac_coupled_sensor_gplfm_and_luenberger_undo_it(name, start, atol):
    model, dc, iepe, tr, acc = _coupled_record()
    cls = estimators.get(name)
    want = cls(**_FIXED[name]).fit(model, 1e-3, sensor=dc).estimate(tr.acc, 120.0).force
    told = cls(**_FIXED[name]).fit(model, 1e-3, sensor=iepe)
    got = told.estimate(acc, 120.0).force
    d = (got - want)[start:]
    if name == "luenberger-pso":
        d = d - d.mean()
    assert np.abs(d).max() < atol
    assert np.std(tr.force) > 10.0  # a force the tolerance is small against


def test_gplfm_dc_sensor_design_and_estimate_are_the_plain_smoother():
    # no AC coupling: the model is the DC front end with the bias_corner offset
    # states and the samples go in as they are, bit for bit
    from pantobench.estimators._kalman import SteadyStateKalman
    from pantobench.estimators.akf import DUMMY_FORCE
    from pantobench.estimators.gplfm import latent_force_model

    model, dc, _, tr, _ = _coupled_record(duration=3.0)
    est = estimators.get("gplfm")(**_FIXED["gplfm"]).fit(model, 1e-3, sensor=dc)
    aug = latent_force_model(model, 1e-3, nu=2.5, acc_noise_std=None, sensor=dc, prior=True,
                             dummy_std=DUMMY_FORCE / 160.0, **_FIXED["gplfm"])
    for field in ("f", "h", "q", "r", "prior"):
        np.testing.assert_array_equal(getattr(est.augmented_, field), getattr(aug, field))
    ss = SteadyStateKalman.design(aug.f, aug.h, aug.q, aug.r, prior=aug.prior, smoother=True)
    z = np.zeros((tr.acc.shape[0], aug.h.shape[0]))
    z[:, :2] = tr.acc
    i, n = aug.force_index, aug.n_plant
    x, _ = ss.smooth(z, index=i, columns=[*range(n), i])
    np.testing.assert_array_equal(est.estimate(tr.acc, 120.0).force, 120.0 + x[:, n])
    assert est.tune(tr.acc)["length_scale"] == 0.05


def test_luenberger_dc_sensor_estimate_is_the_plain_observer():
    # no AC coupling: the observer runs on the lag-compensated samples, bit for bit
    from pantobench.estimators._lag import compensate, lead_alpha
    from pantobench.estimators._lti import LinearFilter, force_readout

    model, dc, _, tr, _ = _coupled_record(duration=3.0)
    est = estimators.get("luenberger-pso")(**_FIXED["luenberger-pso"]).fit(model, 1e-3,
                                                                            sensor=dc)
    a, _, c, _ = model.matrices()
    h, j = force_readout(model)
    filt = LinearFilter.from_continuous(a - est.gain_ @ c, est.gain_, h, j, 1e-3)
    want = 120.0 + filt.run(compensate(tr.acc, lead_alpha(dc, 1e-3)))[:, 0]
    np.testing.assert_array_equal(est.estimate(tr.acc, 120.0).force, want)


def test_undo_poles_sit_exactly_on_the_unit_circle_and_higher_orders_are_refused():
    from pantobench.estimators._sensor import undo_ac_coupling
    from pantobench.plant.validate import InputError

    # first order at 1 kHz: the undone impulse response of the coupling is a unit impulse
    # and stays bounded (a pole a hair outside z = 1 would grow over the record)
    rng = np.random.default_rng(3)
    noise = rng.normal(0.0, 0.05, (30_000, 1))
    walk = undo_ac_coupling(noise, IEPE, 1e-3)
    omega = 2 * np.pi * IEPE.ac_corner_hz
    # a first-order integrator: the walk's std after T is ~ omega * 0.05 * sqrt(T * dt)
    assert np.std(walk[-1000:] - noise[-1000:]) < 10 * omega * 0.05 * np.sqrt(30.0 * 1e-3)
    second = Accelerometer(ac_order=2, ac_corner_hz=0.3)
    with pytest.raises(InputError, match="first-order AC couplings only"):
        undo_ac_coupling(noise, second, 1e-3)
    for name in ("akf", "uio", "jis", "gplfm", "luenberger-pso"):
        with pytest.raises(InputError, match="first-order AC couplings only"):
            estimators.get(name)().fit(Pantograph.preset("seed"), second.dt, sensor=second)
    estimators.get("akf-rts")().fit(Pantograph.preset("seed"), second.dt, sensor=second)
