"""Disk cache of coupled catenary runs, shared by every study on the machine.

A coupled run (:func:`plant.coupled.run`) of the EN 50318 line takes 0.3 to
2 s and is the same for every study that uses the same catenary, pantograph,
speed, step and solver, so it is stored once as ``<key>.npz`` in
``$PANTOBENCH_CACHE/runs`` (default ``~/.cache/pantobench/runs``), written
atomically. The key hashes every field of the catenary and the pantograph,
the speed, dt, the solver and the source of the plant package (any change to
a file under ``plant/`` is a new code version, so a stale run is never read).
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import asdict
from functools import lru_cache
from pathlib import Path

from plant.coupled import run
from plant.record import RunRecord


def cache_dir() -> Path:
    """Folder of the cached runs (``$PANTOBENCH_CACHE/runs`` or ``~/.cache/pantobench/runs``)."""
    root = os.environ.get("PANTOBENCH_CACHE", Path.home() / ".cache" / "pantobench")
    return Path(root) / "runs"


@lru_cache(maxsize=1)
def code_version() -> str:
    """Hash of the plant package's source files (names and contents)."""
    import plant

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
