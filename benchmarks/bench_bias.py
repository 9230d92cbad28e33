"""Unknown accelerometer offsets: every estimator before and after its bias handling.

The scenario of the sensors study and of the EN 50318 replay: a coupled modal
run of the EN 50318:2002 catenary with the EN 50318 reference pantograph
drives the nominal ``seed`` pantograph; the logger is switched on ``LEAD_S``
seconds before the report window; the estimators are told the sensor's data
sheet (rate, anti-alias filter, noise), never its bias. Sensor cases: the
default accelerometer, constant offsets of 0.1 and 0.5 m/s² on both
channels (opposite signs, so neither a common nor a differential offset is
favoured), and a random walk of ``WALK`` m/s²/√s on top of the 0.1 m/s²
offset; and an IEPE sensor (first-order AC coupling at 0.3 Hz, on the data
sheet and told), clean and with a 0.5 m/s² offset the coupling blocks. Each
cell is the median dynamic NRMSE over ``DRAWS`` noise draws (common random
numbers across estimators and cases).

"off" is the estimator with ``bias_corner=None`` (no offset handling), "on"
with ``bias_corner=CORNER`` (offset states in the smoothers ``akf-rts`` and
``gplfm``; the samples' causal offset estimate in ``akf`` (mean), ``uio``,
``jis`` and ``luenberger-pso`` (line), :mod:`estimators._offsets`), and for
the causal ones "on:<form>" the same with the form they do not use; all are
fitted and scored in the same run (``luenberger-pso``'s PSO tunes each
variant through its own front end); the estimator without the parameter
(``inertial``) gets one row "-". The defaults are "on" on a data sheet that
states a zero-g offset and "off" on one that does not
(``bias_corner="auto"``). The ratio columns are the targets: case score /
bias-free score of the same variant (target <= 1.2), and on / off on the
bias-free case (the cost of the offset handling, target <= 1.1).

:func:`walk_confound` shows why a walk costs every estimator something: a
head-channel offset walk ``w`` passes for a slow force. The force ``δp`` whose
head acceleration is exactly ``w`` (the head channel's transfer function
inverted; its double zero at s = 0 makes the inverse a double integral)
changes the frame channel by the ratio of the static compliances, 0.03 on
``seed``, far below the noise. A record with the walk and the force ``p``
and one with the force ``p + δp``, the head walk gone and the frame's walk
changed by that small difference, then have the same accelerations, so any
estimator errs by at least ``|δp| / 2`` on one of the two; which one is
decided by its force prior (how much slow force it allows).

:func:`walk_cost` measures what the walk costs on its own. Every estimator
here is linear in the samples and ignores a constant offset exactly, so the
walk record's estimate is the offset-free record's plus the estimator's
answer to the walk alone: its NRMSE (the walk's "effect") is what the walk
adds, whatever the bias-free score. For ``gplfm`` the same is measured over
a family of priors (dummy 100-300 N, Matérn 3/2, offset corners 0.3 and
3 Hz) with
:func:`head_sine_gain`: the smoother's answer to a sinusoid on the head
channel alone, over the force that makes that head acceleration. A gain of
one is the force taken whole; below the offset states' crossover (a few
hundredths of a hertz) the offset takes it.

Usage::

    python benchmarks/bench_bias.py [--speeds 100,200,300] [--draws 3]
                                    [--estimators a,b] [--csv FILE]
                                    [--walk-draws 20]

``make bench`` runs :func:`run` with one speed and one draw.
"""

from __future__ import annotations

import argparse

import numpy as np
from _cli import entry, estimator_names, finish, speeds

LEAD_S = 2.0
NOISE_SEED = 20261217
WALK = 0.01  # m/s²/√s: bias random walk of the "walk" case
CASES = {
    "none": {},
    "bias=0.1": {"bias": (0.1, -0.1)},
    "bias=0.5": {"bias": (0.5, -0.5)},
    "bias=0.1+walk": {"bias": (0.1, -0.1), "bias_walk": WALK},
    "IEPE": {"ac_order": 1, "ac_corner_hz": 0.3},
    "IEPE+bias=0.5": {"ac_order": 1, "ac_corner_hz": 0.3, "bias": (0.5, -0.5)},
}
#: Fields of a case that are on the data sheet (told to the estimators); the rest is not.
TOLD = ("ac_order", "ac_corner_hz")
CORNER = 0.03  # Hz: the offset bandwidth of the "on" variant


