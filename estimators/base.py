"""The estimator contract every contact-force estimator follows.

In the manner of scikit-learn: ``__init__`` stores its keyword parameters
unchanged and does nothing else; ``fit(model, dt, training=None,
sensor=None)`` does the design work and sets attributes ending in ``_``;
``estimate(acc, static_force=F0)`` returns an :class:`Estimate`.

The sensor is part of the model. ``sensor`` is a
:class:`plant.sensors.Accelerometer` describing the measurement chain as its
data sheet states it: sample rate, anti-alias filter (order, cut-off) and
noise level, and its zero-g offset bound ``zero_g_offset`` (whether the
record may carry offsets at all). Its ``bias`` and ``bias_walk`` are *not*
known to a real user and estimators must not use them. An estimator that can
use the description says so with the tag ``uses_sensor`` and documents what
it does with it (e.g. the anti-alias filter's states in its model); without
a sensor, estimators assume an ideal sampler with their own noise level.

Capabilities are class-level ``tags`` (see :data:`TAG_DEFAULTS`), merged over
the class hierarchy: a subclass states only the tags it changes.

The oracle twin: ``with_model(model)`` returns a fitted copy re-designed on
another pantograph (in a study, the drawn true one) with the same learned
hyperparameters. ``fit`` is therefore split in two steps: ``_fit`` validates
the parameters and learns what the data say (PSO poles, noise intensities,
Matérn length scale ...), then calls ``_design_on(model, dt, sensor)``, which
derives everything that depends on the model (gains, covariances, filters).
``with_model`` runs only ``_design_on``, on a shallow copy, so
``with_model(nominal)`` reproduces the fitted estimator bit for bit. An
estimator that does not override ``_design_on`` (third-party classes written
before the twin) raises ``NotImplementedError`` from ``with_model``: refitting
on the true model instead would let it tune on data simulated from the truth,
which is not the twin; a study records its twin columns as NaN.
"""

from __future__ import annotations

import copy
import inspect
from dataclasses import dataclass

import numpy as np

from pantobench.estimators import _constraints
from pantobench.estimators._constraints import Interval, Options  # noqa: F401  (declarations of subclasses)
from pantobench.plant import Pantograph
from pantobench.plant import validate as check
from pantobench.plant.sensors import Accelerometer

#: Capability tags and their meaning; every estimator class overrides some.
TAG_DEFAULTS: dict[str, object] = {
    "online": True,  # causal: the estimate at k uses samples <= k only
    "uses_prior": True,  # the mean force comes from the static-force prior F0
    "needs_training": False,  # fit() tunes on training data (simulated if not given)
    "stochastic": False,  # fit() draws random numbers (seeded by random_state)
    "uses_sensor": False,  # fit(sensor=...) changes the design (e.g. anti-alias states)
    "reference": "",  # where the method comes from
}


class NotFittedError(RuntimeError):
    """``estimate`` was called before ``fit``."""


@dataclass(frozen=True)
class Estimate:
    """Result of :meth:`ForceEstimator.estimate`.

    Attributes
    ----------
    force : ndarray, shape (n,)
        Estimated contact force P (N, compressive positive).
    states : ndarray, shape (n, k) or None
        Estimated states where the method has them.
    variance : ndarray, shape (n,) or None
        Posterior variance of the force estimate (N²) where the method has it.
    """

    force: np.ndarray
    states: np.ndarray | None = None
    variance: np.ndarray | None = None


#: Shortest training record ``fit`` accepts (s): as long as the run-in the tuning
#: estimators drop before measuring a cost (2 s; an estimator may need more, e.g.
#: ``luenberger-pso`` wants 10 samples after its ``run_in``).
MIN_TRAINING_DURATION = 2.0


@dataclass(frozen=True)
class TrainingData:
    """A record an estimator may tune on: never the data it is scored on.

    ``fit`` checks it: real, finite values, matching lengths, the fitted
    ``dt``, at least :data:`MIN_TRAINING_DURATION` seconds long and a force
    that is not constant.

    Attributes
    ----------
    acc : ndarray, shape (n, 2)
        Measured accelerations of the two top masses (m/s²).
    force : ndarray, shape (n,)
        True contact force (N).
    dt : float
        Sample time (s).
    static_force : float
        The F0 prior for this record (N).
    sensor : plant.sensors.Accelerometer or None
        The sensor the accelerations were measured with (``None``: an ideal
        sampler with white noise). ``fit`` refuses a record whose sensor's
        data sheet differs from the one it is given.
    """

    acc: np.ndarray
    force: np.ndarray
    dt: float
    static_force: float
    sensor: Accelerometer | None = None


