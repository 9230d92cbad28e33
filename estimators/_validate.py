"""Transitional aliases of :mod:`plant.validate` under the estimators' former names
(``option`` is :func:`plant.validate.choice`)."""

from plant.validate import (
    InputError,
    below_nyquist,
    bounded,
    integer,
    interval,
    non_negative,
    positive,
    real,
)
from plant.validate import choice as option

__all__ = ["InputError", "below_nyquist", "bounded", "integer", "interval", "non_negative",
           "option", "positive", "real"]