def _variants(name):
    """``[(label, class, params)]``: "off", "on"; "on:<form>" the other offset form; or "-"."""
    from pantobench import estimators
    from pantobench.estimators._offsets import FORMS

    cls = estimators.get(name)
    if "bias_corner" not in cls().get_params():
        return [("-", cls, {})]
    out = [("off", cls, {"bias_corner": None}), ("on", cls, {"bias_corner": CORNER})]
    form = getattr(cls, "_offset_form", None)
    for other in FORMS:
        if form is not None and other != form and not getattr(cls, "_smoother", False):
            alt = type(f"{cls.__name__}_{other}", (cls,), {"_offset_form": other})
            out.append((f"on:{other}", alt, {"bias_corner": CORNER}))
    return out


def rows(speeds=(100.0, 200.0, 300.0), draws=3, names=None):
    """One row per (speed, estimator, variant, case): median dynamic NRMSE over draws."""
    from dataclasses import replace

    from pantobench import estimators
    from pantobench.estimators.scoring import dynamic_nrmse
    from pantobench.plant import Catenary, Pantograph
    from pantobench.plant.coupled import run
    from pantobench.plant.drive import measure, window_start_s
    from pantobench.plant.sensors import Accelerometer

    cat = Catenary.preset("en50318-2002")
    ref = Pantograph.preset("en50318-2mass")
    model = Pantograph.preset("seed")
    sensor = Accelerometer()
    names = names or estimators.names()
    records = {v: run(cat, ref, v) for v in speeds}
    seeds = np.random.SeedSequence(NOISE_SEED).spawn(draws)
    data = {(v, case, i): measure(rec, model, replace(sensor, **kw), seeds[i],
                                  start=window_start_s(rec) - LEAD_S)
            for v, rec in records.items() for case, kw in CASES.items()
            for i in range(draws)}
    told = {case: replace(sensor, **{k: x for k, x in kw.items() if k in TOLD})
            for case, kw in CASES.items()}
    for name in names:
        for variant, cls, params in _variants(name):
            fits = {}
            for v in speeds:
                for case in CASES:
                    key = (told[case].ac_order, told[case].ac_corner_hz)
                    if key not in fits:
                        fits[key] = cls(**params).fit(model, sensor.dt, sensor=told[case])
                    est = fits[key]
                    scores = []
                    for i in range(draws):
                        d = data[(v, case, i)]
                        out = est.estimate(d.acc, d.static_force)
                        scores.append(dynamic_nrmse(d.force, out.force, d.dt,
                                                    window=d.in_window))
                    yield {"speed_kmh": v, "estimator": name, "variant": variant,
                           "case": case, "nrmse_dyn": float(np.median(scores))}


def walk_confound(speeds=(100.0, 200.0, 300.0), draws=3) -> list[dict]:
    """The slow force a head-channel offset walk of ``WALK`` passes for, per speed.

    Per draw of the walk (the sensor's own increments, the same seeds as
    :func:`rows`): ``δp``, the force whose head acceleration is the walk
    (the head channel's transfer function from the force inverted, from rest
    at the switch-on); its dynamic NRMSE in the scored window (``δp`` added
    to the truth); the RMS change it makes on the frame channel, against the
    sensor's per-sample noise. Medians over the draws.
    """
    from dataclasses import replace

    from scipy import signal

    from pantobench.estimators.scoring import dynamic_nrmse
    from pantobench.plant import Catenary, Pantograph
    from pantobench.plant.coupled import run
    from pantobench.plant.drive import measure, window_start_s
    from pantobench.plant.sensors import Accelerometer

    model = Pantograph.preset("seed")
    a, b, c, d = model.matrices()
    # the head channel (row 1) inverted: x' = (A - B C/D) x + (B/D) u, p = (u - C x) / D
    head, dh = c[1:2], d[1, 0]
    inverse = signal.StateSpace(a - b @ head / dh, b / dh, -head / dh, [[1.0 / dh]])
    frame = signal.StateSpace(a, b, c[0:1], d[0:1])
    clean = Accelerometer()
    walking = replace(clean, bias_walk=WALK)
    seeds = np.random.SeedSequence(NOISE_SEED).spawn(draws)
    out = []
    for v in speeds:
        rec = run(Catenary.preset("en50318-2002"), Pantograph.preset("en50318-2mass"), v)
        cells = []
        for seed in seeds:
            start = window_start_s(rec) - LEAD_S
            d0 = measure(rec, model, clean, seed, start=start)
            walk = measure(rec, model, walking, seed, start=start).acc - d0.acc
            t = np.arange(walk.shape[0]) * d0.dt
            _, dp, _ = signal.lsim(inverse, walk[:, 1], t)
            _, df, _ = signal.lsim(frame, dp, t)
            cells.append((dynamic_nrmse(d0.force, d0.force + dp, d0.dt, window=d0.in_window),
                          float(np.std(dp[d0.in_window])), float(np.sqrt(np.mean(df ** 2)))))
        nrmse, std, frame_rms = np.median(np.array(cells), axis=0)
        out.append({"speed_kmh": v, "nrmse_dp": float(nrmse), "std_dp_N": float(std),
                    "frame_rms": float(frame_rms), "noise_rms": float(clean.noise_rms)})
    return out


