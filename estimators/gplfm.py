"""Gaussian-process latent force model (GPLFM): Kalman filter + RTS smoother.

Method
------
The force deviation ``p = P - F0`` is a zero-mean Gaussian process with a
Matérn covariance (smoothness ``nu`` = 3/2 or 5/2, length scale ``ℓ``,
standard deviation ``σ_f``). A Matérn process has an exact state-space form
(Hartikainen & Särkkä 2010) with ``λ = sqrt(2 nu) / ℓ``::

    nu = 3/2:  g = [p, p'],        g' = [[0, 1], [-λ², -2λ]] g + [0; 1] w,
               E[w w'] = 4 λ³ σ_f² δ
    nu = 5/2:  g = [p, p', p''],   g' = [[0, 1, 0], [0, 0, 1], [-λ³, -3λ², -3λ]] g
               + [0; 0; 1] w,      E[w w'] = (16/3) λ⁵ σ_f² δ

appended to the pantograph states ``x`` (relative to static equilibrium),
the force driving the chain through ``B``; the joint model is discretised
exactly at ``dt`` (matrix exponential, Van Loan for the process noise). The
measurements are the two top-mass accelerations, ``z = C x + D p`` with white
noise. With a sensor (tag ``uses_sensor``) the model also carries its
anti-alias filter on both channels (the measured channels are the filter
outputs, the chain discretised exactly with the Matérn force,
:mod:`estimators._kalman_model`) and the noise is the data sheet's
(``noise_rms²`` + ``q²/12``) unless ``acc_noise_std`` is given (0.05 m/s²
without a sensor). The Matérn model is mean-reverting (its poles are
at ``-λ``), so the augmented pair is observable without a dummy
measurement (checked in the tests by the PBH rank at every eigenvalue).

Why the dummy anyway: observable is not well determined. The force's slow
part reaches the accelerations through a double zero at s = 0, and the
Matérn prior leaves it free (flat power below ``1/ℓ``), so without a dummy
the smoothed estimate wanders slowly (a nearly linear trend over the window),
the more so the higher the sample rate: a finer sampling weighs the mid-band
accelerations more and the free slow part less. The same dummy row as
``akf`` (``dummy_force``, 200 N / ``k_N``) pins the slow part in the
smoother; it is not in the likelihood, whose pair needs none.

The hyperparameters ``(ℓ, σ_f)`` are fitted by maximum likelihood on a
training record: the exact innovation log-likelihood of the accelerations
under the wide prior below (steady-state filter plus its closed-form prior
correction, :func:`estimators._kalman_filter.log_likelihood`), maximised over
``(log ℓ, log σ_f)`` from the best point of a fixed coarse grid by
:func:`estimators._tuning.maximise` (deterministic, the grid-scaled L-BFGS-B
that ``"record"`` tuning uses too, capped at
:data:`TRAINING_MAX_EVALUATIONS` likelihoods, a warning when the maximum is
on a bound; bounds ``ℓ`` in ``[2 dt, 10 s]``, ``σ_f`` in ``[0.1, 1e4] N``).
The noise std is fixed (a property of the sensor, not of the force). With
``training=None`` the record is
``synthetic_training(model, dt, seed=training_seed, sensor=sensor)``: it is
measured through the same sensor (anti-alias filter, noise) and starts in
motion, like the records the estimator is scored on. Either hyperparameter
can be fixed instead by passing it.

``tuning="record"`` maximises the same likelihood on the accelerations of
each record passed to ``estimate`` instead (its first ``tuning_segment_s``
= 8 s), warm-started from the training fit
(:meth:`GaussianProcessLatentForce.tune`). A maximum on a bound warns once,
naming it, and is used; a record shorter than 1 s is refused
(:data:`pantobench.estimators._tuning.MIN_TUNING_S`).

The record starts whenever the logger is switched on: the prior of the first
sample is the stationary covariance of the joint model (the Matérn force is
stationary, so this is the distribution of the state at a random instant in
operation under the model). The estimate is the RTS-smoothed ``p``
(offline) from that prior, computed exactly as the steady-state smoother
plus a closed-form correction for the prior (``method="fast"``, see
:mod:`estimators._kalman_smoother`); ``method="filterpy"`` runs filterpy's
loop from the same prior and ``rts_smoother`` on the same model.

Offsets
-------
Offsets follow the data sheet, as in every estimator here
(:mod:`pantobench.estimators._offsets`): with ``bias_corner="auto"`` (the
default) the model carries one random-walk offset state per channel, as
``akf-rts`` (:mod:`pantobench.estimators._kalman_model` says what is
identifiable), when the told sensor states a zero-g offset
(``sensor.zero_g_offset > 0``), and none otherwise; a number forces them,
``None`` leaves them out. The hyperparameters are fitted by the likelihood
of the same model. Their wide prior is
:data:`estimators._kalman_model.BIAS_PRIOR_STD` (10 m/s², about 1 g): a
narrower one pulled the estimate of a 0.5 m/s² offset toward zero (1.22x
the offset-free score at 300 km/h with 1 m/s²; unchanged at 10 m/s²).

Why the data sheet decides here too: the states cost most where the sensor
is best. The force above the training band (at 300 km/h, tens of newtons
between 20 and 250 Hz), which the fitted Matérn prior all but forbids, is to
the model nearly impossible, so the smoother weighs its accelerations
heavily; a constant over a record of a few seconds is not orthogonal to
them, and the smoothed offsets take a share, which leaves a slow trend in
the force. The lower the noise density (a higher rate at the same
per-sample noise, or a quieter sensor), the larger the share: without
offset states a better sensor scores better, with them worse
(``benchmarks/bench_rate.py`` splits the smoothed head offset by the
acceleration band it comes from and sweeps rate and noise). That is the
whole of the rate dependence once seen at 2 and 5 kHz: the discretisation
is exact at every rate (filterpy's loop gives the same scores) and the
hyperparameters fitted per rate change nothing (held fixed, the same
trend). A walking offset (0.01 m/s²/√s) is taken by the states only below
a crossover of a few hundredths of a hertz; above it the smoother takes a
head motion as the force that makes it, gain one, whatever the dummy, the
Matérn order or the offset corner (tested), so the walk adds the same
NRMSE for every prior, about 0.005 at 300 km/h, which ``akf-rts`` pays
too (``benchmarks/bench_bias.py``, ``walk_cost``; docs/estimation.md,
section 6, says why no prior refuses it for free).

An AC-coupled (IEPE) sensor is undone on the samples, as in ``akf``, ``uio``
and ``jis`` (:func:`estimators._sensor.undo_ac_coupling`, the coupling's
exact inverse at ``dt``): the model is the DC-coupled front end
(:func:`estimators._sensor.without_ac_coupling`), and its offset states
(always, at :func:`estimators._offsets.offset_corner`: a number given as
``bias_corner``, else :data:`estimators._kalman_model.BIAS_CORNER`) take the
constant the inverse's unknown initial state leaves. The training record is
undone the same way before the likelihood fit, and so is the record
``"record"`` tuning reads. Carrying
the coupling's states in the model instead (as ``akf-rts`` does) was the
earlier design; it scored worse on IEPE records at the higher speeds when
the change was made (one comparison, docs/estimation.md; no benchmark
keeps the old variant). Only first-order couplings are undone
(:func:`estimators._sensor.check_undoable` refuses higher orders at fit).
What the undo costs: it integrates the white noise (a random walk of
intensity ``ω_c² noise_rms² dt`` per s), which the model takes as white;
at low speed, where the force's dynamic part is small, that walk still
shows (``benchmarks/bench_bias.py``, IEPE row). A DC-coupled sensor takes
none of this path: the same model and the samples as they are, bit for bit.

References
----------
Nayek, R., Chakraborty, S., Narasimhan, S. (2019). A Gaussian process latent
force model for joint input-state estimation in linear structural systems.
Mechanical Systems and Signal Processing 128, 497-530.

Hartikainen, J., Särkkä, S. (2010). Kalman filtering and smoothing solutions
to temporal Gaussian process regression models. IEEE MLSP 2010.

Defaults
--------
``nu = 5/2``: the contact force is band-limited (no power above the dropper
and span harmonics), so a twice-differentiable prior fits it better: its
maximised log-likelihood on the training record exceeds that of 3/2 on every
preset, and it scores better on the tuning records (seeds 0, 1, 2).
``acc_noise_std = None``: the noise is the sensor's, a property of the sensor
and not of the force. ``training_seed = 2019`` (the year of the reference) is
distinct from every scoring seed.

``tuning = "training"`` by default: record tuning is much better on some
records and much worse on others (``benchmarks/bench_tuning.py``). The maxima
are interior, so the likelihood surface is sane; the likelihood is simply not
the score: accelerations weigh the force by what the pantograph passes to
them (high frequencies), the NRMSE by its own power (low frequencies), and
the slow wander the Matérn prior causes is invisible to the likelihood.
Record tuning also adds a few tenths of a second to a 20 s record.

The oracle twin (:meth:`~pantobench.estimators.base.ForceEstimator.with_model`)
keeps the fitted ``(ℓ, σ_f)`` (learned on the training record of the nominal
model) and re-designs the joint model, prior and smoother on the given model.

What the variance is
--------------------
``Estimate.variance`` is the smoothed posterior variance of ``p_k = P_k -
F0`` given the whole record, under the model: nominal pantograph exact, the
Matérn force with the fitted ``(ℓ, σ_f)``, its stationary prior at the
switch-on, data-sheet noise. On the scored forces the band is over-cautious
(``benchmarks/bench_coverage.py``): the Matérn prior's spectrum is flat below
``1/ℓ``, so much of its σ_f² lies at 0.02-0.3 Hz, which the accelerations
cannot see (double zero at s = 0) and the posterior therefore keeps, while
the scored forces have no power there (first known failure mode below). The
formula itself is right: on eight 20 s records drawn from its own model
(Matérn 5/2 through ``seed``, 0.05 m/s² noise) the error variance matches
the predicted one to within 30 % and the mean coverage is above 0.9
(tested, ``tests/test_coverage.py``). Under that model almost all of the
error variance lies below 0.5 Hz, so one record's coverage rests on a handful
of independent excursions: read it over many draws.

Assumptions
-----------
Linear nominal model known exactly; white accelerometer noise and the given
sensor's anti-alias filter (an ideal sampler without one); a stationary
force whose spectrum the Matérn prior describes; the record starts in
operation; training data from the same kind of operation as the scored
record; the mean force is the F0 prior.

Known failure modes
-------------------
- The Matérn prior has a flat spectrum below ``1/ℓ``, so it expects force
  power at 0.02-0.3 Hz that a catenary force (band 0.3-20 Hz) does not have;
  there, noise double-integrated through the pantograph becomes a slow
  wander of the estimate (a few N). Linear trends are as invisible as the
  mean (double zero at s = 0). A record switched on in motion has no
  start-up transient to reveal the slow part of the force, so the wander
  is larger near the start.
- Maximum likelihood tunes to the training record: a force spectrum that
  differs (another speed, another catenary) makes the prior wrong.
  ``tuning="record"`` fits the record itself, but by the likelihood of its
  accelerations, which can prefer a prior that scores worse (see Defaults).
  Neither tuning closes the gap to ``akf-rts`` on a flat 0.5-20 Hz force:
  the error is the slow wander below 0.5 Hz, which the accelerations, and so
  the likelihood, cannot see; a prior with less power below the band would.
- The dummy's pull and a record's slow force can nearly cancel: at 300 km/h
  the error common to every noise draw is a slow trend that changes sign
  with ``dummy_force``, so the bias-free score has a sharp minimum in it
  (0.0027 at 125 N, 0.011 at 200 N, 0.030 at 300 N on the replay records of
  ``benchmarks/bench_bias.py``, ``walk_cost``; 0.004 at 200 N on the
  sensors study's), and its lead over ``akf-rts`` there depends on the
  record. The 200 N is ``akf``'s, not tuned on any scored record.
- Model errors, head mass above all, bias the force above the head-suspension
  resonance one for one.
- With the offset states (a data sheet stating a zero-g offset), a sensor
  of low noise density (rates above 1 kHz at the default per-sample noise,
  or a quieter sensor), on a force with much power above the training band
  (300 km/h): the smoothed offsets take a share of the accelerations the
  prior forbids, and the force gets a slow trend ("Offsets" above).
  ``tuning="record"`` (a prior fitted to the record) reduces it; on such a
  sensor ``akf-rts``, whose random-walk prior forbids less, costs less
  (``benchmarks/bench_rate.py``; docs/estimation.md, section 6).
"""

