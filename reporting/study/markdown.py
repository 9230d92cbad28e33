"""``summary.md``: what a study concludes, generated from its verdict table.

Written by every study beside ``verdict.csv`` so that prose quoting a study
(the README points here) can never drift from the numbers: the recommended
estimators of the headline slice (:func:`pantobench.studies.verdict.headline_case`),
then every cell of ``verdict.csv`` in one table, then, for an
``--until-settled`` run, the draws each cell got and why drawing stopped.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pantobench.studies.verdict import headline_case, sentence, tied_labels


def _cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _table(header: list[str], rows: list[list]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(_cell(c) for c in r) + " |" for r in rows]
    return out


def _ci(lo: float, hi: float) -> str:
    if not np.isfinite(lo):
        return "–"
    return f"{lo:.3f}–{hi:.3f}" if np.isfinite(hi) else f"{lo:.3f}–∞"


def summary_md(meta: dict, scores: pd.DataFrame, verdict: pd.DataFrame, pairs: pd.DataFrame,
               stops: pd.DataFrame | None = None) -> str:
    """The study's conclusions as Markdown.

    Parameters
    ----------
    meta : dict
        ``store.meta()``.
    scores : DataFrame
        ``store.scores()`` (picks the headline slice).
    verdict, pairs : DataFrame
        :func:`studies.verdict.verdicts` tables.
    stops : DataFrame, optional
        ``store.stops()``.

    Returns
    -------
    str
    """
    name = meta.get("study", "study")
    lines = [f"# What the {name} study concludes", "",
             f"Generated from `verdict.csv` by `pantobench study {name}` (seed entropy "
             f"{meta.get('seed_entropy')}); every study run rewrites it. Statistic: the 95th "
             "percentile of the dynamic NRMSE over the random draws, with its distribution-free "
             "95 % interval; an estimator is named alone only where the paired bootstrap over "
             "whole draws separates it from every other of its role, otherwise the tied group "
             "is listed.", ""]
    if not len(verdict):
        return "\n".join(lines + ["No verdict: the study has no complete random draw.", ""])
    case = headline_case(scores)
    at = verdict[(verdict["uncertainty_pct"] == case["uncertainty_pct"])
                 & (verdict["sensor_case"] == case["sensor_case"])]
    lines += [f"## Recommendation at {case['uncertainty_pct']:g} % uncertainty, sensor case "
              f"{case['sensor_case']}", ""]
    rows = [[f"{r['speed_kmh']:g}", r["role"], sentence(r, pairs)] for _, r in at.iterrows()]
    lines += _table(["speed km/h", "role", "recommendation"], rows)
    settled = sum(not tied_labels(r) for _, r in verdict.iterrows())
    lines += ["", f"{settled} of {len(verdict)} recommendations (cells x roles) name one "
              "estimator; the others are tied.", "", "## Every cell", ""]
    rows = [[f"{r['speed_kmh']:g}", f"{r['uncertainty_pct']:g}", r["sensor_case"], r["role"],
             r["best"], f"{r['value']:.3f}", _ci(r["ci_low"], r["ci_high"]),
             r["tied_with"] or "—", f"{r['p_best']:.2f}", int(r["n_draws"])]
            for _, r in verdict.iterrows()]
    lines += _table(["speed km/h", "uncertainty %", "sensor case", "role", "best", "p95",
                     "95 % CI", "tied with", "p_best", "draws"], rows)
    if stops is not None and len(stops):
        lines += ["", "## Draws per cell (--until-settled)", ""]
        lines += _table(["speed km/h", "uncertainty %", "draws", "why it stopped"],
                        [[f"{r['speed_kmh']:g}", f"{r['uncertainty_pct']:g}", int(r["n_draws"]),
                          r["reason"]] for _, r in stops.iterrows()])
    return "\n".join(lines) + "\n"
