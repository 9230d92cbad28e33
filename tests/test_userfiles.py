"""User inputs of ``pantobench estimate``: pantograph and sensor TOML, recordings."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from conftest import pantograph_text, sensor_text

from pantobench import userfiles
from pantobench.estimators.base import datasheet
from pantobench.plant import Pantograph
from pantobench.plant.sensors import Accelerometer
from pantobench.plant.validate import InputError
from pantobench.userfiles import (
    G,
    load_sensor,
    parse_columns,
    read_recording,
    resolve_pantograph,
)

SEED_TOML = pantograph_text()
SENSOR_TOML = sensor_text()


def _write(tmp_path, name: str, text: str):
    path = tmp_path / name
    path.write_text(text)
    return path


def _one_line(exc_info) -> str:
    msg = str(exc_info.value)
    assert "\n" not in msg
    return msg


def _csv(tmp_path, n=2000, rate=1000.0, name="rec.csv", **cols):
    t = np.arange(n) / rate
    rng = np.random.default_rng(3)
    frame = {"t_s": t, "acc_1_m_s2": rng.standard_normal(n),
             "acc_2_m_s2": rng.standard_normal(n)}
    frame.update(cols)
    path = tmp_path / name
    pd.DataFrame(frame).to_csv(path, index=False)
    return path, frame


# --------------------------------------------------------------- pantograph
def test_pantograph_toml_builds_the_chain(tmp_path):
    pan = resolve_pantograph(_write(tmp_path, "p.toml", SEED_TOML))
    seed = Pantograph.preset("seed")
    assert (pan.masses, pan.stiffness, pan.damping, pan.static_force) == (
        seed.masses, seed.stiffness, seed.damping, seed.static_force)
    assert pan.name == "mine"


def test_pantograph_preset_and_closest_name():
    assert resolve_pantograph("seed") == Pantograph.preset("seed")
    with pytest.raises(InputError) as err:
        resolve_pantograph("sed")
    assert "did you mean 'seed'" in _one_line(err)


@pytest.mark.parametrize("edit, expect", [
    (("masses = [7.5, 9.0, 6.0]", "masses = [7.5, -9.0, 6.0]"), "masses must be > 0"),
    (("static_force = 120.0", ""), "missing key 'static_force'"),
    (("masses =", "mass ="), "did you mean 'masses'"),
    (("damping = [45.0, 0.1, 100.0]", "damping = [45.0, 0.1]"), "entries like masses"),
    (("masses = [7.5, 9.0, 6.0]\nstiffness = [7000.0, 15500.0, 160.0]\n"
      "damping = [45.0, 0.1, 100.0]", "masses = [7.5]\nstiffness = [1.0]\ndamping = [1.0]"),
     "at least 2 masses"),
    (("masses = [7.5, 9.0, 6.0]", "masses = [7.5, nan, 6.0]"), "finite"),
    (("masses = [7.5, 9.0, 6.0]", 'masses = [7.5, "x", 6.0]'), "list of numbers"),
    (("static_force = 120.0", "static_force = 120.0\nnoise = 1"), "unknown key 'noise'"),
    (("[", "[["), "not valid TOML"),
])
def test_bad_pantograph_toml(tmp_path, edit, expect):
    path = _write(tmp_path, "p.toml", SEED_TOML.replace(*edit))
    with pytest.raises(InputError) as err:
        resolve_pantograph(str(path))
    msg = _one_line(err)
    assert expect in msg and str(path) in msg


def test_missing_pantograph_file(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        resolve_pantograph(tmp_path / "nope.toml")


# ------------------------------------------------------------------- sensor
def test_sensor_toml_is_the_default_data_sheet(tmp_path):
    sensor = load_sensor(_write(tmp_path, "s.toml", SENSOR_TOML))
    assert datasheet(sensor) == datasheet(Accelerometer())
    assert sensor.bias == 0.0


def test_sensor_without_filter_and_two_noise_levels(tmp_path):
    text = SENSOR_TOML.replace('type = "butterworth"', 'type = "none"').replace(
        "noise_rms = 0.05", "noise_rms = [0.02, 0.04]\nquantisation = 0.001")
    sensor = load_sensor(_write(tmp_path, "s.toml", text))
    assert sensor.aa_order == 0
    assert sensor.noise_rms == (0.02, 0.04)
    assert sensor.quantisation == 0.001
    zero = load_sensor(_write(tmp_path, "z.toml", SENSOR_TOML.replace("order = 4", "order = 0")))
    assert zero.aa_order == 0


def test_sensor_toml_zero_g_offset(tmp_path):
    # the data sheet's zero-g offset bound is told (0 when the file has none)
    text = SENSOR_TOML.replace("noise_rms = 0.05", "noise_rms = 0.05\nzero_g_offset = 0.5")
    assert load_sensor(_write(tmp_path, "s.toml", text)).zero_g_offset == 0.5
    assert load_sensor(_write(tmp_path, "d.toml", SENSOR_TOML)).zero_g_offset == 0.0


@pytest.mark.parametrize("edit, expect", [
    (('type = "butterworth"', 'type = "bessel"'), "Butterworth anti-alias filter only"),
    (("cutoff_hz = 250.0", "cutoff_hz = 600.0"), "Nyquist"),
    (("cutoff_hz = 250.0", ""), "missing key 'cutoff_hz'"),
    (("rate_hz = 1000.0", ""), "missing key 'rate_hz'"),
    (("noise_rms = 0.05", "noise_rms = 0.05\nbias = 0.1"), "bias is not a data-sheet value"),
    (("noise_rms = 0.05", "noise_rms = [0.05, 0.05, 0.05]"), "one value or two"),
    (("noise_rms = 0.05", "noise_rms = -0.05"), "noise_rms must be >= 0"),
    (("noise_rms = 0.05", "noise_rms = 0.05\nzero_g_offset = -0.1"),
     "zero_g_offset must be >= 0"),
    (("noise_rms = 0.05", "noise_rms = 0.05\nzero_g_offset = [0.1, 0.2]"),
     "zero_g_offset must be one"),
    (("order = 4", "order = 4\ncutof = 3"), "did you mean 'cutoff_hz'"),
    (("rate_hz = 1000.0", "rate = 1000.0"), "did you mean 'rate_hz'"),
])
def test_bad_sensor_toml(tmp_path, edit, expect):
    path = _write(tmp_path, "s.toml", SENSOR_TOML.replace(*edit))
    with pytest.raises(InputError) as err:
        load_sensor(path)
    assert expect in _one_line(err)


def test_example_files_load():
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "examples"
    assert resolve_pantograph(root / "my_pantograph.toml").masses == Pantograph.preset(
        "seed").masses
    assert datasheet(load_sensor(root / "my_sensor.toml")) == datasheet(Accelerometer())


# --------------------------------------------------------------- recordings
def test_columns_guessed_from_the_simulate_writer(tmp_path):
    path, frame = _csv(tmp_path, force_true_N=np.zeros(2000))
    rec = read_recording(path)
    assert rec.columns == {"t": "t_s", "a_frame": "acc_1_m_s2", "a_head": "acc_2_m_s2"}
    assert set(rec.guessed) == {"t", "a_frame", "a_head"}
    assert rec.rate_hz == 1000.0 and rec.n == 2000
    np.testing.assert_array_equal(rec.acc[:, 0], frame["acc_1_m_s2"])
    np.testing.assert_array_equal(rec.acc[:, 1], frame["acc_2_m_s2"])


def test_explicit_columns_g_units_and_declared_rate(tmp_path):
    path = tmp_path / "r.csv"
    x = np.linspace(0.0, 1.0, 600)
    pd.DataFrame({"head_g": x, "frame_g": -x}).to_csv(path, index=False)
    rec = read_recording(path, parse_columns("a_frame=frame_g,a_head=head_g"), rate_hz=500.0,
                         g=True)
    assert rec.columns["t"] is None and rec.guessed == ()
    np.testing.assert_allclose(rec.acc[:, 1], G * x)
    np.testing.assert_allclose(rec.t, np.arange(600) / 500.0)


def test_npz_with_an_acceleration_block(tmp_path):
    path = tmp_path / "r.npz"
    acc = np.random.default_rng(0).standard_normal((300, 2))
    np.savez(path, time=np.arange(300) * 0.002, acc=acc, dt=0.002)
    rec = read_recording(path)
    assert rec.columns == {"t": "time", "a_frame": "acc[0]", "a_head": "acc[1]"}
    assert rec.rate_hz == 500.0
    np.testing.assert_array_equal(rec.acc, acc)


def test_unknown_column_suggests_the_closest(tmp_path):
    path, _ = _csv(tmp_path)
    with pytest.raises(InputError) as err:
        read_recording(path, parse_columns("a_head=acc_2_ms2"))
    assert "did you mean 'acc_2_m_s2'" in _one_line(err)
    with pytest.raises(InputError, match="did you mean 'a_head'"):
        parse_columns("a_haed=x")


def test_one_channel_is_refused(tmp_path):
    path = tmp_path / "one.csv"
    pd.DataFrame({"t": np.arange(100) / 1e3, "acc_1": np.zeros(100)}).to_csv(path, index=False)
    with pytest.raises(InputError) as err:
        read_recording(path)
    assert "two acceleration channels" in _one_line(err) and "found 1" in str(err.value)


def test_no_time_column_needs_a_rate(tmp_path):
    path = tmp_path / "r.csv"
    pd.DataFrame({"a1": np.zeros(100), "a2": np.zeros(100)}).to_csv(path, index=False)
    with pytest.raises(InputError, match="no time column.*--rate"):
        read_recording(path)


def test_rate_disagreeing_with_the_time_column(tmp_path):
    path, _ = _csv(tmp_path)
    with pytest.raises(InputError) as err:
        read_recording(path, rate_hz=500.0)
    assert "disagrees with the time column" in _one_line(err)
    assert read_recording(path, rate_hz=1000.0).rate_hz == 1000.0


def test_non_uniform_sampling_names_the_sample(tmp_path):
    t = np.arange(1000) / 1e3
    t[400:] += 0.0004
    path, _ = _csv(tmp_path, n=1000, t_s=t)
    with pytest.raises(InputError) as err:
        read_recording(path)
    assert "non-uniform sampling at sample 400" in _one_line(err)


def test_nan_is_an_error_unless_filled(tmp_path):
    n = 1000
    a = np.sin(np.arange(n) / 50.0)
    a_nan = a.copy()
    a_nan[300:303] = np.nan
    path, _ = _csv(tmp_path, n=n, acc_1_m_s2=a_nan)
    with pytest.raises(InputError) as err:
        read_recording(path)
    assert "NaN acceleration at sample 300" in _one_line(err)
    rec = read_recording(path, fill="interpolate")
    assert len(rec.filled) == 1 and "3 sample(s) 300..302" in rec.filled[0]
    np.testing.assert_allclose(rec.acc[300:303, 0], a[300:303], atol=1e-3)
    with pytest.raises(InputError, match="longer than 2"):
        read_recording(path, fill="interpolate", max_fill=2)


def test_time_gap_is_an_error_unless_filled(tmp_path):
    keep = np.r_[0:500, 505:1000]
    t = (np.arange(1000) / 1e3)[keep]
    a = np.cos(np.arange(1000) / 40.0)
    path = tmp_path / "gap.csv"
    pd.DataFrame({"t": t, "a1": a[keep], "a2": a[keep]}).to_csv(path, index=False)
    with pytest.raises(InputError) as err:
        read_recording(path)
    assert "time gap of 5 sample(s) after sample 499" in _one_line(err)
    rec = read_recording(path, fill="interpolate")
    assert rec.n == 1000
    np.testing.assert_allclose(rec.t, np.arange(1000) / 1e3, atol=1e-12)
    np.testing.assert_allclose(rec.acc[:, 0], a, atol=5e-3)  # linear over 6 steps: h²/8·|a"|


def test_nan_at_the_end_is_never_filled(tmp_path):
    a = np.zeros(100)
    a[-1] = np.nan
    path, _ = _csv(tmp_path, n=100, acc_2_m_s2=a)
    with pytest.raises(InputError, match=r"they end the record: delete its last 1 data row"):
        read_recording(path, fill="interpolate")


def test_non_numeric_column(tmp_path):
    path = tmp_path / "s.csv"
    path.write_text("t,a1,a2\n0,1,2\n0.001,x,2\n0.002,1,2\n")
    with pytest.raises(InputError, match="not numeric: 'x' at sample 1"):
        read_recording(path)


@pytest.mark.parametrize("make, expect", [
    (lambda p: None, "does not exist"),
    (lambda p: p.mkdir(), "is not a file"),
    (lambda p: p.write_bytes(b""), "cannot read"),
    (lambda p: p.write_bytes(b"\xff\xfe\x00\x81\x92" * 50), "cannot read"),
])
def test_missing_or_unreadable_file(tmp_path, make, expect):
    path = tmp_path / "bad.csv"
    make(path)
    with pytest.raises(InputError) as err:
        read_recording(path)
    assert expect in _one_line(err)


def test_corrupt_npz_and_unknown_suffix(tmp_path):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(InputError, match="cannot read .* as NPZ"):
        read_recording(bad)
    other = tmp_path / "x.xlsx"
    other.write_bytes(b"")
    with pytest.raises(InputError, match="unsupported file type '.xlsx'"):
        read_recording(other)


def test_parquet_without_pyarrow_says_so(tmp_path):
    import importlib.util

    if importlib.util.find_spec("pyarrow") is not None:
        pytest.skip("pyarrow is installed here; Parquet is read")
    path = tmp_path / "r.parquet"
    path.write_bytes(b"PAR1")
    with pytest.raises(InputError, match="Parquet needs pyarrow"):
        read_recording(path)


def test_fill_choices_are_the_documented_ones():
    assert userfiles.FILL_CHOICES == ("none", "interpolate")
    with pytest.raises(InputError, match="fill must be one of"):
        read_recording("x.csv", fill="drop")
