"""Augmented Kalman filter + Rauch-Tung-Striebel smoother (offline).

Method
------
The model of :mod:`estimators.akf` (pantograph states augmented with a
random-walk force deviation ``p = P - F0``, exact discretisation, the two
top-mass accelerations plus a dummy zero measurement of the head-suspension
deflection) followed by the RTS backward pass, so the estimate at sample k
uses the whole record.

With a sensor, the model carries the anti-alias filter's states and the
data sheet's noise, as in :mod:`estimators.akf`. The record starts in
motion: the prior of the first sample is the wide prior of
:mod:`estimators.akf`. The smoothed estimate from that prior is computed
exactly as the steady-state smoother (RTS gain ``G = P_post F' P_prior^-1``
constant, the backward pass an anti-causal LTI filter run vectorised) of the
record corrected by the estimated initial offset, in closed form
(:mod:`estimators._kalman_smoother`): no samples are run differently and none
are skipped. The backward pass carries what the whole record says about the
state back to the start, so the unknown start costs the smoother far less
than the filter. The smoothed force variance is exact, including its rise
towards the filtered value at both ends of the record. ``method="filterpy"``
runs filterpy's ``KalmanFilter`` loop from the same prior and
``rts_smoother`` on the same model.

Told the sensor, the smoother is nearly exact on the EN 50318 replay; not
told, it cannot undo a lag it does not know of (``benchmarks/scenarios.py``
scores both, and a start 2 s before the report window).

Offsets
-------
Offsets follow the data sheet, as in every estimator here
(:mod:`pantobench.estimators._offsets`): with ``bias_corner="auto"`` (the
default) the model carries one random-walk offset state per channel when the
told sensor states a zero-g offset (``sensor.zero_g_offset > 0``), and none
otherwise; a number forces them, ``None`` leaves them out. Offline, the
whole record determines the offsets (:mod:`pantobench.estimators._kalman_model`
says what is identifiable), and a constant offset then leaves the estimate.
Their price is on clean records of a few seconds: a head offset is told from
the force's slow content only by the force prior, so the smoothed offsets
take a share of the motion (about 0.01 m/s² on the head at 300 km/h) and
leave a slow trend in the force. It depends on the speed: on the EN 50318
replay the states cost little at 100-200 km/h (within the spread of noise
draws) and about 3x at 300 km/h (``benchmarks/bench_bias.py`` scores both
variants per speed); on the robustness study's clean records at 0 %
uncertainty they lowered the p95 at 50-150 km/h (the runs with and without
them: 1.2-1.6x) and raised it at 250-300 km/h (2.4-2.9x), and with 5 % or
more of model error they change it by up to about 10 %. No speed rule holds
across scenarios, which is why the data sheet decides; ``bias_corner=0.03``
forces the states on a clean low-speed record. (They help there because
they take the noise's slowest content too, which the smoother would
integrate into a slow force wander; at 300 km/h they take the force's own
slow content: ``bench_bias.py``, ``state_split``.) A walking offset is
taken by the states only below a crossover of a few hundredths of a hertz;
above it the smoother takes a head motion as the force that makes it, so
the walk adds about 0.005 of NRMSE at 300 km/h, as for every ``gplfm``
prior (``bench_bias.py``, ``walk_cost``; docs/estimation.md, section 6). An
AC-coupled sensor has no offset: no offset states, the coupling's states
instead.

References
----------
Rauch, H. E., Tung, F., Striebel, C. T. (1965). Maximum likelihood estimates
of linear dynamic systems. AIAA Journal 3(8), 1445-1450.

Naets, F., Cuadrado, J., Desmet, W. (2015). Stable force identification in
structural dynamics using Kalman filtering and dummy-measurements.
Mechanical Systems and Signal Processing 50-51, 235-248.

Defaults
--------
The same as ``akf`` (``force_rw_std = 50 N/sqrt(s)``, dummy ``200 N / k_N``),
so that the two differ only by the backward pass; see
:mod:`pantobench.estimators.akf` for why.

``tuning = "training"``. ``tuning="record"`` (as in ``akf``, on the first 8 s
of the record) scores about the same on most records and better on a few
(``benchmarks/bench_tuning.py``), but it adds a tenth of a second or more to
a 20 s record, which the robustness study (thousands of records in a
5-minute budget) cannot afford, so the default stays.

The oracle twin (:meth:`~pantobench.estimators.base.ForceEstimator.with_model`)
is that of ``akf`` with the smoother.

What the variance is
--------------------
``Estimate.variance`` is the smoothed posterior variance of ``p_k = P_k -
F0`` given the whole record, under the model of :mod:`estimators.akf`
(nominal pantograph exact, random-walk force, wide prior, data-sheet noise).
The band is over-cautious on the scored forces
(``benchmarks/bench_coverage.py``): the smoother removes most of the filter's
high-frequency error, so what is left of the variance is the random walk's
slow part, which the accelerations cannot see (only the dummy pins it) and
which the scored forces do not have (see :mod:`pantobench.estimators.akf`).

Assumptions and known failure modes
-----------------------------------
As :mod:`estimators.akf`, and: offline only (the whole record is needed);
the last ~1 s of the record is only filtered, not smoothed (the smoothed
variance shows it); a record switched on in motion has no start-up transient
to reveal the force level, so the slow part of the force near the start is
known only through the dummy (time constant 5-14 s with the defaults), so
short records switched on in motion score worse than records started at
rest.
"""

