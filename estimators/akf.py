"""Augmented Kalman filter (AKF): the contact force as a random-walk state.

Method
------
The pantograph states ``x`` (2N: positions then velocities of the N masses,
relative to the static equilibrium under F0) are augmented with the force
deviation ``p = P - F0``, modelled as a random walk::

    d/dt [x; p] = [[A, B], [0, 0]] [x; p] + [0; 1] w,   E[w w'] = q δ,
    q = force_rw_std²  (N²/s)

discretised exactly at ``dt`` (Van Loan: the mean propagation is the
zero-order-hold discretisation of ``(A, B)``, the process noise the exact
integral of the random walk through the pantograph). The measurements are
the two top-mass accelerations and a *dummy* measurement::

    z = [a_{N-1}, a_N, 0],   H = [[C, D], [e_N - e_{N-1}, 0]]

the dummy says that the head-suspension deflection ``y_N - y_{N-1}`` is zero
(around its static value) with standard deviation ``dummy_std``.

Why the dummy row: the mean of P is invisible in accelerations (every channel
from P has a double zero at s = 0), so ``[x; p] = [-A^-1 B; 1]`` is an
unobservable mode of the augmented pair at s = 0 (rank 2N of 2N+1); on the
unit circle after discretisation, the Riccati equation then has no stabilising
solution. The dummy row observes the static deflection caused by ``p`` and
makes the pair observable (Naets, Cuadrado & Desmet 2015). It acts as a
high-pass on the force estimate: the looser ``dummy_std``, the lower the
corner (and the slower the filter's slowest pole).

With a sensor (``fit(..., sensor=...)``, tag ``uses_sensor``), the model
also carries the sensor's anti-alias filter on both channels (its states
follow the pantograph's, :mod:`estimators._kalman_model`), the whole chain
discretised exactly (Van Loan), and the measured channels are the filter
outputs: the filter's lag is in the model instead of in the force estimate.
The measurement noise is the data sheet's (``noise_rms²`` plus ``q²/12`` of
the quantisation) unless ``acc_noise_std`` is given. The dummy row stays on
the pantograph's head-suspension deflection. Without a sensor the model is
the pantograph alone with 0.05 m/s² of white noise.

The record starts whenever the logger is switched on, with the pantograph
in motion. The prior of the first sample is wide: the stationary covariance
of the chain when the random walk is replaced by a first-order Gauss-Markov
force of std ``PRIOR_FORCE_STD = 50 N`` with the same intensity
(:func:`random_walk_model`). The estimate is the exact Kalman filter from
that prior, computed as the steady-state filter (gain from the DARE) plus
the exact correction for the prior, one compiled loop over the record
(:mod:`estimators._kalman_filter`); ``method="filterpy"`` runs filterpy's
``KalmanFilter`` predict/update loop from the same prior (slow; for tests
and benchmarks). The estimate is causal.

``tuning="record"`` sets ``force_rw_std`` by maximum likelihood of the
accelerations of the record's first ``tuning_segment_s`` seconds (default
1 s) under :func:`likelihood_model` (:meth:`AugmentedKalmanFilter.tune`).
The estimate after the segment is causal; before the segment's end it
depends on the whole segment through the tuned intensity (the conformance
causality check, which changes a 3 s record after 1.5 s, passes with the 1 s
default). A record shorter than 1 s is refused.

Offsets
-------
``bias_corner`` (Hz) estimates one unknown offset per channel; the default
``"auto"`` does so at :data:`estimators._offsets.BIAS_CORNER` (0.03 Hz) when
the told sensor's data sheet states a zero-g offset (``zero_g_offset > 0``)
and not otherwise (:func:`estimators._offsets.declared_corner`). Not with
offset states, as the smoother ``akf-rts`` does: a causal filter switched on
in motion must learn the offsets from the first seconds, and there an offset on the head channel
is confounded with a force parabola (:mod:`pantobench.estimators._kalman_model`);
while that direction is still uncertain the filter's posterior force
variance stays high and so does its force gain, which lets the accelerometer
noise through at the scored frequencies (not a slow trend) for the seconds
the offsets take to settle; the offsets' bandwidth does not change this,
their prior does. Instead the offsets leave the samples before the filter:
the weighted running mean of each channel over the last
``1 / (2π bias_corner)`` seconds is subtracted
(:func:`estimators._offsets.remove_offsets`, form ``"mean"``; the motion is
bounded, so the true accelerations have no lasting mean). The estimate then
does not depend on a constant offset at all, and follows a walk slower than
the corner.

Why the data sheet decides: this filter is the most offset-sensitive of the
family. A head-channel offset enters the force through the direct feedthrough (m_N
times the offset) and as a trend the loose dummy pulls back only slowly, so
without the estimate a 0.1 m/s² offset (10 mg, inside a common MEMS zero-g
offset) makes the estimate worse than ``P̂ = F0`` on the EN 50318 replay at
50 and 100 km/h (dynamic NRMSE about 13 and 2.4, against 0.28 and 0.17
offset-free; 1.7x at 300 km/h). The price is the motion's own slow
acceleration, which the running mean takes for an offset in the first
seconds and which this filter remembers long (its dummy pulls a spurious
displacement back slowly): on an offset-free sensor with the logger switched
on 2 s before the window, about 1.15-1.6x at 50-150 km/h, 1.25x at 200 km/h
and within 1.04x at 250-300 km/h (the robustness study's scenario, 20
draws); about 4x on the conformance suite's broadband force from 0.3 Hz and
20x on a switch-on 1 s before its window; and its mean strays from F0 by up
to ~30 N on the replay (``benchmarks/bench_settle.py``): a cost only worth
paying on a record that may carry an offset, which is what the data sheet
says. The line form that ``uio`` and ``jis`` use costs this filter more on
the replay
(``benchmarks/bench_bias.py`` prints both per speed). ``Estimate.variance``
is that of the filter on the corrected samples (the offset estimate's error
is not in it).

An AC-coupled sensor (``ac_order > 0``) has no offset, but its coupling in
the model (as the smoother ``akf-rts`` carries it) hides the slow
accelerations that tell a force parabola apart, the same start-up confound
as the offset states, and costs the causal filter more than not being told
the coupling. So the filter undoes the coupling on the samples instead
(:func:`estimators._sensor.undo_ac_coupling`, the exact inverse of the
coupling at ``dt``), is designed on the DC-coupled front end
(:func:`estimators._sensor.without_ac_coupling`), and removes the constant
that the inverse's unknown initial state leaves as it removes an offset, at
``bias_corner`` or :data:`estimators._offsets.BIAS_CORNER`
(:func:`estimators._offsets.offset_corner`). Its cost is that of the
offset estimate (``benchmarks/bench_bias.py``).

Defaults
--------
``force_rw_std = 50 N/sqrt(s)`` and ``dummy_std = 200 N / k_N`` (the
deflection of the head suspension, stiffness ``k_N``, under 200 N), chosen on
the tuning records ``synthetic_training(model, 1e-3, seed=0, 1, 2)`` of the
three presets (never the scoring seeds), with and without a sensor. A 200 N
equivalent is several times the force's standard deviation, so the dummy only pins the drift the
accelerations cannot see; expressing it through ``k_N`` keeps it meaningful
across presets whose head springs differ by a factor 44.

The intensity follows the declared noise: the model's random-walk std is
``force_rw_std × σ / NOISE_REFERENCE``, ``σ`` the declared noise std (the
data sheet's, or ``acc_noise_std``; the mean over the channels), so the ratio
of force to measurement intensity, and with it the filter's bandwidth, stays
the one chosen at 0.05 m/s². The random walk is a bandwidth knob, not a model
of the force: with the intensity held fixed, a noisier sensor lowers the gain
and the filter lags. At the default sensor nothing changes.

``tuning = "training"`` by default: record tuning helps on some records and
makes the filter lag on others (a short segment can pick a low intensity),
and it costs a tenth of a second or more per 20 s record
(``benchmarks/bench_tuning.py``). It stays an option.

What bounds the causal estimate is the anti-alias filter: it delays the
measured accelerations by ``sensor.delay_s``, and a causal estimate of the
force at ``t`` has seen the head's response only through that lag; the
smoother ``akf-rts``, which sees the samples after ``t``, is not bound by it
(``benchmarks/scenarios.py``).

The oracle twin (:meth:`~pantobench.estimators.base.ForceEstimator.with_model`)
keeps ``force_rw_std`` (and a given ``dummy_std``) and re-designs the filter
on the given model; the default dummy, a force (``200 N / k_N``), is
re-derived from that model's ``k_N``.

What the variance is
--------------------
``Estimate.variance`` is the filtered posterior variance of ``p_k = P_k -
F0`` given the accelerations (and dummy zeros) up to sample k, under the
model: the nominal pantograph taken as exact, the random-walk force of
intensity ``force_rw_std²``, the wide prior at switch-on and white noise of
the data-sheet level. It owns neither model error nor a wrong F0. The band is
over-cautious on the scored forces (``benchmarks/bench_coverage.py``): the
random walk puts its uncertainty at low frequency (a 1/f² spectrum), where
the accelerations see nothing and the scored forces have little power, so
the slow part widens the band. σ starts at the switch-on prior and falls to
its steady state over the first seconds.

Assumptions
-----------
Linear nominal model known exactly; white accelerometer noise (the data
sheet's, or ``acc_noise_std``) on both channels; the anti-alias filter of the
given sensor (an ideal sampler without one); the record starts in operation,
its first state drawn from the wide prior; the mean force is the F0 prior.

Known failure modes
-------------------
- The mean and the slow part of P are set by the prior and the dummy, not by
  the data: force content well below the dummy corner (a fraction of a Hz
  with the defaults) is attenuated; a drifting mean is not followed.
- Model errors (head mass above all: the force readout is ``m_N`` times the
  head acceleration plus the suspension force) bias the force at and above
  the head-suspension resonance one for one.
- A random walk is a poor model of a band-limited force: too small a
  ``force_rw_std`` lags the force, too large a one passes accelerometer noise
  times the head mass.
- Accelerometer bias on a sensor that states no zero-g offset (or with
  ``bias_corner=None``): a constant
  offset on the head channel enters the force estimate through the direct
  feedthrough (m_N times the bias) and as a growing trend until the dummy
  pulls it back (see Offsets).
- With the offsets estimated (a sensor stating a zero-g offset, and always
  when told an AC-coupled sensor), on a short record whose force has power
  below about 1 Hz: the running mean takes the motion's slow acceleration for an offset in the
  first seconds (see Offsets for what it costs).
- A bias walk at low speed: at 50 km/h a 0.01 m/s²/√s walk costs about 4x
  (0.32 to 1.34 on the replay); at 100-300 km/h it costs within 1.1x.

References
----------
Lourens, E., Reynders, E., De Roeck, G., Degrande, G., Lombaert, G. (2012).
An augmented Kalman filter for force identification in structural dynamics.
Mechanical Systems and Signal Processing 27, 446-460.

Naets, F., Cuadrado, J., Desmet, W. (2015). Stable force identification in
structural dynamics using Kalman filtering and dummy-measurements.
Mechanical Systems and Signal Processing 50-51, 235-248.

Examples
--------
>>> from pantobench.estimators import get
>>> from pantobench.plant import Pantograph
>>> est = get("akf")().fit(Pantograph.preset("seed"), 1e-3)   # doctest: +SKIP
>>> result = est.estimate(accelerations)                       # doctest: +SKIP
"""

