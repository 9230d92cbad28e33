"""Observers with a sensor and an unknown start: ``luenberger-pso``, ``uio``, ``jis``, ``inertial``.

Physics and contracts of the lag compensation (:mod:`estimators._lag`), the
least-squares start-up (:mod:`estimators._decoupling`) and what each
estimator does with ``fit(..., sensor=...)``. Records use seed 2024 or
deterministic sines (never a tuning seed 0-2 nor the scoring seed 424242).
"""

from __future__ import annotations

import numpy as np
import pytest

from pantobench.estimators._decoupling import startup_correction, startup_responses
from pantobench.estimators._lag import compensate, lead_alpha, residual
from pantobench.estimators.inertial import InertialCorrection
from pantobench.estimators.jis import JointInputStateEstimator
from pantobench.estimators.luenberger_pso import LuenbergerPSO
from pantobench.estimators.training import synthetic_training
from pantobench.estimators.uio import UnknownInputObserver
from pantobench.plant import Pantograph
from pantobench.plant.sensors import Accelerometer

DT = 1e-3
PRESETS = ["seed", "benchmark-3mass", "en50318-2mass"]
SENSOR = Accelerometer()


# ------------------------------------------------------------ lag compensation
def test_lead_removes_the_first_order_lag():
    """The documented residuals: 2.2e-3 at 5 Hz, 0.035 at 20 Hz (0.052, 0.209 without)."""
    assert lead_alpha(SENSOR, DT) == pytest.approx(SENSOR.delay_s / DT)
    assert lead_alpha(None, DT) == 0.0 and lead_alpha(Accelerometer(aa_order=0), DT) == 0.0
    with_lead = residual(SENSOR, DT, [5.0, 20.0])
    without = residual(SENSOR, DT, [5.0, 20.0], compensated=False)
    np.testing.assert_allclose(without, [0.0523, 0.2089], rtol=2e-3)
    assert with_lead[0] < 2.5e-3 and with_lead[1] < 0.04
    # second order: the residual grows as f², the lag error as f
    assert with_lead[1] / with_lead[0] == pytest.approx(16.0, rel=0.05)


def test_lead_on_a_filtered_sine_and_contract():
    t = np.arange(0.0, 2.0, DT)
    x = np.sin(2 * np.pi * 10.0 * t)[:, None] * np.ones((1, 2))
    z = Accelerometer(noise_rms=0.0).antialias(t, x)
    before = z.copy()
    zc = compensate(z, lead_alpha(SENSOR, DT))
    np.testing.assert_array_equal(z, before)  # input untouched, new array
    err_raw = np.sqrt(np.mean((z[500:] - x[500:]) ** 2))
    err_lead = np.sqrt(np.mean((zc[500:] - x[500:]) ** 2))
    assert err_raw > 0.07 and err_lead < 0.1 * err_raw  # measured 0.074 and 0.0063
    np.testing.assert_array_equal(compensate(z[:700], 1.7), compensate(z, 1.7)[:700])  # causal


def test_what_each_estimator_does_with_the_sensor():
    for cls in (UnknownInputObserver, JointInputStateEstimator, LuenbergerPSO):
        assert cls.get_tag("uses_sensor")
    assert not InertialCorrection.get_tag("uses_sensor")
    model = Pantograph.preset("seed")
    rec = synthetic_training(model, DT, seed=2024, duration=3.0, sensor=SENSOR)
    for est in (UnknownInputObserver(), JointInputStateEstimator()):
        told = type(est)().fit(model, DT, sensor=SENSOR)
        blind = est.fit(model, DT)
        assert told.lead_alpha_ == pytest.approx(SENSOR.delay_s / DT) and blind.lead_alpha_ == 0
        assert not np.allclose(told.estimate(rec.acc, 120.0).force,
                               blind.estimate(rec.acc, 120.0).force)
    a = InertialCorrection().fit(model, DT, sensor=SENSOR).estimate(rec.acc, 120.0).force
    b = InertialCorrection().fit(model, DT).estimate(rec.acc, 120.0).force
    np.testing.assert_array_equal(a, b)  # documented: it ignores the sensor


