"""Costs and accuracy of rig calibration, and the cost of the uncertainty draws.

* ``simulate_rig`` and ``identify`` wall time for the default 60 s random test
  (10 kHz truth, 1 kHz logger) of ``benchmark-3mass``;
* identification accuracy by test length (30, 60, 120 s; period 5 s): per
  parameter the median relative standard deviation from the Fisher
  information and the largest relative error over 3 seeded pantographs ±30 %
  off the preset (start values: the preset);
* ``pantobench estimate``'s model-uncertainty draws on a 60 s record: wall time
  of :func:`studies.estimate_uncertainty.run_draws` with the default count
  per estimator (luenberger-pso with its nominal poles, see that module) and
  in total — the default count is chosen so the total stays under a minute.

Run it with ``.venv/bin/python benchmarks/run.py calibrate``.
"""

from __future__ import annotations

import time
from types import SimpleNamespace

import numpy as np

from pantobench.calibration import ModelUncertainty, identify
from pantobench.calibration.identify import parameter_names, parameter_vector
from pantobench.plant import Accelerometer, Pantograph
from pantobench.plant.rig import RigTest, simulate_rig

LENGTHS_S = (30.0, 60.0, 120.0)
SEEDS = (0, 1, 2)


def _row(metric, value, unit, note=""):
    return {"benchmark": "calibrate", "metric": metric, "value": float(value), "unit": unit,
            "note": note}


def _accuracy(base, sensor) -> list[dict]:
    rows = []
    for length in LENGTHS_S:
        stds, errs = {}, {}
        for seed in SEEDS:
            truth = base.perturbed(0.3, rng=seed)
            cal = identify(simulate_rig(truth, RigTest(duration_s=length), sensor, seed=seed),
                           base, sensor)
            full = dict(zip(parameter_names(base.n), parameter_vector(truth), strict=True))
            for k, v, s in zip(cal.names, cal.values, cal.rel_std, strict=True):
                stds.setdefault(k, []).append(s)
                errs.setdefault(k, []).append(abs(np.log(v / full[k])))
        for k in parameter_names(base.n):
            if k in stds:
                rows.append(_row(f"{k} rel std @{length:g}s", 100 * np.median(stds[k]), "%",
                                 f"max |error| {100 * max(errs[k]):.3g} % over "
                                 f"{len(errs[k])} tests"))
    return rows


def _draw_costs(base, sensor) -> list[dict]:
    from pantobench import estimate as E
    from pantobench import estimators
    from pantobench.estimate.uncertainty import DEFAULT_DRAWS, run_draws
    from pantobench.userfiles import Recording

    truth = base.perturbed(0.3, rng=7)
    cal = identify(simulate_rig(truth, sensor=sensor, seed=7), base, sensor)
    unc = ModelUncertainty(cal.pantograph, cal.names, cal.log_cov)
    rec = simulate_rig(truth, RigTest(duration_s=60.0), sensor, seed=8)
    recording = Recording(t=rec.t, acc=rec.acc, rate_hz=1000.0, path="bench", columns={})
    job = SimpleNamespace(recording=recording, pantograph=cal.pantograph, sensor=sensor,
                          prior_force=120.0, window=np.ones(rec.t.size, bool),
                          window_s=(0.0, 60.0), chunk_s=E.DEFAULT_CHUNK_S,
                          overlap_s=E.DEFAULT_OVERLAP_S,
                          offline_overlap_s=E.DEFAULT_OFFLINE_OVERLAP_S, dt=1e-3)
    rows, total = [], 0.0
    for name in estimators.names():
        run = E.run_estimator(name, job)
        t0 = time.perf_counter()
        run_draws(job, [run], unc, DEFAULT_DRAWS, 0)
        wall = time.perf_counter() - t0
        total += wall
        rows.append(_row(f"draws {name}", wall, "s", f"{DEFAULT_DRAWS} models, 60 s record"))
    rows.append(_row("draws all estimators", total, "s",
                     f"{DEFAULT_DRAWS} models, 60 s record; target < 60 s"))
    return rows


def run() -> list[dict]:
    base, sensor = Pantograph.preset("benchmark-3mass"), Accelerometer()
    simulate_rig(base, RigTest(duration_s=10.0), sensor, seed=0)  # compile the kernel
    t0 = time.perf_counter()
    rec = simulate_rig(base.perturbed(0.3, rng=0), sensor=sensor, seed=0)
    t1 = time.perf_counter()
    identify(rec, base, sensor)
    t2 = time.perf_counter()
    rows = [_row("simulate_rig 60 s", t1 - t0, "s", "10 kHz truth, 1 kHz logger"),
            _row("identify 60 s", t2 - t1, "s", "148 lines, 9 parameters")]
    return rows + _accuracy(base, sensor) + _draw_costs(base, sensor)
