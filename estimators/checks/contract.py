"""Contract checks: construction, parameters, tags, fitting, the sensor, inputs left alone.

Each ``check_<name>(h)`` takes a :class:`~estimators.checks._harness.Harness`
and raises ``AssertionError`` (or :class:`SkipCheck`) with a message that
says what is wrong.
"""

from __future__ import annotations

import copy
import sys

import numpy as np

from pantobench.estimators.base import TAG_DEFAULTS, ForceEstimator, NotFittedError, TrainingData
from pantobench.estimators.checks._harness import (
    Harness,
    defaults,
    expect_error,
    outputs_equal,
    same,
    signature_params,
)
from pantobench.estimators.checks.records import SCORING_SEED
from pantobench.plant.sensors import Accelerometer

#: Seed of the explicit training record of the input-mutation check.
MUTATION_TRAINING_SEED = 424_243

_BOOL_TAGS = ("online", "uses_prior", "needs_training", "stochastic", "uses_sensor")


def check_default_constructible(h: Harness) -> None:
    """A ForceEstimator subclass; keyword parameters only, each with a default."""
    cls = h.cls
    assert isinstance(cls, type) and issubclass(cls, ForceEstimator), \
        f"{cls!r} is not a ForceEstimator subclass"
    for p in signature_params(cls):
        assert p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD), \
            f"__init__ takes *{p.name}; parameters must be explicit keywords"
        assert p.default is not p.empty, f"parameter {p.name!r} has no default"
    try:
        cls()
    except Exception as exc:
        raise AssertionError(f"{cls.__name__}() raised {type(exc).__name__}: {exc}") from exc


def check_params_round_trip(h: Harness) -> None:
    """get_params() equals the constructor kwargs; set_params and clone keep them."""
    cls = h.cls
    defaults_ = defaults(cls)
    est = cls()
    params = est.get_params()
    assert set(params) == set(defaults_), \
        f"get_params() keys {sorted(params)} != __init__ parameters {sorted(defaults_)}"
    for name, value in defaults_.items():
        assert same(params[name], value), \
            f"get_params()[{name!r}] = {params[name]!r}, constructor default {value!r}"
    kwargs = copy.deepcopy(h.params) or copy.deepcopy(defaults_)
    est = cls(**kwargs)
    got = est.get_params()
    for name, value in kwargs.items():
        assert same(got[name], value), \
            f"{cls.__name__}({name}={value!r}).get_params()[{name!r}] = {got[name]!r}"
    fresh = cls()
    ret = fresh.set_params(**copy.deepcopy(kwargs))
    assert ret is fresh, "set_params() must return self"
    assert same(fresh.get_params(), got), \
        f"after set_params(**params) get_params() = {fresh.get_params()!r}, expected {got!r}"
    expect_error(ValueError, lambda: cls().set_params(no_such_parameter_=1),
                 "set_params(no_such_parameter_=1)")
    twin = est.clone()
    assert type(twin) is cls and twin is not est, "clone() must return a new instance of the class"
    assert same(twin.get_params(), got), \
        f"clone().get_params() = {twin.get_params()!r}, expected {got!r}"


def check_init_does_no_work(h: Harness) -> None:
    """__init__ stores each parameter unchanged (same object) and sets nothing else."""
    cls = h.cls
    kwargs = {**copy.deepcopy(defaults(cls)), **copy.deepcopy(h.params)}
    est = cls(**kwargs)
    for name, value in kwargs.items():
        assert hasattr(est, name), f"__init__ does not store parameter {name!r}"
        assert getattr(est, name) is value, \
            f"__init__ changed parameter {name!r}: passed {value!r}, stored {getattr(est, name)!r}"
    state = set(vars(est))
    learned = sorted(a for a in state if a.endswith("_") and not a.startswith("__"))
    assert not learned, f"__init__ sets attributes ending in '_' (fit's job): {learned}"
    extra = sorted(state - set(kwargs))
    assert not extra, f"__init__ sets attributes that are not parameters: {extra}"


def check_parameters_declared(h: Harness) -> None:
    """Every constructor parameter has a constraint declaration, and every default meets it.

    The declarations (``_parameter_constraints``, :mod:`estimators._constraints`)
    are what a study configuration is checked against before anything runs.

    Parameters
    ----------
    h : Harness
        The class under test.
    """
    from pantobench.estimators._constraints import check_declaration

    problems = check_declaration(h.cls)
    assert not problems, f"{h.cls.__name__}: {'; '.join(problems)}"
    import inspect

    given = {k: v for k, v in defaults(h.cls).items() if v is not inspect.Parameter.empty}
    try:
        h.cls.validate_params(given)
    except ValueError as exc:
        raise AssertionError(f"a default violates its own constraint: {exc}") from None


def check_documented(h: Harness) -> None:
    """The class and its module have docstrings (method, reference, failure modes)."""
    cls = h.cls
    assert (cls.__dict__.get("__doc__") or "").strip(), f"{cls.__name__} has no class docstring"
    module = sys.modules.get(cls.__module__)
    assert module is not None and (module.__doc__ or "").strip(), \
        f"module {cls.__module__} has no docstring"


def check_tags_complete(h: Harness) -> None:
    """Tags: only known names, every one resolved, of the right types."""
    cls = h.cls
    assert isinstance(cls.tags, dict), f"tags must be a dict, got {type(cls.tags).__name__}"
    unknown = sorted(set(cls.tags) - set(TAG_DEFAULTS))
    assert not unknown, f"unknown tags {unknown} (known: {sorted(TAG_DEFAULTS)})"
    tags = cls.all_tags()
    missing = sorted(set(TAG_DEFAULTS) - set(tags))
    assert not missing, f"tags missing: {missing}"
    for name in _BOOL_TAGS:
        assert isinstance(tags[name], bool), \
            f"tag {name!r} must be a bool, got {tags[name]!r} ({type(tags[name]).__name__})"
    ref = tags["reference"]
    assert isinstance(ref, str) and ref.strip(), \
        f"tag 'reference' must be a non-empty str, got {ref!r}"
    if tags["stochastic"]:
        assert "random_state" in cls._param_names(), \
            "stochastic estimators must take a random_state parameter"


