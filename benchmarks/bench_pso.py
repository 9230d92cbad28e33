"""Observer estimators: PSO tuning time, estimate throughput, PSO vs differential evolution.

Rows (all measured in this run, side by side):

- ``luenberger-pso fit``: wall and CPU time of ``LuenbergerPSO().fit(model, dt,
  sensor=Accelerometer())`` with the default budget (target <= 15 s on one
  core; the CPU time is the figure to read on a shared machine) and
  evaluations per second, per preset;
- ``<estimator> estimate``: samples/s of ``estimate`` on a 60 s record at
  1 kHz (best of 3), for ``luenberger-pso``, ``uio``, ``jis``;
- ``PSO vs DE``: final training cost (N) of the default PSO and of
  ``scipy.optimize.differential_evolution`` on the same objective with the
  same number of objective evaluations (no polishing), and their ratio.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.optimize import differential_evolution

from estimators.jis import JointInputStateEstimator
from estimators.luenberger_pso import LuenbergerPSO
from estimators.training import synthetic_training
from estimators.uio import UnknownInputObserver
from plant import Pantograph
from plant.sensors import Accelerometer

DT = 1e-3
PRESETS = ("seed", "benchmark-3mass", "en50318-2mass")


def _row(bench, metric, value, unit, note=""):
    return {"benchmark": bench, "metric": metric, "value": float(value), "unit": unit,
            "note": note}


def _throughput(est, acc, f0, repeats=3):
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        est.estimate(acc, f0)
        best = min(best, time.perf_counter() - t0)
    return acc.shape[0] / best


def run() -> list[dict]:
    rows = []
    fitted = {}
    for name in PRESETS:
        model = Pantograph.preset(name)
        est = LuenbergerPSO()
        t0, c0 = time.perf_counter(), time.process_time()
        est.fit(model, DT, sensor=Accelerometer())
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        fitted[name] = est
        rows.append(_row(f"luenberger-pso fit {name}", "wall time", wall, "s",
                         f"{est.n_particles}x{est.n_iter} = {est.nfev_} evals, target <= 15 s"))
        rows.append(_row(f"luenberger-pso fit {name}", "CPU time", cpu, "s", "default sensor"))
        rows.append(_row(f"luenberger-pso fit {name}", "evaluations/s", est.nfev_ / wall, "1/s"))

    model = Pantograph.preset("benchmark-3mass")
    record = synthetic_training(model, DT, seed=99, duration=60.0)
    for label, est in (("luenberger-pso", fitted["benchmark-3mass"]),
                       ("uio", UnknownInputObserver().fit(model, DT)),
                       ("jis", JointInputStateEstimator().fit(model, DT))):
        rows.append(_row(f"{label} estimate", "samples/s",
                         _throughput(est, record.acc, model.static_force), "1/s",
                         "benchmark-3mass, 60 s at 1 kHz, best of 3"))

    for name in PRESETS:
        est = fitted[name]
        problem = est.tuning_problem(Pantograph.preset(name), DT, sensor=Accelerometer())
        dim = len(problem.bounds)
        popsize = 5
        maxiter = est.nfev_ // (popsize * dim) - 1
        t0 = time.perf_counter()
        de = differential_evolution(problem.objective, problem.bounds, popsize=popsize,
                                    maxiter=maxiter, tol=0, seed=0, polish=False,
                                    init="latinhypercube")
        wall = time.perf_counter() - t0
        note = f"{de.nfev} DE evals vs {est.nfev_} PSO evals, same objective"
        rows.append(_row(f"PSO vs DE {name}", "PSO final cost", est.cost_, "N", note))
        rows.append(_row(f"PSO vs DE {name}", "DE final cost", de.fun, "N", f"DE {wall:.1f} s"))
        rows.append(_row(f"PSO vs DE {name}", "PSO/DE cost ratio", est.cost_ / de.fun, "1"))
    return rows
