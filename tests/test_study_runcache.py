"""Disk caches of coupled runs and estimator fits: a second use reads what the first wrote."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from pantobench.plant import Catenary, Pantograph
from pantobench.plant.sensors import Accelerometer
from pantobench.studies import runcache


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setattr(runcache, "cache_dir", lambda kind="runs": tmp_path / kind)
    return tmp_path


def test_run_cached_and_equal(cache):
    cat, pan = Catenary.preset("en50318-2002"), Pantograph.preset("en50318-2mass")
    first, hit1 = runcache.cached_run(cat, pan, 300.0)
    second, hit2 = runcache.cached_run(cat, pan, 300.0)
    assert (hit1, hit2) == (False, True)
    assert np.array_equal(first.contact_force, second.contact_force)
    assert np.array_equal(first.in_window, second.in_window)
    assert first.window == second.window and first.dt == second.dt
    assert len(list((cache / "runs").glob("run-*.npz"))) == 1
    assert not list((cache / "runs").glob("*.tmp"))


def test_run_key_covers_the_inputs():
    cat, pan = Catenary.preset("en50318-2002"), Pantograph.preset("en50318-2mass")
    base = runcache.run_key(cat, pan, 300.0, "modal", 1e-3)
    assert base == runcache.run_key(cat, pan, 300.0, "modal", 1e-3)
    others = [runcache.run_key(cat, pan, 250.0, "modal", 1e-3),
              runcache.run_key(cat, pan, 300.0, "fe", 1e-3),
              runcache.run_key(cat, pan, 300.0, "modal", 5e-4),
              runcache.run_key(cat, replace(pan, static_force=100.0), 300.0, "modal", 1e-3),
              runcache.run_key(replace(cat, presag=cat.presag + 1e-3), pan, 300.0, "modal", 1e-3)]
    assert len({base, *others}) == 6


def test_fit_cached_and_equal(cache):
    from pantobench import estimators

    cls = estimators.get("inertial")
    model, sensor = Pantograph.preset("seed"), Accelerometer()
    a, hit1 = runcache.cached_fit(cls, {"highpass_hz": 0.1}, model, 1e-3, sensor)
    b, hit2 = runcache.cached_fit(cls, {"highpass_hz": 0.1}, model, 1e-3, sensor)
    _, hit3 = runcache.cached_fit(cls, {"highpass_hz": 0.2}, model, 1e-3, sensor)
    _, hit4 = runcache.cached_fit(cls, {"highpass_hz": 0.1}, model, 1e-3, None)
    assert (hit1, hit2, hit3, hit4) == (False, True, False, False)
    acc = np.random.default_rng(0).normal(size=(3000, 2))
    assert np.array_equal(a.estimate(acc, 120.0).force, b.estimate(acc, 120.0).force)


def test_runtime_classes_are_not_cached(cache):
    from pantobench import estimators
    from pantobench.estimators import ForceEstimator
    from pantobench.estimators.base import Estimate

    class Local(ForceEstimator):
        """Runtime test class."""

        tags = {"reference": "test"}

        def _fit(self, model, dt, training, sensor):
            pass

        def _estimate(self, acc, static_force):
            return Estimate(force=np.full(acc.shape[0], static_force))

    if "test-cache-local" not in estimators.names():
        estimators.register("test-cache-local", Local)
    cls = estimators.get("test-cache-local")
    assert runcache.fit_key(cls, {}, Pantograph.preset("seed"), 1e-3, None) is None
    _, hit = runcache.cached_fit(cls, {}, Pantograph.preset("seed"), 1e-3, None)
    _, hit2 = runcache.cached_fit(cls, {}, Pantograph.preset("seed"), 1e-3, None)
    assert not hit and not hit2


def test_estimate_command_fits_once_across_calls(cache, tmp_path, monkeypatch):
    # `pantobench estimate` uses the studies' fit cache: a second call on the same
    # pantograph, sensor and parameters must not fit again (a spy counts the fits)
    import pandas as pd

    from pantobench import estimators
    from pantobench.cli import main
    from pantobench.estimators.training import synthetic_training

    data = synthetic_training(Pantograph.preset("seed"), 1e-3, seed=3, duration=3.0,
                              sensor=Accelerometer())
    rec = tmp_path / "rec.csv"
    pd.DataFrame({"t_s": np.arange(data.acc.shape[0]) * 1e-3, "a_frame": data.acc[:, 0],
                  "a_head": data.acc[:, 1]}).to_csv(rec, index=False)
    sensor = tmp_path / "sensor.toml"
    sheet = "rate_hz = 1000.0\nnoise_rms = {}\n[antialias]\ntype = \"none\"\n"
    sensor.write_text(sheet.format(0.05), encoding="utf-8")
    calls = []
    cls = estimators.get("akf")
    real_fit = cls.fit
    monkeypatch.setattr(cls, "fit", lambda self, *a, **k: calls.append(1) or real_fit(self, *a,
                                                                                      **k))
    argv = ["estimate", str(rec), "--pantograph", "seed", "--sensor", str(sensor),
            "--estimators", "akf", "--columns", "t=t_s,a_frame=a_frame,a_head=a_head"]
    assert main([*argv, "--out", str(tmp_path / "one")]) == 0
    assert main([*argv, "--out", str(tmp_path / "two")]) == 0
    assert len(calls) == 1
    assert len(list((cache / "fits").glob("fit-*.pkl"))) == 1
    one = pd.read_csv(tmp_path / "one" / "force.csv")
    two = pd.read_csv(tmp_path / "two" / "force.csv")
    pd.testing.assert_frame_equal(one, two)
    # another sensor is another fit
    sensor.write_text(sheet.format(0.08), encoding="utf-8")
    assert main([*argv, "--out", str(tmp_path / "three")]) == 0
    assert len(calls) == 2


def test_every_backend_runs_tasks_under_one_blas_thread():
    # the serial runner pins BLAS the way the Dask workers do (threadpoolctl), whatever the
    # process was started with: raise the pool to 2 threads first, as an unpinned shell has it
    from threadpoolctl import threadpool_info, threadpool_limits

    from pantobench.studies import runner

    def blas_threads(item, shared):
        return {i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"}

    with threadpool_limits(limits=2):
        assert blas_threads(0, None) == {2}
        [(_, inside)] = list(runner.SerialExecutor().map(blas_threads, [0], None))
        assert blas_threads(0, None) == {2}  # restored after the task
    assert inside == {1}
    assert runner.pinned(blas_threads, 0, None) == {1}
