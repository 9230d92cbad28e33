"""The convergence table: how fast every estimator settles after switch-on, and its offset.

The scenario of the studies: a coupled modal run of a catenary with the EN
50318 reference pantograph (``en50318-2mass``) drives the nominal ``seed``
pantograph (replay, so the estimators' model is exact); the default
:class:`plant.sensors.Accelerometer` measures it, the estimators are told
its data sheet and the F0 prior is the nominal static uplift. The logger is
switched on :data:`LEAD_S` seconds before the report window, or, where the
run-in is shorter (320 km/h), at :data:`LEAD_FRACTION` of the run-in, the
rule of ``studies.config``. Cases: the EN 50318:2002 catenary at 100-300 km/h
and the benchmark-2015 catenary at its test speed, 320 km/h.

Per estimator and case, the median over :data:`DRAWS` noise draws (common
random numbers) of

* ``convergence_s``: :func:`estimators.scoring.convergence_time` with the
  prior (the error about the prior's own offset against its dynamic level);
* ``beyond_prior_N``: the mean error beyond the prior's offset, ``μ_E - F0``
  over the window (low-passed at 20 Hz): the estimate's mean error minus the
  mean error of the trivial ``P̂ = F0``;
* ``prior_offset_N``: that trivial mean error, ``F0 - μ_T``;
* ``nrmse_dyn``: the dynamic NRMSE.

Beside the defaults, :data:`VARIANTS` (``luenberger-pso`` with every pole
left of ``-4 / settle_s``) show what meeting the settling target by pole
placement alone costs, and ``akf``/``uio``/``jis`` with their offset
estimate forced on (``bias_corner=0.03``, as on a sensor that states a
zero-g offset; the default sensor states none) what that estimate costs the
mean and the settling on an offset-free record.

Targets (issue 17): ``convergence_s <= 1`` for every model-based estimator
(all but ``inertial``) on EN 50318 at 100-300 km/h, and
``|beyond_prior_N| <= 1.5`` at the catenaries' preset speeds (EN 50318 at
250 and 300 km/h, benchmark-2015 at 320 km/h).

Usage::

    python benchmarks/bench_settle.py [--draws 3] [--estimators a,b] [--csv FILE]

``make bench`` runs :func:`run` with one draw.
"""

from __future__ import annotations

import argparse

import numpy as np
from _cli import entry, estimator_names, finish

LEAD_S = 2.0  # the studies' default lead (studies.config.DEFAULT_START_LEAD_S)
LEAD_FRACTION = 0.9  # studies.config.LEAD_FRACTION: where 2 s does not fit the run-in
NOISE_SEED = 20261217
DRAWS = 3
CASES = (("en50318-2002", 100.0), ("en50318-2002", 150.0), ("en50318-2002", 200.0),
         ("en50318-2002", 250.0), ("en50318-2002", 300.0), ("benchmark-2015", 320.0))
#: The catenaries' preset speeds, where the mean-error target applies.
PRESET_SPEEDS = {"en50318-2002": (250.0, 300.0), "benchmark-2015": (320.0,)}
MAX_CONVERGENCE_S = 1.0
MAX_BEYOND_PRIOR_N = 1.5
NOT_MODEL_BASED = ("inertial",)
#: Labelled variants scored beside the defaults (not held to the targets): the
#: settling constraint of ``luenberger-pso`` and what it costs.
VARIANTS = {"luenberger-pso settle_s=1": ("luenberger-pso", {"settle_s": 1.0}),
            # the offset estimate on the samples (on when the data sheet states a
            # zero-g offset; the default sensor states none): what it costs the
            # mean and the settling on an offset-free record
            "uio bias_corner=0.03": ("uio", {"bias_corner": 0.03}),
            "jis bias_corner=0.03": ("jis", {"bias_corner": 0.03}),
            "akf bias_corner=0.03": ("akf", {"bias_corner": 0.03})}


def records(draws=DRAWS):
    """``{(catenary, speed): [EstimationData per draw]}`` and the lead of each case (s)."""
    from pantobench.plant import Catenary, Pantograph
    from pantobench.plant.drive import measure, window_start_s
    from pantobench.plant.sensors import Accelerometer
    from pantobench.studies.runcache import cached_run

    source, model, sensor = (Pantograph.preset("en50318-2mass"), Pantograph.preset("seed"),
                             Accelerometer())
    seeds = np.random.SeedSequence(NOISE_SEED).spawn(draws)
    data, leads = {}, {}
    for cat, v in CASES:
        rec, _ = cached_run(Catenary.preset(cat), source, v)
        start = window_start_s(rec)
        leads[(cat, v)] = min(LEAD_S, LEAD_FRACTION * start)
        data[(cat, v)] = [measure(rec, model, sensor, s, start=start - leads[(cat, v)])
                          for s in seeds]
    return data, leads


def score(truth, force, dt, window, prior) -> dict:
    """The four figures of one estimate (see the module docstring)."""
    from pantobench.estimators.scoring import convergence_time, dynamic_nrmse, lowpass

    lp_t, lp_e = lowpass(truth, dt)[window], lowpass(force, dt)[window]
    return {"convergence_s": convergence_time(truth, force, dt, window, prior=prior),
            "beyond_prior_N": float(lp_e.mean() - prior),
            "prior_offset_N": float(prior - lp_t.mean()),
            "nrmse_dyn": dynamic_nrmse(truth, force, dt, window=window)}


