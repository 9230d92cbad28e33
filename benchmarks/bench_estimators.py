"""Fit time, estimate throughput and estimate peak memory of every registered estimator.

For each name in ``estimators.names()`` whose class loads: the time of
``cls().fit(seed preset, 1 ms)`` (with ``training=None``, so an estimator
that tunes includes simulating its own training record), the throughput of
``estimate`` on a 60 s record at 1 kHz (samples per second, best of up to
five runs within about a second), and the peak Python heap allocated during one
``estimate`` call (``tracemalloc``, traced separately from the timing since
tracing slows Python code down). All estimators run side by side in one
process on the same record. Estimators whose module fails to import (or whose
fit or estimate raises) get one ``skipped`` row saying why.

Run it with ``.venv/bin/python benchmarks/run.py estimators``.
"""

from __future__ import annotations

import time
import tracemalloc

from pantobench import estimators
from pantobench.estimators.training import synthetic_training
from pantobench.plant import Pantograph

DT = 1e-3
DURATION = 60.0
RECORD_SEED = 977  # benchmark record; not a scoring or training seed


def _row(name: str, metric: str, value: float, unit: str, note: str = "") -> dict:
    return {"benchmark": f"estimators/{name}", "metric": metric, "value": float(value),
            "unit": unit, "note": note}


def _time_estimate(est, acc, f0, budget: float = 1.0, repeats: int = 5) -> float:
    best = float("inf")
    spent = 0.0
    for _ in range(repeats):
        t0 = time.perf_counter()
        est.estimate(acc, f0)
        elapsed = time.perf_counter() - t0
        best = min(best, elapsed)
        spent += elapsed
        if spent > budget:
            break
    return best


def run() -> list[dict]:
    model = Pantograph.preset("seed")
    record = synthetic_training(model, DT, seed=RECORD_SEED, duration=DURATION)
    acc, f0, n = record.acc, record.static_force, record.acc.shape[0]
    rows: list[dict] = []
    for name in estimators.names():
        try:
            cls = estimators.get(name)
        except Exception as exc:
            rows.append(_row(name, "skipped", float("nan"), "",
                             f"does not load: {type(exc).__name__}: {exc}"))
            continue
        try:
            est = cls()
            t0 = time.perf_counter()
            est.fit(model, DT)
            fit_time = time.perf_counter() - t0
            est.estimate(acc[:1000], f0)  # warm-up (lazy imports, caches)
            best = _time_estimate(est, acc, f0)
            tracemalloc.start()
            est.estimate(acc, f0)
            _, peak = tracemalloc.get_traced_memory()
            tracemalloc.stop()
        except Exception as exc:
            if tracemalloc.is_tracing():
                tracemalloc.stop()
            rows.append(_row(name, "skipped", float("nan"), "",
                             f"fit/estimate raised {type(exc).__name__}: {exc}"))
            continue
        note = "includes simulating its training record" if cls.get_tag("needs_training") else ""
        rows.append(_row(name, "fit_time", fit_time, "s", note))
        rows.append(_row(name, "estimate_throughput", n / best, "samples/s",
                         f"{DURATION:g} s record at {1 / DT:g} Hz, best run"))
        rows.append(_row(name, "estimate_peak_memory", peak / 2**20, "MiB",
                         f"tracemalloc peak; the record itself is {acc.nbytes / 2**20:.2f} MiB"))
    return rows
