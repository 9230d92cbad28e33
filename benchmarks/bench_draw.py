"""What one Monte Carlo draw of the default robustness study costs, and where it goes.

All in one process, side by side, CPU time (``time.process_time``) under one
BLAS thread (:func:`studies.runner.one_blas_thread`):

* ``draw/cpu_per_draw``: ``studies.tasks.run_task`` on one draw of every cell
  of the default study (draw 0: the nominal truth at 0 %, a random draw
  elsewhere), mean CPU seconds per draw (target 0.10 s).
* ``draw/breakdown``: the same draws done step by step: replay of the drawn
  pantograph + sensor (``plant.drive.measure``), each estimator's
  ``estimate``, the oracle twins (``studies.tasks._twin_force``: each
  estimator re-designed on the drawn truth and estimated; none at 0 %, where
  the twin is the fit itself), the scoring of all estimates and twins
  (``score_draw``), and the
  engine (the rest of ``run_task``: seeds, the drawn model, rows; total minus
  the parts, so it carries the timing noise).
* ``scoring``: ms per scored row, the per-estimate path the tasks used before
  (``tests/scoring_reference.py``: filters designed per call, each estimate
  filtered alone for errors, statistics and convergence) against
  ``score_draw`` on the same estimates, and their ratio (target >= 5x).
* ``threads``: CPU and wall seconds per task of the same one-draw tasks run
  serially with the BLAS pool as an unpinned shell has it (the machine's CPU
  count), serially through the :class:`studies.runner.SerialExecutor`
  (pinned to one thread), and in one Dask worker (the worker's CPU); the
  ratios of CPU per task serial/worker (target within 20 %).

The study context (coupled runs, fits) comes from the machine's caches as
found; its preparation time is reported, not counted in the draws. The
machine is shared: the load average is reported beside the timings.

Run it with ``.venv/bin/python benchmarks/run.py draw``.
"""

from __future__ import annotations

import importlib.util
import os
import time
from pathlib import Path

import numpy as np

SEED = 20261215
ROOT = Path(__file__).resolve().parent.parent


def _row(bench: str, metric: str, value: float, unit: str, note: str = "") -> dict:
    return {"benchmark": f"draw/{bench}", "metric": metric, "value": float(value),
            "unit": unit, "note": note}