from __future__ import annotations

from numbers import Real

import numpy as np

from pantobench.estimators import _kalman, _tuning
from pantobench.estimators._constraints import POSITIVE, Interval, Options
from pantobench.estimators._kalman_estimator import METHODS, KalmanEstimator
from pantobench.estimators._kalman_model import AugmentedModel, augmented_model, channel_variance
from pantobench.estimators._offsets import AUTO, causal_input, declared_corner
from pantobench.estimators._sensor import (
    DEFAULT_NOISE_RMS,
    check_undoable,
    without_ac_coupling,
)
from pantobench.estimators.base import TrainingData
from pantobench.plant import Pantograph
from pantobench.plant.sensors import Accelerometer

__all__ = ["AugmentedKalmanFilter", "AugmentedModel", "random_walk_model",
           "likelihood_model", "DUMMY_FORCE", "PRIOR_FORCE_STD", "METHODS"]

#: Accelerometer noise std (m/s²) at which ``force_rw_std`` is the model's
#: intensity: the noise of the tuning records (see Defaults).
NOISE_REFERENCE = DEFAULT_NOISE_RMS

#: Dummy-measurement default, as a force: ``dummy_std = DUMMY_FORCE / k_N``.
DUMMY_FORCE = 200.0
#: Std of the force deviation in the wide prior of the first sample (N): the
#: contact force's std in operation is 26-40 N (EN 50318:2002 bands at 250 and
#: 300 km/h); 50 N covers it.
PRIOR_FORCE_STD = 50.0


