"""Pantograph chain: the seed equations of motion, statics, frequencies, perturbation."""

import control
import numpy as np
import pytest

from pantobench.plant import Pantograph
from pantobench.plant.pantograph import _replay_loop


def seed_equations(m, k, c):
    """The seed method's equations of motion written out by hand (force on m3 counted
    upwards), as plant/pantograph.py's module docstring describes them."""
    (m1, m2, m3), (k1, k2, k3), (c1, c2, c3) = m, k, c
    a = np.zeros((6, 6))
    a[0:3, 3:6] = np.eye(3)
    a[3] = [-(k1 + k2) / m1, k2 / m1, 0, -(c1 + c2) / m1, c2 / m1, 0]
    a[4] = [k2 / m2, -(k2 + k3) / m2, k3 / m2, c2 / m2, -(c2 + c3) / m2, c3 / m2]
    a[5] = [0, k3 / m3, -k3 / m3, 0, c3 / m3, -c3 / m3]
    b_up = np.array([0, 0, 0, 0, 0, 1 / m3])
    return a, b_up


def test_seed_matches_equations_of_motion_not_printed_matrices():
    p = Pantograph.preset("seed")
    a, b, c, d = p.matrices()
    a_ref, b_up = seed_equations(p.masses, p.stiffness, p.damping)
    np.testing.assert_allclose(a, a_ref, rtol=1e-14, atol=0)
    # the printed defect: A(5,6) is c3/m2, not c3/m3
    assert a[4, 5] == pytest.approx(100.0 / 9.0)
    # contact force P >= 0 pushes the head down: B = -(force-on-m3-upwards column)
    np.testing.assert_allclose(b[:, 0], -b_up)
    assert b.shape == (6, 1)  # six entries, P/m3 last
    np.testing.assert_allclose(c, a_ref[4:6])
    np.testing.assert_allclose(d[:, 0], [0.0, -1 / 6.0])  # feedthrough on the head


def test_state_space_is_control_object_with_names():
    ss = Pantograph.preset("seed").state_space()
    assert isinstance(ss, control.StateSpace)
    assert ss.ninputs == 1 and ss.noutputs == 2 and ss.nstates == 6
    assert np.abs(ss.D).max() > 0


def test_benchmark_preset_is_seed_reversed():
    s, b = Pantograph.preset("seed"), Pantograph.preset("benchmark-3mass")
    assert b.masses == s.masses[::-1]
    assert b.stiffness == s.stiffness[::-1]
    assert b.damping == s.damping[::-1]


@pytest.mark.parametrize("name", ["seed", "benchmark-3mass", "en50318-2mass"])
def test_mean_force_invisible_in_accelerations(name):
    """Every channel P -> acceleration has a double zero at s = 0."""
    ss = Pantograph.preset(name).state_space()
    np.testing.assert_allclose(control.dcgain(ss), 0.0, atol=1e-12)
    a, b, c, d = Pantograph.preset(name).matrices()
    for s in (1e-3, 2e-3):  # |G(s)| ~ s^2 near 0
        g = c @ np.linalg.solve(s * np.eye(a.shape[0]) - a, b) + d
        if s == 1e-3:
            g1 = np.abs(g)
        else:
            np.testing.assert_allclose(np.abs(g) / g1, 4.0, rtol=1e-2)


def test_two_mass_natural_frequencies_closed_form():
    p = Pantograph.preset("en50318-2mass")
    (m1, m2), (k1, k2) = p.masses, p.stiffness[:2]
    # det(K - w^2 M) = 0 with K = [[k1+k2, -k2], [-k2, k2]]
    aa, bb, cc = m1 * m2, -(m1 * k2 + m2 * (k1 + k2)), k1 * k2
    w2 = np.sort(np.roots([aa, bb, cc]).real)
    np.testing.assert_allclose(p.natural_frequencies(), np.sqrt(w2) / (2 * np.pi), rtol=1e-12)
    # the head on 4200 N/m over a near-free frame: about sqrt(k2 (m1+m2)/(m1 m2)) / 2π
    assert p.natural_frequencies()[1] == pytest.approx(
        np.sqrt(k2 * (m1 + m2) / (m1 * m2)) / (2 * np.pi), rel=0.02)


def test_static_equilibrium():
    p = Pantograph.preset("seed")
    y = p.static_equilibrium()
    f = np.array([p.static_force, 0.0, -p.static_force])
    np.testing.assert_allclose(p.stiffness_matrix() @ y, f, atol=1e-10)
    assert y[0] == pytest.approx(0.0, abs=1e-12)  # the chain passes F0 through
    np.testing.assert_allclose(np.diff(y), -p.static_force / np.array(p.stiffness[1:]))
    y2 = p.static_equilibrium(contact_force=100.0)  # 20 N unbalanced lifts the frame
    assert y2[0] == pytest.approx(20.0 / p.stiffness[0])


