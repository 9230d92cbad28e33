"""Conformance of every registered estimator, and proof that every check can fail.

``test_conformance[<Class>-<check>]`` runs each :data:`estimators.checks.CHECKS`
entry on each built-in estimator through
:func:`estimators.checks.parametrize_with_checks` (one cached harness per
class), with the accuracy thresholds of :data:`THRESHOLDS`;
``test_registered_plugin_contract`` does the same for every other registered
estimator with the default thresholds.

The second half runs the same checks on deliberately broken toy estimators:
each toy must fail exactly the checks it was built to break, and the
unbroken parent (``inertial``) and the plugin example must pass them all.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from pantobench import estimators
from pantobench.estimators import checks
from pantobench.estimators.base import Estimate, TrainingData
from pantobench.estimators.checks import (
    CHECK_NAMES,
    Harness,
    check_estimator,
    dynamic_nrmse,
    parametrize_with_checks,
    run_checks,
)
from pantobench.estimators.inertial import InertialCorrection
from pantobench.estimators.training import synthetic_training
from pantobench.plant import Pantograph

PLUGIN_DIR = Path(__file__).resolve().parent / "plugin_example"

#: Upper bounds of the dynamic NRMSE (trivial P̂ = F0 scores 1.0) per built-in
#: estimator and scored record: "<preset>" is the in-distribution record
#: (fitted without a sensor), "ood:<preset>" the catenary-like mid-run record
#: through the default sensor (fitted with it), "+10%" with the all-+10 %
#: truth, "bias:<preset>" what an unknown offset (0.1 m/s² and a 0.01 m/s²/√s
#: walk, not told; the sensor's data sheet states a zero-g offset) adds on the
#: catenary-like record, "lead:<preset>" what a
#: logger switched on 1 s instead of 5 s before the scored window adds (total
#: NRMSE, offsets counted). Each bound is at most 1.3x the value measured (in
#: the comment).
THRESHOLDS: dict[str, dict[str, float]] = {
    # measured in record order: seed, benchmark-3mass, ood:seed, ood:seed+10%,
    # ood:benchmark-3mass, ood:benchmark-3mass+10%; bounds = floor(1.3 x measured).
    # measured 0.4386, 0.4484, 0.4622, 0.4505, 0.4666, 0.4539; bias: 0.0071, 0.1939
    "inertial": {"seed": 0.570, "benchmark-3mass": 0.582, "ood:seed": 0.600,
        "lead:seed": 0.013, "lead:benchmark-3mass": 0.119,  # lead: 0.0101, 0.0916
        "ood:seed+10%": 0.585, "ood:benchmark-3mass": 0.606, "ood:benchmark-3mass+10%": 0.590,
        "bias:seed": 0.009, "bias:benchmark-3mass": 0.252},
    # measured 0.1401, 0.3518, 0.1926, 0.1927, 0.2708, 0.2668; bias: 0.0764, 0.4219
    # with the sensor stating a zero-g offset (offsets removed, the PSO tuned through
    # it; without: 0.1800, 0.5905)
    "luenberger-pso": {"seed": 0.182, "benchmark-3mass": 0.457, "ood:seed": 0.250,
        "lead:seed": 0.249, "lead:benchmark-3mass": 0.127,  # lead: 0.1918, 0.0980
        "ood:seed+10%": 0.250, "ood:benchmark-3mass": 0.352, "ood:benchmark-3mass+10%": 0.346,
        "bias:seed": 0.099, "bias:benchmark-3mass": 0.548},
    # measured 0.0425, 0.0698, 0.0888, 0.1229, 0.1093, 0.1358; lead: 0.0687, 0.1020
    # (default sensor: no zero-g offset stated, no offset estimate); bias: 0.0926,
    # 0.0624 with the sensor stating one (offsets removed; without: 2.5126, 0.0599).
    # With the estimate forced on, the default-sensor records cost 0.1789, 0.1354,
    # 0.2194, 0.2206, 0.1320, 0.1527, lead 1.4980, 0.3510 (estimators.akf, "Offsets").
    "akf": {"seed": 0.055, "benchmark-3mass": 0.090, "ood:seed": 0.115, "ood:seed+10%": 0.159,
        "lead:seed": 0.089, "lead:benchmark-3mass": 0.132,
        "ood:benchmark-3mass": 0.142, "ood:benchmark-3mass+10%": 0.176,
        "bias:seed": 0.120, "bias:benchmark-3mass": 0.081},
    # re-measured with the offsets following the data sheet (bias_corner="auto": the
    # default sensor states no zero-g offset, no offset states):
    # 0.0422, 0.0416, 0.0293, 0.0960, 0.0259, 0.0946; lead: 0.0121, 0.0288; bias:
    # 0.0421, 0.0575 with the sensor stating one (the states on). With the states on
    # the default-sensor records cost 0.0723, 0.0528, 0.0178, 0.0930, 0.0306, 0.0961,
    # lead 0.0268, 0.0329
    "akf-rts": {"seed": 0.054, "benchmark-3mass": 0.054, "ood:seed": 0.038,
        "lead:seed": 0.015, "lead:benchmark-3mass": 0.037,
        "ood:seed+10%": 0.124, "ood:benchmark-3mass": 0.033,
        "ood:benchmark-3mass+10%": 0.122, "bias:seed": 0.054,
        "bias:benchmark-3mass": 0.074},
    # as akf-rts: 0.0284, 0.0292, 0.0277, 0.0955, 0.0223, 0.0938; lead: 0.0057,
    # 0.0199; bias: 0.0422, 0.0576 (states on). With the states on the default-sensor
    # records cost 0.0669, 0.0497, 0.0233, 0.0942, 0.0337, 0.0971, lead 0.0264, 0.0254
    "gplfm": {"seed": 0.036, "benchmark-3mass": 0.037, "ood:seed": 0.036,
        "lead:seed": 0.007, "lead:benchmark-3mass": 0.025,
        "ood:seed+10%": 0.124, "ood:benchmark-3mass": 0.028,
        "ood:benchmark-3mass+10%": 0.121, "bias:seed": 0.054,
        "bias:benchmark-3mass": 0.074},
    # measured 0.0803, 0.0813, 0.0780, 0.1066, 0.0621, 0.0951; lead: 0.0696, 0.0700
    # (no zero-g offset stated: no offset estimate); bias: 0.0789, 0.0934 with the
    # sensor stating one (without the estimate: 1.8014, 2.4634; forced on, the
    # default-sensor records cost 0.1144, 0.0897, 0.0845, 0.1088, 0.0637, 0.0936,
    # lead 0.1365, 0.1759)
    "uio": {"seed": 0.104, "benchmark-3mass": 0.105, "ood:seed": 0.101, "ood:seed+10%": 0.138,
        "lead:seed": 0.090, "lead:benchmark-3mass": 0.091,
        "ood:benchmark-3mass": 0.080, "ood:benchmark-3mass+10%": 0.123,
        "bias:seed": 0.102, "bias:benchmark-3mass": 0.121},
    # as uio: 0.0804, 0.0808, 0.0765, 0.1107, 0.0636, 0.1009; lead: 0.0693, 0.0714;
    # bias: 0.0761, 0.0803 (without: 1.6810, 0.0667; forced on: 0.1108, 0.0917,
    # 0.0817, 0.1121, 0.0615, 0.0977, lead 0.1328, 0.1676)
    "jis": {"seed": 0.104, "benchmark-3mass": 0.105, "ood:seed": 0.099, "ood:seed+10%": 0.143,
        "lead:seed": 0.090, "lead:benchmark-3mass": 0.092,
        "ood:benchmark-3mass": 0.082, "ood:benchmark-3mass+10%": 0.131,
        "bias:seed": 0.098, "bias:benchmark-3mass": 0.104},
}

BUILTINS = ("luenberger-pso", "akf", "akf-rts", "gplfm", "uio", "jis", "inertial")
NAMES = estimators.names()
PLUGINS = [n for n in NAMES if n not in BUILTINS]


def _builtin_classes() -> list[tuple[type, dict]]:
    out = []
    for name in BUILTINS:
        try:
            cls = estimators.get(name)
        except Exception:  # test_registry::test_builtin_imports reports it
            continue
        out.append((cls, {"max_dynamic_nrmse": THRESHOLDS[name]}))
    return out


@parametrize_with_checks(_builtin_classes())
def test_conformance(check):
    check()


@pytest.mark.parametrize("name", PLUGINS)
def test_registered_plugin_contract(name):
    try:
        cls = estimators.get(name)
    except Exception as exc:
        pytest.skip(f"{name} does not load: {type(exc).__name__}: {exc}")
    check_estimator(cls)


def test_thresholds_cover_every_builtin_and_record():
    assert set(THRESHOLDS) == set(BUILTINS) and set(BUILTINS) <= set(NAMES)
    h = Harness(InertialCorrection)
    records = {r for kind in ("nominal", "ood", "bias", "lead") for r in h.record_names(kind)}
    for name, bounds in THRESHOLDS.items():
        assert set(bounds) == records, name


# ----------------------------------------------------------- the metric
def test_trivial_prior_scores_one():
    rec = Harness(InertialCorrection).record(Pantograph.preset("seed"))
    assert dynamic_nrmse(rec.force, np.full_like(rec.force, 120.0), 1e-3) == pytest.approx(
        1.0, abs=1e-12)
    assert dynamic_nrmse(rec.force, rec.force + 3.0, 1e-3) == pytest.approx(0.0, abs=1e-12)
    assert dynamic_nrmse(rec.force, 2 * rec.force, 1e-3) == pytest.approx(1.0, rel=1e-12)


def test_scoring_seed_is_not_a_default_training_seed():
    import inspect

    assert inspect.signature(synthetic_training).parameters["seed"].default != \
        checks.SCORING_SEED
    assert checks.MUTATION_TRAINING_SEED != checks.SCORING_SEED


def test_training_spy_sees_every_import_style_and_restores_them():
    from pantobench.estimators import luenberger_pso, training

    original = training.synthetic_training
    model = Pantograph.preset("en50318-2mass")
    with checks.spy_training() as seeds:
        assert training.synthetic_training is not original
        assert luenberger_pso.synthetic_training is training.synthetic_training
        assert globals()["synthetic_training"] is training.synthetic_training
        training.synthetic_training(model, 1e-3, duration=0.1)  # the default seed, 0
    assert seeds == [0]
    with checks.spy_training() as seeds:
        synthetic_training(model, 1e-3, seed=7, duration=0.1)
        with pytest.raises(TypeError):  # a wrong call still fails as it would unspied
            luenberger_pso.synthetic_training(model, 1e-3, 0.1, seed=8)
    assert seeds == [7]
    assert training.synthetic_training is original
    assert luenberger_pso.synthetic_training is original and synthetic_training is original


def test_spy_records_the_builtin_training_seeds():
    """luenberger-pso and gplfm train on their own records, never the scoring seed."""
    from pantobench.estimators.gplfm import TRAINING_SEED, GaussianProcessLatentForce
    from pantobench.estimators.luenberger_pso import LuenbergerPSO, derived_seed

    model = Pantograph.preset("en50318-2mass")
    for est, expected in ((LuenbergerPSO(n_particles=2, n_iter=1),
                           [derived_seed(0, LuenbergerPSO._SEED_TAG)]),
                          (GaussianProcessLatentForce(length_scale=0.05), [TRAINING_SEED]),
                          (InertialCorrection(), [])):
        with checks.spy_training() as seeds:
            est.fit(model, 1e-3)
        assert seeds == expected and checks.SCORING_SEED not in seeds


# ----------------------------------------------------------- check_estimator
def test_check_estimator_passes_inertial():
    result = check_estimator(InertialCorrection)
    assert list(result) == list(CHECK_NAMES)
    assert set(result.values()) == {"passed"}


def test_check_estimator_on_one_model_and_subset():
    model = Pantograph.preset("en50318-2mass")
    result = check_estimator(InertialCorrection, model=model, params={"highpass_hz": 0.3},
                             checks=["params_round_trip", "nominal_accuracy"],
                             max_dynamic_nrmse=0.95)
    assert result == {"params_round_trip": "passed", "nominal_accuracy": "passed"}
    with pytest.raises(ValueError, match="no_such_check"):
        check_estimator(InertialCorrection, checks=["no_such_check"])


def test_check_estimator_names_the_failed_check():
    with pytest.raises(AssertionError, match=r"TrivialPrior failed 2 check\(s\):\n  "
                                             r"nominal_accuracy: dynamic NRMSE 1\.0000"):
        check_estimator(TrivialPrior)


def test_check_estimator_threshold_argument():
    # inertial scores about 0.38 on both presets: a stricter bound must fail
    with pytest.raises(AssertionError, match="nominal_accuracy"):
        check_estimator(InertialCorrection, max_dynamic_nrmse=0.2, checks=["nominal_accuracy"])
    with pytest.raises(AssertionError, match="benchmark-3mass"):
        check_estimator(InertialCorrection, checks=["nominal_accuracy"],
                        max_dynamic_nrmse={"seed": 0.45, "benchmark-3mass": 0.1})


@pytest.fixture(scope="module")
def plugin_class():
    sys.path.insert(0, str(PLUGIN_DIR))
    try:
        import pantobench_example
    finally:
        sys.path.remove(str(PLUGIN_DIR))
    return pantobench_example.LeastSquaresInertia


def test_plugin_example_passes_check_estimator(plugin_class):
    h = Harness(plugin_class)
    result = run_checks(h)
    # no _design_on step: the twin checks are skipped (the default for third parties)
    assert {k for k, v in result.items() if v != "passed"} == TWIN_CHECKS
    assert all(result[k].startswith("skipped: with_model is not implemented") for k in TWIN_CHECKS)
    # measured 0.46 (seed) and 0.49 (benchmark-3mass): under the plugin default 0.7
    assert h.scores["seed"] < 0.55 and h.scores["benchmark-3mass"] < 0.6


def test_plugin_guide_example_passes_check_estimator(monkeypatch):
    """The first class in docs/plugins.md (writing an estimator) is a working estimator."""
    import types

    guide = (Path(__file__).resolve().parents[1] / "docs" / "plugins.md").read_text()
    code = guide.split("```python\n", 1)[1].split("```", 1)[0]
    module = types.ModuleType("guide_example")
    monkeypatch.setitem(sys.modules, "guide_example", module)
    exec(compile(code, "docs/plugins.md", "exec"), module.__dict__)
    result = check_estimator(module.MyEstimator)
    assert {k for k, v in result.items() if v != "passed"} == TWIN_CHECKS


def test_with_model_default_raises_and_engine_gets_nan(plugin_class):
    """Without a _design_on step: NotImplementedError naming the class, after the fit check."""
    from pantobench.estimators import NotFittedError

    model = Pantograph.preset("seed")
    with pytest.raises(NotFittedError):
        plugin_class().with_model(model)
    fitted = plugin_class().fit(model, 1e-3)
    with pytest.raises(NotImplementedError, match="LeastSquaresInertia does not implement "
                                                  "with_model"):
        fitted.with_model(model)
    with pytest.raises(TypeError, match="plant.Pantograph"):
        InertialCorrection().fit(model, 1e-3).with_model("seed")


# ----------------------------------------------------------- broken toys
# Each toy breaks the contract in one way; the test asserts the exact set of
# checks that fail, so every check is shown to fail, and only where it should.

class TrivialPrior(InertialCorrection):
    """P̂ = F0: the trivial estimate, dynamic NRMSE exactly 1."""

    def _estimate(self, acc, static_force):
        return Estimate(force=np.full(acc.shape[0], static_force))


class NoDefault(InertialCorrection):
    """A parameter without a default."""

    def __init__(self, highpass_hz, highpass_order=3, suspension=True):
        super().__init__(highpass_hz, highpass_order, suspension)


class VarKeywords(InertialCorrection):
    """Parameters hidden behind **kwargs."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)


