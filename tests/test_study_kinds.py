"""The sensors study's fits per sample rate and declared sensor, and coupled mode."""

from __future__ import annotations

import textwrap

import numpy as np

from pantobench.cli import main
from pantobench.studies import config, runner
from pantobench.studies.store import KEY_COLUMNS, Store

SENSORS = """
kind = "sensors"
estimators = ["inertial",
              { name = "inertial", params = { highpass_hz = 0.05 }, label = "inertial-0.05" }]
[scenario]
speeds_kmh = [300]
runs = 1
sensor_told = [true, false]
[[cases]]
label = "default"
[[cases]]
label = "rate=500Hz"
sensor = { rate_hz = 500 }
[[cases]]
label = "declared≠real"
sensor = { aa_order = 2, aa_cutoff_hz = 100, noise_rms = 0.2 }
declared = { }
told = [true]
"""

COUPLED = """
kind = "robustness"
estimators = ["inertial",
              { name = "inertial", params = { highpass_hz = 0.05 }, label = "inertial-0.05" }]
[plant]
mode = "coupled"
[scenario]
speeds_kmh = [300]
uncertainty_pct = [0, 10]
runs = 1
corner = false
start = "rest"
sensor_told = false
"""


def _cfg(tmp_path, text):
    path = tmp_path / "c.toml"
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


def test_sensor_cases_fit_at_their_rate_and_declared_sensor(tmp_path):
    cfg = config.with_seed(config.load("s", _cfg(tmp_path, SENSORS)), 1)
    assert cfg.dt_s == 1e-3  # lcm(500, 1000) Hz
    specs, mapping = runner.fit_specs(cfg, runner._classes(cfg))
    fit = {case: mapping[(case, "inertial")] for case, _ in mapping}
    assert fit["rate=500Hz"].dt == 2e-3 and fit["default"].dt == 1e-3
    assert fit["default (not told)"].sensor is None
    told = fit["declared≠real"].sensor
    assert told is not None and told.aa_order == 4 and told.noise_rms == 0.05


def test_sensors_study_rows(tmp_path):
    out = tmp_path / "out"
    assert main(["study", "s", "--config", str(_cfg(tmp_path, SENSORS)), "--serial",
                 "--quiet", "--seed", "4", "--out", str(out)]) == 0
    df = Store(out).scores()
    assert set(df.sensor_case) == {"default", "default (not told)", "rate=500Hz",
                                   "rate=500Hz (not told)", "declared≠real"}
    assert not df.duplicated(KEY_COLUMNS).any()
    told = df.groupby("sensor_case")["sensor_told"].first()
    assert told["default"] and not told["default (not told)"] and told["declared≠real"]
    # common random numbers: every case of the draw saw the same truth at 1 kHz
    same_rate = df[df.sensor_case.isin(["default", "default (not told)", "declared≠real"])]
    assert same_rate["truth_std_N"].nunique() == 1
    assert {s["sensor_case"] for s in Store(out).series()} == set(df.sensor_case)
    t500 = next(s for s in Store(out).series() if s["sensor_case"] == "rate=500Hz")
    assert np.isclose(t500["dt"], 2e-3)


def test_coupled_mode_reruns_the_drawn_pantograph(tmp_path):
    out = tmp_path / "out"
    assert main(["study", "c", "--config", str(_cfg(tmp_path, COUPLED)), "--serial",
                 "--quiet", "--seed", "4", "--out", str(out)]) == 0
    store = Store(out)
    df = store.scores()
    assert len(df) == 4 and not df.sensor_told.any()
    assert store.meta()["mode"] == "coupled"
    assert store.meta()["start"].startswith("at rest")
    # the drawn pantograph ran under the wire itself: its truth differs from the nominal's
    assert df.truth_std_N.nunique() == 2
    assert store.series()[0]["in_window"][0] == False  # noqa: E712 - at rest: window later