class ForceEstimator:
    """Base class of all contact-force estimators.

    Subclasses implement ``_fit(model, dt, training, sensor)`` and
    ``_estimate(acc, static_force)``; the public methods validate inputs.
    Those that split their design step out into ``_design_on(model, dt,
    sensor)`` (assigning new attributes, never changing shared ones in place)
    also support :meth:`with_model`.
    """

    tags: dict[str, object] = {}

    #: Parameter name -> list of admissible forms (:mod:`estimators._constraints`);
    #: checked by :meth:`set_params`, :meth:`fit` and :meth:`validate_params`.
    #: Every subclass declares all its constructor parameters (a conformance check).
    _parameter_constraints: dict[str, list] | None = None

    # ---------------------------------------------------------- parameters
    @classmethod
    def validate_params(cls, params: dict) -> None:
        """Check parameter values against the declared constraints, without building.

        Parameters
        ----------
        params : dict
            Parameter name -> value (any subset of :meth:`get_params`).

        Raises
        ------
        ValueError
            One line naming the first invalid parameter.
        """
        _constraints.validate_params(cls, params)

    @classmethod
    def _param_names(cls) -> list[str]:
        sig = inspect.signature(cls.__init__)
        kinds = (inspect.Parameter.KEYWORD_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
        return [p.name for p in sig.parameters.values() if p.name != "self" and p.kind in kinds]

    def get_params(self) -> dict:
        """Constructor parameters, as passed."""
        return {name: getattr(self, name) for name in self._param_names()}

    def set_params(self, **params) -> ForceEstimator:
        """Set constructor parameters by keyword (returns ``self``).

        Parameters
        ----------
        **params
            New values of constructor parameters (see :meth:`get_params`);
            an unknown name, or a value outside the declared constraints,
            raises ValueError and changes nothing.

        Returns
        -------
        self
        """
        valid = set(self._param_names())
        for key in params:
            if key not in valid:
                raise ValueError(f"{type(self).__name__} has no parameter {key!r}")
        self.validate_params(params)  # all or nothing: no half-updated estimator
        for key, value in params.items():
            setattr(self, key, value)
        return self

    def clone(self) -> ForceEstimator:
        """Unfitted copy with the same parameters."""
        return type(self)(**copy.deepcopy(self.get_params()))

    @classmethod
    def get_tag(cls, name: str):
        """The value of tag ``name`` (see :meth:`all_tags`)."""
        tags = cls.all_tags()
        if name not in tags:
            raise ValueError(f"unknown tag {name!r} (known: {', '.join(sorted(tags))})")
        return tags[name]

    @classmethod
    def all_tags(cls) -> dict:
        """Tags of this class, merged over its bases.

        :data:`TAG_DEFAULTS`, then the ``tags`` of each class from the most
        basic to this one (merged as skbase merges them).
        """
        out = dict(TAG_DEFAULTS)
        for klass in reversed(cls.__mro__):
            tags = klass.__dict__.get("tags")
            if isinstance(tags, dict):
                out.update(tags)
        return out

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.get_params().items())
        return f"{type(self).__name__}({args})"

    # ------------------------------------------------------------ contract
    def fit(self, model: Pantograph, dt: float, training: TrainingData | None = None,
            sensor: Accelerometer | None = None):
        """Design the estimator for the nominal ``model`` at sample time ``dt``.

        Parameters
        ----------
        model : plant.Pantograph
            The nominal pantograph (never the perturbed truth).
        dt : float
            Sample time of the records to estimate (s).
        training : TrainingData, optional
            A record to tune on; estimators that tune simulate their own when
            it is ``None`` (through the same ``sensor``). Never the record
            they are scored on.
        sensor : plant.sensors.Accelerometer, optional
            The accelerometer's data sheet (rate, anti-alias filter, noise);
            its rate must be ``1 / dt``. Estimators tagged ``uses_sensor``
            design for it; the others ignore it.

        Returns
        -------
        self
        """
        if not isinstance(model, Pantograph):
            raise TypeError(f"model must be a plant.Pantograph, got {type(model).__name__}")
        self.validate_params(self.get_params())
        dt = check.positive("dt", dt)
        _check_sensor(sensor, dt)
        if training is not None:
            _check_training(training, dt, sensor)
        self._fit(model, dt, training, sensor)
        self.model_ = model
        self.dt_ = dt
        self.sensor_ = sensor
        return self

    def with_model(self, model: Pantograph) -> ForceEstimator:
        """A fitted copy re-designed on ``model``, keeping what ``fit`` learned.

        The oracle twin of a study: the same estimator with the same learned
        hyperparameters (what ``fit`` took from training data: PSO poles,
        noise intensities, Matérn length scale ...), with everything ``fit``
        derives from the model (gains, covariances, filters, model-scaled
        defaults) recomputed on ``model``. The sample time and the sensor are
        the fitted ones. ``with_model(self.model_)`` reproduces the fitted
        estimator's estimates bit for bit; the original is left unchanged.

        Parameters
        ----------
        model : plant.Pantograph
            The pantograph to re-design on (e.g. a study's drawn truth).

        Returns
        -------
        ForceEstimator
            A new fitted estimator whose ``model_`` is ``model``.

        Raises
        ------
        NotFittedError
            If the estimator is not fitted.
        TypeError
            If ``model`` is not a :class:`plant.Pantograph`.
        NotImplementedError
            If the class has no ``_design_on`` step (the default for
            third-party estimators; see the module docstring).
        """
        if not hasattr(self, "dt_"):
            raise NotFittedError(f"{type(self).__name__} is not fitted: call fit(model, dt) "
                                 f"before with_model()")
        if not isinstance(model, Pantograph):
            raise TypeError(f"model must be a plant.Pantograph, got {type(model).__name__}")
        twin = copy.copy(self)  # _design_on assigns new attributes: the original keeps its own
        twin._design_on(model, self.dt_, self.sensor_)
        twin.model_ = model
        return twin

    def estimate(self, acc, static_force: float, dt: float | None = None) -> Estimate:
        """Estimate the contact force from measured accelerations.

        Parameters
        ----------
        acc : array_like, shape (n, 2)
            Accelerations of the two top masses, sampled at the fitted ``dt``.
        static_force : float
            Prior on the mean contact force F0 (N).
        dt : float, optional
            Sample time of ``acc``; if given it must equal the fitted ``dt``.
        """
        if not hasattr(self, "dt_"):
            raise NotFittedError(
                f"{type(self).__name__} is not fitted: call fit(model, dt) before estimate()"
            )
        if dt is not None and not np.isclose(check.positive("dt", dt), self.dt_, rtol=1e-9,
                                             atol=0.0):
            raise ValueError(f"dt of the record ({dt!r}) differs from the fitted dt ({self.dt_!r})")
        acc = check_accelerations(acc)
        f0 = check.real("static_force", static_force)
        result = self._estimate(acc, f0)
        if not isinstance(result, Estimate):
            result = Estimate(force=np.asarray(result, dtype=float))
        return result

    # ----------------------------------------------------------- to override
    def _fit(self, model: Pantograph, dt: float, training: TrainingData | None,
             sensor: Accelerometer | None) -> None:
        raise NotImplementedError

    def _design_on(self, model: Pantograph, dt: float, sensor: Accelerometer | None) -> None:
        """Derive everything that depends on the model (the design step of ``fit``)."""
        raise NotImplementedError(f"{type(self).__name__} does not implement with_model(): it "
                                  f"has no _design_on(model, dt, sensor) design step")

    def _estimate(self, acc: np.ndarray, static_force: float) -> Estimate:
        raise NotImplementedError