def check_not_fitted_error(h: Harness) -> None:
    """estimate() and with_model() before fit() (and on a clone of a fitted one) raise."""
    expect_error(NotFittedError, lambda: h.new().estimate(h.acc, h.f0),
                 "estimate() before fit()")
    expect_error(NotFittedError, lambda: h.new().with_model(h.model),
                 "with_model() before fit()")
    expect_error(NotFittedError, lambda: h.fitted().clone().estimate(h.acc, h.f0),
                 "estimate() on clone() of a fitted estimator")


def check_fit_returns_self(h: Harness) -> None:
    """fit() returns self, sets learned attributes ending in '_', leaves parameters alone."""
    for sensor in (False, True):
        info = h.fit_info(sensor)
        what = "fit(model, dt, sensor=...)" if sensor else "fit(model, dt)"
        assert info["returned"] is info["est"], f"{what} returned {info['returned']!r}, not self"
        new = info["attrs_after"] - info["attrs_before"]
        assert {"model_", "dt_", "sensor_"} <= info["attrs_after"], \
            f"{what} did not set model_, dt_ and sensor_ (does it bypass ForceEstimator.fit?)"
        public = sorted(a for a in new if not a.startswith("_") and not a.endswith("_"))
        assert not public, f"{what} sets public attributes not ending in '_': {public}"
        assert same(info["params_after"], info["params_before"]), \
            f"{what} changed parameters: {info['params_before']!r} -> {info['params_after']!r}"


def check_no_training_on_scoring_seed(h: Harness) -> None:
    """No fit trains on synthetic_training(seed=SCORING_SEED), the scoring records' seed."""
    fits = [(h.model, s, h.fit_info(s)["training_seeds"]) for s in (False, True)]
    fits += [(m, s, h.training_seeds(m, s)) for m in h.accuracy_models if m != h.model
             for s in (False, True)]
    for model, sensor, seeds in fits:
        assert SCORING_SEED not in seeds, \
            f"fit on {model.name!r}{' with a sensor' if sensor else ''} trained on " \
            f"synthetic_training(seed={SCORING_SEED}), the seed of the scoring records " \
            f"(seeds used: {seeds})"


def check_no_input_mutation(h: Harness) -> None:
    """fit() leaves model and training data alone; estimate() leaves acc alone."""
    from pantobench.estimators.training import synthetic_training

    assert h.fit_info()["model_unchanged"], "fit(model, dt) modified the model"
    training = synthetic_training(h.model, h.dt, seed=MUTATION_TRAINING_SEED, duration=5.0)
    training = TrainingData(acc=training.acc.copy(), force=training.force.copy(),
                            dt=training.dt, static_force=training.static_force)
    saved = copy.deepcopy(training)
    model_saved = copy.deepcopy(h.model)
    h.new().fit(h.model, h.dt, training=training)
    assert np.array_equal(training.acc, saved.acc), "fit() modified training.acc"
    assert np.array_equal(training.force, saved.force), "fit() modified training.force"
    assert same(h.model, model_saved), "fit(model, dt, training) modified the model"
    acc, saved_acc = h.acc, h.acc
    h.fitted().estimate(acc, h.f0)
    assert np.array_equal(acc, saved_acc), "estimate() modified acc"
    frozen = h.acc
    frozen.flags.writeable = False
    try:
        h.fitted().estimate(frozen, h.f0)
    except Exception as exc:
        raise AssertionError(f"estimate() fails on a read-only acc array: "
                             f"{type(exc).__name__}: {exc}") from exc


def check_sensor_contract(h: Harness) -> None:
    """The ``sensor`` argument of ``fit`` is validated and ``uses_sensor`` tells the truth.

    ``fit(sensor=...)`` refuses a wrong type, another rate and training of
    another sensor, and keeps the sensor as ``sensor_``; the sensor changes
    the output if and only if the class is tagged ``uses_sensor``.

    Parameters
    ----------
    h : Harness
        The estimator class under test, with its cached fits and records.
    """
    sensor = h.sensor
    expect_error(TypeError, lambda: h.new().fit(h.model, h.dt, sensor="default"),
                 "fit(sensor='default')")
    other_rate = Accelerometer(rate_hz=0.5 / h.dt)
    expect_error(ValueError, lambda: h.new().fit(h.model, h.dt, sensor=other_rate),
                 f"fit(dt={h.dt:g}, sensor at {other_rate.rate_hz:g} Hz)", match="rate")
    from pantobench.estimators.training import synthetic_training

    plain = synthetic_training(h.model, h.dt, seed=MUTATION_TRAINING_SEED, duration=2.5)
    expect_error(ValueError, lambda: h.new().fit(h.model, h.dt, training=plain, sensor=sensor),
                 "fit(sensor=default) with a training record of an ideal sampler",
                 match="sensor")
    assert h.fitted(True).sensor_ == sensor, "fit(sensor=...) did not keep sensor_"
    changed = outputs_equal(h.reference(False), h.reference(True))
    if h.cls.all_tags()["uses_sensor"]:
        assert changed is not None, \
            "tagged uses_sensor=True but fit(sensor=...) gives the same output as without"
    else:
        assert changed is None, \
            f"tagged uses_sensor=False but fit(sensor=...) changes the output: {changed}"
