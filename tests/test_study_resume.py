"""A study killed with SIGKILL and started again runs only the missing tasks and
ends with the scores of an uninterrupted run."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pandas as pd

from pantobench.studies.store import SCORE_COLUMNS, Store

CFG = """
kind = "robustness"
estimators = ["inertial",
              { name = "inertial", params = { highpass_hz = 0.05 }, label = "inertial-0.05" }]
[scenario]
speeds_kmh = [50]
uncertainty_pct = [0, 10, 20]
runs = 4
[execution]
batch_draws = 1
"""
N_TASKS = 4 + 5 + 5
PANTOBENCH = str(Path(sys.executable).with_name("pantobench"))


def _argv(cfg, out):
    return [PANTOBENCH, "study", "resume", "--config", str(cfg), "--serial", "--seed", "3",
            "--quiet", "--out", str(out)]


def _stored(out: Path) -> int:
    db = out / "study.sqlite"
    if not db.exists():
        return 0
    try:
        con = sqlite3.connect(db, timeout=1.0)
        try:
            return con.execute("SELECT COUNT(*) FROM tasks").fetchone()[0]
        finally:
            con.close()
    except sqlite3.OperationalError:  # tables not created yet
        return 0


def test_sigkill_then_resume_equals_uninterrupted(tmp_path):
    cfg = tmp_path / "resume.toml"
    cfg.write_text(textwrap.dedent(CFG), encoding="utf-8")
    env = os.environ | {"OPENBLAS_NUM_THREADS": "1"}
    # warm the run cache so the killed run spends its time in tasks
    full = tmp_path / "full"
    subprocess.run(_argv(cfg, full), check=True, env=env, capture_output=True)

    out = tmp_path / "killed"
    proc = subprocess.Popen(_argv(cfg, out), env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while _stored(out) < 3 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL, "the study ended before it could be killed"
    done = _stored(out)
    assert 3 <= done < N_TASKS

    rerun = subprocess.run(_argv(cfg, out), env=env, capture_output=True, text=True)
    assert rerun.returncode == 0, rerun.stderr
    assert f"ran {N_TASKS - done} tasks ({done} already stored)" in rerun.stdout
    assert _stored(out) == N_TASKS

    cols = [c for c in SCORE_COLUMNS if c != "wall_s"]
    a, b = Store(full).scores()[cols], Store(out).scores()[cols]
    assert len(a) == N_TASKS * 2
    pd.testing.assert_frame_equal(a, b, check_exact=True)

    other = subprocess.run(_argv(cfg, out) + ["--runs", "2"], env=env, capture_output=True,
                           text=True)
    assert other.returncode == 2
    assert other.stderr.strip().count("\n") == 0
    assert "the configuration changed: runs 4 -> 2" in other.stderr  # says what changed
