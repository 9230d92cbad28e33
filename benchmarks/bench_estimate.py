"""``pantobench estimate`` at scale: a one-hour record at 1 kHz (3.6 M samples).

The record: the ``seed`` pantograph driven by the band-limited training force
(``estimators.training.synthetic_training``, its own seed), measured by the
default :class:`plant.sensors.Accelerometer`. For every registered estimator:
the fit time (``fit(seed, 1 ms, sensor=...)``; for tuning estimators it
includes simulating their training record, e.g. the PSO of
``luenberger-pso``), the wall time of the chunked estimate over the hour
(:func:`pantobench.estimate.estimate_chunked` with the command's defaults) and
the peak resident memory during it. Then the whole command
(:func:`pantobench.estimate.run`: CSV in, every online estimator, force.csv,
statistics.csv and the HTML report out) on the same hour written as CSV.

Targets: all online estimators together under 60 s of estimation and under
1 GiB of peak memory on the 2-core reference machine.

Peak memory is the process's peak resident set (``VmHWM``), reset before each
measurement through ``/proc/self/clear_refs``, so it includes the record
itself and the interpreter (``baseline`` row); where the kernel does not allow
the reset, the tracemalloc peak of the Python heap is reported instead.

Run it with ``.venv/bin/python benchmarks/run.py estimate``.
"""

from __future__ import annotations

import argparse
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

from pantobench import estimate as E
from pantobench import estimators
from pantobench.estimators.training import synthetic_training
from pantobench.plant import Pantograph
from pantobench.plant.sensors import Accelerometer

DT = 1e-3
DURATION = 3600.0
RECORD_SEED = 3601  # benchmark record; not a scoring or training seed
ONLINE_TARGET_S = 60.0
MEMORY_TARGET_MIB = 1024.0


def _row(name: str, metric: str, value: float, unit: str, note: str = "") -> dict:
    return {"benchmark": f"estimate/{name}", "metric": metric, "value": float(value),
            "unit": unit, "note": note}


def _status_kib(key: str) -> float | None:
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith(key + ":"):
                return float(line.split()[1])
    except OSError:
        return None
    return None


def _reset_peak() -> bool:
    try:
        Path("/proc/self/clear_refs").write_text("5")  # 5: reset the peak RSS to the current
        return _status_kib("VmHWM") is not None
    except OSError:
        return False


def _measure(fn) -> tuple[float, float, str]:
    """Wall time of ``fn()`` and its peak memory (MiB), with how it was measured."""
    if _reset_peak():
        t0 = time.perf_counter()
        fn()
        return time.perf_counter() - t0, _status_kib("VmHWM") / 1024, "peak RSS"
    tracemalloc.start()
    t0 = time.perf_counter()
    try:
        fn()
        elapsed = time.perf_counter() - t0
        peak = tracemalloc.get_traced_memory()[1] / 2**20
    finally:
        tracemalloc.stop()
    return elapsed, peak, "tracemalloc peak (slows Python code)"


def _estimator_rows(name, record, sensor) -> tuple[list[dict], float, float, bool]:
    cls = estimators.get(name)
    online = cls.all_tags()["online"]
    t0 = time.perf_counter()
    est = cls().fit(Pantograph.preset("seed"), DT, sensor=sensor)
    fit_s = time.perf_counter() - t0
    overlap_s = E.DEFAULT_OVERLAP_S if online else E.DEFAULT_OFFLINE_OVERLAP_S
    overlap = int(round(overlap_s / DT))
    wall, peak, how = _measure(lambda: E.estimate_chunked(
        est, record.acc, record.static_force, int(round(E.DEFAULT_CHUNK_S / DT)), overlap,
        lookahead=0 if online else overlap))
    kind = "online" if online else "offline"
    note = f"{kind}; {E.DEFAULT_CHUNK_S:g} s chunks, {overlap_s:g} s overlap"
    return [
        _row(name, "fit_time", fit_s, "s",
             "includes simulating its training record" if cls.get_tag("needs_training") else ""),
        _row(name, "estimate_time_1h", wall, "s", note),
        _row(name, "estimate_peak_memory", peak, "MiB", how),
    ], wall, peak, online


def _command_rows(record, names) -> list[dict]:
    import pandas as pd

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "hour.csv"
        pd.DataFrame({"t_s": np.arange(record.acc.shape[0]) * DT,
                      "acc_1_m_s2": record.acc[:, 0],
                      "acc_2_m_s2": record.acc[:, 1]}).to_csv(path, index=False)
        parser = argparse.ArgumentParser()
        E.add_parser(parser.add_subparsers())
        args = parser.parse_args(["estimate", str(path), "--pantograph", "seed",
                                  "--estimators", ",".join(names), "--out", f"{tmp}/out"])
        wall, peak, how = _measure(lambda: E.run(args))
    note = f"CSV in, {len(names)} online estimators (fits included), CSV + HTML out"
    return [_row("command", "wall_time_1h", wall, "s", note),
            _row("command", "peak_memory", peak, "MiB", how)]


def run() -> list[dict]:
    sensor = Accelerometer()
    t0 = time.perf_counter()
    record = synthetic_training(Pantograph.preset("seed"), DT, seed=RECORD_SEED,
                                duration=DURATION, sensor=sensor)
    rows = [_row("record", "simulate_time", time.perf_counter() - t0, "s",
                 f"{DURATION:g} s at {1 / DT:g} Hz, {record.acc.shape[0]} samples"),
            _row("record", "baseline_rss", (_status_kib("VmRSS") or float("nan")) / 1024,
                 "MiB", "process with the record loaded, before any estimate")]
    online_s, online_peak, online_names = 0.0, 0.0, []
    for name in estimators.names():
        try:
            more, wall, peak, online = _estimator_rows(name, record, sensor)
        except Exception as exc:  # a broken plugin must not hide the others
            rows.append(_row(name, "skipped", float("nan"), "", f"{type(exc).__name__}: {exc}"))
            continue
        rows += more
        if online:
            online_s, online_peak = online_s + wall, max(online_peak, peak)
            online_names.append(name)
    rows += [_row("online", "estimate_time_1h_total", online_s, "s",
                  f"{len(online_names)} estimators; target < {ONLINE_TARGET_S:g} s"),
             _row("online", "estimate_peak_memory_max", online_peak, "MiB",
                  f"target < {MEMORY_TARGET_MIB:g} MiB")]
    return rows + _command_rows(record, online_names)
