"""What the feedthrough-decoupling estimators ``uio`` and ``jis`` share around their designs.

Both learn nothing from data: ``fit`` checks what depends on the sample time
(the leak's ``corner`` and the offsets' ``bias_corner`` below the Nyquist
rate; signs and types are their declared ``_parameter_constraints``, which
:meth:`~estimators.base.ForceEstimator.fit` checks first) and designs on the
model (``_design_on``, which :meth:`~estimators.base.ForceEstimator.with_model`
reuses for the oracle twin). Both estimate the same way: the accelerations
with an AC coupling undone and the lag compensated (:meth:`_input`) through
the designed filter, then the least-squares removal of the switch-on state
along the marginal pair (:meth:`_corrected`, :mod:`estimators._decoupling`).
The accelerometer offsets leave before the filter (:mod:`estimators._offsets`).
"""

from __future__ import annotations

import numpy as np

from pantobench.estimators._decoupling import startup_correction, startup_responses
from pantobench.estimators._lag import compensate
from pantobench.estimators._offsets import causal_input, check_corner
from pantobench.estimators._sensor import check_undoable
from pantobench.estimators.base import ForceEstimator, TrainingData
from pantobench.plant import Pantograph
from pantobench.plant import validate as check
from pantobench.plant.sensors import Accelerometer


class DecouplingEstimator(ForceEstimator):
    """Base of ``uio`` and ``jis``: ``corner`` and ``bias_corner`` checked, design on the model."""

    #: The observers' offset estimate (:func:`estimators._offsets.offset_estimate`):
    #: the line fit, which costs them less than the mean
    #: (``benchmarks/bench_bias.py`` measures both).
    _offset_form = "line"

    def _fit(self, model: Pantograph, dt: float, training: TrainingData | None,
             sensor: Accelerometer | None) -> None:
        check.below_nyquist("corner", float(self.corner), dt)
        check_undoable(sensor)
        check_corner(self.bias_corner, sensor, dt)
        self._design_on(model, dt, sensor)

    def _input(self, acc: np.ndarray) -> np.ndarray:
        """The accelerations the filter sees: AC coupling undone, offsets out, lag compensated.

        The offsets' causal estimate is the line fit
        (:func:`estimators._offsets.offset_estimate`), at ``bias_corner`` (or
        the default corner for the constant an undone AC coupling leaves;
        none without either, :func:`estimators._offsets.offset_corner`).
        """
        acc = causal_input(acc, self.sensor_, self.dt_, self.bias_corner, self._offset_form)
        return compensate(acc, self.lead_alpha_)

    def _corrected(self, p: np.ndarray, start) -> np.ndarray:
        """The force deviation ``p`` without the switch-on state.

        Parameters
        ----------
        p : ndarray, shape (n,)
            The filter's force deviation.
        start : tuple or None
            ``(Φ, h)``: the filter's sampled transition and force readout, for
            the switch-on regressors along the marginal pair; ``None``: the
            start is not estimated.

        Returns
        -------
        ndarray, shape (n,)
        """
        if start is None:
            return p
        return startup_correction(p, startup_responses(start[0], start[1], self.chain_, p.size,
                                                       self.dt_))