from __future__ import annotations

import itertools
from numbers import Real

import numpy as np

from pantobench.estimators import _kalman, _tuning
from pantobench.estimators._constraints import POSITIVE, SEED, Interval, Options
from pantobench.estimators._kalman_estimator import METHODS, KalmanEstimator
from pantobench.estimators._kalman_model import AugmentedModel, augmented_model
from pantobench.estimators._offsets import AUTO, declared_corner, offset_corner
from pantobench.estimators._sensor import (
    check_undoable,
    undo_ac_coupling,
    without_ac_coupling,
)
from pantobench.estimators.akf import DUMMY_FORCE
from pantobench.estimators.base import TrainingData, check_accelerations
from pantobench.plant import Pantograph
from pantobench.plant.sensors import Accelerometer

#: Seed of the synthetic training record used when ``fit`` gets no training data.
TRAINING_SEED = 2019

#: Coarse start grid of the likelihood maximisation (length scale s, force std N).
_GRID_LENGTH = (0.01, 0.03, 0.1, 0.3)
_GRID_STD = (20.0, 60.0)

#: Cap on likelihood evaluations of the training fit (a fit costs 0.1-0.3 s
#: of CPU per evaluation): enough for the fits of the presets to converge;
#: where the likelihood is a flat ridge the search creeps along it, and the
#: cap stops it at the best point seen.
TRAINING_MAX_EVALUATIONS = 80

