"""Nothing mixed, nothing accepted that fails later: study identity by content, every input
checked before a store exists, plugins that fail alone.

What is proven here:

- a resume after a pantograph TOML was edited, or after the code changed, is refused in one
  line saying what changed; ``--restart`` moves the old folder aside and starts anew;
- paths inside a config resolve against the config file, not the working directory;
- held-out bad configurations (estimator parameters outside their declared constraints, a
  start lead longer than a run's run-in, a speed at the wave speed...) end in one line, exit 2,
  no output folder;
- the default start lead fits every speed of every catenary preset (clipped, and said, at
  320 km/h) and ``run_in_s`` equals the window start of a real run;
- a study whose every estimator row fails exits 1;
- a plugin that cannot be imported is left out of "every estimator" with one warning, and
  refused in one line when named.
"""

from __future__ import annotations

import textwrap
import warnings

import numpy as np
import pytest
from conftest import registered

from pantobench import estimators
from pantobench.cli import main
from pantobench.estimators import ForceEstimator
from pantobench.estimators import registry as reg
from pantobench.plant.validate import InputError
from pantobench.studies import config, identity
from pantobench.studies.store import Store

SMALL = """
kind = "speeds"
seed = 3
estimators = ["inertial"]
[plant]
pantograph = "{pantograph}"
[scenario]
speeds_kmh = [250]
runs = 1
"""


def _write(path, text):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


def _study(cfg_path, out, *extra):
    return main(["study", "s", "--config", str(cfg_path), "--serial", "--quiet",
                 "--out", str(out), *extra])


# ------------------------------------------------------------------ identity
def test_relative_paths_resolve_against_the_config_file(tmp_path, monkeypatch,
                                                        pantograph_toml):
    (tmp_path / "sub").mkdir()
    pan = pantograph_toml("sub/p.toml")
    cfg_path = _write(tmp_path / "sub" / "s.toml", SMALL.format(pantograph="p.toml"))
    monkeypatch.chdir(tmp_path)  # p.toml is not in the working directory
    cfg = config.load("s", cfg_path)
    assert cfg.pantograph == str(pan.resolve())


def test_an_edited_pantograph_file_is_refused_then_restarted(tmp_path, pantograph_toml,
                                                             capsys):
    pan = pantograph_toml("p.toml")
    cfg_path = _write(tmp_path / "s.toml", SMALL.format(pantograph="p.toml"))
    out = tmp_path / "out"
    assert _study(cfg_path, out) == 0
    first = Store(out).scores()
    pan.write_text(pan.read_text().replace("static_force = 120.0", "static_force = 100.0"))
    capsys.readouterr()
    assert _study(cfg_path, out) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"the pantograph file {pan.resolve()} changed" in err[0]
    assert "--restart" in err[0]
    assert len(Store(out).scores()) == len(first)  # untouched, nothing mixed in
    assert _study(cfg_path, out, "--restart") == 0
    moved = [p for p in tmp_path.iterdir() if p.name.startswith("out.old-")]
    assert len(moved) == 1 and (moved[0] / "study.sqlite").exists()
    assert Store(moved[0]).scores().equals(first)
    new = Store(out).meta()
    assert new["identity"]["inputs"]["pantograph"]["path"] == str(pan.resolve())
    assert new["prior_force_N"] == 100.0


def test_code_changes_change_the_identity(tmp_path, monkeypatch):
    cfg = config.load("speeds", quick=True)
    before = identity.identity(cfg)
    monkeypatch.setattr(identity, "sources_hash", lambda files=None: "0" * 16)
    after = identity.identity(cfg)
    assert identity.identity_hash(before) != identity.identity_hash(after)
    assert "the code the scores depend on changed" in identity.describe_change(before, after)


def test_sources_hash_follows_the_bytes(tmp_path):
    a, b = tmp_path / "a.py", tmp_path / "b.py"
    a.write_text("x = 1\n")
    b.write_text("y = 2\n")
    h = identity.sources_hash([a, b])
    assert identity.sources_hash([a, b]) == h
    a.write_text("x = 2\n")
    assert identity.sources_hash([a, b]) != h
    assert any(f.name == "tasks.py" for f in identity.source_files())
    assert not any("checks" in f.parts for f in identity.source_files())


# ------------------------------------------------------ checked before a store
BAD_CONFIGS = {
    "uio corner < 0": ('estimators = [{ name = "uio", params = { corner = -1.0 } }]', "corner"),
    "inertial highpass < 0": ('estimators = [{ name = "inertial", params = '
                              '{ highpass_hz = -1.0 } }]', "highpass_hz"),
    "pso one particle": ('estimators = [{ name = "luenberger-pso", params = '
                         '{ n_particles = 1 } }]', "n_particles must be an integer >= 2"),
    "jis negative noise": ('estimators = [{ name = "jis", params = { process_noise = -0.1 } }]',
                           "process_noise"),
    "akf method": ('estimators = [{ name = "akf", params = { method = "slow" } }]', "method"),
    "gplfm nu": ('estimators = [{ name = "gplfm", params = { nu = 2.0 } }]', "nu must be"),
    "inertial order as float": ('estimators = [{ name = "inertial", params = '
                                '{ highpass_order = 3.0 } }]', "highpass_order"),
    "lead of 50 s": ("[scenario]\nstart_lead_s = 50.0", "start_lead_s 50 s does not fit"),
    "lead at 320 km/h": ("[scenario]\nspeeds_kmh = [250, 320]\nstart_lead_s = 2.0",
                         "does not fit the run at 320 km/h"),
    "speed at the wave speed": ("[scenario]\nspeeds_kmh = [600]", "wave speed"),
}


