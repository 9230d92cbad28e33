"""Scores of the studies: :mod:`estimators.scoring`, the one metric module, re-exported.

Studies sit above the estimators, so they import the metrics from the
estimators' layer; nothing is defined here.
"""

from estimators.scoring import *  # noqa: F403
from estimators.scoring import __all__  # noqa: F401
