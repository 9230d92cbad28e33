"""Disk caches of coupled runs and estimator fits: a second use reads what the first wrote."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from plant import Catenary, Pantograph
from plant.sensors import Accelerometer
from studies import runcache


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
    import estimators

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
    import estimators
    from estimators import ForceEstimator
    from estimators.base import Estimate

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
