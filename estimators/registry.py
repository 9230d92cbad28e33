"""Registry of contact-force estimators.

Built-in estimators are listed here by import path (imported lazily);
third-party packages register theirs through the entry-point group
``pantobench.estimators`` (``name = "package.module:Class"``).
"""

from __future__ import annotations

import importlib
from importlib.metadata import entry_points

from plant.validate import choice

from .base import ForceEstimator

ENTRY_POINT_GROUP = "pantobench.estimators"

_BUILTIN: dict[str, str] = {
    "luenberger-pso": "estimators.luenberger_pso:LuenbergerPSO",
    "akf": "estimators.akf:AugmentedKalmanFilter",
    "akf-rts": "estimators.akf_rts:AugmentedKalmanSmoother",
    "gplfm": "estimators.gplfm:GaussianProcessLatentForce",
    "uio": "estimators.uio:UnknownInputObserver",
    "jis": "estimators.jis:JointInputStateEstimator",
    "inertial": "estimators.inertial:InertialCorrection",
}

_RUNTIME: dict[str, type] = {}


def _plugins() -> dict[str, object]:
    return {ep.name: ep for ep in entry_points(group=ENTRY_POINT_GROUP)}


def names() -> list[str]:
    """Registered estimator names: built-ins first, then plugins, then runtime."""
    out = list(_BUILTIN)
    out += [n for n in sorted(_plugins()) if n not in out]
    out += [n for n in sorted(_RUNTIME) if n not in out]
    return out


def get(name: str) -> type[ForceEstimator]:
    """The estimator class registered as ``name``."""
    choice("estimator", name, names())
    if name in _BUILTIN:
        module, attr = _BUILTIN[name].split(":")
        cls = getattr(importlib.import_module(module), attr)
    elif name in _plugins():
        cls = _plugins()[name].load()
    else:
        cls = _RUNTIME[name]
    if not (isinstance(cls, type) and issubclass(cls, ForceEstimator)):
        raise TypeError(f"estimator {name!r} resolves to {cls!r}, not a ForceEstimator subclass")
    return cls


def source(name: str) -> str:
    """Where an estimator comes from: ``builtin``, ``plugin:<dist>`` or ``runtime``."""
    choice("estimator", name, names())
    if name in _BUILTIN:
        return "builtin"
    if name in _plugins():
        ep = _plugins()[name]
        dist = getattr(ep, "dist", None)
        return f"plugin:{dist.name if dist else ep.value}"
    return "runtime"


def register(name: str, cls: type[ForceEstimator]) -> type[ForceEstimator]:
    """Register ``cls`` under ``name`` for this process (tests, notebooks).

    A name taken by a built-in or by an installed plugin is refused (the
    registry would otherwise resolve it to the other class).

    Parameters
    ----------
    name : str
        The registry name.
    cls : type
        A :class:`~estimators.base.ForceEstimator` subclass (else TypeError).

    Returns
    -------
    type
        ``cls``, unchanged.

    Raises
    ------
    ValueError
        If ``name`` is taken by a built-in or an installed plugin.
    """
    if name in _BUILTIN:
        raise ValueError(f"estimator name {name!r} is taken by a built-in")
    plugins = _plugins()
    if name in plugins:
        ep = plugins[name]
        dist = getattr(ep, "dist", None)
        raise ValueError(f"estimator name {name!r} is taken by the plugin "
                         f"{dist.name if dist else ep.value}")
    if not (isinstance(cls, type) and issubclass(cls, ForceEstimator)):
        raise TypeError(f"{cls!r} is not a ForceEstimator subclass")
    _RUNTIME[name] = cls
    return cls