def rows(draws=DRAWS, names=None, variants=True):
    """One row per (label, catenary, speed): medians over the draws.

    The defaults of ``names`` (all registered estimators), then the
    :data:`VARIANTS` of those names if ``variants``.
    """
    from pantobench import estimators
    from pantobench.plant import Pantograph
    from pantobench.plant.sensors import Accelerometer
    from pantobench.studies.runcache import cached_fit

    model, sensor = Pantograph.preset("seed"), Accelerometer()
    data, leads = records(draws)
    names = list(names or estimators.names())
    labels = [(n, n, {}) for n in names]
    labels += [(label, n, p) for label, (n, p) in VARIANTS.items() if variants and n in names]
    for label, name, params in labels:
        est, _ = cached_fit(estimators.get(name), params, model, sensor.dt, sensor)
        for (cat, v), draws_ in data.items():
            cells = [score(d.force, est.estimate(d.acc, d.static_force).force, d.dt,
                           d.in_window, d.static_force) for d in draws_]
            yield {"estimator": label, "catenary": cat, "speed_kmh": v,
                   "lead_s": leads[(cat, v)],
                   **{k: float(np.median([c[k] for c in cells])) for k in cells[0]}}


def misses(df) -> list[str]:
    """The targets each model-based estimator misses, one line each (empty: all met)."""
    out = []
    model_based = df[~df.estimator.isin(NOT_MODEL_BASED + tuple(VARIANTS))]
    en = model_based[model_based.catenary == "en50318-2002"]
    for r in en[en.convergence_s > MAX_CONVERGENCE_S].itertuples():
        out.append(f"{r.estimator}: converges in {r.convergence_s:.2f} s at {r.speed_kmh:g} "
                   f"km/h (target <= {MAX_CONVERGENCE_S:g} s)")
    for cat, speeds in PRESET_SPEEDS.items():
        sel = model_based[(model_based.catenary == cat) & model_based.speed_kmh.isin(speeds)]
        for r in sel[sel.beyond_prior_N.abs() > MAX_BEYOND_PRIOR_N].itertuples():
            out.append(f"{r.estimator}: {r.beyond_prior_N:+.2f} N beyond the prior's offset on "
                       f"{cat} at {r.speed_kmh:g} km/h (target |.| <= {MAX_BEYOND_PRIOR_N:g} N)")
    return out


def table(df):
    """Wide table: convergence time, mean error beyond the prior and NRMSE per case."""
    values = ["convergence_s", "beyond_prior_N", "nrmse_dyn"]
    wide = df.pivot_table(index="estimator", columns=["catenary", "speed_kmh"],
                          values=values, sort=False)
    return wide.reindex(columns=values, level=0)


def run():
    """``make bench`` rows: one draw; the whole table, then per estimator its worst cases."""
    import pandas as pd

    df = pd.DataFrame(list(rows(draws=1)))
    out = [{"benchmark": f"settle {r.estimator} {r.catenary} {r.speed_kmh:g} km/h",
            "metric": metric, "value": float(getattr(r, col)), "unit": unit,
            "note": f"lead {r.lead_s:g} s, 1 draw"}
           for r in df.itertuples()
           for metric, col, unit in (("convergence", "convergence_s", "s"),
                                     ("mean beyond prior", "beyond_prior_N", "N"),
                                     ("dynamic NRMSE", "nrmse_dyn", "1"))]
    for name, sel in df.groupby("estimator", sort=False):
        en = sel[sel.catenary == "en50318-2002"]
        worst = en.loc[en.convergence_s.idxmax()]
        out.append({"benchmark": f"settle {name}", "metric": "worst convergence",
                    "value": float(worst.convergence_s), "unit": "s",
                    "note": f"EN 50318 100-300 km/h, worst at {worst.speed_kmh:g} km/h; "
                            "2 s lead, 1 draw"})
        preset = sel[[v in PRESET_SPEEDS[c] for c, v in zip(sel.catenary, sel.speed_kmh,
                                                             strict=True)]]
        far = preset.loc[preset.beyond_prior_N.abs().idxmax()]
        out.append({"benchmark": f"settle {name}", "metric": "worst mean beyond prior",
                    "value": float(far.beyond_prior_N), "unit": "N",
                    "note": f"preset speeds, worst on {far.catenary} at {far.speed_kmh:g} km/h"})
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--draws", type=int, default=DRAWS, help="noise draws per cell")
    parser.add_argument("--estimators", default="all", help="names, comma-separated, or all")
    parser.add_argument("--csv", help="also write the rows to this CSV file")
    args = parser.parse_args(argv)
    import pandas as pd


    df = pd.DataFrame(list(rows(args.draws, estimator_names(args.estimators))))
    with pd.option_context("display.width", 250, "display.max_columns", 50):
        print(table(df).round(2).to_string())
    lines = misses(df)
    print("\ntargets: " + ("all met" if not lines else f"{len(lines)} missed"))
    for line in lines:
        print("  " + line)
    return finish(df, args.csv)


if __name__ == "__main__":
    entry(main)
