"""Coverage of every estimator's 95 % band: over the window and after convergence.

For each registered estimator that returns a variance, on

* the in-distribution conformance records (:func:`estimators.checks.records.scoring_record`,
  ``seed`` and ``benchmark-3mass``: ``synthetic_training`` with the scoring
  seed, fitted without a sensor as in the ``nominal_accuracy`` check, scored
  after the 2 s run-in),
* the EN 50318 replay with the exact model (as ``benchmarks/scenarios.py``:
  coupled modal run of the EN 50318:2002 catenary with ``en50318-2mass``; its
  force drives the ``seed`` pantograph, which is also the estimation model;
  default :class:`plant.sensors.Accelerometer`, told; logger switched on
  ``LEAD_S`` before the report window, as in the studies),

the window coverage (:func:`estimators.scoring.coverage`), the coverage
after convergence (``coverage(..., after=variance_settled_time(...))``, as
the studies' ``coverage95_conv``), the time the variance settled, and the
calibration ratio: RMS of the error over RMS of the predicted σ after it
settled (1 for a calibrated band; > 1 overconfident, < 1 over-cautious).
The target: 0.90-0.98 after convergence.

Usage::

    python benchmarks/bench_coverage.py [--speeds 250,300] [--estimators a,b]
    python benchmarks/run.py coverage     # rows for make bench
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

LEAD_S = 2.0  # as benchmarks/scenarios.py and the studies
NOISE_SEED = 20261215  # as benchmarks/scenarios.py
PRESETS = ("seed", "benchmark-3mass")


def _score(name, record, truth, out, dt, window):
    from pantobench.estimators.scoring import coverage, variance_settled_time

    conv = variance_settled_time(out.variance, dt, window)
    after = window & (np.arange(truth.size) * dt >= conv)
    err = out.force - truth
    ratio = (float(np.sqrt(np.mean(err[after] ** 2) / np.mean(out.variance[after])))
             if after.any() else float("nan"))
    return {"estimator": name, "record": record,
            "coverage95": coverage(truth, out.force, out.variance, window),
            "coverage95_conv": coverage(truth, out.force, out.variance, window, after=conv,
                                        dt=dt),
            "settled_s": conv, "ratio": ratio}


def _in_distribution(names, dt=1e-3):
    from pantobench import estimators
    from pantobench.estimators.checks.records import RUN_IN, scoring_record
    from pantobench.estimators.scoring import window_mask
    from pantobench.plant import Pantograph

    for preset in PRESETS:
        model = Pantograph.preset(preset)
        rec = scoring_record(model, dt)
        window = window_mask(rec.force.size, dt, start=RUN_IN)
        for name in names:
            out = estimators.get(name)().fit(model, dt).estimate(rec.acc, rec.static_force)
            if out.variance is None:
                continue
            yield _score(name, preset, rec.force, out, dt, window)


def _replay(names, speeds, pantograph="seed"):
    from pantobench import estimators
    from pantobench.plant import Catenary, Pantograph
    from pantobench.plant.coupled import run
    from pantobench.plant.drive import measure, window_start_s
    from pantobench.plant.sensors import Accelerometer

    cat, ref = Catenary.preset("en50318-2002"), Pantograph.preset("en50318-2mass")
    model, sensor = Pantograph.preset(pantograph), Accelerometer()
    fitted = {n: estimators.get(n)().fit(model, sensor.dt, sensor=sensor) for n in names}
    for v in speeds:
        rec = run(cat, ref, v)
        data = measure(rec, model, sensor, NOISE_SEED, start=window_start_s(rec) - LEAD_S)
        for name, est in fitted.items():
            out = est.estimate(data.acc, data.static_force)
            if out.variance is None:
                continue
            yield _score(name, f"en50318 {v:g} km/h", data.force, out, data.dt, data.in_window)


def rows(names=None, speeds=(250.0, 300.0)) -> list[dict]:
    """Every (estimator, record) coverage row.

    Parameters
    ----------
    names : list of str, optional
        Estimators (default: every registered one).
    speeds : sequence of float
        EN 50318 replay speeds (km/h).

    Returns
    -------
    list of dict
    """
    from pantobench import estimators

    names = list(estimators.names() if names is None else names)
    return list(_in_distribution(names)) + list(_replay(names, speeds))


def run() -> list[dict]:
    """Rows for ``benchmarks/run.py``: coverage after convergence per estimator and record."""
    out = []
    for r in rows():
        note = (f"window {r['coverage95']:.3f}, variance settled at {r['settled_s']:.2f} s, "
                f"error/sigma {r['ratio']:.2f}")
        out.append({"benchmark": f"coverage {r['estimator']}", "metric": r["record"],
                    "value": r["coverage95_conv"], "unit": "share", "note": note})
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--speeds", default="250,300", help="km/h, comma-separated")
    parser.add_argument("--estimators", default="all", help="names, comma-separated, or all")
    args = parser.parse_args(argv)
    import pandas as pd

    names = None if args.estimators == "all" else args.estimators.split(",")
    df = pd.DataFrame(rows(names, [float(v) for v in args.speeds.split(",")]))
    table = df.pivot_table(index="estimator", columns="record",
                           values=["coverage95", "coverage95_conv", "settled_s", "ratio"],
                           sort=False)
    with pd.option_context("display.width", 220, "display.max_columns", 50):
        print(table.round(3).to_string())
    return 0


if __name__ == "__main__":
    np.seterr(all="ignore")
    sys.exit(main())