def test_perturbation_seeded_and_corner():
    p = Pantograph.preset("seed")
    a = p.perturbed(0.1, np.random.default_rng(3))
    b = p.perturbed(0.1, np.random.default_rng(3))
    c = p.perturbed(0.1, np.random.default_rng(4))
    assert a == b and a != c
    ratios = np.array(a.masses + a.stiffness + a.damping) / np.array(
        p.masses + p.stiffness + p.damping)
    assert np.all(np.abs(ratios - 1) <= 0.1 + 1e-12)
    corner = p.perturbed(0.1, corner=True)
    np.testing.assert_allclose(np.array(corner.masses) / p.masses, 1.1)
    np.testing.assert_allclose(np.array(corner.damping) / p.damping, 1.1)
    with pytest.raises(ValueError, match="u must be < 1"):
        p.perturbed(1.0, corner=True)


def test_replay_agrees_with_python_control():
    """FOH matrix-exponential replay vs control.forced_response (scipy lsim)."""
    p = Pantograph.preset("benchmark-3mass")
    dt = 1e-3
    t = np.arange(0, 3, dt)
    force = p.static_force + 30 * np.sin(2 * np.pi * 3 * t) + 10 * np.sin(2 * np.pi * 11 * t)
    _, acc = p.replay(dt, force)
    resp = control.forced_response(p.state_space(), T=t, U=force - p.static_force)
    np.testing.assert_allclose(acc, resp.outputs.T, atol=1e-6 * np.abs(acc).max())


@pytest.mark.parametrize("pantograph", [
    Pantograph.preset("seed"),
    Pantograph.preset("en50318-2mass"),
    Pantograph.preset("benchmark-3mass").perturbed(0.3, rng=5),
    # free frame (rigid-body mode, eigenvalue 0) and a heavily overdamped head suspension
    Pantograph((10.0, 5.0, 3.0), (0.0, 8000.0, 5000.0), (20.0, 2.0, 4000.0)),
])
def test_replay_equals_the_reference_loop(pantograph):
    """Compiled replay == the original NumPy loop (plant.pantograph._replay_loop) to 1e-9 of
    the largest value, states and accelerations."""
    rng = np.random.default_rng(11)
    dt = 1e-3
    force = pantograph.static_force + np.cumsum(rng.normal(0.0, 2.0, 5000))
    states, acc = pantograph.replay(dt, force)
    x_ref, acc_ref = _replay_loop(pantograph, dt, force)
    assert states.shape == x_ref.shape and acc.shape == acc_ref.shape
    np.testing.assert_allclose(states, x_ref, rtol=0, atol=1e-9 * np.abs(x_ref).max())
    np.testing.assert_allclose(acc, acc_ref, rtol=0, atol=1e-9 * np.abs(acc_ref).max())


def test_replay_short_records():
    p = Pantograph.preset("seed")
    states, acc = p.replay(1e-3, np.array([]))
    assert states.shape == (0, 6) and acc.shape == (0, 2)
    states, acc = p.replay(1e-3, [p.static_force + 5.0])
    np.testing.assert_array_equal(states, 0.0)
    np.testing.assert_allclose(acc[0], [0.0, -5.0 / p.head_mass])


@pytest.mark.parametrize("kwargs, match", [
    ({"masses": (1.0, 0.0), "stiffness": (1.0, 1.0), "damping": (0.0, 0.0)}, "masses"),
    ({"masses": (1.0, 1.0), "stiffness": (1.0, -1.0), "damping": (0.0, 0.0)}, "stiffness"),
    ({"masses": (1.0, 1.0), "stiffness": (1.0, 1.0), "damping": (0.0, -2.0)}, "damping"),
    ({"masses": (1.0, np.nan), "stiffness": (1.0, 1.0), "damping": (0.0, 0.0)}, "finite"),
    ({"masses": (1.0, 1.0), "stiffness": (1.0, 1.0), "damping": (0.0, 0.0),
      "static_force": np.inf}, "static_force"),
    ({"masses": (1.0, 1.0, 1.0), "stiffness": (1.0, 1.0), "damping": (0.0, 0.0)}, "entries"),
])
def test_bad_parameters_raise_named_errors(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Pantograph(**kwargs)


def test_unknown_preset_suggests():
    with pytest.raises(ValueError, match="did you mean 'seed'"):
        Pantograph.preset("sead")
