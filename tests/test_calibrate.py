"""Identification from rig tests: model responses, round trip, identifiability, uncertainty."""

import numpy as np
import pytest

from pantobench.calibration import ModelUncertainty, identify
from pantobench.calibration.frf import measured_frf
from pantobench.calibration.identify import parameter_names, parameter_vector
from pantobench.calibration.model import chain_frf, response
from pantobench.calibration.uncertainty import pantograph_toml
from pantobench.plant import Accelerometer, Pantograph
from pantobench.plant.rig import LoadCell, RigTest, simulate_rig
from pantobench.plant.validate import InputError

SENSOR = Accelerometer()


@pytest.mark.parametrize("preset", ["seed", "benchmark-3mass", "en50318-2mass"])
def test_chain_response_equals_state_space(preset):
    pan = Pantograph.preset(preset)
    ss = pan.state_space()
    f = np.array([0.3, 2.0, 7.5, 19.0])
    ref = np.array([[complex(ss(2j * np.pi * x)[i, 0]) for i in range(2)] for x in f])
    got = chain_frf(pan.masses, pan.stiffness, pan.damping, f)
    np.testing.assert_allclose(got, ref, rtol=1e-10)


def test_measured_frf_of_a_noise_free_test_is_the_model():
    pan = Pantograph.preset("benchmark-3mass")
    cell = LoadCell(noise_rms=1e-9)
    sensor = Accelerometer(noise_rms=1e-9)
    rec = simulate_rig(pan, RigTest(duration_s=30.0), sensor, cell, seed=0)
    frf = measured_frf(rec.force, rec.acc, rec.dt, 5.0, discard=2)
    model = response(pan, sensor, cell, frf.f_hz)
    # left: the accelerometers' linear interpolation of the 10 kHz truth (3e-5 at 30 Hz)
    np.testing.assert_allclose(frf.h, model, rtol=4e-5)


def _zscores(preset, seed, **test):
    base = Pantograph.preset(preset)
    truth = base.perturbed(0.3, rng=seed)
    cal = identify(simulate_rig(truth, RigTest(**test), SENSOR, seed=seed), base, SENSOR)
    full = dict(zip(parameter_names(base.n), parameter_vector(truth), strict=True))
    true = np.log([full[k] for k in cal.names])
    return cal, (np.log(cal.values) - true) / cal.rel_std, np.log(cal.values) - true


@pytest.mark.parametrize("preset, seed", [("benchmark-3mass", 0), ("en50318-2mass", 1),
                                          ("seed", 2)])
def test_round_trip_within_intervals_and_chi2_near_one(preset, seed):
    cal, z, err = _zscores(preset, seed)
    assert 0.7 < cal.chi2_red < 1.4
    assert np.abs(z).max() < 4.0
    head = [cal.names.index(k) for k in (f"m{cal.start.n}", f"k{cal.start.n}")]
    assert np.abs(err[head]).max() < 0.02


def test_tiny_middle_damper_is_flagged_from_the_fisher_information():
    cal, _, _ = _zscores("benchmark-3mass", 0)
    assert any(w.startswith("c2 is poorly identified") for w in cal.warnings)
    assert not any(w.startswith(("m", "k")) for w in cal.warnings)


def test_parameter_the_test_cannot_see_is_held_at_its_start():
    # excited only far above the modes, the head is a free mass: the rest is invisible
    base = Pantograph.preset("en50318-2mass")
    test = RigTest(duration_s=60.0, period_s=2.0, f_lo_hz=60.0, f_hi_hz=90.0)
    cal = identify(simulate_rig(base, test, SENSOR, seed=0), base.perturbed(0.1, corner=True),
                   SENSOR)
    assert "m2" in cal.names
    assert any("held at its start value" in w for w in cal.warnings)
    assert len(cal.names) < 6


def test_bad_identification_input():
    rec = simulate_rig(Pantograph.preset("seed"), RigTest(duration_s=10.0), SENSOR, seed=0)
    with pytest.raises(InputError, match="need at least"):
        identify(rec, Pantograph.preset("seed"), SENSOR, discard=1)
    with pytest.raises(InputError, match="disagrees"):
        identify(rec, Pantograph.preset("seed"), Accelerometer(rate_hz=500.0))


