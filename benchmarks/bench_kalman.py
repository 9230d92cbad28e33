"""Throughput of the Kalman-type estimators: fast path vs filterpy's plain loop.

On one 60 s record at 1 kHz (``synthetic_training`` of the ``seed`` preset,
switched on in motion), in one process, side by side, without a sensor and
with the default :class:`plant.sensors.Accelerometer` told to the estimator
(its anti-alias states in the model): ``akf`` and ``akf-rts`` with
``method="fast"`` (steady-state gain, vectorised LTI recursions, plus the
closed-form correction for the wide prior of the first sample) and
``method="filterpy"`` (filterpy's ``KalmanFilter`` predict/update loop from
the same prior, plus ``rts_smoother``), the ratio of the two, and the
agreement of their force estimates; the maximum-likelihood fit time of
``gplfm`` and its fast estimate throughput.

Fast paths are timed as the best of ``REPEATS`` runs (they take milliseconds
and a busy machine adds noise); the filterpy loops once (seconds). Throughput
depends on the BLAS thread setting: on a machine shared with other jobs,
``OPENBLAS_NUM_THREADS=1`` makes the small-matrix work several times faster.
"""

from __future__ import annotations

import os
import time

import numpy as np

PRESET = "seed"
DT = 1e-3
DURATION = 60.0
SEED = 7
REPEATS = 5


def _best(fn, repeats: int = REPEATS) -> tuple[float, object]:
    best, out = np.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def run() -> list[dict]:
    from estimators.akf import AugmentedKalmanFilter
    from estimators.akf_rts import AugmentedKalmanSmoother
    from estimators.gplfm import GaussianProcessLatentForce
    from estimators.training import synthetic_training
    from plant import Pantograph
    from plant.sensors import Accelerometer

    model = Pantograph.preset(PRESET)
    threads = os.environ.get("OPENBLAS_NUM_THREADS", "unset")
    rows: list[dict] = []

    def row(bench, metric, value, unit, note=""):
        rows.append({"benchmark": bench, "metric": metric, "value": float(value),
                     "unit": unit, "note": note})

    for label, sensor in (("", None), (" +sensor", Accelerometer())):
        rec = synthetic_training(model, DT, seed=SEED, duration=DURATION, sensor=sensor)
        n = rec.acc.shape[0]
        where = f"{PRESET} preset, {n} samples at {1 / DT:g} Hz, OPENBLAS_NUM_THREADS={threads}"
        for name, cls in (("akf", AugmentedKalmanFilter), ("akf-rts", AugmentedKalmanSmoother)):
            fast = cls().fit(model, DT, sensor=sensor)
            slow = cls(method="filterpy").fit(model, DT, sensor=sensor)
            t_fast, out_fast = _best(lambda est=fast, r=rec: est.estimate(r.acc, r.static_force))
            t0 = time.perf_counter()
            out_slow = slow.estimate(rec.acc, rec.static_force)
            t_slow = time.perf_counter() - t0
            diff = np.abs(out_fast.force - out_slow.force).max()
            tag = f"{name}{label}"
            row(f"{tag} fast", "throughput", n / t_fast, "samples/s",
                f"best of {REPEATS}; {fast.kalman_.dim} states; {where}")
            row(f"{tag} filterpy loop", "throughput", n / t_slow, "samples/s", where)
            row(tag, "speed-up fast/filterpy", t_slow / t_fast, "x", "same run, same record")
            row(tag, "max |force fast - filterpy|", diff, "N",
                "every sample from the wide prior, none skipped")

        t0 = time.perf_counter()
        gp = GaussianProcessLatentForce().fit(model, DT, sensor=sensor)
        t_fit = time.perf_counter() - t0
        row(f"gplfm{label}", "fit time (ML)", t_fit, "s",
            f"{gp.n_evaluations_} likelihood evaluations on a 20 s training record; "
            f"l = {gp.length_scale_:.4g} s, sigma_f = {gp.force_std_:.4g} N")
        t_gp, _ = _best(lambda est=gp, r=rec: est.estimate(r.acc, r.static_force))
        row(f"gplfm{label} fast", "throughput", n / t_gp, "samples/s",
            f"RTS smoother from the wide prior; {where}")
    return rows


if __name__ == "__main__":
    for r in run():
        print(f"{r['benchmark']:<24} {r['metric']:<30} {r['value']:>12.4g} {r['unit']:<10} "
              f"{r['note']}")