#: Names of the hyperparameters (keys of a ``tuning`` dict).
HYPERPARAMETERS = ("length_scale", "force_std")

#: ``tuning="record"``: default segment (s; None = whole record), grid factors
#: around the training fit, cap on likelihood evaluations, L-BFGS-B tolerance.
RECORD_SEGMENT_S = 8.0
RECORD_GRID = (1.0 / 3.0, 3.0)
RECORD_MAX_EVALUATIONS = 14
RECORD_FTOL = 1e-9


def _bounds(dt: float) -> dict:
    """Bounds of the likelihood maximisation: ℓ in [2 dt, 10 s], σ_f in [0.1, 1e4] N."""
    return {"length_scale": (2.0 * dt, 10.0), "force_std": (0.1, 1e4)}


def matern_state_space(nu: float, length_scale: float, force_std: float):
    """State-space form of a Matérn GP.

    Parameters
    ----------
    nu : {1.5, 2.5}
        Smoothness.
    length_scale : float
        Length scale ℓ (s).
    force_std : float
        Standard deviation σ_f (N).

    Returns
    -------
    f : ndarray, shape (r, r)
        Feedback matrix.
    l : ndarray, shape (r, 1)
        Noise input.
    qc : float
        White-noise spectral density.
    """
    if nu == 1.5:
        lam = np.sqrt(3.0) / length_scale
        f = np.array([[0.0, 1.0], [-lam ** 2, -2.0 * lam]])
        qc = 4.0 * lam ** 3 * force_std ** 2
    elif nu == 2.5:
        lam = np.sqrt(5.0) / length_scale
        f = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-lam ** 3, -3.0 * lam ** 2, -3.0 * lam]])
        qc = 16.0 / 3.0 * lam ** 5 * force_std ** 2
    else:
        raise ValueError(f"nu must be 1.5 or 2.5, got {nu!r}")
    l_in = np.zeros((f.shape[0], 1))
    l_in[-1, 0] = 1.0
    return f, l_in, qc


