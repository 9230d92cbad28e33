"""Studies engine: wall time, memory, scaling, per-task overhead and where the time goes.

Rows (``benchmarks/run.py`` format):

* ``studies/robustness-quick`` and ``studies/robustness-default``: wall time of
  ``pantobench study robustness [--quick]`` as a user runs it (2 workers,
  fresh output folder, the machine's run/fit/mode caches as they are; the
  default study is measured once, it takes minutes), and the peak RSS of its
  largest process (``ru_maxrss`` of the waited-for children: the driver or a
  worker).
* ``studies/where-time-goes``: from the quick study's own store, CPU seconds
  in each estimator (estimate + scoring, summed over its rows) and in the rest
  of the tasks (replay of the drawn pantograph, sensor, truth statistics),
  and the time to prepare the shared context (coupled runs + fits).
* ``studies/per-estimator``: median seconds per draw of each estimator
  (estimate + score), at 50 and 300 km/h.
* ``studies/scaling``: the quick study's cells with 6 draws in tasks of one
  (78 tasks, context prepared once) run on
  an embedded LocalCluster of 1 and of 2 workers, cluster start-up excluded,
  scatter included; the speed-up is the ratio (target >= 1.7 on 2 cores),
  with the workers' CPU share (their CPU seconds over workers x wall) to tell
  a machine shared with other jobs from idle workers, and the machine's own
  ceiling (two busy loops in two processes against one).
* ``studies/overhead``: per-task cost of the machinery with empty tasks (no
  draws) through 2 Dask workers, and of one store transaction.

Run it with ``.venv/bin/python benchmarks/run.py studies``.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

BIN = Path(sys.executable).with_name("pantobench")
SEED = 20261215  # benchmark entropy; any value works


def _row(bench: str, metric: str, value: float, unit: str, note: str = "") -> dict:
    return {"benchmark": f"studies/{bench}", "metric": metric, "value": float(value),
            "unit": unit, "note": note}


def _cli(args: list[str]) -> tuple[float, float]:
    """Wall time (s) and peak RSS (MiB) of one ``pantobench`` command in a child process."""
    code = ("import resource, subprocess, sys, time; t = time.perf_counter(); "
            "r = subprocess.run(sys.argv[1:]); w = time.perf_counter() - t; "
            "print(w, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, r.returncode)")
    env = os.environ | {"OPENBLAS_NUM_THREADS": "1"}
    out = subprocess.run([sys.executable, "-c", code, str(BIN), *args], env=env,
                         capture_output=True, text=True, check=True).stdout.split()
    wall, rss_kib, rc = float(out[-3]), float(out[-2]), int(out[-1])
    if rc != 0:
        raise RuntimeError(f"pantobench {' '.join(args)} exited with {rc}")
    return wall, rss_kib / 1024.0


def _study(rows, name: str, out: Path, extra: list[str]) -> None:
    wall, rss = _cli(["study", "robustness", *extra, "--seed", str(SEED), "--workers", "2",
                      "--quiet", "--out", str(out)])
    rows.append(_row(name, "wall_time", wall, "s", "2 workers, caches as found"))
    rows.append(_row(name, "peak_rss", rss, "MiB", "largest process (driver or a worker)"))


def _where_time_goes(rows, out: Path) -> None:
    import sqlite3

    import pandas as pd

    from pantobench.studies.store import Store

    scores = Store(out).scores()
    con = sqlite3.connect(Store(out).path)
    tasks_wall = float(pd.read_sql("SELECT SUM(wall_s) AS w FROM tasks", con)["w"].iloc[0])
    con.close()
    per_label = scores.groupby("label")["wall_s"].sum()
    for label, seconds in per_label.items():
        rows.append(_row("where-time-goes", f"cpu_{label}", seconds, "s",
                         f"{100 * seconds / tasks_wall:.0f} % of task time"))
    rest = tasks_wall - float(per_label.sum())
    rows.append(_row("where-time-goes", "cpu_replay_sensor_truth", rest, "s",
                     f"{100 * rest / tasks_wall:.0f} % of task time"))
    for speed in (50.0, 300.0):
        med = scores[scores.speed_kmh == speed].groupby("label")["wall_s"].median()
        for label, seconds in med.items():
            rows.append(_row("per-estimator", f"{label}@{speed:g}kmh", seconds, "s/draw"))


_BUSY = "s = 0\nfor i in range(20_000_000):\n    s += i\n"


def _machine_ceiling(rows) -> None:
    """Speed-up of 2 pure-Python busy loops in 2 processes over 1: what the machine gives."""
    def wall(n: int) -> float:
        t0 = time.perf_counter()
        procs = [subprocess.Popen([sys.executable, "-c", _BUSY]) for _ in range(n)]
        for p in procs:
            p.wait()
        return time.perf_counter() - t0

    one, two = wall(1), wall(2)
    rows.append(_row("scaling", "machine_ceiling_1_to_2", 2 * one / two, "x",
                     "two busy loops in two processes vs one: the best any code gets here now"))


def _scaling(rows) -> None:
    from pantobench.studies import config, runner

    # the quick cells with 6 draws in tasks of one: 78 tasks, enough to balance 2 workers
    cfg = config.with_seed(config.replace(config.load("robustness", quick=True), runs=6,
                                          batch_draws=1), SEED)
    classes = runner._classes(cfg)
    t0 = time.perf_counter()
    ctx = runner.prepare(cfg, SEED, runner.SerialExecutor(), classes)
    rows.append(_row("where-time-goes", "prepare_context", time.perf_counter() - t0, "s",
                     "coupled runs + fits, serial, caches as found"))
    specs = runner.plan(cfg)
    walls = {}
    for n in (1, 2):
        ex = runner.DaskExecutor(runner.Backend("local", workers=n))
        try:
            cpu0 = ex.client.run(time.process_time)
            t0 = time.perf_counter()
            shared = ex.share(ctx)
            results = list(ex.map(runner.run_task, specs, shared))
            walls[n] = time.perf_counter() - t0
            cpu = sum(ex.client.run(time.process_time)[w] - cpu0[w] for w in cpu0)
            rows.append(_row("scaling", f"worker_cpu_share_{n}_worker", cpu / (n * walls[n]),
                             "", "worker CPU s / (workers x wall): < 1 = waiting for a "
                             "core (machine shared) or idle at the tail"))
            if n == 1:
                rows.append(_row("scaling", "tasks", len(results), "tasks"))
        finally:
            ex.close()
        rows.append(_row("scaling", f"tasks_wall_{n}_worker", walls[n], "s",
                         "quick cells x 6 draws, scatter included, start-up excluded"))
    rows.append(_row("scaling", "speedup_1_to_2", walls[1] / walls[2], "x", "target >= 1.7"))
    _machine_ceiling(rows)
    _overhead(rows, ctx)


def _overhead(rows, ctx) -> None:
    from pantobench.studies import runner
    from pantobench.studies.store import SCORE_COLUMNS, Store
    from pantobench.studies.tasks import TaskResult, TaskSpec

    empty = [TaskSpec(f"empty-{i}", 300.0, 0.0, ()) for i in range(200)]
    ex = runner.DaskExecutor(runner.Backend("local", workers=2))
    try:
        shared = ex.share(ctx)
        list(ex.map(runner.run_task, empty[:10], shared))  # warm
        t0 = time.perf_counter()
        list(ex.map(runner.run_task, empty, shared))
        per = (time.perf_counter() - t0) / len(empty)
    finally:
        ex.close()
    rows.append(_row("overhead", "dask_per_task", per * 1e3, "ms",
                     "empty task through 2 workers (submit, run, gather)"))
    with tempfile.TemporaryDirectory() as tmp:
        store = Store(Path(tmp))
        store.create({"config_hash": "bench"})
        row = {c: 0.0 for c in SCORE_COLUMNS}
        row |= {"sensor_case": "default", "label": "x", "estimator": "x", "task_key": "k",
                "sensor_told": True, "online": True}
        t0 = time.perf_counter()
        for i in range(50):
            rows_i = [row | {"draw": i, "label": f"l{j}"} for j in range(14)]
            store.write_task(f"k{i}", TaskResult(rows=rows_i))
        per_tx = (time.perf_counter() - t0) / 50
        store.close()
    rows.append(_row("overhead", "store_per_task", per_tx * 1e3, "ms",
                     "one transaction of 14 score rows (WAL, synchronous=NORMAL)"))


def run() -> list[dict]:
    np.seterr(all="ignore")
    rows: list[dict] = []
    with tempfile.TemporaryDirectory() as tmp:
        quick = Path(tmp) / "quick"
        _study(rows, "robustness-quick", quick, ["--quick"])
        _where_time_goes(rows, quick)
        _scaling(rows)
        if os.environ.get("PANTOBENCH_BENCH_SKIP_DEFAULT") != "1":
            _study(rows, "robustness-default", Path(tmp) / "default", [])
    return rows
