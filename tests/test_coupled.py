"""Coupled runs with the modal model: EN 50318 bands, refinement, contact and record."""

import dataclasses

import numpy as np
import pytest

from pantobench.plant import Accelerometer, Catenary, Pantograph
from pantobench.plant.coupled import run
from pantobench.plant.drive import measure
from pantobench.plant.record import RunRecord
from pantobench.plant.statistics import statistics
from pantobench.plant.validation import QUANTITIES, Case, case_values

CAT = Catenary.preset("en50318-2002")
PAN = Pantograph.preset("en50318-2mass")


@pytest.fixture(scope="module")
def records():
    return {v: run(CAT, PAN, v) for v in (250, 300)}


@pytest.mark.parametrize("speed", [250, 300])
def test_en50318_all_quantities_in_band_modal(records, speed):
    case = Case(speed, "modal", case_values(records[speed]))
    failed = {q: case.values[q] for q, v in case.verdicts().items() if v != "pass"}
    assert not failed, f"outside the EN 50318 bands at {speed} km/h: {failed}"


def test_halving_time_step_changes_mean_and_std_below_2pct(records):
    ref = statistics(records[300].contact_force, 1e-3, window=records[300].in_window)
    fine = run(CAT, PAN, 300, dt=5e-4)
    st = statistics(fine.contact_force, 5e-4, window=fine.in_window)
    assert st.mean == pytest.approx(ref.mean, rel=0.02)
    assert st.std == pytest.approx(ref.std, rel=0.02)


def test_compiled_kernel_equals_python_loop(records):
    """The numba modal kernel and the shared Python time loop are one algorithm."""
    ref = run(CAT, PAN, 300, kernel="python")
    rec = records[300]
    np.testing.assert_allclose(rec.contact_force, ref.contact_force, rtol=0, atol=1e-7)
    np.testing.assert_allclose(rec.panto_acc, ref.panto_acc, rtol=0, atol=1e-7)
    np.testing.assert_allclose(rec.support_uplift, ref.support_uplift, rtol=0, atol=1e-10)
    np.testing.assert_array_equal(rec.dropper_slack, ref.dropper_slack)


def test_contact_never_pulls_and_droppers_go_slack(records):
    rec = records[300]
    assert rec.dropper_slack_events() > 0  # at 300 km/h droppers do go slack
    # slack is caused by the pantograph lifting the wire: it happens around the
    # contact point (and in the wake behind it), hardly ever far ahead of it
    i, j = np.nonzero(rec.dropper_slack)
    ahead = CAT.dropper_positions[j] - rec.x[i]
    assert np.median(np.abs(ahead)) < 10.0
    assert np.percentile(ahead, 95) < 15.0


def test_loss_of_contact_is_counted():
    light = dataclasses.replace(PAN, static_force=30.0, name="light")
    rec = run(CAT, light, 300)
    st = statistics(rec.contact_force, rec.dt, window=rec.in_window)
    assert st.loss_of_contact_pct > 0
    assert rec.loss_of_contact.any() and rec.contact_force.min() == 0.0


def test_slow_run_stays_in_static_equilibrium():
    """Started from the static state under F0, a crawl keeps P close to F0: the
    only excitation left is the static sag profile between droppers."""
    rec = run(CAT, PAN, 5.0, x_start=300.0, x_end=304.0, window=(300.0, 304.0))
    assert np.abs(rec.contact_force - PAN.static_force).max() < 0.03 * PAN.static_force


def test_same_inputs_same_numbers():
    a = run(CAT, PAN, 200, x_start=250.0, x_end=290.0, window=(260.0, 290.0))
    b = run(CAT, PAN, 200, x_start=250.0, x_end=290.0, window=(260.0, 290.0))
    np.testing.assert_array_equal(a.contact_force, b.contact_force)


def test_replay_of_own_force_reproduces_coupled_accelerations(records):
    """Newmark pantograph in the coupled run vs exact FOH replay of its force."""
    rec = records[250]
    _, acc = PAN.replay(rec.dt, rec.contact_force)
    win = rec.in_window
    err = np.sqrt(np.mean((acc[win] - rec.acc[win]) ** 2, axis=0))
    assert np.all(err < 0.03 * rec.acc[win].std(axis=0))


def test_sensor_data_replay_and_coupled(records):
    rec = records[250]
    sensor = Accelerometer()
    d1 = measure(rec, Pantograph.preset("seed"), sensor, np.random.default_rng(1))
    d2 = measure(rec, Pantograph.preset("seed"), sensor, np.random.default_rng(1))
    np.testing.assert_array_equal(d1.acc, d2.acc)
    assert d1.acc.shape == (d1.t.size, 2) and d1.force.shape == d1.t.shape
    d3 = measure(rec, PAN, sensor, np.random.default_rng(1), mode="coupled")
    assert d3.mode == "coupled" and d3.in_window.any()
    with pytest.raises(ValueError, match="coupled mode"):
        measure(rec, Pantograph.preset("seed"), sensor, 1, mode="coupled")