def random_walk_model(model: Pantograph, dt: float, *, force_rw_std: float,
                      acc_noise_std: float | None, dummy_std: float | None,
                      sensor: Accelerometer | None = None,
                      prior: bool = False,
                      bias_corner: float | None = None) -> AugmentedModel:
    """The AKF model: pantograph (+ anti-alias filters) + random-walk force.

    Parameters
    ----------
    model : Pantograph
        Nominal pantograph.
    dt : float
        Sample time (s).
    force_rw_std : float
        Random-walk intensity of ``p`` (N/sqrt(s)).
    acc_noise_std : float or None
        Accelerometer noise std (m/s²); ``None``: the sensor's data sheet
        (0.05 m/s² without a sensor).
    dummy_std : float or None
        Std of the dummy deflection measurement (m); ``None``: no dummy row
        (the pair is then not observable; for the observability tests).
    sensor : Accelerometer, optional
        Its anti-alias filter states go into the model.
    prior : bool
        Also compute the wide prior (``AugmentedModel.prior``): the stationary
        covariance of the chain when the random walk is replaced by a
        first-order Gauss-Markov force with std :data:`PRIOR_FORCE_STD` and
        the same intensity (correlation time ``2 σ² / q``: over times short
        against it the two forces have the same increments).
    bias_corner : float or None
        Bandwidth (Hz) of one random-walk offset state per channel; ``None``:
        no offset states (:func:`estimators._kalman_model.augmented_model`).

    Returns
    -------
    AugmentedModel
    """
    q = float(force_rw_std) ** 2
    tau = 2.0 * PRIOR_FORCE_STD ** 2 / q
    return augmented_model(model, dt, force_a=[[0.0]], force_g=[[1.0]], force_qc=q,
                           sensor=sensor, acc_noise_std=acc_noise_std, dummy_std=dummy_std,
                           prior_force=[[-1.0 / tau]] if prior else None,
                           bias_corner=bias_corner)


