"""The harness the conformance checks run on: one class under test, its fits cached.

A :class:`Harness` holds one estimator class and the parameters under test,
and caches the expensive parts — the fits (with and without the sensor), the
scoring records and a reference estimate — so the whole suite fits each
estimator only a handful of times. Every fit runs under :func:`spy_training`,
which records the seed of each ``synthetic_training`` call, so a check can
prove no fit trained on :data:`~estimators.checks.records.SCORING_SEED`.
"""

from __future__ import annotations

import contextlib
import copy
import functools
import inspect
import re
import sys
from collections.abc import Callable, Iterator, Mapping
from dataclasses import replace

import numpy as np

from pantobench.estimators.base import Estimate, ForceEstimator, TrainingData
from pantobench.estimators.checks import records
from pantobench.estimators.scoring import dynamic_nrmse, errors, window_mask
from pantobench.plant import Pantograph
from pantobench.plant.sensors import Accelerometer

#: Presets the accuracy checks score on when no model is given.
ACCURACY_PRESETS = ("seed", "benchmark-3mass")
#: Samples of the (shorter) record the contract checks run on.
CONTRACT_SAMPLES = 3000
#: Default accuracy threshold for third-party classes (trivial ``P̂ = F0`` scores 1.0).
DEFAULT_MAX_DYNAMIC_NRMSE = 0.7


class SkipCheck(Exception):
    """A check does not apply to this class (e.g. causality of an offline method)."""


# ------------------------------------------------------------------ training spy
@contextlib.contextmanager
def spy_training() -> Iterator[list]:
    """Record the seed of every ``synthetic_training`` call made inside the block.

    ``estimators.training.synthetic_training`` is replaced by a recording
    wrapper, and so is every module-level name bound to it in an imported
    module (``from estimators.training import synthetic_training``, as
    :mod:`estimators.luenberger_pso` and third-party estimators do); all are
    restored on exit. Yields the list the seeds are appended to. Not
    thread-safe (it patches module globals): the checks run one at a time.
    """
    from pantobench.estimators import training

    original = training.synthetic_training
    signature = inspect.signature(original)
    seeds: list = []

    @functools.wraps(original)
    def recording(*args, **kwargs):
        try:
            bound = signature.bind(*args, **kwargs)
            bound.apply_defaults()
            seeds.append(bound.arguments["seed"])
        except TypeError:
            pass  # a wrong call: let the original raise its own error
        return original(*args, **kwargs)

    patched = []
    for module in list(sys.modules.values()):
        try:
            namespace = vars(module)
        except TypeError:  # not a module (sys.modules may hold anything)
            continue
        if isinstance(namespace, dict) and namespace.get("synthetic_training") is original:
            namespace["synthetic_training"] = recording
            patched.append(namespace)
    try:
        yield seeds
    finally:
        for namespace in patched:
            if namespace.get("synthetic_training") is recording:
                namespace["synthetic_training"] = original


def fit_spied(est, *args, **kwargs) -> tuple[object, list]:
    """``est.fit(*args, **kwargs)`` under :func:`spy_training`: (return value, seeds)."""
    with spy_training() as seeds:
        returned = est.fit(*args, **kwargs)
    return returned, list(seeds)


# ------------------------------------------------------------------ harness
class _Memo:
    """Cache of computed values and of the exceptions they raised."""

    def __init__(self):
        self._store: dict = {}

    def get(self, key, make: Callable, label: str | None = None):
        if key not in self._store:
            try:
                self._store[key] = (True, make())
            except Exception as exc:  # cached so an expensive failure is not repeated
                self._store[key] = (False, exc)
        ok, value = self._store[key]
        if not ok:
            raise AssertionError(f"{label or key} raised {type(value).__name__}: {value}") \
                from value
        return value


