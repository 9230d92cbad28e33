"""Round trip: what ``pantobench simulate --sensor-out`` writes, ``estimate`` reads back.

A replay run of the ``seed`` pantograph at 250 km/h (EN 50318 catenary, the
reference pantograph's force) is written with the CLI's own sensor writer;
``pantobench.estimate.run`` on that CSV, told the default sensor through a TOML
data sheet, must give the forces the Python API gives on the same data with
the same fit (to round-off: the CSV holds every digit), and statistics over
the report window within each estimator's accuracy of the truth: σ within
20 % and the mean within 3 N (the prior, F0 = 120 N, is within 1 N of the
true mean here), except where an estimator documents a larger mean error
(``MEAN_TOL_N``).
"""

from __future__ import annotations

import argparse

import numpy as np
import pandas as pd
import pytest
from conftest import sensor_text

from pantobench import estimate as E
from pantobench import estimators
from pantobench.cli.simulate import save_measurement
from pantobench.estimators.scoring import statistics
from pantobench.plant import Catenary, Pantograph
from pantobench.plant.drive import simulate
from pantobench.plant.sensors import Accelerometer

STD_RTOL = 0.2
MEAN_TOL_N = 3.0
#: gplfm: its Matérn prior lets double-integrated noise wander slowly by "a few N"
#: (estimators/gplfm.py, known failure modes); measured +3.3 N on this record.
MEAN_TOL_BY_NAME = {"gplfm": 5.0}


@pytest.fixture(scope="module")
def roundtrip(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("roundtrip")
    _, data = simulate(Catenary.preset("en50318-2002"), Pantograph.preset("seed"), 250.0,
                       mode="replay", seed=7)
    csv = save_measurement(data, tmp / "run.csv")
    sensor = tmp / "sensor.toml"
    sensor.write_text(sensor_text())
    window = (float(data.t[data.in_window][0]), float(data.t[data.in_window][-1]))
    parser = argparse.ArgumentParser()
    E.add_parser(parser.add_subparsers())
    args = parser.parse_args(["estimate", str(csv), "--pantograph", "seed", "--sensor",
                              str(sensor), "--start", repr(window[0]), "--stop", repr(window[1]),
                              "--out", str(tmp / "out")])
    assert E.run(args) == 0
    return data, pd.read_csv(tmp / "out" / "force.csv"), pd.read_csv(
        tmp / "out" / "statistics.csv").set_index("estimator"), window


@pytest.mark.parametrize("name", estimators.names())
def test_command_reproduces_the_api(roundtrip, name):
    data, forces, _, _ = roundtrip
    est = estimators.get(name)().fit(Pantograph.preset("seed"), data.dt, sensor=Accelerometer())
    api = est.estimate(data.acc, data.static_force)
    np.testing.assert_allclose(forces[f"P_{name}_N"], api.force, rtol=0, atol=1e-8)
    np.testing.assert_allclose(forces["t_s"], data.t, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", estimators.names())
def test_statistics_match_the_truth(roundtrip, name):
    data, _, stats, _ = roundtrip
    truth = statistics(data.force, data.dt, window=data.in_window)
    row = stats.loc[name]
    assert row["mean_N"] == pytest.approx(truth.mean, abs=MEAN_TOL_BY_NAME.get(name, MEAN_TOL_N))
    assert row["std_N"] == pytest.approx(truth.std, rel=STD_RTOL)


def test_window_is_the_report_window(roundtrip):
    data, _, stats, window = roundtrip
    got = (stats["window_start_s"].iloc[0], stats["window_stop_s"].iloc[0])
    assert got == pytest.approx(window, abs=1e-12)
    assert (stats.index == estimators.names()).all()
