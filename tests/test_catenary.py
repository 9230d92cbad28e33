"""Catenary: analytic checks of the FE discretisation, statics, energy, modal model."""

import dataclasses

import numpy as np
import pytest
import scipy.linalg as sl
import scipy.sparse as sp

from pantobench.plant import Catenary, Wire
from pantobench.plant.beam import beam_element
from pantobench.plant.fe import FESolver
from pantobench.plant.newmark import Newmark
from pantobench.plant.statics import GRAVITY


def wire_eigs(length, n_el, wire, lumped=False):
    """Natural frequencies (Hz) of one pinned-pinned tensioned beam."""
    h = np.full(n_el, length / n_el)
    ke, me = beam_element(h, wire.bending_stiffness, wire.tension, wire.mass_per_length,
                           lumped=lumped)
    n = 2 * (n_el + 1)
    k, m = np.zeros((n, n)), np.zeros((n, n))
    for e in range(n_el):
        d = slice(2 * e, 2 * e + 4)
        k[d, d] += ke[e]
        m[d, d] += me[e]
    free = np.r_[1:n - 2, n - 1]  # w = 0 at both ends, rotations free
    w2 = sl.eigh(k[np.ix_(free, free)], m[np.ix_(free, free)], eigvals_only=True)
    return np.sqrt(w2) / (2 * np.pi)


def analytic(length, wire, n):
    c = wire.wave_speed
    return n * c / (2 * length) * np.sqrt(1 + (n * np.pi / length) ** 2 *
                                          wire.bending_stiffness / wire.tension)


CW = Wire(20000.0, 1.35, 195.0)


def test_wave_speed():
    cat = Catenary.preset("en50318-2002")
    assert cat.wave_speed == pytest.approx(np.sqrt(20000 / 1.35))
    assert cat.wave_speed == pytest.approx(121.7, abs=0.1)


@pytest.mark.parametrize("lumped, rtol", [(False, 2e-4), (True, 3e-3)])
def test_tensioned_beam_frequencies(lumped, rtol):
    """Consistent mass converges as h^4; HRZ-lumped mass as h^2 and from below."""
    f = wire_eigs(60.0, 160, CW, lumped=lumped)
    n = np.arange(1, 21)
    np.testing.assert_allclose(f[:20], analytic(60.0, CW, n), rtol=rtol)
    if lumped:
        assert np.all(f[:20] <= analytic(60.0, CW, n))


def test_string_limit_and_convergence_under_refinement():
    string = Wire(16000.0, 1.07, 0.0)
    errs = []
    for n_el in (20, 40, 80):
        f = wire_eigs(60.0, n_el, string)
        errs.append(abs(f[9] / analytic(60.0, string, 10) - 1))
    assert errs[0] > errs[1] > errs[2]
    assert errs[1] / errs[2] > 8  # Hermite elements: error ~ h^4
    assert errs[2] < 1e-4


def _cat(**kw):
    return dataclasses.replace(Catenary.preset("en50318-2002"), **kw)


def test_static_equilibrium_balances_gravity():
    cat = Catenary.preset("en50318-2002")
    st = cat.mesh.static_state
    cw_weight = cat.contact_wire.mass_per_length * GRAVITY * cat.length
    clamps = cat.clamp_mass_cw * GRAVITY * cat.dropper_positions.size
    # CW: droppers + steady arms (+ line-end anchors) carry its weight and the clamps
    assert st.dropper_tension.sum() + st.steady_arm_force.sum() == pytest.approx(
        cw_weight + clamps, rel=1e-9)
    assert np.all(st.dropper_tension > 0)
    mid = 5 * cat.span
    assert st.cw_height[cat.mesh.node_of(mid)] == pytest.approx(0.0, abs=1e-12)


def _string_cat(h):
    return _cat(contact_wire=Wire(20000.0, 1.35, 0.0), messenger=Wire(16000.0, 1.07, 0.0),
                element_length=h)


def _richardson(values):
    """O(h) extrapolation: Hermite beams force slope continuity at the dropper
    kinks of a string, so with EI = 0 nodal values converge linearly in h."""
    coarse, fine = values
    return 2 * fine - coarse


def test_static_sag_between_droppers_string_limit():
    sags = []
    for h in (0.1875, 0.09375):
        cat = _string_cat(h)
        st = cat.mesh.static_state
        sags.append(-st.cw_height[cat.mesh.node_of(300 + cat.droppers[3] + 3.0)])
    d = 6.375
    expected = 1.35 * GRAVITY / (2 * 20000.0) * 3.0 * (d - 3.0)  # parabola of a string
    assert sags[0] < sags[1] < expected
    assert _richardson(sags) == pytest.approx(expected, rel=2e-4)


