"""``pantobench estimate`` through the real CLI entry point: wired, one-line errors, exit 2."""

from __future__ import annotations

import numpy as np
import pandas as pd

from pantobench.cli import main
from pantobench.estimators.training import synthetic_training
from pantobench.plant import Pantograph
from pantobench.plant.sensors import Accelerometer


def _record(path):
    data = synthetic_training(Pantograph.preset("seed"), 1e-3, seed=12, duration=4.0,
                              sensor=Accelerometer())
    pd.DataFrame({"t_s": np.arange(data.acc.shape[0]) * 1e-3, "acc_1_m_s2": data.acc[:, 0],
                  "acc_2_m_s2": data.acc[:, 1]}).to_csv(path, index=False)
    return data


def test_estimate_runs_through_main(tmp_path, capsys):
    _record(tmp_path / "rec.csv")
    out = tmp_path / "out"
    code = main(["estimate", str(tmp_path / "rec.csv"), "--pantograph", "seed",
                 "--estimators", "inertial,akf", "--out", str(out)])
    assert code == 0
    force = pd.read_csv(out / "force.csv")
    assert {"t_s", "P_inertial_N", "P_akf_N", "var_akf_N2"} <= set(force.columns)
    assert (out / "statistics.csv").exists() and (out / "index.html").exists()


def test_estimate_bad_input_is_exit_2_one_line(tmp_path, capsys):
    _record(tmp_path / "rec.csv")
    code = main(["estimate", str(tmp_path / "rec.csv"), "--pantograph", "sed",
                 "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and err.startswith("error: ") and "seed" in err and "\n" not in err
    assert not (tmp_path / "out").exists()
