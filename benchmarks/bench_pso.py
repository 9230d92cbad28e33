"""Observer estimators: PSO tuning time, estimate throughput, PSO vs differential evolution.

Rows (all measured in this run, side by side):

- ``luenberger-pso fit``: wall and CPU time of ``LuenbergerPSO().fit(model, dt,
  sensor=Accelerometer())`` with the default budget (target <= 10 s at 1 kHz;
  the CPU time is the figure to read on a shared machine) and evaluations per
  second, per preset;
- ``PSO generation``: CPU time of one generation (30 particles) evaluated as
  before (SciPy's ``place_poles`` and the per-particle ``lfilter``
  simulation, one particle after the other) and as ``fit`` does now (compiled
  placement, all observers in one compiled batch), on the same particles in
  the same run, and their ratio;
- ``<estimator> estimate``: samples/s of ``estimate`` on a 60 s record at
  1 kHz (best of 3), for ``luenberger-pso``, ``uio``, ``jis``;
- ``PSO vs DE``: final training cost (N) of the default PSO and of
  ``scipy.optimize.differential_evolution`` on the same objective with the
  same number of objective evaluations (no polishing), and their ratio.
"""

from __future__ import annotations

import time
import warnings

import numpy as np
from scipy.optimize import differential_evolution
from scipy.signal import place_poles

from pantobench.estimators._lti import YT_MAXITER, _verify, check_poles
from pantobench.estimators.jis import JointInputStateEstimator
from pantobench.estimators.luenberger_pso import LuenbergerPSO, poles_from_vector
from pantobench.estimators.training import synthetic_training
from pantobench.estimators.uio import UnknownInputObserver
from pantobench.plant import Pantograph
from pantobench.plant.sensors import Accelerometer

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


def _objective_before(problem, theta) -> float:
    """The objective as evaluated before batching: SciPy's YT placement, verified, then the
    per-particle lfilter simulation (the rarely taken Ackermann fallback left out)."""
    try:
        poles = check_poles(poles_from_vector(theta, problem.n_real), problem._a.shape[0])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            gain = place_poles(problem._a.T, problem._c.T, poles, method="YT",
                               maxiter=YT_MAXITER).gain_matrix.T
    except ValueError:
        return np.inf
    if _verify(problem._a, problem._c, gain, poles) is not None:
        return np.inf
    return problem.cost_of_gain(gain)


def _generation_rows(name) -> list[dict]:
    problem = LuenbergerPSO().tuning_problem(Pantograph.preset(name), DT,
                                             sensor=Accelerometer())
    box = problem.bounds
    swarm = box[:, 0] + (box[:, 1] - box[:, 0]) * np.random.default_rng(0).random((30, len(box)))
    problem.objectives(swarm[:2])  # compiled kernels loaded
    c0 = time.process_time()
    before = np.array([_objective_before(problem, x) for x in swarm])
    c1 = time.process_time()
    after = problem.objectives(swarm)
    c2 = time.process_time()
    ok = np.isfinite(before) & np.isfinite(after)
    agree = float(np.max(np.abs(after[ok] - before[ok]) / before[ok])) if ok.any() else np.nan
    bench = f"PSO generation {name}"
    return [
        {"benchmark": bench, "metric": "CPU before", "value": c1 - c0, "unit": "s",
         "note": "30 particles: SciPy place_poles + lfilter, one by one"},
        {"benchmark": bench, "metric": "CPU after", "value": c2 - c1, "unit": "s",
         "note": "compiled placement + one compiled batch"},
        {"benchmark": bench, "metric": "before / after", "value": (c1 - c0) / (c2 - c1),
         "unit": "x", "note": f"largest relative cost difference {agree:.1e}"},
    ]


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
                         f"{est.n_particles}x{est.n_iter} = {est.nfev_} evals, target <= 10 s"))
        rows.append(_row(f"luenberger-pso fit {name}", "CPU time", cpu, "s", "default sensor"))
        rows.append(_row(f"luenberger-pso fit {name}", "evaluations/s", est.nfev_ / wall, "1/s"))

    for name in PRESETS:
        rows += _generation_rows(name)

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