def latent_force_model(model: Pantograph, dt: float, *, nu: float, length_scale: float,
                       force_std: float, acc_noise_std: float | None,
                       sensor: Accelerometer | None = None,
                       prior: bool = False,
                       bias_corner: float | None = None,
                       dummy_std: float | None = None) -> AugmentedModel:
    """Pantograph (+ anti-alias filters) augmented with a Matérn force, discretised exactly.

    ``prior=True`` also returns the wide prior of the first sample: the
    stationary covariance of the joint model (the Matérn force is
    stationary, so this is the distribution of the state of a record switched
    on at a random instant in operation, under the model).

    Parameters
    ----------
    model : Pantograph
        Nominal pantograph.
    dt : float
        Sample time (s).
    nu, length_scale, force_std : float
        The Matérn prior (see :func:`matern_state_space`).
    acc_noise_std : float or None
        Noise std of both channels (m/s²); ``None``: the sensor's data sheet
        (0.05 m/s² without a sensor).
    sensor : Accelerometer, optional
        Its anti-alias filter states go into the model.
    prior : bool
        Also compute the wide prior.
    bias_corner : float or None
        Bandwidth (Hz) of one random-walk offset state per channel; ``None``:
        none (:func:`estimators._kalman_model.augmented_model`).
    dummy_std : float or None
        Std (m) of a dummy zero measurement of the head-suspension
        deflection, as in :mod:`estimators.akf`; ``None``: no dummy row.

    Returns
    -------
    AugmentedModel
    """
    fg, lg, qg = matern_state_space(nu, length_scale, force_std)
    return augmented_model(model, dt, force_a=fg, force_g=lg, force_qc=qg, sensor=sensor,
                           acc_noise_std=acc_noise_std, dummy_std=dummy_std,
                           prior_force=fg if prior else None, bias_corner=bias_corner)


