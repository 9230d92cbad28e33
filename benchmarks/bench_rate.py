"""``gplfm`` across sample rates and noise levels: what its offset states cost, and why.

The sensors study's scenario at 300 km/h: a coupled modal run of the EN 50318:2002
catenary with the EN 50318 reference pantograph (truth step 0.1 ms, which every
rate divides) drives the nominal ``seed`` pantograph; the logger is switched
on ``LEAD_S`` seconds before the report window; the default accelerometer at
each rate (anti-alias cutoff a quarter of the rate), told to the estimator,
no offset. Per rate, ``gplfm`` is fitted once with its defaults (a data
sheet stating no zero-g offset, so no offset states; dummy 200 N / k_N;
Matérn hyperparameters by maximum likelihood of its 0.3-20 Hz training
record); the variants change one thing:

* ``offsets on`` -- ``bias_corner=BIAS_CORNER`` (the offset states a data
  sheet stating a zero-g offset gets), the fitted hyperparameters kept;
* ``dummy <F> N`` -- the dummy deflection's std as a force, the fitted
  hyperparameters kept;
* ``tuning=record`` -- the hyperparameters by maximum likelihood of each
  scored record's own accelerations (whole record);
* ``aa 250 Hz`` -- the sensor's anti-alias cutoff held at the 1 kHz
  sensor's 250 Hz (record and design alike).

Then, at 1 kHz, the per-sample noise lowered (:data:`NOISES`, the record
and the design alike, the hyperparameters of the 0.05 m/s² fit kept), with
and without the offset states: a 2 kHz sensor with the same per-sample
noise has a noise density 1/√2 that of the 1 kHz one, and these rows show
that the offset states' cost follows the noise density, not the rate.

What the rows show: the contact force at 300 km/h has a sizeable part above
the 20 Hz that the training force spans (:func:`force_bands`, printed
first), which the fitted Matérn prior (ℓ about 0.06 s) all but forbids. To
the model those accelerations are almost impossible, so the smoother weighs
them heavily, and a constant over a record of a few seconds is not
orthogonal to them: the smoothed offsets take a share. :func:`offset_bands`
splits the smoothed head offset (true value 0) by the band of the measured
acceleration it comes from (the smoother is linear and its prior mean zero,
so the shares add up to the whole). The lower the noise density, the more
weight, the larger the offset error and the slow force trend it leaves;
without offset states there is nothing for that content to move but the
force's own fast part, which the 20 Hz scoring filter removes.

Each cell is the median dynamic NRMSE over ``DRAWS`` noise draws; the column
``head offset`` is the smoothed estimate of the head channel's offset (m/s²,
true value 0) on the first draw.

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
#: Per-sample noise levels (m/s²) of the 1 kHz noise rows (the default sensor's 0.05 first).
NOISES = (0.05, 0.035, 0.022, 0.01)
#: Acceleration bands (Hz) of :func:`offset_bands`.
OFFSET_BANDS = (0.0, 0.3, 1.0, 3.0, 10.0, 20.0, 50.0, 100.0, 250.0, np.inf)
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


def _record():
    from pantobench.plant import Catenary, Pantograph
    from pantobench.plant.coupled import run

    return run(Catenary.preset("en50318-2002"), Pantograph.preset("en50318-2mass"), 300.0,
               dt=TRUTH_DT)


def offset_bands(rate=2000.0, noise=0.05) -> dict:
    """The smoothed head offset (m/s², true 0) split by the band of the measured acceleration.

    ``gplfm`` with the offset states (``bias_corner=BIAS_CORNER``) on the
    first noise draw's record at ``rate`` and ``noise``; each band of the
    record (an FFT mask over the whole record) is smoothed alone and the
    head offset read at the record's middle. The smoother is linear with a
    zero prior mean, so the shares add up to the offset of the whole record
    (the ``total`` key).
    """
    from dataclasses import replace

    from pantobench import estimators
    from pantobench.estimators._offsets import BIAS_CORNER
    from pantobench.plant import Pantograph
    from pantobench.plant.drive import measure, window_start_s
    from pantobench.plant.sensors import Accelerometer

    model = Pantograph.preset("seed")
    rec = _record()
    sensor = replace(Accelerometer(), rate_hz=float(rate), noise_rms=float(noise))
    d = measure(rec, model, sensor, np.random.SeedSequence(NOISE_SEED).spawn(1)[0],
                start=window_start_s(rec) - LEAD_S)
    est = estimators.get("gplfm")(bias_corner=BIAS_CORNER).fit(model, sensor.dt,
                                                                 sensor=sensor)
    ss, aug = est.kalman_, est.augmented_
    n = d.acc.shape[0]
    spectrum = np.fft.rfft(d.acc, axis=0)
    freq = np.fft.rfftfreq(n, d.dt)
    out = {}
    for lo, hi in zip(OFFSET_BANDS[:-1], OFFSET_BANDS[1:], strict=True):
        part = np.where(((freq >= lo) & (freq < hi))[:, None], spectrum, 0.0)
        z = np.zeros((n, aug.h.shape[0]))
        z[:, :2] = np.fft.irfft(part, n, axis=0)
        x, _ = ss.smooth(z, index=aug.force_index, columns=[aug.f.shape[0] - 1])
        out[f"{lo:g}-{hi:g} Hz"] = float(x[n // 2, 0])
    out["total"] = float(sum(out.values()))
    return out


def rows(rates=(1000.0, 2000.0, 5000.0), draws=3):
    """One row per (rate, noise, variant): median dynamic NRMSE over draws, head offset."""
    from dataclasses import replace

    from pantobench import estimators
    from pantobench.estimators._offsets import BIAS_CORNER
    from pantobench.estimators.scoring import dynamic_nrmse
    from pantobench.plant import Pantograph
    from pantobench.plant.drive import measure, window_start_s
    from pantobench.plant.sensors import Accelerometer

    cls = estimators.get("gplfm")
    model = Pantograph.preset("seed")
    rec = _record()
    seeds = np.random.SeedSequence(NOISE_SEED).spawn(draws)

    def measured(sensor):
        return [measure(rec, model, sensor, s, start=window_start_s(rec) - LEAD_S)
                for s in seeds]

    def scored(label, est, sens, recs, rate, fixed):
        scores = [dynamic_nrmse(d.force, est.estimate(d.acc, d.static_force).force, d.dt,
                                window=d.in_window) for d in recs]
        # the fitted design's offset states (record tuning designs per record)
        keep = est.augmented_.n_bias and est.tuning != "record"
        head = _head_offset(est, recs[0].acc) if keep else np.nan
        return {"rate_hz": float(rate), "noise_rms": float(np.mean(sens.noise_rms)),
                "variant": label, "nrmse_dyn": float(np.median(scores)), "head_offset": head,
                "length_scale": fixed["length_scale"], "force_std": fixed["force_std"]}

    for rate in rates:
        sensor = replace(Accelerometer(), rate_hz=float(rate))
        data = measured(sensor)
        base = cls().fit(model, sensor.dt, sensor=sensor)
        fixed = {"length_scale": base.length_scale_, "force_std": base.force_std_}
        variants = [("default", base, sensor, data),
                    ("offsets on", cls(bias_corner=BIAS_CORNER, **fixed), sensor, data)]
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
            yield scored(label, est, sens, recs, rate, fixed)
        if rate != 1000.0:
            continue
        for noise in NOISES[1:]:  # the noise rows (module docstring)
            quiet = replace(sensor, noise_rms=noise)
            recs = measured(quiet)
            for label, corner in (("noise", None), ("noise, offsets on", BIAS_CORNER)):
                est = cls(bias_corner=corner, **fixed).fit(model, quiet.dt, sensor=quiet)
                yield scored(f"{label} {noise:g}", est, quiet, recs, rate, fixed)


def run():
    """``make bench`` rows: every (rate, variant), two draws; the 2 kHz head offset by band."""
    out = []
    for r in rows(draws=2):
        out.append({"benchmark": f"rate gplfm {r['rate_hz']:g} Hz {r['variant']}",
                    "metric": "dynamic NRMSE", "value": r["nrmse_dyn"], "unit": "",
                    "note": (f"head offset estimate {r['head_offset']:+.4f} m/s2 (true 0); "
                             if np.isfinite(r["head_offset"]) else "") + "300 km/h, 2 draws"})
    for band, value in offset_bands().items():
        out.append({"benchmark": f"rate gplfm 2000 Hz head offset from {band}",
                    "metric": "smoothed head offset", "value": value, "unit": "m/s2",
                    "note": "offsets on, first draw, true offset 0; the bands add up to total"})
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
        print(df[df.variant.isin(["default", "offsets on"])][
            ["rate_hz", "variant", "head_offset", "length_scale", "force_std"]
        ].round(5).to_string(index=False))
    print("smoothed head offset (m/s2, true 0) at 2 kHz by acceleration band:",
          ", ".join(f"{k} {v:+.4f}" for k, v in offset_bands().items()))
    return finish(df, args.csv)


if __name__ == "__main__":
    entry(main)
