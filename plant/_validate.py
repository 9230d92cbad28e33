"""Input checks shared by the plant, raising :class:`InputError` on failure.

Every failure is a one-line :class:`InputError` (a ``ValueError``) that names
the offending parameter and its value.

:class:`InputError` is the project's type for *bad input* (arguments, config
files, data): the CLI turns it, and only it, into ``error: ...`` and exit
status 2. Any other exception is a bug and keeps its traceback.
"""

from __future__ import annotations

import numpy as np


class InputError(ValueError):
    """Bad user input: an argument, a config value or a data file is not acceptable.

    A ``ValueError`` subclass, so code that catches ``ValueError`` keeps
    working; the CLI reports it as one line and exits with status 2.
    """


def _fmt(arr: np.ndarray, idx: int) -> str:
    value = repr(float(arr.ravel()[idx]))
    return value if arr.size == 1 else f"{value} at index {idx}"


def finite(name: str, value) -> np.ndarray:
    """Return ``value`` as a float array, raising if any entry is NaN or inf."""
    arr = np.asarray(value, dtype=float)
    bad = ~np.isfinite(arr)
    if bad.any():
        idx = np.flatnonzero(bad.ravel())[0]
        raise InputError(f"{name} must be finite, got {_fmt(arr, idx)}")
    return arr


def positive(name: str, value) -> np.ndarray:
    """Return ``value`` as a finite float array, raising if any entry is not > 0."""
    arr = finite(name, value)
    bad = arr <= 0
    if bad.any():
        idx = np.flatnonzero(bad.ravel())[0]
        raise InputError(f"{name} must be > 0, got {_fmt(arr, idx)}")
    return arr


def non_negative(name: str, value) -> np.ndarray:
    """Return ``value`` as a finite float array, raising if any entry is < 0."""
    arr = finite(name, value)
    bad = arr < 0
    if bad.any():
        idx = np.flatnonzero(bad.ravel())[0]
        raise InputError(f"{name} must be >= 0, got {_fmt(arr, idx)}")
    return arr


def choice(name: str, value: str, options) -> str:
    """Check ``value`` is one of ``options``; suggest the closest on failure."""
    import difflib

    options = list(options)
    if value in options:
        return value
    close = difflib.get_close_matches(str(value), options, n=1)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    raise InputError(f"unknown {name} {value!r}{hint} (known: {', '.join(options)})")
