"""Registry of contact-force estimators.

Built-in estimators are listed here by import path (imported lazily);
third-party packages register theirs through the entry-point group
``pantobench.estimators`` (``name = "package.module:Class"``).

Plugins fail alone: :func:`get` turns a plugin that cannot be imported, is
not a :class:`~estimators.base.ForceEstimator` subclass or cannot be built
with its defaults into one :class:`PluginError` line (bad input, exit 2 at
the CLI) naming the plugin; :func:`available` leaves such plugins out and
warns once per plugin and process, so a study of "every estimator" still
runs the others.
"""

from __future__ import annotations

import importlib
import warnings
from importlib.metadata import entry_points

from pantobench.estimators.base import ForceEstimator
from pantobench.plant.validate import InputError, choice, first_line

ENTRY_POINT_GROUP = "pantobench.estimators"

_BUILTIN: dict[str, str] = {
    "luenberger-pso": "pantobench.estimators.luenberger_pso:LuenbergerPSO",
    "akf": "pantobench.estimators.akf:AugmentedKalmanFilter",
    "akf-rts": "pantobench.estimators.akf_rts:AugmentedKalmanSmoother",
    "gplfm": "pantobench.estimators.gplfm:GaussianProcessLatentForce",
    "uio": "pantobench.estimators.uio:UnknownInputObserver",
    "jis": "pantobench.estimators.jis:JointInputStateEstimator",
    "inertial": "pantobench.estimators.inertial:InertialCorrection",
}

_RUNTIME: dict[str, type] = {}

#: Broken plugins already warned about in this process.
_WARNED: set[str] = set()


class PluginError(InputError, TypeError):
    """An installed plugin cannot be imported, is not an estimator, or cannot be built.

    An :class:`~plant.validate.InputError` (one line, exit 2 at the CLI) and
    a ``TypeError`` (what resolving a non-estimator always raised).
    """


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
    elif name in (plugins := _plugins()):
        return _load_plugin(name, plugins[name])
    else:
        cls = _RUNTIME[name]
    if not (isinstance(cls, type) and issubclass(cls, ForceEstimator)):
        raise TypeError(f"estimator {name!r} resolves to {cls!r}, not a ForceEstimator subclass")
    return cls


def _first_line(exc: BaseException) -> str:
    text = first_line(exc, "")
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _load_plugin(name: str, ep) -> type[ForceEstimator]:
    """The plugin's class, imported, type-checked and built once with its defaults."""
    where = f"estimator plugin {name!r} ({ep.value})"
    try:
        cls = ep.load()
    except Exception as exc:  # any import-time failure of third-party code
        raise PluginError(f"{where} cannot be imported: {_first_line(exc)}") from None
    if not (isinstance(cls, type) and issubclass(cls, ForceEstimator)):
        raise PluginError(f"estimator {name!r} resolves to {cls!r}, not a ForceEstimator "
                          "subclass")
    try:
        cls()
    except Exception as exc:  # __init__ only stores parameters: any failure is the plugin's
        raise PluginError(f"{where} cannot be built with its defaults: "
                          f"{_first_line(exc)}") from None
    return cls


def available() -> list[str]:
    """:func:`names` without the plugins that cannot be loaded (each warned once).

    What "every estimator" means for a study or ``estimate --estimators all``:
    a broken third-party plugin is reported in one line and left out, not
    allowed to stop the built-ins.

    Returns
    -------
    list of str
        Names :func:`get` resolves.
    """
    plugins = _plugins()
    out = []
    for name in names():
        if name in plugins and name not in _BUILTIN:
            try:
                _load_plugin(name, plugins[name])
            except PluginError as exc:
                if name not in _WARNED:
                    _WARNED.add(name)
                    warnings.warn(f"{exc}; left out", RuntimeWarning, stacklevel=2)
                continue
        out.append(name)
    return out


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
