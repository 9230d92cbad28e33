"""Disk caches shared by every study on the machine: coupled runs and estimator fits.

A coupled run (:func:`plant.coupled.run`) of the EN 50318 line takes 0.3 to
2 s and is the same for every study that uses the same catenary, pantograph,
speed, step and solver, so it is stored once as ``<key>.npz`` in
``$PANTOBENCH_CACHE/runs`` (default ``~/.cache/pantobench/runs``), written
atomically. The key hashes every field of the catenary and the pantograph,
the speed, dt, the solver and the source of the plant package (any change to
a file under ``plant/`` is a new code version, so a stale run is never read).

Estimator fits (:func:`cached_fit`) are cached beside them in
``$PANTOBENCH_CACHE/fits`` as pickles (a fitted estimator pickles by
contract), keyed by the class, its parameters, the nominal model, dt, the
declared sensor and the source of the ``estimators`` package and of the
class's own module: a tuned fit (the PSO observer takes ~20 s) is made once.
Classes registered at runtime are never cached (their source may change
under the same name). The cache holds pickles: only point
``$PANTOBENCH_CACHE`` at a folder you trust.
"""

from __future__ import annotations

import hashlib
import inspect
import json
import os
import pickle
from dataclasses import asdict
from functools import lru_cache
from pathlib import Path

from pantobench.plant.coupled import run
from pantobench.plant.record import RunRecord


def cache_dir(kind: str = "runs") -> Path:
    """Folder of one cache (``$PANTOBENCH_CACHE/<kind>``, default ``~/.cache/pantobench``)."""
    root = os.environ.get("PANTOBENCH_CACHE", Path.home() / ".cache" / "pantobench")
    return Path(root) / kind


@lru_cache(maxsize=1)
def code_version() -> str:
    """Hash of the plant package's source files (names and contents)."""
    from pantobench import plant

    h = hashlib.sha256()
    for path in sorted(Path(plant.__file__).parent.glob("*.py")):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def run_key(catenary, pantograph, speed_kmh: float, model: str, dt: float) -> str:
    """Content key of one coupled run.

    Parameters
    ----------
    catenary : plant.Catenary
    pantograph : plant.Pantograph
    speed_kmh : float
        Speed (km/h).
    model : str
        Catenary solver (``"modal"`` or ``"fe"``).
    dt : float
        Time step (s).

    Returns
    -------
    str
        20 hex digits.
    """
    cat = asdict(catenary)
    cat.pop("sources", None)
    pan = asdict(pantograph)
    pan.pop("note", None)
    payload = json.dumps({"catenary": cat, "pantograph": pan, "speed_kmh": float(speed_kmh),
                          "model": model, "dt": float(dt), "code": code_version()},
                         sort_keys=True, default=repr)
    return hashlib.sha256(payload.encode()).hexdigest()[:20]


def cached_run(catenary, pantograph, speed_kmh: float, *, model: str = "modal",
               dt: float = 1.0e-3) -> tuple[RunRecord, bool]:
    """The coupled run from the cache, or computed and stored.

    Parameters
    ----------
    catenary, pantograph, speed_kmh, model, dt
        As :func:`plant.coupled.run`.

    Returns
    -------
    record : RunRecord
    hit : bool
        Whether it came from the cache.
    """
    path = cache_dir() / f"run-{run_key(catenary, pantograph, speed_kmh, model, dt)}.npz"
    if path.exists():
        try:
            return RunRecord.load(path), True
        except (OSError, ValueError, KeyError):
            pass  # unreadable (e.g. written by an older numpy): recompute and overwrite
    record = run(catenary, pantograph, speed_kmh, model=model, dt=dt)
    record.save(path)
    return record, False


def _source_hash(paths) -> str:
    h = hashlib.sha256()
    for path in sorted(set(paths)):
        h.update(str(path.name).encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def fit_key(cls, params: dict, model, dt: float, sensor) -> str | None:
    """Content key of one fit, or ``None`` for a class that is not cached (runtime, no source).

    Parameters
    ----------
    cls : type
        The estimator class.
    params : dict
        Its parameters.
    model : plant.Pantograph
        The nominal model it is fitted on.
    dt : float
        Sample time (s).
    sensor : plant.sensors.Accelerometer or None
        The declared sensor.

    Returns
    -------
    str or None
    """
    from pantobench import estimators

    try:
        own = Path(inspect.getsourcefile(cls))
    except (TypeError, OSError):
        return None
    package = Path(estimators.__file__).parent
    if cls.__module__ == "__main__" or not own.exists() or _is_runtime(cls):
        return None
    pan = asdict(model)
    pan.pop("note", None)
    payload = json.dumps({
        "class": f"{cls.__module__}:{cls.__qualname__}", "params": params, "model": pan,
        "dt": float(dt), "sensor": None if sensor is None else asdict(sensor),
        "code": _source_hash([*package.glob("*.py"), own]), "plant": code_version(),
    }, sort_keys=True, default=repr)
    return hashlib.sha256(payload.encode()).hexdigest()[:20]


def _is_runtime(cls) -> bool:
    from pantobench.estimators import registry

    return any(c is cls for c in registry._RUNTIME.values())


def cached_fit(cls, params: dict, model, dt: float, sensor):
    """``cls(**params).fit(model, dt, sensor=sensor)``, from the cache when possible.

    Parameters
    ----------
    cls, params, model, dt, sensor
        As :func:`fit_key`.

    Returns
    -------
    estimator : ForceEstimator
        Fitted.
    hit : bool
        Whether it came from the cache.
    """
    key = fit_key(cls, params, model, dt, sensor)
    path = None if key is None else cache_dir("fits") / f"fit-{key}.pkl"
    if path is not None and path.exists():
        try:
            with open(path, "rb") as fh:
                est = pickle.load(fh)
            if type(est) is cls:
                return est, True
        except Exception:  # noqa: BLE001 - a stale or partial pickle is recomputed, never fatal
            pass
    est = cls(**params).fit(model, dt, sensor=sensor)
    if path is not None:
        from pantobench.plant.io import atomic_write

        atomic_write(path, lambda fh: pickle.dump(est, fh, protocol=pickle.HIGHEST_PROTOCOL))
    return est, False
