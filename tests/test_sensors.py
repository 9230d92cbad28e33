"""Accelerometer model: noise, bias, seeding, anti-alias filter, sampling, errors."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy import signal

from pantobench.plant.sensors import Accelerometer, SensorRecord


def _truth(rate: float, duration: float, k: int = 2, fill: float = 0.0):
    t = np.arange(int(round(rate * duration))) / rate
    return t, np.full((t.size, k), fill)


def _sine_fit(t, y, f):
    """Least-squares amplitude and phase (rad) of y ≈ a sin(2πft + φ) + c."""
    w = 2 * np.pi * f * t
    basis = np.column_stack([np.sin(w), np.cos(w), np.ones_like(t)])
    s, c, _ = np.linalg.lstsq(basis, y, rcond=None)[0]
    return np.hypot(s, c), np.arctan2(c, s)


def _butter_mag(f, fc, n):
    return 1.0 / np.sqrt(1.0 + (f / fc) ** (2 * n))


# ------------------------------------------------------------------ defaults
def test_defaults_documented_values():
    a = Accelerometer()
    assert a.rate_hz == 1000.0 and a.dt == 1e-3
    assert a.aa_order == 4 and a.aa_cutoff_hz is None and a.cutoff_hz == 250.0
    assert a.noise_rms == 0.05 and a.bias == 0.0 and a.quantisation is None
    # 1 / (2π·250·sin(π/8)) = 1.6636 ms
    assert a.delay_s == pytest.approx(1.66357e-3, rel=1e-4)
    # the default cutoff follows the rate under replace()
    assert dataclasses.replace(a, rate_hz=2000.0).cutoff_hz == 500.0


# --------------------------------------------------------------- noise, bias
def test_noise_rms_and_bias_as_configured():
    # 20 000 samples per channel on a zero truth (the filter of zero is zero).
    # Standard errors: mean σ/√m = 3.5e-4 m/s², relative std 1/√(2m) = 0.5 %;
    # tolerances are 5 standard errors.
    m = 20_000
    t, acc = _truth(1000.0, m / 1000.0)
    sensor = Accelerometer(noise_rms=(0.05, 0.2), bias=(0.1, -0.3))
    rec = sensor.measure(t, acc, 7)
    assert rec.acc.shape == (m, 2)
    mean, std = rec.acc.mean(axis=0), rec.acc.std(axis=0)
    assert np.all(np.abs(mean - [0.1, -0.3]) < 5 * np.array([0.05, 0.2]) / np.sqrt(m))
    np.testing.assert_allclose(std, [0.05, 0.2], rtol=5 / np.sqrt(2 * m))
    # white: lag-1 autocorrelation within 5/√m of zero
    d = rec.acc - mean
    rho = (d[1:] * d[:-1]).mean(axis=0) / d.var(axis=0)
    assert np.all(np.abs(rho) < 5 / np.sqrt(m))


def test_noise_draws_are_common_random_numbers():
    t, acc = _truth(1000.0, 1.0)
    a = Accelerometer(noise_rms=0.05).measure(t, acc, 3).acc
    b = Accelerometer(noise_rms=0.10, bias=1.0).measure(t, acc, 3).acc
    np.testing.assert_allclose(b - 1.0, 2 * a, atol=1e-14)


def test_bias_walk_grows_like_sqrt_time():
    # 2000 channels x 1000 samples, no noise: the walk at the last sample has
    # std bias_walk·√((m-1)·dt); relative standard error 1/√(2·2000) = 1.6 %,
    # tolerance 5 of them.
    t, acc = _truth(1000.0, 1.0, k=2000)
    sensor = Accelerometer(aa_order=0, noise_rms=0.0, bias=0.5, bias_walk=0.02)
    y = sensor.measure(t, acc, 11).acc
    np.testing.assert_array_equal(y[0], 0.5)  # the walk starts at the bias
    expected = 0.02 * np.sqrt((t.size - 1) * 1e-3)
    assert y[-1].std() == pytest.approx(expected, rel=5 / np.sqrt(2 * 2000))


# ----------------------------------------------------------------- seeding
def test_same_seed_same_output_different_seed_different():
    t, acc = _truth(2000.0, 0.5)
    acc[:, 0] = np.sin(2 * np.pi * 7 * t)
    s = Accelerometer()
    r1, r2, r3 = s.measure(t, acc, 42), s.measure(t, acc, 42), s.measure(t, acc, 43)
    np.testing.assert_array_equal(r1.acc, r2.acc)
    assert not np.allclose(r1.acc, r3.acc)
    ss = np.random.SeedSequence(5)
    np.testing.assert_array_equal(s.measure(t, acc, ss).acc, s.measure(t, acc, ss).acc)
    gen = np.random.default_rng(1)
    g1, g2 = s.measure(t, acc, gen).acc, s.measure(t, acc, gen).acc
    assert not np.allclose(g1, g2)  # a Generator is advanced
    np.testing.assert_array_equal(g1, s.measure(t, acc, np.random.default_rng(1)).acc)


def test_measure_does_not_mutate_input_and_returns_read_only():
    t, acc = _truth(1000.0, 0.2)
    acc[:, 1] = np.cos(t)
    t0, acc0 = t.copy(), acc.copy()
    rec = Accelerometer().measure(t, acc, 0)
    np.testing.assert_array_equal(t, t0)
    np.testing.assert_array_equal(acc, acc0)
    with pytest.raises(ValueError):
        rec.acc[0, 0] = 1.0


# ----------------------------------------------------------- anti-alias filter
@pytest.mark.parametrize("truth_rate", [10_000.0, 20_000.0])
def test_antialias_attenuation_matches_butterworth(truth_rate):
    # 400 Hz (below the sensor Nyquist) and 750 Hz (aliases onto 250 Hz).
    # Expected: analogue |H| = 1/√(1+(f/fc)^8), times the first-order-hold
    # interpolation factor sinc²(f/truth_rate) (0.9947 at 400 Hz / 10 kHz).
    # The fit is noise-free; measured agreement 2.5e-7 (750 Hz at 10 kHz),
    # tolerance 1e-5 for the higher-order terms of the interpolation factor.
    # Without the sinc² factor the mismatch would be up to 1.8 %.
    sensor = Accelerometer(noise_rms=0.0)
    t = np.arange(int(truth_rate)) / truth_rate
    for f, f_seen in ((400.0, 400.0), (750.0, 250.0)):
        rec = sensor.measure(t, np.sin(2 * np.pi * f * t), 0)
        keep = rec.t >= 0.2  # start-up transient of the sine gone (τ ≈ 1 ms)
        amp, _ = _sine_fit(rec.t[keep], rec.acc[keep], f_seen)
        expected = _butter_mag(f, 250.0, 4) * np.sinc(f / truth_rate) ** 2
        assert amp == pytest.approx(expected, rel=1e-5)
    assert _butter_mag(750.0, 250.0, 4) < 10 ** (-38 / 20)  # 38 dB rejection of 750 Hz


def test_default_antialias_is_flat_in_the_scoring_band():
    # documented: the default analogue filter (order 4 at 250 Hz) is flat to
    # 8.4e-10 at 20 Hz, the EN 50317 band edge, and to 1.2e-14 at 5 Hz
    a = Accelerometer()
    z, p, k = signal.butter(a.aa_order, 2 * np.pi * a.cutoff_hz, analog=True, output="zpk")
    _, h = signal.freqs_zpk(z, p, k, 2 * np.pi * np.array([5.0, 20.0]))
    assert 1 - abs(h[1]) == pytest.approx(8.4e-10, rel=0.01)
    assert 1 - abs(h[0]) < 1e-13


@pytest.mark.parametrize("truth_rate", [1000.0, 10_000.0])
def test_no_surprise_at_5_hz_lag_is_the_butterworth_group_delay(truth_rate):
    # Expected at 5 Hz with fc = 250 Hz, order 4: magnitude 1 - 1.2e-14 (filter)
    # times sinc²(5/truth_rate) (1 - 8.2e-5 at 1 kHz); phase lag 2.9946°, i.e. a
    # delay of 1.6637 ms, which is the DC group delay delay_s to 5.5e-5
    # (measured 5.5e-5 at both truth rates; tolerance 2e-4).
    sensor = Accelerometer(noise_rms=0.0)
    t = np.arange(int(2 * truth_rate)) / truth_rate
    rec = sensor.measure(t, 3.0 * np.sin(2 * np.pi * 5 * t), 0)
    keep = rec.t >= 0.2
    amp, phase = _sine_fit(rec.t[keep], rec.acc[keep], 5.0)
    assert amp / 3.0 == pytest.approx(np.sinc(5 / truth_rate) ** 2, abs=1e-6)
    assert abs(1 - amp / 3.0) < 1e-4
    lag = -phase / (2 * np.pi * 5)
    assert lag == pytest.approx(sensor.delay_s, rel=2e-4)
    _, h = signal.freqs(*signal.butter(4, 2 * np.pi * 250, analog=True), [2 * np.pi * 5])
    assert np.degrees(phase) == pytest.approx(np.degrees(np.angle(h[0])), abs=1e-3)


def test_filter_starts_at_rest_on_first_sample():
    t, acc = _truth(5000.0, 0.2, fill=3.5)
    rec = Accelerometer(noise_rms=0.0).measure(t, acc, 0)
    np.testing.assert_allclose(rec.acc, 3.5, rtol=1e-12)


# ------------------------------------------------------------- quantisation
def test_quantisation_step_respected():
    t, acc = _truth(1000.0, 1.0)
    acc[:, 0] = np.sin(2 * np.pi * 3 * t)
    q = 0.01
    plain = Accelerometer().measure(t, acc, 9).acc
    quant = Accelerometer(quantisation=q).measure(t, acc, 9).acc
    steps = quant / q
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-9)
    assert np.abs(quant - plain).max() <= q / 2 + 1e-12
    assert np.unique(np.round(steps)).size > 10  # not a degenerate record


# ---------------------------------------------------------------- sampling
def test_decimation_picks_the_right_instants():
    rate = 5000.0
    t = 10.0 + np.arange(5003) / rate  # not a multiple of 5 samples, offset clock
    acc = np.column_stack([np.sin(t), np.cos(3 * t)])
    force = 120 + np.sin(7 * t)
    sensor = Accelerometer.ideal()
    rec = sensor.measure(t, acc, 0)
    assert isinstance(rec, SensorRecord)
    np.testing.assert_array_equal(rec.indices, np.arange(0, 5003, 5))
    np.testing.assert_array_equal(rec.t, t[::5])
    np.testing.assert_array_equal(rec.acc, acc[::5])
    np.testing.assert_array_equal(rec.pick(force), force[::5])
    assert rec.dt == 1e-3 and rec.truth_length == 5003
    ts, fs = sensor.pick(t, force)
    np.testing.assert_array_equal(ts, rec.t)
    np.testing.assert_array_equal(fs, rec.pick(force))
    np.testing.assert_array_equal(sensor.sample_indices(t), rec.indices)
    # 1-D truth gives a 1-D record
    assert sensor.measure(t, acc[:, 0], 0).acc.shape == (1001,)


def test_same_rate_truth_keeps_every_sample():
    t, acc = _truth(1000.0, 0.1, k=1)
    rec = Accelerometer.ideal().measure(t, acc + 1.0, 0)
    np.testing.assert_array_equal(rec.indices, np.arange(t.size))


# -------------------------------------------------------------- bad inputs
@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"rate_hz": 0.0}, "rate_hz"),
        ({"rate_hz": -1000.0}, "rate_hz"),
        ({"rate_hz": float("nan")}, "rate_hz"),
        ({"noise_rms": -0.1}, "noise_rms"),
        ({"noise_rms": (0.05, -0.1)}, "noise_rms"),
        ({"aa_cutoff_hz": 500.0}, "aa_cutoff_hz"),
        ({"aa_cutoff_hz": 800.0}, "aa_cutoff_hz"),
        ({"aa_cutoff_hz": float("nan")}, "aa_cutoff_hz"),
        ({"aa_cutoff_hz": 0.0}, "aa_cutoff_hz"),
        ({"aa_order": -1}, "aa_order"),
        ({"aa_order": 2.5}, "aa_order"),
        ({"aa_order": True}, "aa_order"),
        ({"bias": float("inf")}, "bias"),
        ({"bias_walk": -1.0}, "bias_walk"),
        ({"quantisation": 0.0}, "quantisation"),
    ],
)
def test_bad_parameters_raise_one_line_value_error(kwargs, name):
    with pytest.raises(ValueError, match=name) as err:
        Accelerometer(**kwargs)
    assert "\n" not in str(err.value)


def test_truth_rate_must_be_integer_multiple():
    t = np.arange(1500) / 1500.0
    with pytest.raises(ValueError, match=r"truth rate 1500 Hz .* rate_hz 1000 Hz"):
        Accelerometer().measure(t, np.zeros((t.size, 2)), 0)
    t = np.arange(500) / 500.0  # slower than the sensor
    with pytest.raises(ValueError, match="integer multiple"):
        Accelerometer().measure(t, np.zeros((t.size, 2)), 0)


@pytest.mark.parametrize(
    "case, match",
    [
        ("non_uniform", "uniformly sampled"),
        ("decreasing", "increasing"),
        ("shape", "acc must have shape"),
        ("nan", "acc must be finite"),
        ("rng", "rng"),
        ("bias_channels", "bias has 3 channel values"),
        ("short", "at least 2 samples"),
    ],
)
def test_bad_measure_inputs(case, match):
    t = np.arange(100) / 1000.0
    acc = np.zeros((100, 2))
    sensor, rng = Accelerometer(), 0
    if case == "non_uniform":
        t = t.copy()
        t[50] += 2e-4
    elif case == "decreasing":
        t = t[::-1]
    elif case == "shape":
        acc = np.zeros((99, 2))
    elif case == "nan":
        acc[3, 1] = np.nan
    elif case == "rng":
        rng = None
    elif case == "bias_channels":
        sensor = Accelerometer(bias=(0.0, 0.1, 0.2))
    elif case == "short":
        t, acc = t[:1], acc[:1]
    with pytest.raises(ValueError, match=match) as err:
        sensor.measure(t, acc, rng)
    assert "\n" not in str(err.value)


def test_pick_checks_length():
    t, acc = _truth(1000.0, 0.1)
    rec = Accelerometer().measure(t, acc, 0)
    with pytest.raises(ValueError, match="100 truth samples"):
        rec.pick(np.zeros(99))


def test_mid_run_switch_on_keeps_the_filter_state_and_samples_from_there():
    # 10 kHz truth, 1 kHz sensor, switch-on at truth sample 1234 (not on the
    # sensor's grid from sample 0): samples 1234, 1244, ... of the filtered truth
    t = np.arange(4000) / 10_000.0
    acc = np.column_stack([np.sin(2 * np.pi * 30 * t), np.cos(2 * np.pi * 45 * t)])
    quiet = Accelerometer(noise_rms=0.0)
    rec = quiet.measure(t, acc, 0, start_index=1234)
    np.testing.assert_array_equal(rec.indices, np.arange(1234, 4000, 10))
    np.testing.assert_array_equal(rec.acc, quiet.antialias(t, acc)[rec.indices])
    noisy = Accelerometer(noise_rms=0.1).measure(t, acc, 9, start_index=1234)
    draws = np.random.default_rng(9).standard_normal(rec.acc.shape)
    np.testing.assert_allclose(noisy.acc - rec.acc, 0.1 * draws, atol=1e-12)


@pytest.mark.parametrize("start", [-1, 4000, 2.5, True])
def test_bad_start_index(start):
    t, acc = _truth(1000.0, 4.0)
    with pytest.raises(ValueError, match="start_index must be an integer"):
        Accelerometer().measure(t, acc, 0, start_index=start)
