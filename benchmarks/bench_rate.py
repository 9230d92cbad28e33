"""``gplfm`` across sample rates: what its offset states and its dummy do at 1, 2 and 5 kHz.

The sensors study's scenario at 300 km/h: a coupled modal run of the EN 50318:2002
catenary with the EN 50318 reference pantograph (truth step 0.1 ms, which every
rate divides) drives the nominal ``seed`` pantograph; the logger is switched
on ``LEAD_S`` seconds before the report window; the default accelerometer at
each rate (anti-alias cutoff a quarter of the rate), told to the estimator,
no offset. Per rate, ``gplfm`` is fitted once with its defaults (offset
states at 0.03 Hz, dummy 200 N / k_N); the variants keep those fitted
hyperparameters (``length_scale``, ``force_std``) and change one thing:

* ``offsets off`` -- ``bias_corner=None`` (no offset states);
* ``dummy <F> N`` -- the dummy deflection's std as a force.

Each cell is the median dynamic NRMSE over ``DRAWS`` noise draws; the column
``head offset`` is the smoothed estimate of the head channel's offset (m/s²,
true value 0) on the first draw, which shows what the offset states take for
an offset: part of the head's real mean acceleration over the short record.

Usage::

    python benchmarks/bench_rate.py [--rates 1000,2000,5000] [--draws 3] [--csv FILE]

``make bench`` runs :func:`run` with two draws.
"""

from __future__ import annotations

import argparse

import numpy as np
from _cli import entry, finish

LEAD_S = 2.0
NOISE_SEED = 20261218
TRUTH_DT = 1e-4
DUMMIES = (20.0, 50.0, 100.0, 200.0, 400.0)


def _head_offset(est, acc) -> float:
    """The smoothed offset state of the head channel (the last state), mean over the record."""
    ss, aug = est.kalman_, est.augmented_
    z = np.zeros((acc.shape[0], aug.h.shape[0]))
    z[:, :2] = est._measurements(acc)
    x, _ = ss.smooth(z, index=aug.force_index, columns=[aug.f.shape[0] - 1])
    return float(np.mean(x[:, 0]))


def rows(rates=(1000.0, 2000.0, 5000.0), draws=3):
    """One row per (rate, variant): median dynamic NRMSE over draws, head offset estimate."""
    from dataclasses import replace

    from pantobench import estimators
    from pantobench.estimators.scoring import dynamic_nrmse
    from pantobench.plant import Catenary, Pantograph
    from pantobench.plant.coupled import run
    from pantobench.plant.drive import measure, window_start_s
    from pantobench.plant.sensors import Accelerometer

    cls = estimators.get("gplfm")
    model = Pantograph.preset("seed")
    rec = run(Catenary.preset("en50318-2002"), Pantograph.preset("en50318-2mass"), 300.0,
              dt=TRUTH_DT)
    seeds = np.random.SeedSequence(NOISE_SEED).spawn(draws)
    for rate in rates:
        sensor = replace(Accelerometer(), rate_hz=float(rate))
        data = [measure(rec, model, sensor, s, start=window_start_s(rec) - LEAD_S)
                for s in seeds]
        base = cls().fit(model, sensor.dt, sensor=sensor)
        fixed = {"length_scale": base.length_scale_, "force_std": base.force_std_}
        variants = [("default", base), ("offsets off", cls(bias_corner=None, **fixed))]
        variants += [(f"dummy {f:g} N", cls(dummy_force=f, **fixed)) for f in DUMMIES
                     if f != 200.0]
        for label, est in variants:
            if est is not base:
                est.fit(model, sensor.dt, sensor=sensor)
            scores = [dynamic_nrmse(d.force, est.estimate(d.acc, d.static_force).force, d.dt,
                                    window=d.in_window) for d in data]
            head = _head_offset(est, data[0].acc) if est.bias_corner is not None else np.nan
            yield {"rate_hz": float(rate), "variant": label,
                   "nrmse_dyn": float(np.median(scores)), "head_offset": head,
                   "length_scale": fixed["length_scale"], "force_std": fixed["force_std"]}


def run():
    """``make bench`` rows: every (rate, variant), two draws."""
    out = []
    for r in rows(draws=2):
        out.append({"benchmark": f"rate gplfm {r['rate_hz']:g} Hz {r['variant']}",
                    "metric": "dynamic NRMSE", "value": r["nrmse_dyn"], "unit": "",
                    "note": f"head offset estimate {r['head_offset']:+.4f} m/s2 (true 0); "
                            f"300 km/h, 2 draws"})
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rates", default="1000,2000,5000", help="Hz, comma-separated")
    parser.add_argument("--draws", type=int, default=3, help="noise draws per cell")
    parser.add_argument("--csv", help="also write the rows to this CSV file")
    args = parser.parse_args(argv)
    import pandas as pd

    rates = [float(r) for r in args.rates.split(",")]
    df = pd.DataFrame(list(rows(rates, args.draws)))
    wide = df.pivot_table(index="variant", columns="rate_hz", values="nrmse_dyn", sort=False)
    with pd.option_context("display.width", 200):
        print(wide.round(4).to_string())
        print()
        print(df[df.variant == "default"][["rate_hz", "head_offset", "length_scale",
                                           "force_std"]].round(5).to_string(index=False))
    return finish(df, args.csv)


if __name__ == "__main__":
    entry(main)