#: ``gplfm``'s prior family in :func:`walk_cost`, label -> parameters (the
#: default: the 200 N dummy, Matérn 5/2, offset corner :data:`CORNER`).
GPLFM_PRIORS = {f"dummy {f:g} N": {"dummy_force": f}
                for f in (100.0, 125.0, 150.0, 175.0, 250.0, 300.0)}
GPLFM_PRIORS["nu 3/2"] = {"nu": 1.5}
GPLFM_PRIORS.update({f"corner {f:g} Hz": {"bias_corner": f} for f in (0.3, 3.0)})
#: "Slow" in :func:`walk_cost`: the window's DFT bins below this (Hz; at 300 km/h
#: the 1.44 s window has one, 0.69 Hz).
SLOW_HZ = 1.0
#: Frequencies (Hz) of :func:`head_sine_gain`.
SINE_HZ = (0.01, 0.03, 0.1, 0.3, 1.0)


def _walk_pairs(speed, draws):
    """``(offset-free, walk)`` record pairs at ``speed``: the same noise, the walk on top."""
    from dataclasses import replace

    from pantobench.plant import Catenary, Pantograph
    from pantobench.plant.coupled import run
    from pantobench.plant.drive import measure, window_start_s
    from pantobench.plant.sensors import Accelerometer

    rec = run(Catenary.preset("en50318-2002"), Pantograph.preset("en50318-2mass"), speed)
    model = Pantograph.preset("seed")
    start = window_start_s(rec) - LEAD_S
    sensor = Accelerometer()
    walking = replace(sensor, **CASES["bias=0.1+walk"])
    seeds = np.random.SeedSequence(NOISE_SEED).spawn(draws)
    return [(measure(rec, model, sensor, s, start=start),
             measure(rec, model, walking, s, start=start)) for s in seeds]


def _below(x, dt, hz) -> float:
    """RMS of the window signal ``x`` (mean removed) below ``hz``: its DFT bins under it."""
    spec = np.fft.rfft(x - x.mean())
    spec[np.fft.rfftfreq(x.size, dt) >= hz] = 0.0
    return float(np.sqrt(np.mean(np.fft.irfft(spec, x.size) ** 2)))


def _walk_row(est, pairs) -> dict:
    from pantobench.estimators.scoring import dynamic_nrmse, lowpass

    cells, errors = [], []
    for clean, walk in pairs:
        e0 = est.estimate(clean.acc, clean.static_force).force
        e1 = est.estimate(walk.acc, walk.static_force).force
        # the scored signals (20 Hz low-pass, window): the effect's and the truth's slow part
        truth = lowpass(clean.force, clean.dt, 20.0)[clean.in_window]
        effect = lowpass(e1 - e0, clean.dt, 20.0)[clean.in_window]
        error = lowpass(e0, clean.dt, 20.0)[clean.in_window] - truth
        errors.append((error - error.mean()) / np.std(truth))
        scores = [dynamic_nrmse(clean.force, e, clean.dt, window=clean.in_window)
                  for e in (e0, e1, clean.force + e1 - e0)]
        cells.append((*scores,
                      _below(effect, clean.dt, SLOW_HZ) / np.std(truth),
                      _below(truth, clean.dt, SLOW_HZ) / np.std(truth)))
    cells, errors = np.array(cells), np.array(errors)
    base, walked = np.median(cells[:, 0]), np.median(cells[:, 1])
    # the bias-free error common to every draw (one truth, the noise differs) and the rest
    common = errors.mean(axis=0)
    return {"bias_free": float(base), "walk": float(walked), "ratio": float(walked / base),
            "common_rms": float(np.sqrt(np.mean(common ** 2))),
            "noise_rms": float(np.sqrt(np.mean((errors - common) ** 2))),
            "effect_rms": float(np.sqrt(np.mean(cells[:, 2] ** 2))),
            "effect_slow": float(np.sqrt(np.mean(cells[:, 3] ** 2))),
            "truth_slow": float(np.median(cells[:, 4]))}