class UndeclaredParam(InertialCorrection):
    """A parameter without a constraint declaration."""

    def __init__(self, highpass_hz=0.5, highpass_order=3, suspension=True, gain=1.0):
        super().__init__(highpass_hz, highpass_order, suspension)
        self.gain = gain


class DropsParam(InertialCorrection):
    """get_params() forgets a parameter."""

    def get_params(self):
        params = super().get_params()
        params.pop("suspension")
        return params


class SetParamsNoSelf(InertialCorrection):
    """set_params() returns None."""

    def set_params(self, **params):
        super().set_params(**params)


class ConvertsParam(InertialCorrection):
    """__init__ stores an equal but converted value (a new object)."""

    def __init__(self, highpass_hz=0.5, highpass_order=3, suspension=True):
        super().__init__(float(str(highpass_hz)), highpass_order, suspension)


class WorkInInit(InertialCorrection):
    """__init__ sets a learned-looking attribute."""

    def __init__(self, highpass_hz=0.5, highpass_order=3, suspension=True):
        super().__init__(highpass_hz, highpass_order, suspension)
        self.ready_ = False


class Undocumented(InertialCorrection):
    pass


class StringTag(InertialCorrection):
    """A tag of the wrong type."""

    tags = {**InertialCorrection.tags, "online": "yes"}


