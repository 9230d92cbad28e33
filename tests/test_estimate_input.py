"""``pantobench estimate`` takes what real loggers write, and refuses the rest in one line.

What is proven here (through ``pantobench.cli.main``):

- one column mapped to both channels, a semicolon CSV (with a delimiter hint), a time column
  in milliseconds under a seconds name (naming ms), missing samples at either end (advice
  that works there), a foreign non-empty ``--out``, and a held-out set of other bad
  recordings: one line, exit 2, nothing written;
- a ``time_ms`` column is read as milliseconds, trailing empty spreadsheet rows are ignored;
- no numpy repr in any message;
- filled samples are marked in ``force.csv`` and a fill longer than ``FILL_WARN_S`` warns
  with its measured effect, which agrees with an independent re-estimate;
- chunks that return a variance only later leave NaN, never uninitialised memory.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from pantobench import estimate as E
from pantobench.cli import main
from pantobench.estimators.akf import AugmentedKalmanFilter
from pantobench.estimators.base import Estimate
from pantobench.estimators.training import synthetic_training
from pantobench.plant import Pantograph
from pantobench.plant.sensors import Accelerometer


@pytest.fixture(scope="module")
def data():
    return synthetic_training(Pantograph.preset("seed"), 1e-3, seed=12, duration=6.0,
                              sensor=Accelerometer())


def _frame(data, t_scale=1.0, t_name="t_s"):
    n = data.acc.shape[0]
    return pd.DataFrame({t_name: np.arange(n) * 1e-3 * t_scale, "acc_1": data.acc[:, 0],
                         "acc_2": data.acc[:, 1]})


def _estimate(path, out, *extra):
    return main(["estimate", str(path), "--pantograph", "seed", "--estimators", "inertial",
                 "--out", str(out), *extra])


def _one_line_exit_2(capsys, code, out, match):
    err = capsys.readouterr().err.strip()
    assert code == 2 and err.startswith("error: ") and "\n" not in err, err
    assert match in err, err
    assert "np." not in err and "float64" not in err
    assert not out.exists()
    return err


def test_one_column_for_both_channels_is_refused(tmp_path, data, capsys):
    path = tmp_path / "r.csv"
    _frame(data).to_csv(path, index=False)
    out = tmp_path / "out"
    code = _estimate(path, out, "--columns", "a_frame=acc_1,a_head=acc_1")
    _one_line_exit_2(capsys, code, out, "column 'acc_1' is given for a_frame and a_head")


def test_a_semicolon_csv_gets_a_delimiter_hint(tmp_path, data, capsys):
    path = tmp_path / "r.csv"
    _frame(data).to_csv(path, index=False, sep=";")
    out = tmp_path / "out"
    _one_line_exit_2(capsys, _estimate(path, out), out, "looks ';'-separated")


def test_milliseconds(tmp_path, data, capsys):
    named = tmp_path / "named.csv"
    _frame(data, 1e3, "time_ms").to_csv(named, index=False)
    assert _estimate(named, tmp_path / "a") == 0
    assert "1000 Hz" in capsys.readouterr().out
    hidden = tmp_path / "hidden.csv"
    _frame(data, 1e3, "time").to_csv(hidden, index=False)
    out = tmp_path / "b"
    _one_line_exit_2(capsys, _estimate(hidden, out), out, "it looks like milliseconds")
    assert _estimate(hidden, out, "--time-unit", "ms") == 0
    ref = pd.read_csv(tmp_path / "a" / "force.csv")
    pd.testing.assert_frame_equal(pd.read_csv(out / "force.csv"), ref)


@pytest.mark.parametrize("where, advice", [(slice(0, 3), "delete its first 3 data row(s)"),
                                           (slice(-2, None), "delete its last 2 data row(s)")])
def test_missing_samples_at_an_end_get_advice_that_works(tmp_path, data, capsys, where, advice):
    frame = _frame(data)
    frame.loc[frame.index[where], "acc_2"] = np.nan
    path = tmp_path / "r.csv"
    frame.to_csv(path, index=False)
    out = tmp_path / "out"
    for fill in ("none", "interpolate"):
        err = _one_line_exit_2(capsys, _estimate(path, out, "--fill", fill), out, advice)
        assert "--start" not in err and ("start the record" in err or "end the record" in err)
    frame = frame.iloc[3:] if where.start == 0 else frame.iloc[:-2]
    frame.to_csv(path, index=False)  # the advice taken: it works
    assert _estimate(path, out) == 0


def test_trailing_empty_rows_are_ignored(tmp_path, data, capsys):
    path = tmp_path / "r.csv"
    _frame(data).to_csv(path, index=False)
    with open(path, "a") as fh:
        fh.write(",,\n,,\n")
    assert _estimate(path, tmp_path / "out") == 0
    captured = capsys.readouterr()
    assert "ignored 2 empty row(s) at the end" in captured.out
    assert len(pd.read_csv(tmp_path / "out" / "force.csv")) == data.acc.shape[0]


def test_a_foreign_folder_is_not_overwritten(tmp_path, data, capsys):
    path = tmp_path / "r.csv"
    _frame(data).to_csv(path, index=False)
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("precious")
    code = _estimate(path, out)
    err = capsys.readouterr().err.strip()
    assert code == 2 and "not empty and was not written by pantobench estimate" in err
    assert sorted(p.name for p in out.iterdir()) == ["thesis.tex"]
    assert _estimate(path, out, "--force") == 0
    assert (out / "thesis.tex").read_text() == "precious"
    assert _estimate(path, out) == 0  # its own folder: rewritten without --force


def test_a_long_fill_is_marked_and_warned_with_its_measured_effect(tmp_path, data, capsys):
    frame = _frame(data)
    frame.loc[3000:3049, ["acc_1", "acc_2"]] = np.nan  # 50 samples = 50 ms
    path = tmp_path / "r.csv"
    frame.to_csv(path, index=False)
    out = tmp_path / "out"
    assert main(["estimate", str(path), "--pantograph", "seed", "--estimators", "akf",
                 "--fill", "interpolate", "--max-fill", "50", "--out", str(out)]) == 0
    err = capsys.readouterr().err
    line = next(x for x in err.splitlines() if "the fill of samples 3000..3049" in x)
    effect = float(line.split("by up to ")[1].split(" N")[0])
    force = pd.read_csv(out / "force.csv")
    assert force["filled"].sum() == 50 and force["filled"].iloc[3000:3050].all()
    # independent re-estimate: the whole record with the gap held instead of interpolated
    est = AugmentedKalmanFilter().fit(Pantograph.preset("seed"), 1e-3)  # no --sensor
    acc = frame[["acc_1", "acc_2"]].to_numpy(dtype=float)
    lin = acc.copy()
    for j in range(2):
        lin[3000:3050, j] = np.interp(np.arange(3000, 3050), [2999, 3050],
                                      [acc[2999, j], acc[3050, j]])
    held = acc.copy()
    held[3000:3050] = acc[2999]
    assert "channel means kept" in err  # 6 s of real motion: nothing removed
    a = est.estimate(lin, 120.0).force
    b = est.estimate(held, 120.0).force
    assert np.max(np.abs(a - b)[3050:5050]) == pytest.approx(effect, rel=0.05)
    assert effect > 0.1  # a 50 ms gap in a 0.3-20 Hz record is not harmless


class _LateVariance:
    """Stub estimator: a variance only from the second call on."""

    def __init__(self):
        self.calls = 0

    def estimate(self, acc, static_force):
        self.calls += 1
        var = None if self.calls == 1 else np.full(acc.shape[0], 4.0)
        return Estimate(force=np.full(acc.shape[0], static_force), variance=var)


def test_variance_from_later_chunks_only_is_nan_before():
    force, var = E.estimate_chunked(_LateVariance(), np.zeros((1000, 2)), 120.0, chunk=250,
                                    overlap=10)
    assert np.isnan(var[:250]).all() and (var[250:] == 4.0).all()


HELD_OUT = {
    "header only": ("t_s,acc_1,acc_2\n", "at least 2 samples"),
    "text in a channel": ("t_s,acc_1,acc_2\n0,1,2\n0.001,x,2\n0.002,1,2\n", "not numeric: 'x'"),
    "time goes back": ("t_s,acc_1,acc_2\n" + "".join(
        f"{t},0,0\n" for t in (0.0, 0.001, 0.002, 0.0015, 0.003, 0.004)), "non-uniform"),
    "one channel": ("t_s,acc_1\n0,1\n0.001,1\n", "needs two acceleration channels"),
    "tab separated": ("t_s\tacc_1\tacc_2\n0\t1\t2\n", "looks tab-separated"),
    "NaN time": ("t_s,acc_1,acc_2\n0,1,2\n,1,2\n0.002,1,2\n", "time column has nan"),
}


@pytest.mark.parametrize("case", list(HELD_OUT))
def test_held_out_bad_recordings(tmp_path, capsys, case):
    text, match = HELD_OUT[case]
    path = tmp_path / "r.csv"
    path.write_text(text)
    out = tmp_path / "out"
    _one_line_exit_2(capsys, _estimate(path, out), out, match)
