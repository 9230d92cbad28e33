"""Parameter checks shared by the estimators: every failure is a one-line ``ValueError``
naming the parameter and the value it got.

Scalars are checked on top of :mod:`plant._validate` (same messages as the
plant's); only real numbers are accepted (``bool`` and strings are refused, a
0-d numpy array counts as its value).
"""

from __future__ import annotations

import numbers

import numpy as np

from plant import _validate as _plant
from plant._validate import InputError


def real(name: str, value) -> float:
    """``value`` as a finite float; refuses bools, strings, sequences and None."""
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
        value = value.item()
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise InputError(f"{name} must be a real number, got {value!r}")
    return float(_plant.finite(name, float(value)))


def positive(name: str, value) -> float:
    """A finite real number > 0."""
    return float(_plant.positive(name, real(name, value)))


def non_negative(name: str, value) -> float:
    """A finite real number >= 0."""
    return float(_plant.non_negative(name, real(name, value)))


def bounded(name: str, value, lo: float, hi: float, *, lo_open: bool = True,
            hi_open: bool = True) -> float:
    """A finite real number in the interval from ``lo`` to ``hi`` (open ends by default)."""
    v = real(name, value)
    ok_lo = v > lo if lo_open else v >= lo
    ok_hi = v < hi if hi_open else v <= hi
    if not (ok_lo and ok_hi):
        left, right = ("(" if lo_open else "["), (")" if hi_open else "]")
        raise InputError(f"{name} must be in {left}{lo:g}, {hi:g}{right}, got {value!r}")
    return v


def integer(name: str, value, minimum: int) -> int:
    """An integer (not a bool, not a float) >= ``minimum``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) \
            or value < minimum:
        raise InputError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def interval(name: str, value, lo: float, hi: float) -> tuple[float, float]:
    """A pair ``(low, high)`` of finite numbers with ``lo < low < high < hi``."""
    try:
        low, high = value
        low, high = real(name, low), real(name, high)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a pair (low, high) of finite numbers, "
                         f"got {value!r}") from None
    if not lo < low < high < hi:
        raise InputError(f"{name} must satisfy {lo:g} < low < high < {hi:g}, got {value!r}")
    return low, high


def option(name: str, value, options) -> str:
    """One of ``options`` (strings); suggests the closest on failure."""
    if not isinstance(value, str):
        raise InputError(f"{name} must be one of {', '.join(map(repr, options))}, "
                         f"got {value!r}")
    return _plant.choice(name, value, options)


def below_nyquist(name: str, value: float, dt: float) -> float:
    """A frequency (Hz, already checked) below the Nyquist rate ``0.5 / dt``."""
    nyquist = 0.5 / dt
    if not value < nyquist:
        raise InputError(f"{name} must be below the Nyquist rate {nyquist:g} Hz, got {value!r}")
    return value
