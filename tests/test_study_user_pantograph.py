"""A pantograph TOML is usable wherever a preset name is: study configs and simulate."""

from __future__ import annotations

import pytest
from conftest import pantograph_text

from pantobench.cli import main
from pantobench.plant.validate import InputError
from pantobench.studies.config import load


def test_study_config_accepts_a_pantograph_toml(tmp_path):
    pan = tmp_path / "my.toml"
    pan.write_text(pantograph_text("my-seed", 110.0))
    cfg_file = tmp_path / "study.toml"
    cfg_file.write_text(f'kind = "speeds"\nestimators = ["inertial"]\n[plant]\n'
                        f'pantograph = "{pan}"\n[scenario]\nspeeds_kmh = [250]\nruns = 1\n')
    cfg = load("mine", path=cfg_file)
    assert cfg.pantograph == str(pan)
    out = tmp_path / "out"
    assert main(["study", "mine", "--config", str(cfg_file), "--serial", "--quiet",
                 "--out", str(out)]) == 0
    import pandas as pd

    scores = pd.read_csv(out / "scores.csv")
    assert len(scores) == 1 and scores["label"].tolist() == ["inertial"]


def test_study_config_refuses_a_bad_pantograph_file(tmp_path):
    cfg_file = tmp_path / "study.toml"
    cfg_file.write_text('kind = "speeds"\n[plant]\npantograph = "missing.toml"\n')
    with pytest.raises(InputError, match="pantograph"):
        load("mine", path=cfg_file)


def test_simulate_accepts_a_pantograph_toml(tmp_path, capsys):
    pan = tmp_path / "my.toml"
    pan.write_text(pantograph_text("my-seed", 110.0))
    assert main(["simulate", "--speed", "250", "--pantograph", str(pan), "--mode", "coupled"]) == 0
    assert "my-seed" in capsys.readouterr().out