class TypoTag(InertialCorrection):
    """A misspelt tag."""

    tags = {**InertialCorrection.tags, "onlne": True}


class StochasticNoSeed(InertialCorrection):
    """Claims to be stochastic but takes no random_state."""

    tags = {**InertialCorrection.tags, "stochastic": True}


class NeverNotFitted(InertialCorrection):
    """Answers before fit()."""

    def estimate(self, acc, static_force, dt=None):
        if not hasattr(self, "dt_"):
            return Estimate(force=np.full(len(acc), float(static_force)))
        return super().estimate(acc, static_force, dt)


class FitReturnsNone(InertialCorrection):
    """fit() does not return self."""

    def fit(self, model, dt, training=None, sensor=None):
        super().fit(model, dt, training, sensor)


class FitSetsPublic(InertialCorrection):
    """fit() sets a public attribute without the trailing underscore."""

    def _fit(self, model, dt, training, sensor):
        super()._fit(model, dt, training, sensor)
        self.gain = 1.0


class FitChangesParam(InertialCorrection):
    """fit() overwrites a parameter."""

    def _fit(self, model, dt, training, sensor):
        self.highpass_hz = self.highpass_hz * 0.9
        super()._fit(model, dt, training, sensor)


class MutatesTraining(InertialCorrection):
    """fit() detrends the training record in place."""

    def _fit(self, model, dt, training, sensor):
        if training is not None:
            training.acc[:] -= training.acc.mean(axis=0)
        super()._fit(model, dt, training, sensor)