class GaussianProcessLatentForce(KalmanEstimator):
    """Latent force model with a Matérn GP force (offline).

    Hyperparameters by maximum likelihood, then a Kalman filter and RTS
    smoother on the augmented state-space model.

    Parameters
    ----------
    nu : {1.5, 2.5}
        Matérn smoothness.
    length_scale : float or None
        GP length scale ℓ (s); ``None``: maximum likelihood.
    force_std : float or None
        GP standard deviation σ_f (N); ``None``: maximum likelihood.
    acc_noise_std : float or None
        Accelerometer white-noise std, both channels (m/s²), fixed. ``None``:
        from the sensor's data sheet given to ``fit`` (noise and
        quantisation), or 0.05 m/s² without one; a value overrides it.
    training_seed : int
        Seed of ``synthetic_training`` when ``fit`` gets no training data.
    method : {"fast", "filterpy"}
        ``"fast"``: steady-state filter and smoother plus the exact
        correction for the wide prior, compiled loops
        (:mod:`estimators._kalman_smoother`).
        ``"filterpy"``: filterpy's loop and ``rts_smoother`` (slow).
    tuning : {"training", "record"} or dict
        Where ``(ℓ, σ_f)`` come from. ``"training"``: maximum likelihood on
        the training record at ``fit``, kept for every record. ``"record"``:
        maximum likelihood of the accelerations of each record passed to
        ``estimate`` (its first ``tuning_segment_s`` seconds), warm-started
        from the training fit (:meth:`tune`). A dict such as
        ``{"length_scale": 0.03, "force_std": 40.0}`` fixes the values it
        names (s, N); the others are fitted on the training record.
        ``length_scale`` / ``force_std`` given as parameters stay fixed in
        every mode.
    tuning_segment_s : float or None
        Seconds at the start of the record that ``"record"`` tuning uses
        (``None``: the whole record); at least
        :data:`estimators._tuning.MIN_TUNING_S`.
    bias_corner : float, None or "auto"
        Bandwidth (Hz) of the per-channel offset states, as in
        :class:`estimators.akf_rts.AugmentedKalmanSmoother`: ``"auto"``
        (default) carries them when the told sensor's data sheet states a
        zero-g offset; a number forces them, ``None`` leaves them out.
    dummy_force : float or None
        Dummy zero measurement of the head-suspension deflection with std
        ``dummy_force / k_N`` (N; default :data:`estimators.akf.DUMMY_FORCE`,
        200 N, as ``akf``) in the smoother, not in the likelihood; ``None``:
        none (the model without it). See "Why the dummy" above.

    Attributes
    ----------
    length_scale_, force_std_ : float
        Hyperparameters used (fitted or given).
    log_likelihood_ : float
        Innovation log-likelihood of the training accelerations at them
        (NaN when both were given).
    n_evaluations_ : int
        Likelihood evaluations spent by the fit.
    training_fit_ : dict
        ``length_scale``, ``force_std`` from the training record (or fixed):
        the warm start of ``"record"`` tuning.
    kalman_ : estimators._kalman.SteadyStateKalman
        Steady-state design.
    augmented_ : estimators.akf.AugmentedModel
        The joint pantograph + GP model.

    Examples
    --------
    >>> from pantobench.estimators import get
    >>> from pantobench.plant import Pantograph
    >>> from pantobench.plant.sensors import Accelerometer
    >>> est = get("gplfm")()
    >>> est = est.fit(Pantograph.preset("seed"), 1e-3, sensor=Accelerometer())  # doctest: +SKIP
    """

    tags = {  # what differs from base.TAG_DEFAULTS
        "online": False,
        "needs_training": True,
        "uses_sensor": True,
        "reference": "Nayek, Chakraborty & Narasimhan 2019 (MSSP 128)",
    }

    _smoother = True
    _name = "gplfm"
    HYPERPARAMETERS = HYPERPARAMETERS
    RECORD_GRID = RECORD_GRID
    RECORD_MAX_EVALUATIONS = RECORD_MAX_EVALUATIONS
    RECORD_FTOL = RECORD_FTOL
    UNITS = {"length_scale": "s", "force_std": "N"}

    _parameter_constraints = {
        "nu": [Options((1.5, 2.5))], "length_scale": [None, POSITIVE],
        "force_std": [None, POSITIVE], "acc_noise_std": [None, POSITIVE],
        "training_seed": [SEED], "method": [Options(METHODS)],
        "tuning": [Options(_tuning.MODES), dict],
        "tuning_segment_s": [None, Interval(Real, _tuning.MIN_TUNING_S, None, closed="left")],
        "bias_corner": [None, POSITIVE, Options((AUTO,))], "dummy_force": [None, POSITIVE],
    }

    def __init__(self, nu: float = 2.5, length_scale: float | None = None,
                 force_std: float | None = None, acc_noise_std: float | None = None,
                 training_seed: int = TRAINING_SEED, method: str = "fast",
                 tuning="training", tuning_segment_s: float | None = RECORD_SEGMENT_S,
                 bias_corner: float | str | None = AUTO,
                 dummy_force: float | None = DUMMY_FORCE):
        self.nu = nu
        self.length_scale = length_scale
        self.force_std = force_std
        self.acc_noise_std = acc_noise_std
        self.training_seed = training_seed
        self.method = method
        self.tuning = tuning
        self.tuning_segment_s = tuning_segment_s
        self.bias_corner = bias_corner
        self.dummy_force = dummy_force

    # ------------------------------------------------------------------ fit
    def _design(self, model, dt, length_scale, force_std, smoother=True, sensor=None):
        # the likelihood designs (smoother=False) leave the dummy row out: it is not data
        noise = None if self.acc_noise_std is None else float(self.acc_noise_std)
        dummy = (None if self.dummy_force is None or not smoother
                 else float(self.dummy_force) / model.stiffness[-1])
        # an AC coupling is undone on the samples (module docstring, "Offsets"): the model
        # is the DC-coupled front end, its offset states take the constant the undo leaves
        coupled = sensor is not None and bool(sensor.ac_order)
        corner = (offset_corner(self.bias_corner, sensor) if coupled
                  else declared_corner(self.bias_corner, sensor))
        aug = latent_force_model(model, dt, nu=self.nu, length_scale=length_scale,
                                 force_std=force_std, acc_noise_std=noise,
                                 sensor=without_ac_coupling(sensor), prior=True,
                                 bias_corner=corner, dummy_std=dummy)
        return aug, _kalman.SteadyStateKalman.design(aug.f, aug.h, aug.q, aug.r,
                                                     prior=aug.prior, smoother=smoother)

    def _fit(self, model: Pantograph, dt: float, training: TrainingData | None,
             sensor: Accelerometer | None) -> None:
        check_undoable(sensor)
        tuning = self._checked_tuning(dt, sensor)
        fixed_l = None if self.length_scale is None else float(self.length_scale)
        fixed_s = None if self.force_std is None else float(self.force_std)
        if isinstance(tuning, dict):
            fixed_l = tuning.get("length_scale", fixed_l)
            fixed_s = tuning.get("force_std", fixed_s)
        self.n_evaluations_ = 0
        self.log_likelihood_ = float("nan")
        if fixed_l is None or fixed_s is None:
            if training is None:
                from pantobench.estimators.training import synthetic_training

                training = synthetic_training(model, dt, seed=int(self.training_seed),
                                              sensor=sensor)
            acc = undo_ac_coupling(training.acc, sensor, dt)
            fixed_l, fixed_s = self._maximise(model, dt, acc, fixed_l, fixed_s, sensor)
        self.length_scale_ = float(fixed_l)
        self.force_std_ = float(fixed_s)
        self.training_fit_ = {"length_scale": self.length_scale_, "force_std": self.force_std_}
        self._design_on(model, dt, sensor)

    def _design_on(self, model, dt, sensor):
        # (ℓ, σ_f) are learned from the training record and kept; the joint model is the model's
        self.augmented_, self.kalman_ = self._design(model, dt, self.length_scale_,
                                                     self.force_std_, sensor=sensor)
        self.acc_noise_var_ = np.diag(self.augmented_.r)[:2].copy()

    def _maximise(self, model, dt, acc, fixed_l, fixed_s, sensor=None):
        """Maximum likelihood of the training accelerations over the free ones of (ℓ, σ_f).

        :func:`estimators._tuning.maximise` from the coarse grid
        ``_GRID_LENGTH × _GRID_STD`` (no warm start exists before the fit),
        at most :data:`TRAINING_MAX_EVALUATIONS` likelihoods, warning when
        the maximum is on a bound.
        """
        given = {"length_scale": fixed_l, "force_std": fixed_s}
        grids = {"length_scale": _GRID_LENGTH, "force_std": _GRID_STD}
        free = [k for k, v in given.items() if v is None]
        fixed = {k: v for k, v in given.items() if v is not None}
        starts = [dict(zip(free, p, strict=True))
                  for p in itertools.product(*(grids[k] for k in free))]

        def loglik(theta):
            p = dict(fixed, **theta)
            _, ss = self._design(model, dt, p["length_scale"], p["force_std"], smoother=False,
                                 sensor=sensor)
            return ss.log_likelihood(acc)

        fit = _tuning.maximise(loglik, starts[0], {k: _bounds(dt)[k] for k in free},
                               starts=starts, max_evaluations=TRAINING_MAX_EVALUATIONS,
                               ftol=1e-10, units=self.UNITS, who="gplfm")
        self.n_evaluations_ = fit.n_evaluations
        self.log_likelihood_ = fit.log_likelihood
        p = dict(fixed, **fit.values)
        return p["length_scale"], p["force_std"]

    def tune(self, acc) -> dict:
        """Hyperparameters ``estimate`` uses on the record ``acc``.

        :meth:`KalmanEstimator.tune <estimators._kalman_estimator.KalmanEstimator.tune>`
        on the accelerations the design sees: an AC coupling undone
        (:func:`estimators._sensor.undo_ac_coupling`; a causal filter from
        rest, so undoing the record and then taking its leading segment is
        the same as undoing the segment).

        Parameters
        ----------
        acc : array_like, shape (n, 2)
            The record's accelerations (m/s²).

        Returns
        -------
        dict
            As :meth:`KalmanEstimator.tune`.
        """
        if getattr(self, "training_fit_", None) is not None:
            acc = self._measurements(check_accelerations(acc))
        return super().tune(acc)

    # ------------------------------------------- the KalmanEstimator hooks
    def _measurements(self, acc):
        # an AC coupling undone on the samples (module docstring, "Offsets")
        return undo_ac_coupling(acc, self.sensor_, self.dt_)

    def _fitted_hyper(self):
        return getattr(self, "training_fit_", None)

    def _record_free(self):
        # record tuning: the hyperparameters not given as parameters, from the training fit
        free = {k: v for k, v in self.training_fit_.items() if getattr(self, k) is None}
        return free, {k: v for k, v in self.training_fit_.items() if k not in free}

    def _record_bounds(self, free):
        return {k: _bounds(self.dt_)[k] for k in free}

    def _likelihood_design(self, hyper):
        return self._design(self.model_, self.dt_, hyper["length_scale"], hyper["force_std"],
                            smoother=False, sensor=self.sensor_)[1]

    def _record_design(self, hyper):
        return self._design(self.model_, self.dt_, hyper["length_scale"], hyper["force_std"],
                            sensor=self.sensor_)
