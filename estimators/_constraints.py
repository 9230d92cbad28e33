"""Parameter constraints declared as data, checked before any work is done.

In the spirit of scikit-learn's ``_parameter_constraints``
(``sklearn.utils._param_validation``): every estimator class maps each
constructor parameter to a list of admissible forms, and a value is valid if
it matches at least one of them. The forms are

* an :class:`Interval` (real or integer, open or closed ends);
* an :class:`Options` set of strings;
* ``None`` (the value ``None``);
* ``"boolean"`` (``bool`` or ``numpy.bool_``);
* ``"array-like"`` (list, tuple or ndarray; its contents are the estimator's
  to check, e.g. a pole list whose length depends on the model);
* a type (``dict``, ...): any instance of it.

Constraints that need the fit's inputs (a corner below the Nyquist rate of
``dt``, a pole count of ``2N - 2``) stay in ``fit``: these are the ones a
study configuration can be checked against before anything runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from numbers import Integral, Real

import numpy as np

from pantobench.plant.validate import InputError

#: String forms a constraint list may hold.
STRING_FORMS = ("boolean", "array-like")


@dataclass(frozen=True)
class Interval:
    """A real or integer interval.

    Parameters
    ----------
    kind : {numbers.Real, numbers.Integral}
        ``Real`` accepts any finite real number (not a bool), ``Integral``
        only integers.
    left, right : float or None
        Bounds; ``None`` is unbounded on that side.
    closed : {"left", "right", "both", "neither"}
        Which bounds belong to the interval.
    """

    kind: type
    left: float | None
    right: float | None
    closed: str = "both"

    def __post_init__(self):
        if self.kind not in (Real, Integral):
            raise TypeError(f"Interval kind must be numbers.Real or numbers.Integral, "
                            f"got {self.kind!r}")
        if self.closed not in ("left", "right", "both", "neither"):
            raise ValueError(f"Interval closed must be left, right, both or neither, "
                             f"got {self.closed!r}")

    def accepts(self, value) -> bool:
        """Whether ``value`` lies in the interval (and is of its kind)."""
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, self.kind):
            return False
        v = float(value)
        if not math.isfinite(v):
            return False
        if self.left is not None:
            if v < self.left or (v == self.left and self.closed in ("right", "neither")):
                return False
        if self.right is not None:
            if v > self.right or (v == self.right and self.closed in ("left", "neither")):
                return False
        return True

    def __str__(self) -> str:
        what = "an integer" if self.kind is Integral else "a number"
        if self.right is None and self.left is not None:  # the common half-bounded forms
            return f"{what} {'>=' if self.closed in ('left', 'both') else '>'} {self.left:g}"
        if self.left is None and self.right is not None:
            return f"{what} {'<=' if self.closed in ('right', 'both') else '<'} {self.right:g}"
        lo = "-inf" if self.left is None else f"{self.left:g}"
        hi = "inf" if self.right is None else f"{self.right:g}"
        left = "[" if self.left is not None and self.closed in ("left", "both") else "("
        right = "]" if self.right is not None and self.closed in ("right", "both") else ")"
        return f"{what} in {left}{lo}, {hi}{right}"


@dataclass(frozen=True)
class Options:
    """One of a fixed set of strings or numbers.

    Parameters
    ----------
    values : tuple of str or float
        The admissible values; a string matches only a string, a number only
        a number (never a bool).
    """

    values: tuple

    def accepts(self, value) -> bool:
        """Whether ``value`` is one of :attr:`values`."""
        if isinstance(value, (bool, np.bool_)):
            return False
        return any(isinstance(value, str) == isinstance(v, str) and value == v
                   for v in self.values)

    def __str__(self) -> str:
        return "one of " + ", ".join(repr(v) for v in self.values)


#: Common intervals.
POSITIVE = Interval(Real, 0.0, None, closed="neither")
NON_NEGATIVE = Interval(Real, 0.0, None, closed="left")
SEED = Interval(Integral, 0, None, closed="left")


def _accepts(form, value) -> bool:
    if form is None:
        return value is None
    if form == "boolean":
        return isinstance(value, (bool, np.bool_))
    if form == "array-like":
        return isinstance(value, (list, tuple, np.ndarray))
    if isinstance(form, type):
        return isinstance(value, form)
    return form.accepts(value)


def _describe(form) -> str:
    if form is None:
        return "None"
    if form == "boolean":
        return "True or False"
    if form == "array-like":
        return "a list or array"
    if isinstance(form, type):
        return f"a {form.__name__}"
    return str(form)


def _valid_form(form) -> bool:
    return (form is None or form in STRING_FORMS or isinstance(form, (Interval, Options, type)))


def check_declaration(cls) -> list[str]:
    """Problems with ``cls._parameter_constraints`` (empty list: complete and well-formed).

    Parameters
    ----------
    cls : type
        An estimator class with ``_param_names()``.

    Returns
    -------
    list of str
        Parameters without a declaration, declarations of no parameter and
        forms this module does not know.
    """
    declared = cls.__dict__.get("_parameter_constraints")
    if declared is None:  # inherited declarations count when the signature is inherited too
        declared = getattr(cls, "_parameter_constraints", None)
    if not isinstance(declared, dict):
        return [f"{cls.__name__} declares no _parameter_constraints dict"]
    names = cls._param_names()
    out = [f"parameter {n!r} has no constraint" for n in names if n not in declared]
    out += [f"constraint for {k!r}, which is not a parameter" for k in declared if k not in names]
    for key, forms in declared.items():
        if not isinstance(forms, list) or not forms or not all(map(_valid_form, forms)):
            out.append(f"constraint for {key!r} must be a non-empty list of forms, got {forms!r}")
    return out


def validate_params(cls, params: dict) -> None:
    """Check ``params`` against ``cls._parameter_constraints``.

    A parameter without a declaration is not checked here (the conformance
    suite reports it); a class without any declaration is not checked at all.

    Parameters
    ----------
    cls : type
        The estimator class.
    params : dict
        Parameter name -> value.

    Raises
    ------
    plant.validate.InputError
        A ``ValueError``: one line naming the first invalid parameter, what
        it may be and what it is.
    """
    declared = getattr(cls, "_parameter_constraints", None) or {}
    for key, value in params.items():
        forms = declared.get(key)
        if forms is None or any(_accepts(f, value) for f in forms):
            continue
        allowed = " or ".join(_describe(f) for f in forms)
        raise InputError(f"{key} must be {allowed}, got {_show(value)} "
                         f"({cls.__name__} parameter)")


def _show(value) -> str:
    """A value as a user wrote it: plain numbers, no numpy reprs."""
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        value = value.item()
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."
