"""Which sensor is enough, answered apart for MEMS (offsets) and IEPE (AC-coupled) sensors.

The two families fail differently. A MEMS accelerometer is DC-coupled: it
passes its zero-g offset (and gravity left in a channel), whose bound its
data sheet states (``zero_g_offset``) and whose value no estimator is told;
its cases are the DC-coupled ones whose real sensor carries an offset or an
offset walk, or whose data sheet states a zero-g offset (an offset that
happens to be 0 is inside the bound too). An IEPE
(piezoelectric) accelerometer is AC-coupled: its high-pass, on the data
sheet, blocks the offset but not its walk and takes the slow part of the
acceleration; its cases are those with ``ac_order > 0``. The other cases (a
DC-coupled sensor without an offset) describe neither family and are left
to the table of all cases (:func:`pantobench.reporting.study.findings.sensor_requirements`).

Statistic and claims: per estimator label, sensor case and speed, the
median dynamic NRMSE over the random draws with its distribution-free 95 %
order-statistic interval (:func:`pantobench.studies.verdict.order_statistic_ci`;
a p95 would need 72 draws for an upper end). Only rows whose estimators were
told the real data sheet count (``sensor_told`` and a declared sensor equal
to the real one). A label is *enough* for a family and target when the
upper end of the interval is at or below the target at every speed in every
case of the family; it *misses* when the lower end is above the target at
some speed in some case; otherwise the draws do not decide. Each interval
is a per-cell 95 % interval, so "enough at every speed in every case" holds
jointly at a lower level (at least ``1 - 0.025 k`` over ``k`` cells, by the
union bound on the one-sided upper ends); the page says so. Each sentence
names the worst (case, speed) of the label it cites, with the interval it
rests on.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pantobench.reporting.study.findings import TARGETS, case_sensors
from pantobench.reporting.study.tables import HEADLINE, random_draws, select
from pantobench.studies.verdict import order_statistic_ci

#: Family names, in the order the report prints them.
FAMILIES = ("MEMS", "IEPE")
#: What each family's sentences say it is.
DESCRIPTION = {
    "MEMS": "MEMS (DC-coupled, an unknown offset or offset walk, not told)",
    "IEPE": "IEPE (AC-coupled, the coupling on the data sheet)",
}


def family(real: dict) -> str | None:
    """The sensor family a real sensor belongs to, or None for neither.

    Parameters
    ----------
    real : dict
        Real sensor fields (``ac_order``, ``bias``, ``bias_walk``,
        ``zero_g_offset``; missing ones count as 0).

    Returns
    -------
    str or None
        ``"IEPE"`` when AC-coupled, ``"MEMS"`` when DC-coupled with a nonzero
        offset or walk or a stated zero-g offset, else None.
    """
    if int(real.get("ac_order") or 0) > 0:
        return "IEPE"
    bias = np.atleast_1d(np.asarray(real.get("bias") or 0.0, dtype=float))
    walk = np.atleast_1d(np.asarray(real.get("bias_walk") or 0.0, dtype=float))
    stated = float(real.get("zero_g_offset") or 0.0) > 0
    return "MEMS" if np.any(bias != 0) or np.any(walk != 0) or stated else None


def family_table(scores: pd.DataFrame, meta: dict) -> pd.DataFrame:
    """Median dynamic NRMSE with its 95 % interval per family, case, speed and label.

    Parameters
    ----------
    scores : DataFrame
        ``store.scores()`` of a sensors study.
    meta : dict
        ``store.meta()`` (resolved cases; see :func:`findings.case_sensors`).

    Returns
    -------
    DataFrame
        Columns ``family, sensor_case, speed_kmh, label, online, n, median,
        low, high`` at the study's highest uncertainty level, told rows with a
        true data sheet only.
    """
    columns = ["family", "sensor_case", "speed_kmh", "label", "online", "n", "median",
               "low", "high"]
    rows = select(scores, uncertainty_pct=float(scores["uncertainty_pct"].max()))
    rows = rows[rows["sensor_told"].astype(bool)]
    sensors = case_sensors(meta, rows["sensor_case"].unique())
    out = []
    for (case, speed, label), group in rows.groupby(["sensor_case", "speed_kmh", "label"],
                                                    sort=True):
        fam = family(sensors[case]["real"])
        if fam is None or not sensors[case]["true_declared"]:
            continue
        x = random_draws(group)[HEADLINE].to_numpy(dtype=float)
        x = x[np.isfinite(x)]
        low, high = order_statistic_ci(x, q=0.5)
        out.append({"family": fam, "sensor_case": case, "speed_kmh": float(speed),
                    "label": label, "online": bool(group["online"].iloc[0]), "n": int(x.size),
                    "median": float(np.median(x)) if x.size else float("nan"),
                    "low": low, "high": high})
    return pd.DataFrame(out, columns=columns)


def _cite(row) -> str:
    return (f"{row['label']} ({row['sensor_case']}, {row['speed_kmh']:g} km/h: "
            f"{row['median']:.3f} [{row['low']:.3f}, {row['high']:.3f}])")


def _verdicts(sub: pd.DataFrame, target: float) -> pd.DataFrame:
    """Per label: its worst row (largest upper end, NaN worst) and enough / misses."""
    out = []
    for label, grp in sub.groupby("label", sort=True):
        high = grp["high"].fillna(np.inf)
        worst = grp.loc[high.idxmax()]
        above = grp[grp["low"] > target]
        out.append({"label": label, "enough": bool((high <= target).all()),
                    "misses": len(above) > 0,
                    "worst": above.loc[above["low"].idxmax()] if len(above) else worst,
                    "key": (float(high.max()), label)})
    return pd.DataFrame(out).sort_values("key", kind="stable")


def _role_sentence(sub: pd.DataFrame, online: bool, target: float) -> str:
    kind = "online" if online else "offline"
    sub = sub[sub["online"] == online]
    if sub.empty:
        return f"no {kind} estimator ran"
    v = _verdicts(sub, target)
    enough = v[v["enough"]]
    if len(enough):
        return f"{kind}, enough with " + ", ".join(_cite(r["worst"]) for _, r in enough.iterrows())
    best = v.iloc[0]
    if v["misses"].all():
        return (f"{kind}, every estimator misses it somewhere, its interval above the target "
                f"(the lowest worst case: {_cite(best['worst'])})")
    undecided = v[~v["misses"]]
    return (f"{kind}, none shown to meet it; the draws do not decide for "
            + ", ".join(_cite(r["worst"]) for _, r in undecided.iterrows()))


def sentences(scores: pd.DataFrame, meta: dict, targets=TARGETS) -> list[str]:
    """One sentence per family and target: which estimators a sensor of that family is enough for.

    Parameters
    ----------
    scores : DataFrame
        ``store.scores()`` of a sensors study.
    meta : dict
        ``store.meta()``.
    targets : sequence of float
        Median dynamic-NRMSE targets.

    Returns
    -------
    list of str
        Empty when the study has no case of either family.
    """
    table = family_table(scores, meta)
    out = []
    for fam in FAMILIES:
        sub = table[table["family"] == fam]
        if sub.empty:
            continue
        cases = "; ".join(f"'{c}'" for c in sorted(sub["sensor_case"].unique()))
        k = len(sub[["sensor_case", "speed_kmh"]].drop_duplicates())
        joint = (f"jointly at least {1 - 0.025 * k:.0%} by the union bound over its {k} cells"
                 if 0.025 * k < 1 else f"no joint level over its {k} cells")
        for t in targets:
            out.append(f"{DESCRIPTION[fam]}, cases {cases}; for a median dynamic NRMSE of "
                       f"{t:g} or less at every speed in every case (each cell's equal-tailed "
                       f"95 % interval, {joint}; the same holds for a miss): "
                       f"{_role_sentence(sub, True, t)}; {_role_sentence(sub, False, t)}.")
    return out