# --------------------------------------------------------------- uncertainty
def test_tolerance_draws_have_the_stated_spread_and_are_seeded():
    pan = Pantograph.preset("seed")
    unc = ModelUncertainty.from_table({"masses_rel": 0.1, "stiffness_std": [700.0, 0, 16.0]},
                                      pan, "x")
    assert unc.names == ("m1", "m2", "m3", "k1", "k3")
    models = unc.draw(4000, 1)
    m = np.array([p.masses for p in models])
    assert np.std(np.log(m), axis=0) == pytest.approx([np.sqrt(np.log1p(0.01))] * 3, rel=0.05)
    assert all(p.stiffness[1] == pan.stiffness[1] for p in models[:10])
    again = unc.draw(3, 1)
    assert [p.masses for p in again] == [p.masses for p in models[:3]]


@pytest.mark.parametrize("table, match", [
    ({"masses_rel": 0.1, "parameters": ["m1"], "log_covariance": [[1.0]]}, "not both"),
    ({"parameters": ["m9"], "log_covariance": [[1.0]]}, "unknown parameter"),
    ({"parameters": ["m1", "m2"], "log_covariance": [[1.0, 2.0], [2.0, 1.0]]},
     "positive semi-definite"),
    ({"parameters": ["m1", "m2"], "log_covariance": [[1.0, 0.5], [0.4, 1.0]]}, "symmetric"),
    ({"damping_rel": -0.1}, ">= 0"),
    ({"mass_rel": 0.1}, "unknown key"),
    ({"stiffness_rel": 0.0}, "every tolerance is 0"),
])
def test_bad_uncertainty_tables(table, match):
    with pytest.raises(InputError, match=match):
        ModelUncertainty.from_table(table, Pantograph.preset("seed"), "p.toml")


def test_zero_parameter_cannot_be_uncertain():
    pan = Pantograph((10.0, 7.0), (0.0, 4000.0), (90.0, 10.0))
    with pytest.raises(InputError, match="of 0"):
        ModelUncertainty.from_table({"stiffness_std": 5.0}, pan, "p.toml")


def test_written_toml_reads_back_with_its_covariance(tmp_path):
    from pantobench.estimate.uncertainty import load_uncertainty
    from pantobench.userfiles import load_pantograph

    cal, _, _ = _zscores("seed", 3, duration_s=30.0)
    unc = ModelUncertainty(cal.pantograph, cal.names, cal.log_cov)
    path = tmp_path / "cal.toml"
    path.write_text(pantograph_toml(cal.pantograph, unc, comment="a\nb"))
    back = load_pantograph(path)
    assert back.masses == cal.pantograph.masses and back.damping == cal.pantograph.damping
    got = load_uncertainty(path, back)
    np.testing.assert_array_equal(got.log_cov, cal.log_cov)
    assert got.names == cal.names


def test_calibration_never_imports_studies():
    import ast
    from pathlib import Path

    from pantobench import calibration

    for path in Path(calibration.__file__).parent.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                [node.module or ""] if isinstance(node, ast.ImportFrom) else []
            assert not any(n.split(".")[0] == "studies" for n in names), path.name


def test_sweep_excitation_identifies_too():
    base = Pantograph.preset("seed")
    truth = base.perturbed(0.3, rng=0)
    cal = identify(simulate_rig(truth, RigTest(kind="sweep"), SENSOR, seed=0), base, SENSOR)
    assert 0.7 < cal.chi2_red < 1.3
    np.testing.assert_allclose(cal.pantograph.masses, truth.masses, rtol=0.005)
    np.testing.assert_allclose(cal.pantograph.stiffness, truth.stiffness, rtol=0.01)


def test_leaving_the_antialias_filter_out_of_the_model_is_a_reported_misfit():
    base = Pantograph.preset("seed")
    rec = simulate_rig(base.perturbed(0.3, rng=4), sensor=SENSOR, seed=4)
    good = identify(rec, base, SENSOR)
    bad = identify(rec, base, Accelerometer.ideal())  # the data sheet forgets the filter
    assert good.chi2_red < 1.3 < 10 < bad.chi2_red
    assert any("reduced chi-square" in w for w in bad.warnings)