class MutatesAcc(InertialCorrection):
    """estimate() reuses its input as scratch space."""

    def estimate(self, acc, static_force, dt=None):
        result = super().estimate(acc, static_force, dt)
        acc[:] = 0.0
        return result


class ShortOutput(InertialCorrection):
    """Drops the last sample."""

    def _estimate(self, acc, static_force):
        return Estimate(force=super()._estimate(acc, static_force).force[:-1])


class NaNOutput(InertialCorrection):
    """Returns a NaN late in the record."""

    def _estimate(self, acc, static_force):
        force = super()._estimate(acc, static_force).force
        if force.size > 2000:
            force[2000] = np.nan
        return Estimate(force=force)


class RandomFit(InertialCorrection):
    """fit() draws unseeded random numbers."""

    def _fit(self, model, dt, training, sensor):
        super()._fit(model, dt, training, sensor)
        self.inertia_sos_[:, :3] *= 1 + 1e-12 * np.random.default_rng().random()


class CountsCalls(InertialCorrection):
    """estimate() depends on how often it was called."""

    def _estimate(self, acc, static_force):
        self.calls_ = getattr(self, "calls_", 0) + 1
        return Estimate(force=super()._estimate(acc, static_force).force + 1e-9 * self.calls_)


class Unpicklable(InertialCorrection):
    """Keeps a lambda after fit()."""

    def _fit(self, model, dt, training, sensor):
        super()._fit(model, dt, training, sensor)
        self.post_ = lambda f: f


