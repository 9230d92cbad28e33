"""The sensors study's MEMS / IEPE answer: families, intervals, and sentences that hold."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from pantobench.reporting.study import sensor_answer
from pantobench.studies.verdict import order_statistic_ci

DEFAULT = {"rate_hz": 1000.0, "aa_order": 4, "noise_rms": 0.05, "bias": 0.0,
           "bias_walk": 0.0, "ac_order": 0, "ac_corner_hz": None}


def _meta(cases):
    return {"kind": "sensors", "sensor": DEFAULT,
            "config": {"cases": [{"label": k, "real": dict(DEFAULT, **v),
                                  "declared": dict(DEFAULT, **v)} for k, v in cases.items()]}}


def _scores(values, cases, speeds=(300.0,)):
    # values: label -> (online, draws array per case); 20 draws per cell
    rows = []
    for label, (online, per_case) in values.items():
        for case in cases:
            for speed in speeds:
                for i, x in enumerate(per_case[case]):
                    rows.append({"uncertainty_pct": 0.0, "sensor_told": True,
                                 "sensor_case": case, "speed_kmh": speed, "label": label,
                                 "online": online, "draw": i, "nrmse_dyn": float(x)})
    return pd.DataFrame(rows)


CASES = {"default": {}, "bias=0.5": {"bias": 0.5}, "bias=0.1+walk": {"bias": 0.1,
                                                                       "bias_walk": 0.01},
         "IEPE 0.3Hz": {"ac_order": 1, "ac_corner_hz": 0.3}}


@pytest.mark.parametrize("real, want", [
    ({}, None), ({"bias": 0.1}, "MEMS"), ({"bias_walk": 0.01}, "MEMS"),
    ({"bias": [0.0, -0.2]}, "MEMS"), ({"ac_order": 1, "ac_corner_hz": 0.3}, "IEPE"),
    ({"ac_order": 1, "ac_corner_hz": 0.3, "bias": 0.5}, "IEPE"),
    ({"zero_g_offset": 0.5}, "MEMS"),  # a MEMS sheet on a record whose offset is 0
])
def test_family_of_a_real_sensor(real, want):
    assert sensor_answer.family(dict(DEFAULT, **real)) == want


def test_sentences_claim_only_what_the_intervals_show():
    rng = np.random.default_rng(3)
    n = 20
    good = {c: rng.uniform(0.02, 0.04, n) for c in CASES}
    bad = {c: rng.uniform(0.2, 0.3, n) for c in CASES}
    # straddles 0.05 on the MEMS walk case only: median interval contains it
    mixed = {c: rng.uniform(0.02, 0.04, n) for c in CASES}
    mixed["bias=0.1+walk"] = np.linspace(0.03, 0.07, n)
    scores = _scores({"a": (True, good), "b": (True, bad), "c": (True, mixed),
                      "d": (False, bad)}, CASES)
    table = sensor_answer.family_table(scores, _meta(CASES))
    assert set(table["family"]) == {"MEMS", "IEPE"}
    assert "default" not in set(table["sensor_case"])  # a DC sensor without offset: neither
    lo, hi = order_statistic_ci(mixed["bias=0.1+walk"], q=0.5)
    row = table[(table["label"] == "c") & (table["sensor_case"] == "bias=0.1+walk")].iloc[0]
    assert (row["low"], row["high"]) == (lo, hi) and lo < 0.05 < hi
    text = sensor_answer.sentences(scores, _meta(CASES), targets=(0.05,))
    assert len(text) == 2
    mems, iepe = text
    assert mems.startswith("MEMS") and "cases 'bias=0.1+walk'; 'bias=0.5';" in mems
    assert "online, enough with a (" in mems and "c (" not in mems.split("offline")[0]
    assert "offline, every estimator misses it" in mems
    online_iepe = iepe.split("; offline")[0]
    assert "online, enough with " in online_iepe and "a (" in online_iepe
    assert "c (" in online_iepe and "b (" not in online_iepe  # c is fine on IEPE
    # the cited interval is the label's worst case (largest upper end)
    worst = table[(table["label"] == "a") & (table["family"] == "MEMS")]
    w = worst.loc[worst["high"].idxmax()]
    assert f"{w['median']:.3f} [{w['low']:.3f}, {w['high']:.3f}]" in mems


def test_undecided_when_no_interval_settles_it():
    cases = {"bias=0.5": {"bias": 0.5}}
    straddle = {"bias=0.5": np.linspace(0.02, 0.09, 20)}
    scores = _scores({"x": (True, straddle)}, cases)
    (text,) = sensor_answer.sentences(scores, _meta(cases), targets=(0.05,))
    assert "online, none shown to meet it; the draws do not decide for x (" in text
    assert "no offline estimator ran" in text


def test_untold_and_wrong_data_sheet_rows_are_no_evidence():
    cases = {"bias=0.5": {"bias": 0.5}}
    scores = _scores({"x": (True, {"bias=0.5": np.full(20, 0.01)})}, cases)
    scores["sensor_told"] = False
    assert sensor_answer.family_table(scores, _meta(cases)).empty
    meta = _meta(cases)
    meta["config"]["cases"][0]["declared"] = dict(DEFAULT)  # the data sheet is not the unit
    scores["sensor_told"] = True
    assert sensor_answer.family_table(scores, meta).empty
    assert sensor_answer.sentences(scores, meta) == []
