"""``gplfm`` across sample rates: what its offset states and its dummy do at 1, 2 and 5 kHz.

The sensors study's scenario at 300 km/h: a coupled modal run of the EN 50318:2002
catenary with the EN 50318 reference pantograph (truth step 0.1 ms, which every
rate divides) drives the nominal ``seed`` pantograph; the logger is switched
on ``LEAD_S`` seconds before the report window; the default accelerometer at
each rate (anti-alias cutoff a quarter of the rate), told to the estimator,
no offset. Per rate, ``gplfm`` is fitted once with its defaults (offset
states at 0.03 Hz, dummy 200 N / k_N, Matérn hyperparameters by maximum
likelihood of its 0.3-20 Hz training record); the variants change one thing:

* ``offsets off`` -- ``bias_corner=None`` (no offset states), the fitted
  hyperparameters kept;
* ``dummy <F> N`` -- the dummy deflection's std as a force, the fitted
  hyperparameters kept;
* ``tuning=record`` -- the hyperparameters by maximum likelihood of each
  scored record's own accelerations (whole record);
* ``aa 250 Hz`` -- the sensor's anti-alias cutoff held at the 1 kHz
  sensor's 250 Hz (record and design alike).

What the rows show: the contact force at 300 km/h has a sizeable part above
the 20 Hz that the training force spans (:func:`force_bands`, printed first),
which the fitted Matérn prior (ℓ about 0.06 s) all but forbids;
the 1 kHz sensor's filter and noise hide most of the accelerations it
causes, the 2 and 5 kHz sensors show them, and the smoother, which may not
explain them as force, bends its slow estimate, which the offset states
leave free (the head-offset column).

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
DUMMIES = (20.0, 100.0, 400.0)
#: Anti-alias cutoff of the ``aa 250 Hz`` variant (the default at 1 kHz).
AA_FIXED_HZ = 250.0


def force_bands(bands=((0, 20), (20, 100), (100, 250), (250, 1000))) -> dict:
    """RMS (N) of the 300 km/h truth's dynamic contact force per band (Hz), Welch estimate."""
    from scipy.signal import welch

    from pantobench.plant import Catenary, Pantograph
    from pantobench.plant.coupled import run

    rec = run(Catenary.preset("en50318-2002"), Pantograph.preset("en50318-2mass"), 300.0,
              dt=TRUTH_DT)
    f, p = welch(rec.contact_force - rec.contact_force.mean(), fs=1.0 / TRUTH_DT,
                 nperseg=8192)
    out = {}
    for lo, hi in bands:
        m = (f >= lo) & (f < hi)
        out[f"{lo}-{hi} Hz"] = float(np.sqrt(np.trapezoid(p[m], f[m])))
    return out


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

    def measured(sensor):
        return [measure(rec, model, sensor, s, start=window_start_s(rec) - LEAD_S)
                for s in seeds]

    for rate in rates:
        sensor = replace(Accelerometer(), rate_hz=float(rate))
        data = measured(sensor)
        base = cls().fit(model, sensor.dt, sensor=sensor)
        fixed = {"length_scale": base.length_scale_, "force_std": base.force_std_}
        variants = [("default", base, sensor, data),
                    ("offsets off", cls(bias_corner=None, **fixed), sensor, data)]
        variants += [(f"dummy {f:g} N", cls(dummy_force=f, **fixed), sensor, data)
                     for f in DUMMIES]
        variants.append(("tuning=record", cls(tuning="record", tuning_segment_s=None),
                         sensor, data))
        if rate * 0.25 != AA_FIXED_HZ:
            aa = replace(sensor, aa_cutoff_hz=AA_FIXED_HZ)
            variants.append((f"aa {AA_FIXED_HZ:g} Hz", cls(), aa, measured(aa)))
        for label, est, sens, recs in variants:
            if est is not base:
                est.fit(model, sens.dt, sensor=sens)
            scores = [dynamic_nrmse(d.force, est.estimate(d.acc, d.static_force).force, d.dt,
                                    window=d.in_window) for d in recs]
            # the fitted design's offset states (record tuning designs per record)
            keep = est.bias_corner is not None and est.tuning != "record"
            head = _head_offset(est, recs[0].acc) if keep else np.nan
            yield {"rate_hz": float(rate), "variant": label,
                   "nrmse_dyn": float(np.median(scores)), "head_offset": head,
                   "length_scale": fixed["length_scale"], "force_std": fixed["force_std"]}


def run():
    """``make bench`` rows: every (rate, variant), two draws."""
    out = []
    for r in rows(draws=2):
        out.append({"benchmark": f"rate gplfm {r['rate_hz']:g} Hz {r['variant']}",
                    "metric": "dynamic NRMSE", "value": r["nrmse_dyn"], "unit": "",
                    "note": (f"head offset estimate {r['head_offset']:+.4f} m/s2 (true 0); "
                             if np.isfinite(r["head_offset"]) else "") + "300 km/h, 2 draws"})
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rates", default="1000,2000,5000", help="Hz, comma-separated")
    parser.add_argument("--draws", type=int, default=3, help="noise draws per cell")
    parser.add_argument("--csv", help="also write the rows to this CSV file")
    args = parser.parse_args(argv)
    import pandas as pd

    rates = [float(r) for r in args.rates.split(",")]
    print("truth force RMS per band (N):",
          ", ".join(f"{k} {v:.1f}" for k, v in force_bands().items()))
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