class AcceptsNaN(InertialCorrection):
    """Silently replaces non-finite samples."""

    def estimate(self, acc, static_force, dt=None):
        return super().estimate(np.nan_to_num(np.asarray(acc, float)), static_force, dt)


class AcceptsOneChannel(InertialCorrection):
    """Silently duplicates a 1-D record into two channels."""

    def estimate(self, acc, static_force, dt=None):
        acc = np.asarray(acc, float)
        if acc.ndim == 1:
            acc = np.column_stack([acc, acc])
        return super().estimate(acc, static_force, dt)


class IgnoresDt(InertialCorrection):
    """Accepts a record with another sample time."""

    def estimate(self, acc, static_force, dt=None):
        return super().estimate(acc, static_force)


class NonCausal(InertialCorrection):
    """Tagged online but removes the whole-record mean first."""

    def _estimate(self, acc, static_force):
        return super()._estimate(acc - acc.mean(axis=0), static_force)


class IgnoresPrior(InertialCorrection):
    """Takes the mean from the model instead of the F0 prior passed in."""

    def _estimate(self, acc, static_force):
        return super()._estimate(acc, self.model_.static_force)


class TrainsOnScoringSeed(InertialCorrection):
    """Tunes on a record of the scoring seed (through the name imported from
    estimators.training, as luenberger_pso does), then ignores it."""

    def _fit(self, model, dt, training, sensor):
        if training is None:
            training = synthetic_training(model, dt, seed=424_242, duration=2.0)
        super()._fit(model, dt, training, sensor)


class SensorTagLies(InertialCorrection):
    """Tagged uses_sensor but designs the same filter whatever the sensor."""

    tags = {"uses_sensor": True}