def test_record_roundtrip(tmp_path, records):
    rec = records[250]
    back = RunRecord.load(rec.save(tmp_path / "r.npz"))
    np.testing.assert_array_equal(back.contact_force, rec.contact_force)
    assert back.window == rec.window and back.model == "modal"
    frame = RunRecord.to_frame(rec)
    assert {"t_s", "x_m", "contact_force_N", "a2_m_s2", "in_window"} <= set(frame.columns)
    with pytest.raises(ValueError, match=".npz or .csv"):
        rec.save(tmp_path / "r.txt")


@pytest.mark.parametrize("kw, match", [
    ({"dt": 5e-3}, "too large"),
    ({"dt": -1.0}, "dt"),
    ({"model": "fem"}, "unknown catenary model"),
    ({"x_start": 700.0}, "x_start"),
    ({"x_start": 250.0}, "start before it"),
    ({"x_start": 64.5}, "slackens a dropper"),
    ({"window": (300.0,)}, "window"),
    ({"window": (360.0, 240.0)}, "window"),
    ({"modal_fmax": -5.0}, "modal_fmax"),
])
def test_bad_run_arguments(kw, match):
    with pytest.raises(ValueError, match=match):
        run(CAT, PAN, 250, **kw)


def test_validate_cli_json(tmp_path, capsys):
    import json

    from pantobench.cli import main

    out = tmp_path / "v.json"
    assert main(["validate", "en50318", "--speed", "250", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["cases"][0]["speed_kmh"] == 250.0
    assert set(QUANTITIES) <= set(data["cases"][0])
    assert "pass" in capsys.readouterr().out


@pytest.mark.parametrize("argv", [
    ["simulate", "--speed", "-5"], ["simulate", "--speed", "450"],
    ["simulate", "--speed", "200", "--catenary", "nope"],
    ["simulate", "--speed", "200", "--out", "x.txt"], ["validate", "en50318", "--model", "x"],
])
def test_cli_bad_input_exit_2(argv, capsys):
    from pantobench.cli import main

    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err and "Traceback" not in "\n".join(err)


def test_simulate_cli_writes_record_and_sensor_files(tmp_path, capsys):
    import pandas as pd

    from pantobench.cli import main

    rec_path, sens_path = tmp_path / "run.npz", tmp_path / "acc.csv"
    argv = ["simulate", "--speed", "250", "--pantograph", "seed", "--mode", "replay",
            "--out", str(rec_path), "--sensor-out", str(sens_path)]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "std" in out and "loss_of_contact_pct" in out
    rec = RunRecord.load(rec_path)
    assert rec.pantograph == "en50318-2mass"  # replay: the reference ran under the wire
    acc = pd.read_csv(sens_path)
    assert list(acc.columns[:4]) == ["t_s", "acc_1_m_s2", "acc_2_m_s2", "force_true_N"]
    assert np.isclose(acc["t_s"].diff().iloc[1], 1e-3)
    assert not list(tmp_path.glob("*.tmp"))  # atomic writes leave nothing behind


def test_mode_cache_key_ignores_docstrings_and_comments_not_code(monkeypatch):
    """A docstring or comment edit in the functions behind the cached modes keeps the key
    (no minute-long recomputation); a change to their code alters it."""
    import inspect

    from pantobench.plant import modal

    src = 'def f(x):\n    """Doc."""\n    return x + 1  # note\n'
    fp = modal._code_fingerprint(src)
    assert modal._code_fingerprint(src.replace("Doc.", "Other doc\n    on two lines.")) == fp
    assert modal._code_fingerprint(src.replace("# note", "# another note")) == fp
    assert modal._code_fingerprint('def f(x):\n    return x + 1\n') == fp
    assert modal._code_fingerprint(src.replace("x + 1", "x + 2")) != fp
    assert modal._code_fingerprint(src.replace("return", "y = 0\n    return")) != fp

    modal._code_key.cache_clear()  # the fingerprints are computed once per process
    base = modal._key(CAT, 80.0)
    real = inspect.getsource

    def edited(marker, new):
        def getsource(obj):
            text = real(obj)
            return text.replace(marker, new, 1) if obj is modal.residual else text
        return getsource

    doc = inspect.getdoc(modal.residual).splitlines()[0]
    monkeypatch.setattr(inspect, "getsource", edited(doc, doc + " Edited."))
    modal._code_key.cache_clear()
    assert modal._key(CAT, 80.0) == base
    monkeypatch.setattr(inspect, "getsource", edited("return ", "return 0 or "))
    modal._code_key.cache_clear()
    assert modal._key(CAT, 80.0) != base
    monkeypatch.undo()
    modal._code_key.cache_clear()
    assert modal._key(CAT, 80.0) == base