class Harness:
    """One estimator class under test, with its expensive parts cached.

    Parameters
    ----------
    cls : type
        The class under test.
    model : Pantograph, optional
        Nominal model of the contract checks and of the accuracy checks;
        default: the ``seed`` preset for the contract and every preset of
        :data:`ACCURACY_PRESETS` for accuracy.
    dt : float
        Sample time (s).
    params : dict, optional
        Constructor parameters of the instances under test (default: the
        defaults). A stochastic class without an integer ``random_state``
        gets ``random_state=0``.
    max_dynamic_nrmse : float or mapping, optional
        Accuracy threshold, or thresholds keyed by record name (see
        :meth:`record_names`).
    """

    def __init__(self, cls, *, model: Pantograph | None = None, dt: float = 1e-3,
                 params: Mapping | None = None,
                 max_dynamic_nrmse: float | Mapping[str, float] = DEFAULT_MAX_DYNAMIC_NRMSE):
        self.cls = cls
        self.dt = float(dt)
        self.model = model if model is not None else Pantograph.preset("seed")
        self.accuracy_models = ([model] if model is not None
                                else [Pantograph.preset(n) for n in ACCURACY_PRESETS])
        self.sensor = Accelerometer(rate_hz=1.0 / self.dt)
        self.params = dict(params or {})
        try:
            stochastic = cls.all_tags().get("stochastic") is True
            seeded = "random_state" in cls._param_names()
        except Exception:  # not a ForceEstimator or broken tags: the checks will say so
            stochastic = seeded = False
        if stochastic and seeded and self.params.get("random_state") is None:
            self.params["random_state"] = 0
        self.max_dynamic_nrmse = max_dynamic_nrmse
        self.scores: dict[str, float] = {}
        self._memo = _Memo()

    # ---------------------------------------------------------- building
    def new(self) -> ForceEstimator:
        """A fresh instance with the parameters under test."""
        return self.cls(**copy.deepcopy(self.params))

    def record_names(self, kind: str) -> list[str]:
        """Names of the scored records of one kind.

        ``"<preset>"`` for the in-distribution records (``kind="nominal"``),
        ``"ood:<preset>"`` and ``"ood:<preset>+10%"`` for the catenary-like
        ones (``kind="ood"``), ``"bias:<preset>"`` for the offset records
        (``kind="bias"``), ``"lead:<preset>"`` for the short-lead records
        (``kind="lead"``).

        Parameters
        ----------
        kind : {"nominal", "ood", "bias", "lead"}
            Which records.
        """
        names = [m.name for m in self.accuracy_models]
        if kind == "nominal":
            return names
        if kind in ("bias", "lead"):
            return [f"{kind}:{n}" for n in names]
        return [f"ood:{n}{suffix}" for n in names for suffix in ("", "+10%")]

    def threshold(self, record_name: str) -> float:
        """Accuracy threshold of the record ``record_name``."""
        thr = self.max_dynamic_nrmse
        if isinstance(thr, Mapping):
            if record_name not in thr:
                raise AssertionError(f"no accuracy threshold for record {record_name!r}")
            return float(thr[record_name])
        return float(thr)

    def record(self, model: Pantograph) -> TrainingData:
        """In-distribution scoring record of ``model``; a fresh copy each call."""
        rec = self._memo.get(("record", model), lambda: records.scoring_record(model, self.dt),
                             f"synthetic_training({model.name!r})")
        return TrainingData(acc=rec.acc.copy(), force=rec.force.copy(), dt=rec.dt,
                            static_force=rec.static_force, sensor=rec.sensor)

    @property
    def acc(self) -> np.ndarray:
        """Contract-check record: the first :data:`CONTRACT_SAMPLES` of the scoring record.

        A fresh copy each call, so an estimator that mutates its input cannot
        corrupt it.
        """
        return self.record(self.model).acc[:CONTRACT_SAMPLES].copy()

    @property
    def f0(self) -> float:
        """The F0 prior of the contract record (N)."""
        return self.record(self.model).static_force

    def _fit_contract(self, sensor: Accelerometer | None) -> dict:
        est = self.new()
        before_params = copy.deepcopy(est.get_params())
        before_attrs = set(vars(est))
        model_copy = copy.deepcopy(self.model)
        returned, seeds = fit_spied(est, self.model, self.dt, sensor=sensor)
        info = {"est": est, "returned": returned, "params_before": before_params,
                "params_after": est.get_params(), "attrs_before": before_attrs,
                "attrs_after": set(vars(est)), "model_unchanged": same(self.model, model_copy),
                "training_seeds": seeds}
        try:  # the reference output is the first estimate after the fit
            info["reference"] = est.estimate(self.acc, self.f0)
        except Exception as exc:
            info["reference_error"] = exc
        return info

    def fit_info(self, sensor: bool = False) -> dict:
        """The contract fit and what it changed.

        Parameters
        ----------
        sensor : bool
            ``False`` for ``fit(model, dt)``, ``True`` for the fit with the
            default sensor.
        """
        key = "fit(model, dt, sensor)" if sensor else "fit(model, dt)"
        return self._memo.get(key, lambda: self._fit_contract(self.sensor if sensor else None))

    def fitted(self, sensor: bool = False) -> ForceEstimator:
        """The estimator of the contract fit."""
        return self.fit_info(sensor)["est"]

    def reference(self, sensor: bool = False) -> Estimate:
        """First estimate of the contract fit, on the contract record."""
        info = self.fit_info(sensor)
        if "reference_error" in info:
            exc = info["reference_error"]
            raise AssertionError(f"estimate(acc, F0) raised {type(exc).__name__}: {exc}") from exc
        return info["reference"]

    def fitted_on(self, model: Pantograph, sensor: bool = False) -> ForceEstimator:
        """The estimator fitted on ``model`` (with the default sensor if asked)."""
        return self._fit_on(model, sensor)[0]

    def fitted_mems(self, model: Pantograph) -> ForceEstimator:
        """The estimator fitted on ``model`` with the default sensor stating a zero-g offset."""
        sensor = replace(self.sensor, zero_g_offset=records.ZERO_G_OFFSET)

        def fit():
            est = self.new()
            fit_spied(est, model, self.dt, sensor=sensor)
            return est

        return self._memo.get(("fit-mems", model), fit, f"fit({model.name!r} model, dt, "
                              f"sensor with zero_g_offset={records.ZERO_G_OFFSET:g})")

    def training_seeds(self, model: Pantograph, sensor: bool = False) -> list:
        """Seeds of the ``synthetic_training`` calls of the fit on ``model``."""
        return self._fit_on(model, sensor)[1]

    def _fit_on(self, model: Pantograph, sensor: bool) -> tuple[ForceEstimator, list]:
        if model == self.model:
            return self.fitted(sensor), self.fit_info(sensor)["training_seeds"]

        def fit():
            est = self.new()
            _, seeds = fit_spied(est, model, self.dt, sensor=self.sensor if sensor else None)
            return est, seeds

        return self._memo.get(("fit", model, sensor), fit,
                              f"fit({model.name!r} model, dt{', sensor' if sensor else ''})")

    # ------------------------------------------------------------ scores
    def nominal_score(self, model: Pantograph) -> float:
        """Dynamic NRMSE of the estimator fitted on ``model`` on its in-distribution record.

        Fitted without a sensor; scored after the run-in :data:`~records.RUN_IN`.

        Parameters
        ----------
        model : Pantograph
            The nominal model (an :data:`ACCURACY_PRESETS` preset).
        """
        def score():
            rec = self.record(model)
            out = self.fitted_on(model).estimate(rec.acc, rec.static_force, dt=self.dt)
            window = window_mask(rec.force.size, self.dt, start=records.RUN_IN)
            return dynamic_nrmse(rec.force, out.force, self.dt, window=window)

        return self._recorded(("score", model), model.name, score)

    def ood_score(self, model: Pantograph, perturbed: bool) -> float:
        """Dynamic NRMSE on the catenary-like record, switched on mid-run.

        The estimator is fitted on ``model`` with the default sensor.

        Parameters
        ----------
        model : Pantograph
            The nominal model (an :data:`ACCURACY_PRESETS` preset).
        perturbed : bool
            Score on the all-+10 % truth instead of the nominal one.
        """
        name = f"ood:{model.name}{'+10%' if perturbed else ''}"

        def score():
            force, acc, window, _ = records.catenary_like_record(model, self.dt, perturbed)
            out = self.fitted_on(model, sensor=True).estimate(acc.copy(), model.static_force,
                                                              dt=self.dt)
            return dynamic_nrmse(force, out.force, self.dt, window=window)

        return self._recorded(("ood", model, perturbed), name, score)

    def _recorded(self, key: tuple, name: str, score) -> float:
        """``score()`` once per ``key`` (failures memoised too), kept in ``scores[name]``."""
        value = self._memo.get(key, score, f"scoring on {name!r}")
        self.scores[name] = value
        return value

    def bias_score(self, model: Pantograph) -> float:
        """What an unknown accelerometer offset adds to the error, as a dynamic NRMSE.

        The estimator, fitted on ``model`` with the default sensor as a
        MEMS data sheet states it (its zero-g offset
        :data:`~estimators.checks.records.ZERO_G_OFFSET`; never told the
        offset itself), estimates the offset record
        (:func:`~estimators.checks.records.offset_record`) and the same
        record without the offset; the score is the dynamic NRMSE of
        ``truth + (P̂_offset - P̂_clean)`` against the truth: 0 for an
        estimator the offset does not move.

        Parameters
        ----------
        model : Pantograph
            The nominal model (an :data:`ACCURACY_PRESETS` preset).
        """
        name = f"bias:{model.name}"

        def score():
            force, biased, window, clean = records.offset_record(model, self.dt)
            est = self.fitted_mems(model)
            f0 = model.static_force
            moved = (est.estimate(biased.copy(), f0, dt=self.dt).force
                     - est.estimate(clean.copy(), f0, dt=self.dt).force)
            return dynamic_nrmse(force, force + moved, self.dt, window=window)

        return self._recorded(("bias", model), name, score)

    def lead_score(self, model: Pantograph) -> float:
        """What a short lead before the scored window adds to the error, as an NRMSE.

        The estimator, fitted on ``model`` with the default sensor, estimates
        the short-lead record (:func:`~estimators.checks.records.lead_record`,
        switched on :data:`~records.SHORT_LEAD` s before the window) and the
        long-lead one (:data:`~records.LONG_LEAD` s) of the same samples; the
        score is the total NRMSE (means *not* removed: a start-up offset
        counts) of ``truth + (P̂_short - P̂_long)`` against the truth over
        the window, 20 Hz low-passed: 0 for an estimator that has forgotten
        its switch-on state within the short lead.

        Parameters
        ----------
        model : Pantograph
            The nominal model (an :data:`ACCURACY_PRESETS` preset).
        """
        name = f"lead:{model.name}"

        def score():
            force, acc, window, skip = records.lead_record(model, self.dt)
            est = self.fitted_on(model, sensor=True)
            f0 = model.static_force
            moved = (est.estimate(acc[skip:].copy(), f0, dt=self.dt).force
                     - est.estimate(acc.copy(), f0, dt=self.dt).force[skip:])
            truth = force[skip:]
            return errors(truth, truth + moved, self.dt, window=window[skip:],
                          bands=())["nrmse"]

        return self._recorded(("lead", model), name, score)