class HidesSensorUse(InertialCorrection):
    """Not tagged uses_sensor, yet a sensor changes its output (compensates the lag)."""

    def _estimate(self, acc, static_force):
        out = super()._estimate(acc, static_force).force
        if self.sensor_ is not None:
            out = out + 1e-3 * np.concatenate([[0.0], np.diff(out)])  # causal
        return Estimate(force=out)


class DriftsWithOffset(InertialCorrection):
    """Adds 700 N per m/s² of the head acceleration low-passed at 0.05 Hz (order 2).

    A dynamic acceleration barely passes (its low-pass is about ω_c² times
    the head displacement); a constant offset does, as a 5-s rise.
    """

    def _estimate(self, acc, static_force):
        from scipy import signal

        out = super()._estimate(acc, static_force).force
        sos = signal.butter(2, 0.05, fs=1.0 / self.dt_, output="sos")
        return Estimate(force=out + 700.0 * signal.sosfilt(sos, acc[:, 1]))


class StartsLate(InertialCorrection):
    """Holds F0 + 100 N for the first 1.5 s after switch-on (a slow start).

    Every other scored window starts 2 s after the switch-on, so only the
    short-lead record (scored from 1 s after it) sees the start.
    """

    def _estimate(self, acc, static_force):
        force = super()._estimate(acc, static_force).force
        force[:int(round(1.5 / self.dt_))] = static_force + 100.0
        return Estimate(force=force)


class SwallowsSensor(InertialCorrection):
    """Drops the sensor argument instead of letting the base class check it."""

    def fit(self, model, dt, training=None, sensor=None):
        return super().fit(model, dt, training)


class TwinInPlace(InertialCorrection):
    """with_model writes the new design into the arrays it shares with the original."""

    def _design_on(self, model, dt, sensor):
        old = getattr(self, "inertia_sos_", None)
        super()._design_on(model, dt, sensor)
        if old is not None:
            old[...] = self.inertia_sos_
            self.inertia_sos_ = old


class TwinRounds(InertialCorrection):
    """with_model re-designs on a model re-read with 9 significant digits (not bit for bit)."""

    def with_model(self, model):
        from dataclasses import replace

        rounded = replace(model, masses=tuple(m * (1 + 1e-9) for m in model.masses))
        twin = super().with_model(rounded)
        twin.model_ = model
        return twin


class TwinKeepsDesign(InertialCorrection):
    """_design_on designs once: a twin keeps the nominal filters."""

    def _design_on(self, model, dt, sensor):
        if not hasattr(self, "inertia_sos_"):
            super()._design_on(model, dt, sensor)


class TwinBeforeFit(InertialCorrection):
    """with_model answers before fit() (with an assumed 1 ms)."""

    def with_model(self, model):
        import copy

        twin = copy.copy(self)
        twin._design_on(model, getattr(self, "dt_", 1e-3), getattr(self, "sensor_", None))
        twin.model_ = model
        return twin


BROKEN: dict[type, set[str]] = {
    TrivialPrior: {"nominal_accuracy", "ood_accuracy"},
    NoDefault: {"default_constructible"},
    VarKeywords: {"default_constructible"},
    UndeclaredParam: {"parameters_declared"},
    DropsParam: {"params_round_trip"},
    SetParamsNoSelf: {"params_round_trip"},
    ConvertsParam: {"init_does_no_work"},
    WorkInInit: {"init_does_no_work"},
    Undocumented: {"documented"},
    StringTag: {"tags_complete"},
    TypoTag: {"tags_complete"},
    StochasticNoSeed: {"tags_complete"},
    NeverNotFitted: {"not_fitted_error"},
    FitReturnsNone: {"fit_returns_self"},
    FitSetsPublic: {"fit_returns_self"},
    FitChangesParam: {"fit_returns_self"},
    MutatesTraining: {"no_input_mutation"},
    MutatesAcc: {"no_input_mutation"},
    ShortOutput: {"output_length_finite", "online_is_causal", "nominal_accuracy",
                  "ood_accuracy", "bias_robustness", "short_lead"},
    NaNOutput: {"output_length_finite", "prior_shift", "nominal_accuracy", "ood_accuracy",
                "bias_robustness", "short_lead"},
    SensorTagLies: {"sensor_contract"},
    HidesSensorUse: {"sensor_contract"},
    SwallowsSensor: {"sensor_contract"},
    DriftsWithOffset: {"bias_robustness"},
    StartsLate: {"short_lead"},
    # its sensor fit differs by chance too, and so does the twin's design from the fit's
    RandomFit: {"deterministic", "sensor_contract", "with_model_reproduces",
                "with_model_redesigns"},
    # every comparison of two estimates sees the call count
    CountsCalls: {"estimate_is_repeatable", "pickle_round_trip", "with_model_reproduces",
                  "with_model_leaves_original", "with_model_redesigns"},
    Unpicklable: {"pickle_round_trip"},
    AcceptsNaN: {"rejects_non_finite"},
    AcceptsOneChannel: {"rejects_wrong_shape"},
    IgnoresDt: {"rejects_bad_arguments"},
    NonCausal: {"online_is_causal"},
    IgnoresPrior: {"prior_shift"},
    TrainsOnScoringSeed: {"no_training_on_scoring_seed"},
    TwinInPlace: {"with_model_leaves_original"},
    TwinRounds: {"with_model_reproduces", "with_model_redesigns"},
    TwinKeepsDesign: {"with_model_redesigns"},
    TwinBeforeFit: {"not_fitted_error"},
}