def walk_cost(speed=300.0, draws=20, names=None) -> list[dict]:
    """The walk's own cost per estimator ("on"), and over ``gplfm``'s prior family.

    Per draw: the offset-free record and the same record with the
    ``bias=0.1+walk`` case's offset and walk; the estimator's scores on both
    and the NRMSE of the difference of its two estimates (the walk's effect,
    RMS over the draws); the bias-free error split into its part common to
    every draw (the mean error over the draws: the draws share one truth and
    differ in their noise) and the rest; the effect's part below
    :data:`SLOW_HZ` and the
    truth's (both over the truth's σ, as the NRMSE), the band where an
    estimator would have to refuse the walk. The walk rows' median over the
    bias-free median is the sensors study's gate (1.2x).
    """
    from pantobench import estimators
    from pantobench.plant import Pantograph
    from pantobench.plant.sensors import Accelerometer

    model = Pantograph.preset("seed")
    sensor = Accelerometer()
    pairs = _walk_pairs(speed, draws)
    out = []
    for name in names or estimators.names():
        for _, cls, params in (v for v in _variants(name) if v[0] == "on"):
            est = cls(**params).fit(model, sensor.dt, sensor=sensor)
            if name != "gplfm":
                out.append({"estimator": name, "prior": "default", **_walk_row(est, pairs)})
                continue
            # the family shares the default's likelihood fit (the dummy is not in the
            # likelihood); Matérn 3/2 is fitted for itself
            fitted = {"length_scale": est.length_scale_, "force_std": est.force_std_}
            family = {"default": est}
            for label, extra in GPLFM_PRIORS.items():
                kw = {**params, **({} if "nu" in extra else fitted), **extra}
                family[label] = cls(**kw).fit(model, sensor.dt, sensor=sensor)
            for label, alt in family.items():
                out.append({"estimator": name, "prior": label, **_walk_row(alt, pairs),
                            **head_sine_gain(alt)})
    return out


def state_split(speeds=(100.0, 150.0, 300.0), draws=10) -> list[dict]:
    """The smoothers' bias-free error with and without offset states, split as in :func:`walk_cost`.

    Per speed and smoother, ``bias_corner=None`` ("off") and :data:`CORNER`
    ("on") on the offset-free records of :func:`walk_cost`: the median score
    and its parts common to the draws (the truth's) and the rest (the
    noise's; the common part also holds the noise's mean over the draws,
    about the noise's part over √draws). The states take the head channel's
    slowest content whatever makes it, the noise's as well as the force's.
    """
    from pantobench import estimators
    from pantobench.plant import Pantograph
    from pantobench.plant.sensors import Accelerometer

    model, sensor = Pantograph.preset("seed"), Accelerometer()
    out = []
    for v in speeds:
        pairs = _walk_pairs(v, draws)
        for name in ("akf-rts", "gplfm"):
            for label, corner in (("off", None), ("on", CORNER)):
                est = estimators.get(name)(bias_corner=corner).fit(model, sensor.dt,
                                                                   sensor=sensor)
                r = _walk_row(est, pairs)
                out.append({"speed_kmh": v, "estimator": name, "states": label,
                            **{k: r[k] for k in ("bias_free", "common_rms", "noise_rms")}})
    return out