def likelihood_model(model: Pantograph, dt: float, *, force_rw_std: float,
                     acc_noise_std: float | None,
                     sensor: Accelerometer | None = None,
                     bias_corner: float | None = None) -> AugmentedModel:
    """The model whose likelihood ``tuning="record"`` maximises over ``force_rw_std``.

    The accelerations alone cannot see a random walk's mean (the pair is not
    detectable without the dummy row), and the dummy row is not data: its
    zeros would add a likelihood of the deflection instead of the record's.
    So the likelihood is that of the accelerations under the model of the
    wide prior, the first-order Gauss-Markov force of std
    :data:`PRIOR_FORCE_STD` with the random walk's intensity (the same
    increments over times short against ``2 σ² / q``), stationary from the
    first sample, without the dummy row.

    Parameters
    ----------
    model : Pantograph
        Nominal pantograph.
    dt : float
        Sample time (s).
    force_rw_std : float
        Random-walk intensity whose likelihood is wanted (N/sqrt(s)).
    acc_noise_std : float or None
        Noise std of both channels (m/s²); ``None``: the sensor's data sheet.
    sensor : Accelerometer, optional
        Its anti-alias filter states go into the model.
    bias_corner : float or None
        Offset states as in :func:`random_walk_model` (observable from the
        accelerations alone, so the pair stays detectable without the dummy).

    Returns
    -------
    AugmentedModel
        With its stationary prior (the offsets' part: ``BIAS_PRIOR_STD``).
    """
    q = float(force_rw_std) ** 2
    pole = [[-q / (2.0 * PRIOR_FORCE_STD ** 2)]]
    return augmented_model(model, dt, force_a=pole, force_g=[[1.0]], force_qc=q,
                           sensor=sensor, acc_noise_std=acc_noise_std, dummy_std=None,
                           prior_force=pole, bias_corner=bias_corner)


#: Names of the hyperparameters (keys of a ``tuning`` dict).
HYPERPARAMETERS = ("force_rw_std", "dummy_std")

#: ``tuning="record"``: leading segment tuned on (s) for ``akf`` (half a 2 s
#: record, so a conformance record's second half is estimated causally),
#: grid factors around the start, cap on likelihood evaluations, tolerance,
#: bounds of ``force_rw_std`` (N/sqrt(s)).
RECORD_SEGMENT_S = 1.0
RECORD_GRID = (0.25, 4.0)
RECORD_MAX_EVALUATIONS = 12
RECORD_FTOL = 1e-9
RW_BOUNDS = (1.0, 1e4)


