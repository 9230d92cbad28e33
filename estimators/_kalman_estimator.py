"""The tune/estimate skeleton shared by the Kalman-family estimators.

``akf`` (and ``akf-rts``) and ``gplfm`` differ in the force model they
augment the pantograph with (a random walk, a Matérn GP) and in what ``fit``
learns, not in how a record is estimated: the ``tuning`` parameter's three
forms, the maximum likelihood of a record's leading segment
(:func:`estimators._tuning.maximise`, warm-started from the fitted values), the
design on the tuned values, and the run of the steady-state filter or
smoother (``method="fast"``, compiled) or of filterpy's loops
(``method="filterpy"``) from the same wide prior. :class:`KalmanEstimator`
holds that once; a subclass states its hyperparameters and three designs.
"""

from __future__ import annotations

import numpy as np

from pantobench.estimators import _tuning
from pantobench.estimators._offsets import check_corner
from pantobench.estimators.base import (
    Estimate,
    ForceEstimator,
    NotFittedError,
    check_accelerations,
)
from pantobench.plant import validate as check

#: Values of the ``method`` parameter.
METHODS = ("fast", "filterpy")


class KalmanEstimator(ForceEstimator):
    """Base of the Kalman-family estimators: ``tuning``, :meth:`tune` and the estimate.

    A subclass sets the class attributes below and implements
    :meth:`_fitted_hyper`, :meth:`_record_free`, :meth:`_likelihood_design`
    and :meth:`_record_design`; its ``fit`` stores ``kalman_`` and
    ``augmented_`` (the design on the fitted hyperparameters).

    Attributes
    ----------
    HYPERPARAMETERS : tuple of str
        Names of the tunable hyperparameters (keys of a ``tuning`` dict).
    RECORD_GRID : tuple of float
        Grid factors around the warm start of ``"record"`` tuning.
    RECORD_MAX_EVALUATIONS : int
        Cap on likelihood evaluations of ``"record"`` tuning.
    RECORD_FTOL : float
        L-BFGS-B tolerance of ``"record"`` tuning (several hyperparameters).
    UNITS : dict
        Unit of each hyperparameter, for the bound warning.
    """

    HYPERPARAMETERS: tuple = ()
    RECORD_GRID: tuple = (1.0,)
    RECORD_MAX_EVALUATIONS = 12
    RECORD_FTOL = 1e-9
    UNITS: dict = {}
    #: Run the RTS smoother after the filter (offline estimators).
    _smoother = False
    #: Name in warnings.
    _name = ""

    # ------------------------------------------------------------ subclass
    def _fitted_hyper(self) -> dict | None:
        """Hyperparameters of the fitted design (natural units), None before ``fit``."""
        raise NotImplementedError

    def _record_free(self) -> tuple[dict, dict]:
        """``(free, fixed)``: warm start of the hyperparameters ``"record"`` tunes, the rest."""
        raise NotImplementedError

    def _record_bounds(self, free: dict) -> dict:
        """Bounds ``name -> (low, high)`` of the free hyperparameters of ``"record"`` tuning."""
        raise NotImplementedError

    def _likelihood_design(self, hyper: dict):
        """The steady-state design whose ``log_likelihood`` ``"record"`` tuning maximises."""
        raise NotImplementedError

    def _record_design(self, hyper: dict):
        """``(augmented model, design)`` that estimates a record at the tuned ``hyper``."""
        raise NotImplementedError

    def _measurements(self, acc: np.ndarray) -> np.ndarray:
        """The accelerations as the design sees them (default: as given)."""
        return acc

    # -------------------------------------------------------------- shared
    def _checked_tuning(self, dt: float, sensor=None):
        """``tuning`` validated (a dict's values as floats); the dt-dependent checks.

        Signs, types and choices are the declared ``_parameter_constraints``,
        checked by ``fit`` before ``_fit``; only what depends on ``dt`` is
        checked here.
        """
        check_corner(self.bias_corner, sensor, dt)
        return _tuning.check_tuning(self.tuning, self.HYPERPARAMETERS)

    def tune(self, acc) -> dict:
        """Hyperparameters ``estimate`` uses on the record ``acc``.

        With ``tuning="record"``: maximum likelihood of the accelerations of
        the record's first ``tuning_segment_s`` seconds over the free
        hyperparameters, from the fitted values (grid: each one times the
        factors of ``RECORD_GRID``), then a bounded search
        (:func:`estimators._tuning.maximise`), at most
        ``RECORD_MAX_EVALUATIONS`` likelihoods. Otherwise the fitted values.
        Nothing is stored: ``estimate`` calls this and stays free of state.

        Parameters
        ----------
        acc : array_like, shape (n, 2)
            The record's accelerations (m/s²).

        Returns
        -------
        dict
            The hyperparameters, ``log_likelihood`` (of the tuning segment;
            NaN when nothing was tuned on the record), ``n_evaluations``,
            ``on_bound`` (the bounds the maximum is on).

        Raises
        ------
        NotFittedError
            Before ``fit``.
        InputError
            If the record is shorter than :data:`estimators._tuning.MIN_TUNING_S`.
        """
        hyper = self._fitted_hyper()
        if hyper is None:
            raise NotFittedError(f"{type(self).__name__} is not fitted: call fit(model, dt) "
                                 f"before tune()")
        out = dict(hyper, log_likelihood=float("nan"), n_evaluations=0, on_bound=())
        if self.tuning != "record":
            return out
        seg = _tuning.tuning_segment(check_accelerations(acc), self.dt_,
                                     _tuning.check_segment(self.tuning_segment_s))
        free, fixed = self._record_free()
        if not free:
            return out

        def loglik(theta):
            return self._likelihood_design(dict(fixed, **theta)).log_likelihood(seg)

        fit = _tuning.maximise(loglik, free, self._record_bounds(free), grid=self.RECORD_GRID,
                               max_evaluations=self.RECORD_MAX_EVALUATIONS,
                               ftol=self.RECORD_FTOL, units=self.UNITS, who=self._name)
        out.update(fit.values, log_likelihood=fit.log_likelihood,
                   n_evaluations=fit.n_evaluations, on_bound=fit.on_bound)
        return out

    def _estimate(self, acc: np.ndarray, static_force: float) -> Estimate:
        ss, aug = self.kalman_, self.augmented_
        if self.tuning == "record":
            aug, ss = self._record_design(self.tune(acc))
        z = np.zeros((acc.shape[0], aug.h.shape[0]))  # the accelerations, then dummy zeros
        z[:, :2] = self._measurements(acc)
        i, n = aug.force_index, aug.n_plant
        if check.choice("method", self.method, METHODS) == "fast":
            # only the states returned: the plant's, then the force
            run = ss.smooth if self._smoother else ss.filter
            x, var = run(z, index=i, columns=[*range(n), i])
            return Estimate(force=static_force + x[:, n],
                            states=x[:, :n], variance=var)
        x_post, p_post, x_s, p_s = ss.reference(z, smoother=self._smoother)
        x, p = (x_s, p_s) if self._smoother else (x_post, p_post)
        return Estimate(force=static_force + x[:, i],
                        states=np.ascontiguousarray(x[:, :n]), variance=p[:, i, i].copy())