def _real_array(name: str, value) -> np.ndarray:
    """A new float array from ``value``; complex, string or object input is refused."""
    if np.iscomplexobj(value):
        raise ValueError(f"{name} must be real, got complex values")
    try:
        arr = np.array(value, dtype=float, copy=True)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of real numbers, "
                         f"got {type(value).__name__}") from None
    return arr


def check_accelerations(acc, name: str = "acc") -> np.ndarray:
    """Validate an (n, 2) acceleration record; returns a new float array."""
    arr = _real_array(name, acc)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(f"{name} must have shape (n, 2), got {arr.shape}")
    if arr.shape[0] < 2:
        raise ValueError(f"{name} must hold at least 2 samples, got {arr.shape[0]}")
    bad = ~np.isfinite(arr)
    if bad.any():
        row, col = np.argwhere(bad)[0]
        raise ValueError(f"{name} has a non-finite value {arr[row, col]!r} at sample {row}, "
                         f"channel {col}")
    return arr


def datasheet(sensor: Accelerometer | None) -> tuple | None:
    """What a user knows of a sensor: its data sheet.

    Rate, anti-alias order and cut-off, noise, quantisation, AC coupling
    (order and corner) and the stated zero-g offset bound. The coupling
    changes the record and the zero-g bound changes what the estimators do
    with it (:mod:`estimators._offsets`), so a training record measured
    through another data sheet would tune an estimator for another front end.
    Bias and bias walk are left out: no data sheet states the offset of one
    unit on one day, so estimators must not rely on them.

    Parameters
    ----------
    sensor : plant.sensors.Accelerometer or None
        The accelerometer, or ``None`` for an ideal sampler.

    Returns
    -------
    tuple or None
        ``(rate_hz, aa_order, cutoff_hz, noise_rms, quantisation, ac_order,
        ac_corner_hz, zero_g_offset)``, with ``cutoff_hz`` ``None`` when
        there is no anti-alias filter (``aa_order == 0``) and
        ``ac_corner_hz`` ``None`` when there is no coupling; ``None`` if
        ``sensor`` is ``None``.
    """
    if sensor is None:
        return None
    return (sensor.rate_hz, sensor.aa_order, sensor.cutoff_hz if sensor.aa_order else None,
            sensor.noise_rms, sensor.quantisation, sensor.ac_order,
            sensor.ac_corner_hz if sensor.ac_order else None, sensor.zero_g_offset)