def test_bending_stiffness_reduces_sag_and_converges():
    sags = []
    for h in (0.375, 0.1875, 0.09375):
        cat = _cat(element_length=h)
        sags.append(-cat.mesh.static_state.cw_height[cat.mesh.node_of(300 + cat.droppers[3]
                                                                      + 3.0)])
    string = 1.35 * GRAVITY / (2 * 20000.0) * 3.0 * 3.375
    assert 0.85 * string < sags[-1] < string  # EI = 195 N m² stiffens a 6.4 m bay a little
    assert abs(sags[2] - sags[1]) < 0.2 * abs(sags[1] - sags[0])


def test_messenger_static_shape_matches_string_under_point_loads():
    values = []
    for h in (0.1875, 0.09375):
        cat = _string_cat(h)
        mesh = cat.mesh
        st = mesh.static_state
        span0 = 4 * cat.span
        xs = span0 + np.asarray(cat.droppers)
        loads = st.dropper_tension[4 * 9:5 * 9] + cat.clamp_mass_mw * GRAVITY
        L, q, xi = cat.span, 1.07 * GRAVITY, 30.0
        # string: T w(x) = -M(x), M the simply supported bending moment of all loads
        moment = q * xi * (L - xi) / 2 + sum(
            P * ((L - (p - span0)) * xi / L if xi <= p - span0 else (p - span0) * (L - xi) / L)
            for P, p in zip(loads, xs, strict=True))
        values.append((st.mw_height[mesh.node_of(span0 + xi)], -moment / 16000.0))
    assert _richardson([v[0] for v in values]) == pytest.approx(values[-1][1], rel=2e-4)


def test_undamped_newmark_conserves_energy():
    cat = _cat(rayleigh_alpha=0.0, rayleigh_beta=0.0)
    nm = Newmark(1e-3)
    fe = FESolver(cat, nm)
    rng = np.random.default_rng(0)
    fe.u = fe._static_lu.solve(rng.standard_normal(fe.mesh.n_free))
    fe.a = -sp.linalg.spsolve(fe.m.tocsc(), fe.k @ fe.u)

    def energy():
        return 0.5 * fe.v @ (fe.m @ fe.v) + 0.5 * fe.u @ (fe.k @ fe.u)

    e0 = energy()
    for _ in range(200):
        fe.commit(fe.predictor())
    assert energy() == pytest.approx(e0, rel=1e-9)


def test_lumped_modal_frequencies_agree_with_consistent_fe():
    """Two discretisations of the same catenary: first 40 frequencies within 0.3 %."""
    from pantobench.plant.modal import cached_modal_data

    cat = Catenary.preset("en50318-2002")
    omega = cached_modal_data(cat, 80.0)["omega"]  # the modal model's own (cached) modes
    k, m = cat.mesh.matrices
    w2 = sp.linalg.eigsh(k, k=40, M=m, sigma=-1.0, which="LM", return_eigenvectors=False)
    np.testing.assert_allclose(omega[:40], np.sqrt(np.sort(w2)), rtol=3e-3)


@pytest.mark.parametrize("kw, match", [
    ({"droppers": (4.5, 61.0)}, "outside its span"),
    ({"droppers": (0.0, 10.0)}, "outside its span"),
    ({"contact_wire": Wire(-1.0, 1.35, 195.0)}, "contact_wire.tension"),
    ({"messenger": Wire(16000.0, 1.07, -5.0)}, "messenger.bending_stiffness"),
    ({"dropper_stiffness": np.nan}, "dropper_stiffness"),
    ({"span": 0.0}, "span"),
    ({"element_length": 10.0}, "element_length"),
])
def test_bad_catenary_raises(kw, match):
    with pytest.raises(ValueError, match=match):
        _cat(**kw)


def test_speed_checks():
    cat = Catenary.preset("en50318-2002")
    with pytest.raises(ValueError, match="wave speed"):
        cat.check_speed(cat.wave_speed * 3.6)
    with pytest.raises(ValueError, match="speed"):
        cat.check_speed(0.0)
    with pytest.warns(UserWarning, match="0.7"):
        cat.check_speed(0.75 * cat.wave_speed * 3.6)
    with pytest.raises(ValueError, match="unknown catenary preset"):
        Catenary.preset("en50318")


def test_catenary_pickles_with_its_mesh():
    """Studies ship catenaries to Dask workers: a cached mesh must not break pickling."""
    import pickle

    cat = Catenary.preset("en50318-2002")
    _ = cat.mesh.static_state
    back = pickle.loads(pickle.dumps(cat))
    assert back == cat
    np.testing.assert_array_equal(back.mesh.static_state.dropper_tension,
                                  cat.mesh.static_state.dropper_tension)