def _reference():
    path = ROOT / "tests" / "scoring_reference.py"
    spec = importlib.util.spec_from_file_location("scoring_reference", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _context():
    from pantobench.studies import config, runner

    cfg = config.with_seed(config.load("robustness"), SEED)
    classes = runner._classes(cfg)
    t0 = time.perf_counter()
    ctx = runner.prepare(cfg, SEED, runner.SerialExecutor(), classes)
    prep = time.perf_counter() - t0
    from pantobench.studies.tasks import TaskSpec

    specs = [TaskSpec(f"bench-{s.speed_kmh:g}-{s.uncertainty_pct:g}", s.speed_kmh,
                      s.uncertainty_pct, (0,))
             for s in runner.plan(cfg) if s.draws[0] in (-1, 0)]
    return cfg, ctx, specs, prep


def _steps(spec, ctx, ref, acc: dict) -> None:
    """One draw of ``spec`` step by step, CPU seconds added to ``acc`` per step."""
    from pantobench.estimators.scoring import score_draw
    from pantobench.plant.drive import measure, window_start_s
    from pantobench.studies import tasks

    clock = time.process_time
    c0 = clock()
    draw = spec.draws[0]
    param_seed, noise_seed = tasks.draw_seeds(ctx.entropy, spec.speed_kmh,
                                              spec.uncertainty_pct, draw)
    panto = tasks.true_pantograph(ctx.nominal, spec.uncertainty_pct, draw, param_seed)
    record = tasks._truth_record(spec, ctx, panto)
    start = (None if ctx.start == "rest"
             else window_start_s(record) - ctx.start_lead_s[spec.speed_kmh])
    for case in ctx.cases:
        data = measure(record, tasks._memo(panto), ctx.sensors[case.label],
                       np.random.default_rng(noise_seed), mode=ctx.mode, start=start)
        c1 = clock()
        acc["replay+sensor"] += c1 - c0
        forces, twins = [], []
        for label in ctx.labels:
            c0 = clock()
            est = ctx.fits[(case.label, label)].estimator.estimate(data.acc,
                                                                   ctx.nominal.static_force)
            forces.append(np.asarray(est.force, dtype=float))
            acc[f"estimate {label}"] += clock() - c0
            c0 = clock()
            if panto is not ctx.nominal:  # at 0 % the twin is the fit itself (tasks._SAME)
                twin = tasks._twin_force(data, ctx.fits[(case.label, label)].estimator, panto,
                                         ctx.nominal.static_force)
                if twin is not None:
                    twins.append(twin)
            acc["oracle twins"] += clock() - c0
        c0 = clock()
        score_draw(data.force, np.vstack(forces + twins), data.dt, window=data.in_window)
        acc["scoring"] += clock() - c0
        c0 = clock()
        ref.statistics(data.force, data.dt, data.in_window)
        for f in forces:
            ref.row(data.force, f, data.dt, data.in_window)
        acc["scoring before"] += clock() - c0
        acc["rows"] += len(forces)
        c0 = clock()


def _per_draw(rows, ctx, specs) -> None:
    from pantobench.studies import runner, tasks

    ref = _reference()
    acc = dict.fromkeys(["replay+sensor", *(f"estimate {lab}" for lab in ctx.labels),
                         "oracle twins", "scoring", "scoring before", "rows"], 0.0)
    total = 0.0
    with runner.one_blas_thread():
        tasks.run_task(specs[0], ctx)  # warm: numba kernels, caches
        for spec in specs:
            c0 = time.process_time()
            tasks.run_task(spec, ctx)
            total += time.process_time() - c0
            _steps(spec, ctx, ref, acc)
    n = len(specs)
    parts = sum(v for k, v in acc.items() if k not in ("scoring before", "rows"))
    rows.append(_row("cpu_per_draw", "run_task", total / n, "s",
                     f"mean of {n} draws, one per cell; target <= 0.10 s"))
    for key in ("replay+sensor", *(f"estimate {lab}" for lab in ctx.labels), "oracle twins",
                "scoring"):
        rows.append(_row("breakdown", key, acc[key] / n, "s/draw",
                         f"{100 * acc[key] / total:.0f} % of run_task"))
    rows.append(_row("breakdown", "engine", (total - parts) / n, "s/draw",
                     "run_task minus the parts above (seeds, drawn model, rows; timing noise)"))
    before, after = acc["scoring before"] / acc["rows"], acc["scoring"] / acc["rows"]
    rows.append(_row("scoring", "before_ms_per_row", 1e3 * before, "ms",
                     "per-estimate path (tests/scoring_reference.py)"))
    rows.append(_row("scoring", "after_ms_per_row", 1e3 * after, "ms", "score_draw"))
    rows.append(_row("scoring", "speedup", before / after, "x", "same rows; target >= 5"))


def _timed(fn) -> tuple[float, float]:
    """(CPU s, wall s) of ``fn()`` in this process."""
    c0, w0 = time.process_time(), time.perf_counter()
    fn()
    return time.process_time() - c0, time.perf_counter() - w0


def _threads(rows, ctx, specs) -> None:
    from threadpoolctl import threadpool_limits

    from pantobench.studies import runner, tasks

    n_cpu, n = os.cpu_count() or 1, len(specs)
    with threadpool_limits(limits=n_cpu):
        unpinned = _timed(lambda: [tasks.run_task(s, ctx) for s in specs])
    pinned = _timed(lambda: list(runner.SerialExecutor().map(tasks.run_task, specs, ctx)))
    dask = runner.DaskExecutor(runner.Backend("local", workers=1))
    try:
        shared = dask.share(ctx)
        list(dask.map(tasks.run_task, specs[:1], shared))  # warm the worker
        cpu0 = dask.client.run(time.process_time)
        w0 = time.perf_counter()
        results = [r for _, r in dask.map(tasks.run_task, specs, shared)]
        wall = time.perf_counter() - w0
        cpu = sum(dask.client.run(time.process_time)[w] - cpu0[w] for w in cpu0)
        worker = (cpu, wall)
    finally:
        dask.close()
    for key, (cpu, wall), note in (
            ("serial_unpinned", unpinned, f"{n_cpu} BLAS threads, as a shell without "
                                          "OPENBLAS_NUM_THREADS had them"),
            ("serial", pinned, "SerialExecutor: one BLAS thread"),
            ("worker", worker, "one Dask worker process (worker CPU only)")):
        rows.append(_row("threads", f"{key}_cpu_per_task", cpu / n, "s",
                         f"{note}; {n} one-draw tasks"))
        rows.append(_row("threads", f"{key}_wall_per_task", wall / n, "s", "machine shared"))
    rows.append(_row("threads", "worker_task_thread_cpu", np.mean([r.cpu_s for r in results]),
                     "s", "CPU of the thread that ran the task (TaskResult.cpu_s)"))
    rows.append(_row("threads", "serial_over_worker", pinned[0] / worker[0], "x",
                     "CPU per task; target 0.8-1.2"))
    rows.append(_row("threads", "unpinned_over_worker", unpinned[0] / worker[0], "x",
                     "CPU per task: what pinning the serial runner removes"))


def run() -> list[dict]:
    np.seterr(all="ignore")
    load0 = os.getloadavg()[0]
    cfg, ctx, specs, prep = _context()
    rows = [_row("context", "prepare", prep, "s",
                 f"coupled runs + fits of the default study, caches as found "
                 f"({len(ctx.labels)} estimators, {len(specs)} cells)")]
    _per_draw(rows, ctx, specs)
    _threads(rows, ctx, specs[::5])
    rows.append(_row("machine", "load_average_1min", os.getloadavg()[0], "",
                     f"{load0:.2f} at the start; {os.cpu_count()} CPUs"))
    return rows