def test_jis_noise_from_the_data_sheet():
    model = Pantograph.preset("en50318-2mass")
    ref = JointInputStateEstimator().fit(model, DT)  # no sensor: 0.05 m/s²
    loud = JointInputStateEstimator().fit(model, DT, sensor=Accelerometer(noise_rms=0.1))
    assert loud.force_variance_ == pytest.approx(4 * ref.force_variance_, rel=1e-6)
    fixed = JointInputStateEstimator(acc_noise_std=0.05).fit(
        model, DT, sensor=Accelerometer(noise_rms=0.1))  # a value overrides the data sheet
    assert fixed.force_variance_ == pytest.approx(ref.force_variance_, rel=1e-9)


def test_pso_tunes_through_the_sensor():
    model = Pantograph.preset("en50318-2mass")
    est = LuenbergerPSO(n_particles=2, n_iter=1)
    problem = est.tuning_problem(model, DT, sensor=SENSOR)
    assert problem.training.sensor is SENSOR
    fitted = est.fit(model, DT, sensor=SENSOR)
    assert fitted.lead_alpha_ == pytest.approx(SENSOR.delay_s / DT)
    with pytest.raises(ValueError, match="tune on records of the sensor"):
        LuenbergerPSO(n_particles=2, n_iter=1).fit(model, DT, training=problem.training)


# ------------------------------------------------------------- unknown start
def test_startup_correction_is_causal_and_length_independent():
    est = UnknownInputObserver().fit(Pantograph.preset("seed"), DT)
    from scipy.linalg import expm

    from pantobench.estimators._lti import force_readout

    f, _ = est.system_
    h, _ = force_readout(est.model_)
    g_long = startup_responses(expm(f * DT), h, est.chain_, 5000, DT)
    g_short = startup_responses(expm(f * DT), h, est.chain_, 1200, DT)
    np.testing.assert_allclose(g_short, g_long[:, :1200], rtol=1e-12, atol=1e-14)
    p0 = np.random.default_rng(3).standard_normal(5000) * 20
    np.testing.assert_allclose(startup_correction(p0[:1200], g_short),
                               startup_correction(p0, g_long)[:1200], rtol=1e-9, atol=1e-9)
    # an error that is exactly a switch-on state along (v1, v2) is removed exactly
    theta = np.array([30.0, -12.0])
    clean = startup_correction(theta @ g_long, g_long)
    assert np.max(np.abs(clean[10:])) < 1e-4  # the ridge only: measured 5e-6 N at sample 10


@pytest.mark.parametrize("name", PRESETS)
@pytest.mark.parametrize("cls", [UnknownInputObserver, JointInputStateEstimator])
def test_switched_on_at_a_slow_crest(name, cls):
    """Switched on where a 0.4 Hz force component peaks: the leak alone is tens of N off
    2-4 s later (measured 23-99 N RMS), the least-squares start about 9 N (8.6-9.1 N).

    The start mechanism without the offset estimate; with it (the default) the
    motion's slow acceleration is partly taken for an offset: measured 11-16 N
    switched on at the crest, 3.8-8.8 N from rest.
    """
    model = Pantograph.preset(name)
    t = np.arange(0.0, 15.0, DT)
    force = (model.static_force + 25 * np.sin(2 * np.pi * 1.3 * t)
             + 20 * np.sin(2 * np.pi * 0.4 * t))
    _, acc = model.replay(DT, force)
    k0 = 5625  # a crest of the 0.4 Hz component
    win = slice(2000, 4000)
    rms = {}
    for start in (True, False):
        est = cls(unknown_start=start, bias_corner=None).fit(model, DT)
        mid = est.estimate(acc[k0:], model.static_force).force
        rms[start] = np.sqrt(np.mean((mid[win] - force[k0:][win]) ** 2))
        rest = est.estimate(acc, model.static_force).force[k0:]
        assert np.sqrt(np.mean((rest[win] - force[k0:][win]) ** 2)) < 5.0  # measured 2.3-3.8
    assert rms[True] < 12.0 and rms[False] > 20.0, rms
    est = cls().fit(model, DT)
    mid = est.estimate(acc[k0:], model.static_force).force
    assert np.sqrt(np.mean((mid[win] - force[k0:][win]) ** 2)) < 20.0
    rest = est.estimate(acc, model.static_force).force[k0:]
    assert np.sqrt(np.mean((rest[win] - force[k0:][win]) ** 2)) < 12.0