#: The checks a class without a _design_on step skips (the documented default).
TWIN_CHECKS = {"with_model_reproduces", "with_model_leaves_original", "with_model_redesigns"}


def test_every_check_is_broken_by_some_toy():
    broken = set().union(*BROKEN.values())
    assert broken == set(CHECK_NAMES), f"checks no toy breaks: {set(CHECK_NAMES) - broken}"


@pytest.mark.parametrize("toy", list(BROKEN), ids=lambda c: c.__name__)
def test_broken_toy_fails_exactly_its_checks(toy):
    results = run_checks(Harness(toy))
    failed = {name for name, r in results.items() if r.startswith("failed")}
    assert failed == BROKEN[toy], {k: v for k, v in results.items() if v != "passed"}


# ----------------------------------------------------------- the inertial baseline
# The documented properties of the parent of every toy above.

def _highpass(order: int, fc: float, dt: float) -> np.ndarray:
    from scipy import signal

    z, p, k = signal.butter(order, 2 * np.pi * fc, btype="highpass", analog=True, output="zpk")
    return signal.zpk2sos(*signal.bilinear_zpk(z, p, k, 1 / dt))


@pytest.mark.parametrize("preset", ["seed", "benchmark-3mass", "en50318-2mass"])
def test_inertial_is_the_highpassed_exact_inversion(preset):
    """Noise-free: P̂ - F0 = H(s) p once the start-up step has decayed."""
    from scipy import signal

    model, dt = Pantograph.preset(preset), 1e-3
    rec = Harness(InertialCorrection, model=model).record(model)
    _, acc = model.replay(dt, rec.force)
    est = InertialCorrection().fit(model, dt).estimate(acc, rec.static_force).force
    ref = rec.static_force + signal.sosfilt(_highpass(3, 0.5, dt), rec.force - rec.static_force)
    assert np.abs(est - ref)[-5000:].max() < 1e-3 * rec.force.std()
    single = InertialCorrection(suspension=False).fit(model, dt).estimate(acc, 120.0).force
    ref = 120.0 - model.head_mass * signal.sosfilt(_highpass(3, 0.5, dt), acc[:, 1])
    assert np.allclose(single, ref, rtol=0, atol=1e-9)


def test_inertial_rejects_bias_from_order_three():
    model, dt = Pantograph.preset("benchmark-3mass"), 1e-3
    acc = Harness(InertialCorrection, model=model).record(model).acc
    bias = np.array([0.3, 0.4])
    for order in (2, 3):
        est = InertialCorrection(highpass_order=order).fit(model, dt)
        shift = est.estimate(acc + bias, 120.0).force - est.estimate(acc, 120.0).force
        if order == 3:
            assert np.abs(shift[-5000:]).max() < 1e-6
        else:  # documented: offset k_N b / wc^2 for a relative bias b
            offset = model.stiffness[-1] * (bias[1] - bias[0]) / (2 * np.pi * 0.5) ** 2
            assert shift[-5000:] == pytest.approx(-offset, rel=1e-6)


def test_inertial_mass_error_gives_relative_force_error():
    """Above the suspension resonance an error dm/m in the head mass is a force error dm/m."""
    from dataclasses import replace

    model, dt = Pantograph.preset("benchmark-3mass"), 1e-3
    t = np.arange(10_000) * dt
    force = 120.0 + 20.0 * np.sin(2 * np.pi * 30.0 * t)
    _, acc = model.replay(dt, force)
    heavy = replace(model, masses=model.masses[:-1] + (1.1 * model.masses[-1],))
    right = InertialCorrection().fit(model, dt).estimate(acc, 120.0).force[2000:]
    wrong = InertialCorrection().fit(heavy, dt).estimate(acc, 120.0).force[2000:]
    assert np.std(wrong - right) / np.std(force[2000:]) == pytest.approx(0.1, abs=0.01)