class AugmentedKalmanFilter(KalmanEstimator):
    """Augmented Kalman filter with a random-walk force (causal).

    The state is augmented with the force deviation; a dummy head-suspension
    deflection measurement keeps the augmented model observable.

    Parameters
    ----------
    force_rw_std : float
        Random-walk intensity of the force deviation (N/sqrt(s)) at the
        reference noise :data:`NOISE_REFERENCE` (0.05 m/s²); the model's
        intensity is ``force_rw_std`` times the declared noise std over it
        (see Defaults).
    acc_noise_std : float or None
        Accelerometer white-noise std, both channels (m/s²). ``None``: from
        the sensor's data sheet given to ``fit`` (noise and quantisation), or
        0.05 m/s² without one; a value overrides the data sheet.
    dummy_std : float or None
        Std of the dummy zero measurement of the head-suspension deflection
        ``y_N - y_{N-1}`` (m). ``None``: ``200 N / k_N``.
    method : {"fast", "filterpy"}
        ``"fast"``: the steady-state filter plus the exact correction for the
        wide prior, in one compiled loop (:mod:`estimators._kalman_filter`).
        ``"filterpy"``: filterpy's predict/update loop from the same prior
        (same result, slow).
    tuning : {"training", "record"} or dict
        Where the hyperparameters come from. ``"training"``: the parameters
        ``force_rw_std`` and ``dummy_std`` as given (their defaults were
        chosen on training records). ``"record"``: ``force_rw_std`` by maximum
        likelihood of the accelerations of the first ``tuning_segment_s``
        seconds of each record passed to ``estimate``
        (:func:`likelihood_model`, warm start ``force_rw_std``, :meth:`tune`);
        the dummy stays. A dict such as ``{"force_rw_std": 80.0}`` fixes the
        values it names (N/sqrt(s), m) over the parameters.
    tuning_segment_s : float or None
        Seconds at the start of the record that ``"record"`` tuning uses
        (``None``: the whole record; a shorter record is used whole); at
        least :data:`estimators._tuning.MIN_TUNING_S`. For ``akf`` the
        estimate after the segment is causal; before its end it depends on
        the whole segment through the tuned intensity.
    bias_corner : float, None or "auto"
        Unknown channel offsets (see "Offsets" above): the forgetting corner
        (Hz) of their causal running-mean estimate, so that a walk slower
        than it is followed; ``None``: offsets not estimated. ``"auto"``
        (default): :data:`estimators._offsets.BIAS_CORNER` (0.03 Hz, the
        bandwidth the offline estimators' offset states use) when the told
        sensor states a zero-g offset, else none.

    Attributes
    ----------
    kalman_ : estimators._kalman.SteadyStateKalman
        The design (steady-state gain, covariances, prior, start-up gains).
    augmented_ : AugmentedModel
        The augmented model (with the sensor's anti-alias states if given one;
        an AC coupling's states only in the smoother's, see "Offsets").
    dummy_std_ : float
        The dummy std used (m).
    acc_noise_var_ : ndarray, shape (2,)
        Measurement-noise variance assumed per channel (m²/s⁴).
    hyper_ : dict
        ``force_rw_std`` and ``dummy_std`` of the fitted design (the warm
        start of ``"record"`` tuning).
    dummy_from_model_ : bool
        The dummy std is the default ``200 N / k_N`` of the model designed on
        (re-derived by :meth:`with_model`), not a given value.
    """

    tags = {  # what differs from base.TAG_DEFAULTS
        "uses_sensor": True,
        "reference": "Lourens et al. 2012 (MSSP 27); Naets, Cuadrado & Desmet 2015 (MSSP 50-51)",
    }

    _smoother = False
    _name = "akf"
    #: The causal filter's offset estimate (:func:`estimators._offsets.offset_estimate`):
    #: the weighted mean, which costs this filter less than the line
    #: (``benchmarks/bench_bias.py`` measures both).
    _offset_form = "mean"
    HYPERPARAMETERS = HYPERPARAMETERS
    RECORD_GRID = RECORD_GRID
    RECORD_MAX_EVALUATIONS = RECORD_MAX_EVALUATIONS
    RECORD_FTOL = RECORD_FTOL
    UNITS = {"force_rw_std": "N/sqrt(s)"}

    _parameter_constraints = {
        "force_rw_std": [POSITIVE], "acc_noise_std": [None, POSITIVE],
        "dummy_std": [None, POSITIVE], "method": [Options(METHODS)],
        "tuning": [Options(_tuning.MODES), dict],
        "tuning_segment_s": [None, Interval(Real, _tuning.MIN_TUNING_S, None, closed="left")],
        "bias_corner": [None, POSITIVE, Options((AUTO,))],
    }

    def __init__(self, force_rw_std: float = 50.0, acc_noise_std: float | None = None,
                 dummy_std: float | None = None, method: str = "fast", tuning="training",
                 tuning_segment_s: float | None = RECORD_SEGMENT_S,
                 bias_corner: float | str | None = AUTO):
        self.force_rw_std = force_rw_std
        self.acc_noise_std = acc_noise_std
        self.dummy_std = dummy_std
        self.method = method
        self.tuning = tuning
        self.tuning_segment_s = tuning_segment_s
        self.bias_corner = bias_corner

    def _fit(self, model: Pantograph, dt: float, training: TrainingData | None,
             sensor: Accelerometer | None) -> None:
        if not self._smoother:  # the smoother carries the coupling's states: any order
            check_undoable(sensor)
        tuning = self._checked_tuning(dt, sensor)
        dummy = None if self.dummy_std is None else float(self.dummy_std)
        hyper = {"force_rw_std": float(self.force_rw_std), "dummy_std": dummy}
        if isinstance(tuning, dict):
            hyper.update(tuning)
        # a default dummy is a force (200 N / k_N): with_model re-derives it from its model
        self.dummy_from_model_ = hyper["dummy_std"] is None
        self.hyper_ = hyper
        self._design_on(model, dt, sensor)

    def _design_on(self, model, dt, sensor):
        # the intensities (given, or set by a tuning dict) stay; the design is the model's
        dummy = DUMMY_FORCE / model.stiffness[-1] if self.dummy_from_model_ else \
            self.hyper_["dummy_std"]
        self.hyper_ = {"force_rw_std": self.hyper_["force_rw_std"], "dummy_std": dummy}
        self.augmented_, self.kalman_ = self._design(model, dt, sensor, **self.hyper_)
        self.dummy_std_ = dummy
        self.acc_noise_var_ = np.diag(self.augmented_.r)[:2].copy()

    def _noise_scale(self, sensor) -> float:
        """Declared noise std over the reference :data:`NOISE_REFERENCE` (see Defaults)."""
        r = None if self.acc_noise_std is None else float(self.acc_noise_std)
        return float(np.sqrt(np.mean(channel_variance(sensor, r)))) / NOISE_REFERENCE

    def _design(self, model, dt, sensor, *, force_rw_std, dummy_std):
        r = None if self.acc_noise_std is None else float(self.acc_noise_std)
        force_rw_std = force_rw_std * self._noise_scale(sensor)
        # offset and AC-coupling states in the smoother's model only; the filter
        # undoes the coupling and removes the offsets from the samples (module docstring)
        smoother = self._smoother
        aug = random_walk_model(model, dt, force_rw_std=force_rw_std, acc_noise_std=r,
                                dummy_std=dummy_std, prior=True,
                                sensor=sensor if smoother else without_ac_coupling(sensor),
                                bias_corner=declared_corner(self.bias_corner, sensor)
                                if smoother else None)
        return aug, _kalman.SteadyStateKalman.design(aug.f, aug.h, aug.q, aug.r,
                                                     prior=aug.prior, smoother=self._smoother)

    # ------------------------------------------- the KalmanEstimator hooks
    def _fitted_hyper(self):
        return getattr(self, "hyper_", None)

    def _record_free(self):
        # record tuning: force_rw_std by the likelihood of the record, the dummy stays
        return {"force_rw_std": self.hyper_["force_rw_std"]}, {}

    def _record_bounds(self, free):
        return {"force_rw_std": RW_BOUNDS}

    def _likelihood_design(self, hyper):
        r = None if self.acc_noise_std is None else float(self.acc_noise_std)
        aug = likelihood_model(self.model_, self.dt_,
                               force_rw_std=hyper["force_rw_std"] * self._noise_scale(self.sensor_),
                               acc_noise_std=r, sensor=self.sensor_,
                               bias_corner=declared_corner(self.bias_corner, self.sensor_))
        return _kalman.SteadyStateKalman.design(aug.f, aug.h, aug.q, aug.r, prior=aug.prior,
                                                smoother=False)

    def _record_design(self, hyper):
        return self._design(self.model_, self.dt_, self.sensor_,
                            force_rw_std=hyper["force_rw_std"], dummy_std=hyper["dummy_std"])

    def _measurements(self, acc):
        # the filter undoes an AC coupling on the samples and removes the
        # offsets' running mean before it sees them (module docstring, "Offsets")
        if self._smoother:
            return acc
        return causal_input(acc, self.sensor_, self.dt_, self.bias_corner, self._offset_form)
