"""The numbers of a study report: headline slice, summary over draws, ranking.

Everything here is a pure function of ``store.scores()`` (the tidy frame of
the studies store, one row per speed, uncertainty level, draw, sensor case
and estimator label) and returns DataFrames; :mod:`pantobench.reporting.study.page`
turns them into HTML tables and :func:`pantobench.reporting.study.export` writes
``summary.csv``.

Statistics over draws
---------------------
Medians and 95th percentiles run over the *random* draws (``draw >= 0``);
the deterministic all-+u corner (``draw == -1``) is kept apart, as
``nrmse_dyn_corner``, because one extreme point would otherwise move a
percentile of a few dozen draws. A group with only the corner uses it.

``<metric>_p95`` is the 95 % worst case of the metric, which depends on what
"worse" means for it (:data:`WORSE`): the 95th percentile for errors that
grow (NRMSE, RMSE, convergence time), the 95th percentile of the magnitude
for signed errors (mean error, σ error, extremes' errors), and the 5th
percentile for scores that shrink (correlation, 95 % coverage).
Percentiles use numpy's default linear interpolation.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

#: Headline metric: dynamic NRMSE over the report window after the 20 Hz low-pass.
HEADLINE = "nrmse_dyn"

#: Error metrics of an estimate and which way they get worse:
#: ``up`` (larger is worse), ``abs`` (signed; larger magnitude is worse), ``down``.
WORSE = {
    "nrmse_dyn": "up", "nrmse": "up", "rmse_N": "up", "rmse_dyn_N": "up",
    "mean_err_N": "abs", "std_err_pct": "abs",
    "stat_max_err_N": "abs", "stat_min_err_N": "abs", "max_err_N": "abs", "min_err_N": "abs",
    "corr": "down",
    "band_0.5_2_nrmse": "up", "band_2_5_nrmse": "up", "band_5_10_nrmse": "up",
    "band_10_20_nrmse": "up",
    "convergence_s": "up", "coverage95": "down",
}

#: Statistics of one signal in ``summary.csv`` and the score columns they come from.
SIGNAL_STATS = ("mean_N", "std_N", "stat_min_N", "stat_max_N", "max_N", "min_N", "kurtosis")
_TRUTH_COLS = {s: "truth_" + s for s in SIGNAL_STATS}
_EST_COLS = {s: "est_" + s for s in SIGNAL_STATS}

#: Columns that identify one score row apart from the draw.
CASE_KEYS = ["speed_kmh", "uncertainty_pct", "sensor_case", "sensor_told"]
#: Sort order that makes every output independent of the order tasks finished in.
ROW_ORDER = ["speed_kmh", "uncertainty_pct", "draw", "sensor_case", "sensor_told", "label"]
#: Key columns of ``summary.csv``.
SUMMARY_KEYS = ["speed_kmh", "uncertainty_pct", "sensor_case", "sensor_told", "signal"]


def sorted_scores(scores: pd.DataFrame) -> pd.DataFrame:
    """Return ``scores`` in a fixed row order (speed, level, draw, case, told, label).

    Parameters
    ----------
    scores : DataFrame
        ``store.scores()`` (key columns missing from it are skipped).

    Returns
    -------
    DataFrame
        Sorted (stable), with a fresh index.
    """
    keys = [k for k in ROW_ORDER if k in scores.columns]
    return scores.sort_values(keys, kind="stable").reset_index(drop=True)


def worst95(values, worse: str) -> float:
    """The 95 % worst case of ``values`` (NaNs ignored; NaN if none is left).

    Parameters
    ----------
    values : array_like
        One metric over draws.
    worse : {"up", "abs", "down"}
        Which way the metric gets worse (see :data:`WORSE`).

    Returns
    -------
    float
    """
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return float("nan")
    if worse == "abs":
        return float(np.percentile(np.abs(x), 95))
    return float(np.percentile(x, 5 if worse == "down" else 95))


def _median(values) -> float:
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    return float(np.median(x)) if x.size else float("nan")


def random_draws(group: pd.DataFrame) -> pd.DataFrame:
    """The random draws of one group (``draw >= 0``), or the group if it has none.

    Parameters
    ----------
    group : DataFrame
        Score rows with a ``draw`` column.

    Returns
    -------
    DataFrame
    """
    rnd = group[group["draw"] >= 0]
    return rnd if len(rnd) else group


def _corner(group: pd.DataFrame) -> float:
    corner = group.loc[group["draw"] == -1, HEADLINE]
    return float(corner.iloc[0]) if len(corner) else float("nan")


def _estimator_row(group: pd.DataFrame) -> dict:
    rnd = random_draws(group)
    row = {"estimator": group["estimator"].iloc[0], "online": bool(group["online"].iloc[0]),
           "n_draws": len(rnd)}
    row.update({s: _median(rnd[c]) for s, c in _EST_COLS.items()})
    for metric, worse in WORSE.items():
        row[metric + "_median"] = _median(rnd[metric])
        row[metric + "_p95"] = worst95(rnd[metric], worse)
    row[HEADLINE + "_corner"] = _corner(group)
    return row


def _truth_row(group: pd.DataFrame) -> dict:
    # the truth is repeated on every label of a draw: one value per draw
    per_draw = random_draws(group).drop_duplicates("draw")
    row = {"estimator": "", "online": pd.NA, "n_draws": len(per_draw)}
    row.update({s: _median(per_draw[c]) for s, c in _TRUTH_COLS.items()})
    return row


def summary(scores: pd.DataFrame) -> pd.DataFrame:
    """Medians and 95 % worst cases over draws, one row per case and signal.

    Parameters
    ----------
    scores : DataFrame
        ``store.scores()``.

    Returns
    -------
    DataFrame
        One row per (speed_kmh, uncertainty_pct, sensor_case, sensor_told,
        signal), ``signal`` being ``truth`` or an estimator label. Columns:
        the keys, ``estimator``, ``online``, ``n_draws``, the signal's
        statistics :data:`SIGNAL_STATS` (medians over draws) and, for
        estimators, ``<metric>_median`` and ``<metric>_p95`` for every
        metric of :data:`WORSE` and ``nrmse_dyn_corner``. The truth rows
        carry no ``sensor_told`` (the truth does not depend on it).
    """
    scores = sorted_scores(scores)
    rows = []
    truth_keys = [k for k in CASE_KEYS if k != "sensor_told"]
    for key, group in scores.groupby(truth_keys, sort=True):
        keys = dict(zip(truth_keys, key, strict=True))
        rows.append({**keys, "sensor_told": pd.NA, "signal": "truth", **_truth_row(group)})
        for (told, label), sub in group.groupby(["sensor_told", "label"], sort=True):
            rows.append({**keys, "sensor_told": bool(told), "signal": label,
                         **_estimator_row(sub)})
    columns = (SUMMARY_KEYS + ["estimator", "online", "n_draws"] + list(SIGNAL_STATS)
               + [m + s for m in WORSE for s in ("_median", "_p95")] + [HEADLINE + "_corner"])
    return pd.DataFrame(rows).reindex(columns=columns)


def select(scores: pd.DataFrame, uncertainty_pct=None, sensor_case=None,
           sensor_told=None) -> pd.DataFrame:
    """Rows of ``scores`` matching every argument that is not None.

    Parameters
    ----------
    scores : DataFrame
        ``store.scores()``.
    uncertainty_pct : float, optional
    sensor_case : str, optional
    sensor_told : bool, optional
        Values the rows must have; None matches any.

    Returns
    -------
    DataFrame
    """
    mask = np.ones(len(scores), dtype=bool)
    for col, value in (("uncertainty_pct", uncertainty_pct), ("sensor_case", sensor_case),
                       ("sensor_told", sensor_told)):
        if value is not None:
            mask &= (scores[col] == value).to_numpy()
    return scores[mask]


def per_label(rows: pd.DataFrame, metric: str = HEADLINE) -> pd.DataFrame:
    """Median and 95 % worst case of ``metric`` per (speed, label) over random draws.

    Parameters
    ----------
    rows : DataFrame
        Score rows of one slice (see :func:`headline_case`).
    metric : str
        A metric of :data:`WORSE`; default the dynamic NRMSE.

    Returns
    -------
    DataFrame
        Columns ``speed_kmh, label, online, median, p95``, sorted by speed
        then p95 (best first), ties by label.
    """
    out = []
    for (speed, label), group in rows.groupby(["speed_kmh", "label"], sort=True):
        rnd = random_draws(group)
        out.append({"speed_kmh": speed, "label": label, "online": bool(group["online"].iloc[0]),
                    "median": _median(rnd[metric]), "p95": worst95(rnd[metric], WORSE[metric])})
    frame = pd.DataFrame(out, columns=["speed_kmh", "label", "online", "median", "p95"])
    return frame.sort_values(["speed_kmh", "p95", "label"], kind="stable",
                             na_position="last").reset_index(drop=True)


#: Metrics of the ranking table, in order.
RANKING_METRICS = ("nrmse_dyn", "mean_err_N", "convergence_s", "coverage95")


def ranking(rows: pd.DataFrame) -> pd.DataFrame:
    """Ranking table: one row per (speed, label), median and p95 of the ranking metrics.

    Parameters
    ----------
    rows : DataFrame
        Score rows of one slice (see :func:`headline_case`).

    Returns
    -------
    DataFrame
        Index (speed km/h, estimator), columns ``online`` and ``(metric,
        median|p95)`` for :data:`RANKING_METRICS`; ``coverage95`` is left
        out when no estimator reports a variance. Sorted by speed, then p95
        of the dynamic NRMSE.
    """
    metrics = [m for m in RANKING_METRICS if m in rows and rows[m].notna().any()]
    order = per_label(rows)
    records = []
    for speed, label in zip(order["speed_kmh"], order["label"], strict=True):
        rnd = random_draws(rows[(rows["speed_kmh"] == speed) & (rows["label"] == label)])
        rec = {("", "online"): "online" if rnd["online"].iloc[0] else "offline"}
        for m in metrics:
            rec[(m, "median")] = _median(rnd[m])
            rec[(m, "p95")] = worst95(rnd[m], WORSE[m])
        records.append(rec)
    index = pd.MultiIndex.from_arrays([order["speed_kmh"], order["label"]],
                                      names=["speed km/h", "estimator"])
    frame = pd.DataFrame(records, index=index)
    frame.columns = pd.MultiIndex.from_tuples(frame.columns)
    return frame


def headline_pivot(rows: pd.DataFrame) -> pd.DataFrame:
    """p95 of the dynamic NRMSE, estimators (rows) by speed (columns).

    Parameters
    ----------
    rows : DataFrame
        Score rows of one slice (see :func:`headline_case`).

    Returns
    -------
    DataFrame
    """
    table = per_label(rows).pivot(index="label", columns="speed_kmh", values="p95")
    table.index.name, table.columns.name = "estimator", "speed km/h"
    return table


def signal_statistics(summ: pd.DataFrame, speed: float, case: dict) -> pd.DataFrame:
    """Method-style statistics (medians over draws) of the truth and every estimate at one speed.

    Parameters
    ----------
    summ : DataFrame
        :func:`summary` output.
    speed : float
        Speed (km/h).
    case : dict
        :func:`headline_case` output.

    Returns
    -------
    DataFrame
        Index signal (``truth`` first), columns :data:`SIGNAL_STATS`.
    """
    at = summ[(summ["speed_kmh"] == speed) & (summ["uncertainty_pct"] == case["uncertainty_pct"])
              & (summ["sensor_case"] == case["sensor_case"])]
    truth = at[at["signal"] == "truth"]
    est = at[at["signal"] != "truth"]
    if case["sensor_told"] is not None:
        est = est[est["sensor_told"] == case["sensor_told"]]
    table = pd.concat([truth, est]).set_index("signal")[list(SIGNAL_STATS)]
    table.index.name = "signal"
    return table


def failure_groups(failures: pd.DataFrame) -> pd.DataFrame:
    """Failed rows grouped by estimator and message: how many, where, one task to look at.

    Parameters
    ----------
    failures : DataFrame
        ``store.failures()``.

    Returns
    -------
    DataFrame
        Columns ``estimator, message, rows, speeds km/h, uncertainty %,
        sensor cases, first task``, most frequent first.
    """
    def values(col):
        return lambda x: ", ".join(f"{v:g}" if isinstance(v, float) else str(v)
                                   for v in sorted(x.unique()))

    out = (failures.sort_values(["task_key", "label"], kind="stable")
           .groupby(["label", "message"], sort=True)
           .agg(rows=("task_key", "size"), speeds=("speed_kmh", values("speed_kmh")),
                levels=("uncertainty_pct", values("uncertainty_pct")),
                cases=("sensor_case", values("sensor_case")), first=("task_key", "first"))
           .reset_index())
    out.columns = ["estimator", "message", "rows", "speeds km/h", "uncertainty %",
                   "sensor cases", "first task"]
    return out.sort_values(["rows", "estimator"], ascending=[False, True],
                           kind="stable").reset_index(drop=True)


#: EN 50317 statistics of the uncertainty table, in order.
_NAMED_STATS = ("mean", "std", "stat_max", "stat_min", "max", "min")


def named_statistics(entries: list[dict]) -> pd.DataFrame:
    """EN 50317 statistics of the truth and every estimate of named draws, per level.

    Parameters
    ----------
    entries : list of dict
        ``store.examples()`` entries of one speed, sensor case and name.

    Returns
    -------
    DataFrame
        Index (uncertainty %, draw, signal; ``truth`` first per level),
        columns mean, σ, statistical max/min, max, min (N) over the report
        window after the 20 Hz low-pass.
    """
    from pantobench.estimators.scoring import statistics

    records, index = [], []
    for e in sorted(entries, key=lambda e: (float(e["uncertainty_pct"]), e["label"])):
        level = float(e["uncertainty_pct"])
        if (level, e["draw"], "truth") not in index:
            st = statistics(e["truth"], e["dt"], window=e["in_window"])
            records.append({k: getattr(st, k) for k in _NAMED_STATS})
            index.append((level, e["draw"], "truth"))
        st = statistics(e["estimate"], e["dt"], window=e["in_window"])
        records.append({k: getattr(st, k) for k in _NAMED_STATS})
        index.append((level, e["draw"], e["label"]))
    frame = pd.DataFrame(records, columns=list(_NAMED_STATS))
    frame.columns = ["mean_N", "std_N", "stat_max_N", "stat_min_N", "max_N", "min_N"]
    frame.index = pd.MultiIndex.from_tuples(index, names=["uncertainty %", "draw", "signal"])
    return frame


def level_statistics(summ: pd.DataFrame, speed: float, case: dict) -> pd.DataFrame:
    """Medians over all draws of the statistics of the truth and every estimate, per level.

    Parameters
    ----------
    summ : DataFrame
        :func:`summary` output.
    speed : float
        Speed (km/h).
    case : dict
        :func:`headline_case` output (its level is ignored: every level).

    Returns
    -------
    DataFrame
        Index (uncertainty %, signal), columns :data:`SIGNAL_STATS`.
    """
    parts = []
    for level in sorted(summ.loc[summ["speed_kmh"] == speed, "uncertainty_pct"].unique()):
        table = signal_statistics(summ, speed, {**case, "uncertainty_pct": level})
        table.index = pd.MultiIndex.from_product([[float(level)], table.index],
                                                 names=["uncertainty %", "signal"])
        parts.append(table)
    return pd.concat(parts) if parts else pd.DataFrame(columns=list(SIGNAL_STATS))