@pytest.mark.parametrize("params, match", [
    ({"highpass_hz": 0.0}, "highpass_hz"), ({"highpass_hz": 600.0}, "highpass_hz"),
    ({"highpass_hz": "0.5"}, "highpass_hz"), ({"highpass_order": 1}, "highpass_order"),
    ({"highpass_order": 3.0}, "highpass_order"), ({"suspension": "yes"}, "suspension"),
])
def test_inertial_rejects_bad_parameters_at_fit(params, match):
    est = InertialCorrection(**params)  # __init__ does no validation (contract)
    with pytest.raises(ValueError, match=match):
        est.fit(Pantograph.preset("seed"), 1e-3)


# ----------------------------------------------------------- bad input to the base class
# Every estimator goes through ForceEstimator.fit/estimate: one clear line, a ValueError.

@pytest.fixture(scope="module")
def small_record():
    return synthetic_training(Pantograph.preset("seed"), 1e-3, seed=11, duration=3.0)


def _with(rec, **changes):
    fields = {"acc": rec.acc, "force": rec.force, "dt": rec.dt,
              "static_force": rec.static_force, **changes}
    return TrainingData(**fields)


@pytest.mark.parametrize("static_force", [None, [120.0], "120", 120 + 0j, True, np.inf])
def test_estimate_rejects_a_static_force_that_is_not_a_number(small_record, static_force):
    est = InertialCorrection().fit(Pantograph.preset("seed"), 1e-3)
    with pytest.raises(ValueError, match="static_force must be") as info:
        est.estimate(small_record.acc, static_force)
    assert "\n" not in str(info.value)


def test_estimate_rejects_complex_and_non_numeric_acc(small_record):
    est = InertialCorrection().fit(Pantograph.preset("seed"), 1e-3)
    with pytest.raises(ValueError, match="acc must be real, got complex"):
        est.estimate(small_record.acc + 1e-3j, 120.0)
    with pytest.raises(ValueError, match="acc must be an array of real numbers"):
        est.estimate([["a", "b"], ["c", "d"]], 120.0)


@pytest.mark.parametrize("dt, match", [(None, "dt must be a real number"),
                                       ("1e-3", "dt must be a real number"),
                                       ([1e-3], "dt must be a real number"),
                                       (0.0, "dt must be > 0")])
def test_fit_rejects_a_dt_that_is_not_a_positive_number(dt, match):
    with pytest.raises(ValueError, match=match):
        InertialCorrection().fit(Pantograph.preset("seed"), dt)
    est = InertialCorrection().fit(Pantograph.preset("seed"), 1e-3)
    if dt is not None:  # estimate(dt=None) means "the fitted dt"
        with pytest.raises(ValueError, match=match):
            est.estimate(np.zeros((10, 2)), 120.0, dt=dt)


def test_fit_rejects_bad_training_records(small_record):
    model, rec = Pantograph.preset("seed"), small_record
    bad = {
        "training must be an estimators.TrainingData": [{"acc": rec.acc}, (rec.acc, rec.force),
                                                        "synthetic"],
        "training.acc must be real": [_with(rec, acc=rec.acc * (1 + 0j))],
        "training.force must be real": [_with(rec, force=rec.force + 1j)],
        r"training.force must have shape \(3000,\)": [_with(rec, force=rec.force[:-1])],
        "training.dt must be a real number": [_with(rec, dt=None), _with(rec, dt="0.001")],
        "training.dt .* differs from dt": [_with(rec, dt=2e-3)],
        "training.static_force must be": [_with(rec, static_force=None)],
        r"training record too short: 1999 samples = 1.999 s, need >= 2 s": [
            _with(rec, acc=rec.acc[:1999], force=rec.force[:1999])],
        "training.force is constant": [_with(rec, force=np.full(rec.force.shape, 120.0))],
    }
    for match, records in bad.items():
        for training in records:
            with pytest.raises(ValueError, match=match) as info:
                InertialCorrection().fit(model, 1e-3, training=training)
            assert "\n" not in str(info.value)
    # the boundary itself is accepted: exactly 2 s
    InertialCorrection().fit(model, 1e-3, training=_with(rec, acc=rec.acc[:2000],
                                                         force=rec.force[:2000]))
