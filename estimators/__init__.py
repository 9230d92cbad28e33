"""Contact-force estimators behind one contract (see :mod:`estimators.base`).

``estimators.check_estimator`` is the conformance suite's entry point
(:mod:`estimators.checks`); it is imported on first use, so importing the
estimators does not load the suite.
"""

from pantobench.estimators.base import Estimate, ForceEstimator, NotFittedError, TrainingData
from pantobench.estimators.registry import PluginError, available, get, names, register, source

__all__ = [
    "Estimate", "ForceEstimator", "NotFittedError", "PluginError", "TrainingData",
    "available", "check_estimator", "get", "names", "register", "source",
]


def __getattr__(name: str):
    if name == "check_estimator":
        from pantobench.estimators.checks import check_estimator

        return check_estimator
    raise AttributeError(f"module 'estimators' has no attribute {name!r}")