# ------------------------------------------------------------------ helpers
def same(a, b) -> bool:
    """Deep equality that understands numpy arrays and NaN."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        return a.shape == b.shape and a.dtype == b.dtype and np.array_equal(
            a, b, equal_nan=a.dtype.kind in "fc")
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return type(a) is type(b) and len(a) == len(b) and all(map(same, a, b))
    if isinstance(a, float) and isinstance(b, float) and np.isnan(a) and np.isnan(b):
        return True
    try:
        return bool(a == b)
    except Exception:
        return False


def signature_params(cls) -> list[inspect.Parameter]:
    """``__init__`` parameters of ``cls`` without ``self``."""
    sig = inspect.signature(cls.__init__)
    return [p for p in sig.parameters.values() if p.name != "self"]


def defaults(cls) -> dict:
    """``__init__`` defaults of ``cls``."""
    return {p.name: p.default for p in signature_params(cls)}


def expect_error(exc_type, fn, what: str, match: str | None = None) -> None:
    """Assert ``fn()`` raises ``exc_type`` (with a message matching ``match``)."""
    try:
        fn()
    except exc_type as exc:
        if match is not None and not re.search(match, str(exc)):
            raise AssertionError(f"{what}: {exc_type.__name__} message {str(exc)!r} does "
                                 f"not match {match!r}") from exc
        return
    except Exception as exc:
        raise AssertionError(f"{what}: expected {exc_type.__name__}, got "
                             f"{type(exc).__name__}: {exc}") from exc
    raise AssertionError(f"{what}: expected {exc_type.__name__}, nothing was raised")


def outputs_equal(a: Estimate, b: Estimate) -> str | None:
    """None if bit-identical, else a description of the first difference."""
    for field in ("force", "states", "variance"):
        x, y = getattr(a, field), getattr(b, field)
        if x is None and y is None:
            continue
        if x is None or y is None or not same(np.asarray(x), np.asarray(y)):
            if x is not None and y is not None and np.shape(x) == np.shape(y):
                diff = np.nanmax(np.abs(np.asarray(x, float) - np.asarray(y, float)))
                return f"{field} differs (max |diff| = {diff:.3g})"
            return f"{field} differs"
    return None