from __future__ import annotations

from pantobench.estimators._offsets import AUTO
from pantobench.estimators.akf import METHODS, AugmentedKalmanFilter

#: ``tuning="record"``: leading segment tuned on (s); offline, so longer than
#: ``akf``'s (the cost is bounded by the evaluation cap and this length).
RECORD_SEGMENT_S = 8.0

__all__ = ["AugmentedKalmanSmoother", "METHODS", "RECORD_SEGMENT_S"]


class AugmentedKalmanSmoother(AugmentedKalmanFilter):
    """Augmented Kalman filter followed by the RTS smoother (offline).

    The filter is :class:`~estimators.akf.AugmentedKalmanFilter` (random-walk
    force, dummy measurement); the smoother runs backwards over the record.

    Parameters
    ----------
    force_rw_std : float
        Random-walk intensity of the force deviation (N/sqrt(s)).
    acc_noise_std : float
        Accelerometer white-noise std, both channels (m/s²).
    dummy_std : float or None
        Std of the dummy zero measurement of the head-suspension deflection
        ``y_N - y_{N-1}`` (m). ``None``: ``200 N / k_N``.
    method : {"fast", "filterpy"}
        ``"fast"``: steady-state filter and smoother plus the exact
        correction for the wide prior, compiled loops
        (:mod:`estimators._kalman_smoother`).
        ``"filterpy"``: filterpy's loop and ``rts_smoother`` (slow).
    tuning : {"training", "record"} or dict
        As :class:`estimators.akf.AugmentedKalmanFilter`.
    tuning_segment_s : float or None
        Seconds at the start of the record that ``"record"`` tuning uses
        (``None``: the whole record; a shorter record is used whole).
    bias_corner : float, None or "auto"
        Bandwidth (Hz) of the per-channel offset states. ``"auto"``
        (default): :data:`estimators._kalman_model.BIAS_CORNER` when the told
        sensor's data sheet states a zero-g offset, none otherwise
        (:func:`estimators._offsets.declared_corner`); a number forces them,
        ``None`` leaves them out.

    Attributes
    ----------
    kalman_ : estimators._kalman.SteadyStateKalman
        The steady-state design (gains, covariances, smoother gain).
    augmented_ : estimators.akf.AugmentedModel
        The augmented model.
    dummy_std_ : float
        The dummy std used (m).

    Examples
    --------
    >>> from pantobench.estimators import get
    >>> from pantobench.plant import Pantograph
    >>> est = get("akf-rts")().fit(Pantograph.preset("seed"), 1e-3)   # doctest: +SKIP
    """

    tags = {  # the rest (uses_prior, uses_sensor, ...) is inherited from akf
        "online": False,
        "reference": "Rauch, Tung & Striebel 1965 (AIAA J 3); Naets et al. 2015 (MSSP 50-51)",
    }

    _smoother = True
    _name = "akf-rts"

    def __init__(self, force_rw_std: float = 50.0, acc_noise_std: float | None = None,
                 dummy_std: float | None = None, method: str = "fast", tuning="training",
                 tuning_segment_s: float | None = RECORD_SEGMENT_S,
                 bias_corner: float | str | None = AUTO):
        super().__init__(force_rw_std=force_rw_std, acc_noise_std=acc_noise_std,
                         dummy_std=dummy_std, method=method, tuning=tuning,
                         tuning_segment_s=tuning_segment_s, bias_corner=bias_corner)