def head_sine_gain(est, amplitude=0.01) -> dict:
    """``est``'s force estimate for a sinusoid on the head channel alone, per :data:`SINE_HZ`.

    The frame channel is zero, no force, no noise; the gain is the estimate's
    amplitude at the sinusoid's frequency, over a whole number of periods in
    the middle half of the record (at least 10 s), against that of the force
    whose head acceleration is the sinusoid (the head channel's transfer
    function inverted). One: the head motion is taken as force; zero: as an
    offset.
    """
    a, b, c, d = est.model_.matrices()
    dt, f0 = est.dt_, est.model_.static_force
    out = {}
    for f in SINE_HZ:
        w = 2.0 * np.pi * f
        head = c[1] @ np.linalg.solve(1j * w * np.eye(a.shape[0]) - a, b[:, 0]) + d[1, 0]
        span = int(round(np.ceil(10.0 * f) / f / dt))  # whole periods, >= 10 s
        t = np.arange(2 * span) * dt
        acc = np.zeros((t.size, 2))
        acc[:, 1] = amplitude * np.sin(w * t)
        p = est.estimate(acc, f0).force - f0
        mid = slice(span // 2, span // 2 + span)
        z = 2.0 * np.mean(p[mid] * np.exp(-1j * w * t[mid]))
        out[f"gain {f:g} Hz"] = float(abs(z * head / (-1j * amplitude)))
    return out


def table(df):
    """Wide table: NRMSE per case, case / bias-free ratios, each variant's cost over "off"."""
    import pandas as pd

    wide = df.pivot_table(index=["estimator", "variant", "speed_kmh"], columns="case",
                          values="nrmse_dyn")[list(CASES)]
    ratio = wide.div(wide["none"], axis=0).drop(columns="none").add_prefix("x ")
    out = pd.concat([wide, ratio], axis=1)
    base = wide["none"].unstack("variant")
    if "off" in base:  # the cost of each offset handling on the bias-free case
        cost = base.drop(columns="off").div(base["off"], axis=0).stack().rename("/off (none)")
        cost = cost.reorder_levels(["estimator", "variant", "speed_kmh"])
        out = pd.concat([out, cost], axis=1).loc[out.index]
    return out


def run():
    """``make bench`` rows: 300 km/h, one draw; the worst case ratio per estimator and variant."""
    import pandas as pd

    df = pd.DataFrame(list(rows(speeds=(300.0,), draws=1)))
    tab = table(df)
    out = []
    for (name, variant, _), row in tab.iterrows():
        worst = max(row[c] for c in row.index if c.startswith("x "))
        out.append({"benchmark": f"bias {name} {variant}", "metric": "worst case/bias-free",
                    "value": float(worst), "unit": "x",
                    "note": f"bias-free NRMSE {row['none']:.3f}; 300 km/h, 1 draw"})
    for r in walk_cost(draws=10, names=("gplfm",)):
        gains = ", ".join(f"{k[5:]} {v:.2f}" for k, v in r.items() if k.startswith("gain "))
        out.append({"benchmark": f"bias walk cost gplfm {r['prior']}",
                    "metric": "NRMSE of the walk's effect alone", "value": r["effect_rms"],
                    "unit": "", "note": (f"bias-free {r['bias_free']:.4f}, walk {r['walk']:.4f} "
                                         f"({r['ratio']:.2f}x); head-sine gain {gains}; "
                                         "300 km/h, 10 draws")})
    for r in walk_confound(speeds=(100.0, 300.0), draws=3):
        out.append({"benchmark": f"bias walk confound {r['speed_kmh']:g} km/h",
                    "metric": "NRMSE of the force a head walk passes for", "value": r["nrmse_dp"],
                    "unit": "", "note": (f"{r['std_dp_N']:.2f} N std in the window; frame channel "
                                         f"moved {r['frame_rms']:.4f} m/s2 RMS against "
                                         f"{r['noise_rms']:g} noise; 3 draws")})
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--speeds", default="100,200,300", help="km/h, comma-separated")
    parser.add_argument("--draws", type=int, default=3, help="noise draws per cell")
    parser.add_argument("--estimators", default="all", help="names, comma-separated, or all")
    parser.add_argument("--csv", help="also write the rows to this CSV file")
    parser.add_argument("--walk-draws", type=int, default=20,
                        help="draws of walk_cost at 300 km/h (0: skip it)")
    args = parser.parse_args(argv)
    import pandas as pd

    df = pd.DataFrame(list(rows(speeds(args.speeds), args.draws,
                                estimator_names(args.estimators))))
    with pd.option_context("display.width", 250, "display.max_columns", 50):
        print(table(df).round(3).to_string())
        print()
        print("the slow force a head walk of", WALK, "m/s2/sqrt(s) passes for (medians):")
        print(pd.DataFrame(walk_confound(speeds(args.speeds), args.draws)).round(4)
              .to_string(index=False))
        if args.walk_draws:
            print()
            print(f"the walk's own cost at 300 km/h ({args.walk_draws} draws; 'on' variants; "
                  "effect = the walk record's estimate minus the offset-free one's):")
            print(pd.DataFrame(walk_cost(draws=args.walk_draws,
                                         names=estimator_names(args.estimators)))
                  .round(4).to_string(index=False))
            print()
            print("the smoothers' bias-free error without and with offset states, split "
                  f"(median, common to the {args.walk_draws} draws, the noise's):")
            print(pd.DataFrame(state_split(draws=args.walk_draws)).round(4)
                  .to_string(index=False))
    return finish(df, args.csv)


if __name__ == "__main__":
    entry(main)
