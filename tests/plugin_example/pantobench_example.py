"""Least-squares inertial correction: an example third-party pantobench estimator.

Method
------
The dynamic force is a fixed linear combination of the two accelerometers,
``P̂ = F0 + w_0 a_{N-1} + w_1 a_N``, with the weights ``w`` fitted by (ridge)
least squares on a training record: the record passed to ``fit``, or a
synthetic one simulated from the nominal model with ``training_seed``. It is
the data-driven cousin of the EN 50317 inertia correction
``P̂ = F0 - m_N a_N`` (where ``w = (0, -m_N)``).

Reference
---------
EN 50317:2012 inertial correction; ordinary least squares. This module is a
template for plugins (see the README section "Writing an estimator"), not a
competitive method.

Assumptions
-----------
The training record has the spectrum of the scored force; the estimator is
memoryless, so it cannot represent the suspension force (a spring force needs
the integrated acceleration).

Known failure modes
-------------------
Below the head-suspension resonance, where the spring carries the force, the
estimate is poor; a training spectrum unlike the scored one biases ``w``.
"""

from __future__ import annotations

from numbers import Integral, Real

import numpy as np

from pantobench.estimators import ForceEstimator
from pantobench.estimators.base import Estimate, Interval
from pantobench.estimators.training import synthetic_training


class LeastSquaresInertia(ForceEstimator):
    """Memoryless least-squares map from the two accelerations to the force.

    Parameters
    ----------
    ridge : float
        Tikhonov weight, relative to the mean diagonal of ``XᵀX`` (>= 0).
    training_seed : int
        Seed of the synthetic training record used when ``fit`` gets none.

    Attributes
    ----------
    weights_ : ndarray, shape (2,)
        Force per unit acceleration of each channel (N per m/s², i.e. kg).
    """

    tags = {
        "online": True,
        "uses_prior": True,
        "needs_training": True,
        "stochastic": False,
        "uses_sensor": True,  # it tunes on a record measured through the sensor
        "reference": "EN 50317 inertial correction, least-squares weights (plugin example)",
    }

    _parameter_constraints = {"ridge": [Interval(Real, 0.0, None, closed="left")],
                              "training_seed": [Interval(Integral, 0, None)]}

    def __init__(self, ridge=0.0, training_seed=1):
        self.ridge = ridge
        self.training_seed = training_seed

    def _fit(self, model, dt, training, sensor):
        if not (np.isfinite(self.ridge) and self.ridge >= 0):
            raise ValueError(f"ridge must be a finite number >= 0, got {self.ridge!r}")
        if training is None:
            # through the sensor it will read, so the weights see its lag and noise
            training = synthetic_training(model, dt, seed=self.training_seed, sensor=sensor)
        x = training.acc - training.acc.mean(axis=0)
        y = training.force - training.force.mean()
        gram = x.T @ x
        gram = gram + self.ridge * np.trace(gram) / 2 * np.eye(2)
        self.weights_ = np.linalg.solve(gram, x.T @ y)

    def _estimate(self, acc, static_force):
        return Estimate(force=static_force + acc @ self.weights_)