def _check_sensor(sensor, dt: float) -> None:
    if sensor is None:
        return
    if not isinstance(sensor, Accelerometer):
        raise TypeError(f"sensor must be a plant.sensors.Accelerometer or None, "
                        f"got {type(sensor).__name__}")
    if not np.isclose(sensor.dt, dt, rtol=1e-9, atol=0.0):
        raise ValueError(f"sensor rate {sensor.rate_hz:g} Hz disagrees with dt {dt!r} s "
                         f"(1/dt = {1.0 / dt:g} Hz)")


def _check_training(training: TrainingData, dt: float,
                    sensor: Accelerometer | None = None) -> None:
    if not isinstance(training, TrainingData):
        raise ValueError(f"training must be an estimators.TrainingData or None, "
                         f"got {type(training).__name__}")
    acc = check_accelerations(training.acc, "training.acc")
    force = _real_array("training.force", training.force)
    if force.shape != (acc.shape[0],):
        raise ValueError(f"training.force must have shape ({acc.shape[0]},), got {force.shape}")
    if not np.isfinite(force).all():
        raise ValueError("training.force has non-finite values")
    tdt = check.positive("training.dt", training.dt)
    if not np.isclose(tdt, dt, rtol=1e-9, atol=0.0):
        raise ValueError(f"training.dt ({training.dt!r}) differs from dt ({dt!r})")
    check.real("training.static_force", training.static_force)
    duration = acc.shape[0] * dt
    if duration < MIN_TRAINING_DURATION * (1 - 1e-9):
        raise ValueError(f"training record too short: {acc.shape[0]} samples = {duration:g} s, "
                         f"need >= {MIN_TRAINING_DURATION:g} s")
    if np.ptp(force) <= 1e-12 * np.abs(force).max():
        raise ValueError("training.force is constant: nothing to tune on")
    tsensor = training.sensor
    if tsensor is not None and not isinstance(tsensor, Accelerometer):
        raise ValueError(f"training.sensor must be a plant.sensors.Accelerometer or None, "
                         f"got {type(tsensor).__name__}")
    if datasheet(tsensor) != datasheet(sensor):
        raise ValueError(f"training record was measured with sensor {datasheet(tsensor)} "
                         f"(rate, aa order, cut-off, noise, quantisation, ac order, ac corner, "
                         f"zero-g offset) but fit got "
                         f"{datasheet(sensor)}: tune on records of the sensor you estimate with")