@pytest.mark.parametrize("case", list(BAD_CONFIGS))
def test_bad_config_is_one_line_exit_2_nothing_written(tmp_path, capsys, case):
    text, match = BAD_CONFIGS[case]
    head = 'kind = "speeds"\n' + ("" if text.startswith("estimators") else
                                 'estimators = ["inertial"]\n')
    cfg_path = _write(tmp_path / "bad.toml", head + text + "\n")
    out = tmp_path / "out"
    assert _study(cfg_path, out) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and match in err[0], err
    assert not out.exists()


def test_constraints_are_checked_by_set_params_and_fit():
    from pantobench.estimators.uio import UnknownInputObserver
    from pantobench.plant import Pantograph

    est = UnknownInputObserver()
    with pytest.raises(InputError, match="corner must be a number >= 0, got -1.0"):
        est.set_params(corner=-1.0, leak_damping=2.0)
    assert est.get_params()["leak_damping"] != 2.0  # all or nothing
    est = UnknownInputObserver(corner=-1.0)  # __init__ only stores
    with pytest.raises(InputError, match="corner"):
        est.fit(Pantograph.preset("seed"), 1e-3)


@pytest.mark.parametrize("catenary", ["en50318-2002", "benchmark-2015"])
def test_default_lead_fits_every_speed(tmp_path, catenary):
    speeds = [50, 100, 150, 200, 250, 300, 320]
    cfg_path = _write(tmp_path / "s.toml", f'kind = "speeds"\nestimators = ["inertial"]\n'
                      f'[plant]\ncatenary = "{catenary}"\n[scenario]\nspeeds_kmh = {speeds}\n')
    cfg = config.load("s", cfg_path)
    from pantobench.plant import Catenary, Pantograph

    cat, source = Catenary.preset(catenary), Pantograph.preset(cfg.source_pantograph)
    for speed, lead in cfg.start_leads:
        run_in = config.run_in_s(cat, source, speed, cfg.dt_s)
        assert 0 < lead < run_in
        assert lead == (config.DEFAULT_START_LEAD_S if config.DEFAULT_START_LEAD_S < run_in
                        else pytest.approx(config.LEAD_FRACTION * run_in))
    clipped = [n for n in cfg.lead_notes if "320 km/h" in n]
    assert len(clipped) == 1 and "clipped" in clipped[0]


def test_run_in_matches_a_real_run_and_the_clipped_lead_measures():
    from pantobench.plant import Catenary, Pantograph
    from pantobench.plant.drive import measure, window_start_s
    from pantobench.plant.sensors import Accelerometer
    from pantobench.studies.runcache import cached_run

    cat, pan = Catenary.preset("benchmark-2015"), Pantograph.preset("en50318-2mass")
    record, _ = cached_run(cat, pan, 320.0, model="modal", dt=1e-3)
    run_in = config.run_in_s(cat, pan, 320.0, 1e-3)
    assert run_in == pytest.approx(window_start_s(record), abs=1e-9)
    assert run_in < config.DEFAULT_START_LEAD_S  # the old default could not work here
    lead = config.LEAD_FRACTION * run_in
    data = measure(record, pan, Accelerometer(), np.random.default_rng(0),
                   start=window_start_s(record) - lead)
    assert data.start_s == pytest.approx(window_start_s(record) - lead, abs=1e-3)
    assert data.in_window.any() and not data.in_window[0]  # switched on before the window


# ------------------------------------------------------------- all rows fail
class AlwaysRaises(ForceEstimator):
    """Test estimator whose every estimate raises."""

    tags = {"reference": "test"}
    _parameter_constraints: dict = {}

    def _fit(self, model, dt, training, sensor):
        self.n_ = model.n

    def _estimate(self, acc, static_force):
        raise RuntimeError("boom")


def test_a_study_whose_rows_all_fail_exits_1(tmp_path, capsys):
    cfg_path = _write(tmp_path / "s.toml", 'kind = "speeds"\nestimators = ["test-raises"]\n'
                      "[scenario]\nspeeds_kmh = [300]\n")
    with registered({"test-raises": AlwaysRaises}):
        assert _study(cfg_path, tmp_path / "out") == 1
    err = capsys.readouterr().err
    assert "error: every estimator row failed (1); first: test-raises: " in err
    assert "boom" in err


# ------------------------------------------------------------------ plugins
@pytest.fixture
def broken_plugin(tmp_path, monkeypatch):
    """An installed distribution whose entry point names a module that does not exist."""
    info = tmp_path / "pbbroken-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: pbbroken\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(
        f"[{reg.ENTRY_POINT_GROUP}]\nbroken-plugin = pbbroken_missing.module:Estimator\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    assert "broken-plugin" in estimators.names()
    return "broken-plugin"


def test_a_broken_plugin_is_left_out_of_every_estimator(broken_plugin):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        cfg = config.load("speeds", quick=True)
    assert broken_plugin not in [e.name for e in cfg.estimators]
    assert {e.name for e in cfg.estimators} >= set(reg._BUILTIN)
    msgs = [str(w.message) for w in caught if "broken-plugin" in str(w.message)]
    assert len(msgs) == 1 and "cannot be imported: ModuleNotFoundError" in msgs[0]
    assert "\n" not in msgs[0] and "left out" in msgs[0]


def test_a_broken_plugin_named_explicitly_is_exit_2(tmp_path, broken_plugin, capsys):
    cfg_path = _write(tmp_path / "s.toml", 'kind = "speeds"\nestimators = ["broken-plugin"]\n')
    assert _study(cfg_path, tmp_path / "out") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "estimator plugin 'broken-plugin'" in err[0]
    assert "cannot be imported" in err[0] and not (tmp_path / "out").exists()
    assert main(["estimators", "list"]) == 0
