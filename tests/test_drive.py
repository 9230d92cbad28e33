"""Estimation data from a run: mid-run switch-on of the logger, window, errors."""

import numpy as np
import pytest

from pantobench.plant import Accelerometer, Catenary, Pantograph
from pantobench.plant.coupled import run
from pantobench.plant.drive import measure, simulate, window_start_s

CAT = Catenary.preset("en50318-2002")
PAN = Pantograph.preset("en50318-2mass")
SEED = Pantograph.preset("seed")


@pytest.fixture(scope="module")
def record():
    # short run: 0.9 s before a one-span window
    return run(CAT, PAN, 250, x_start=120.0, x_end=250.0, window=(183.0, 240.0))


def test_window_start_s_is_the_first_window_sample(record):
    ws = window_start_s(record)
    i = int(np.argmax(record.in_window))
    assert ws == record.t[i] - record.t[0]
    assert record.x[i] >= 183.0 > record.x[i - 1]


@pytest.mark.parametrize("mode, pan", [("replay", SEED), ("coupled", PAN)])
def test_mid_run_first_sample_equals_full_record_at_that_instant(record, mode, pan):
    """Truth force, states and the filtered acceleration (no noise) at the first
    kept sample are those of the full record at the same instant."""
    quiet = Accelerometer(noise_rms=0.0)  # anti-alias filter on, no noise
    full = measure(record, pan, quiet, 0, mode=mode)
    start = window_start_s(record) - 0.5
    mid = measure(record, pan, quiet, 0, mode=mode, start=start)
    i = int(np.searchsorted(full.t, record.t[0] + start - 1e-9))
    assert mid.start_s == pytest.approx(start, abs=1e-9) and mid.t[0] == full.t[i]
    assert mid.t.size == full.t.size - i
    np.testing.assert_array_equal(mid.force, full.force[i:])
    np.testing.assert_array_equal(mid.states, full.states[i:])
    np.testing.assert_array_equal(mid.acc, full.acc[i:])  # filter ran on the whole truth
    np.testing.assert_array_equal(mid.in_window, full.in_window[i:])
    # the pantograph is in motion at the switch-on, not at rest
    assert np.abs(mid.states[0]).max() > 1e-5 and abs(mid.force[0] - PAN.static_force) > 0.1
    # the window follows the start: leading samples outside it, then the window
    assert not mid.in_window[0] and mid.in_window.any()
    assert full.start_s == 0.0


def test_mid_run_filter_is_not_restarted(record):
    """A filter restarted at rest on the first kept sample would differ: the
    front end is powered before the logger, so the kept samples carry no
    switch-on transient."""
    quiet = Accelerometer(noise_rms=0.0)
    start = window_start_s(record) - 0.5
    mid = measure(record, SEED, quiet, 0, start=start)
    _, acc = SEED.replay(record.dt, record.contact_force)
    i0 = int(round(start / record.dt))
    restarted = quiet.antialias(record.t[i0:], acc[i0:, -2:])
    assert np.abs(mid.acc[:5] - restarted[:5]).max() > 1e-3


def test_start_position_means_the_same_instant(record):
    quiet = Accelerometer(noise_rms=0.0)
    i = 400
    a = measure(record, SEED, quiet, 0, start_position=float(record.x[i]))
    b = measure(record, SEED, quiet, 0, start=float(record.t[i] - record.t[0]))
    assert a.start_s == b.start_s == pytest.approx(record.t[i] - record.t[0])
    np.testing.assert_array_equal(a.acc, b.acc)


def test_noise_is_drawn_for_the_kept_samples_only(record):
    """Documented choice: the k-th kept sample gets the k-th draw of the rng,
    whatever the start (same seed, same noise sequence)."""
    sensor, quiet = Accelerometer(noise_rms=0.05), Accelerometer(noise_rms=0.0)
    start = 0.3
    noisy = measure(record, SEED, sensor, np.random.default_rng(4), start=start)
    clean = measure(record, SEED, quiet, 0, start=start)
    noise = noisy.acc - clean.acc
    expected = 0.05 * np.random.default_rng(4).standard_normal(noise.shape)
    np.testing.assert_allclose(noise, expected, atol=1e-12)
    full = measure(record, SEED, sensor, np.random.default_rng(4)).acc
    full_clean = measure(record, SEED, quiet, 0).acc
    np.testing.assert_allclose((full - full_clean)[:noise.shape[0]], noise, atol=1e-12)


def test_simulate_passes_start_through():
    rec, data = simulate(CAT, SEED, 250, start=1.0)
    assert data.start_s == pytest.approx(1.0) and data.t[0] == pytest.approx(rec.t[0] + 1.0)
    assert data.in_window.any() and not data.in_window[0]


@pytest.mark.parametrize("kw, match", [
    ({"start": -0.1}, "start -0.1 s lies outside the run"),
    ({"start": 100.0}, "start 100.0 s lies outside the run"),
    ({"start": float("nan")}, "start must be finite"),
    ({"start": 0.4, "start_position": 170.0}, "not both"),
    ({"start_position": 10.0}, "start_position 10.0 m lies outside the run"),
    ({"start_position": 200.0}, "at or after the beginning of the report window"),
    ({"start": "window"}, "start must be a number in seconds"),
    ({"start_position": [1.0, 2.0]}, "start_position must be a scalar"),
])
def test_bad_start_raises_one_line(record, kw, match):
    with pytest.raises(ValueError, match=match) as err:
        measure(record, SEED, Accelerometer(), 0, **kw)
    assert "\n" not in str(err.value)


def test_start_at_the_window_is_refused(record):
    ws = window_start_s(record)
    with pytest.raises(ValueError, match="window must follow the start"):
        measure(record, SEED, Accelerometer(), 0, start=ws)
    measure(record, SEED, Accelerometer(), 0, start=ws - record.dt)  # one step before: fine
