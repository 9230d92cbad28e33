"""Transitional aliases of :mod:`plant.validate` under the plant's former names
(``finite``/``positive``/``non_negative`` returning arrays)."""

from .validate import InputError, choice
from .validate import finite_array as finite
from .validate import non_negative_array as non_negative
from .validate import positive_array as positive

__all__ = ["InputError", "choice", "finite", "non_negative", "positive"]
