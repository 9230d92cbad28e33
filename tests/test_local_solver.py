"""The contact/dropper complementarity solve against brute-force enumeration."""

import itertools

import numpy as np
import pytest

from pantobench.plant._modal_kernel import _solve_local as solve_compiled
from pantobench.plant.coupled import _solve_local as solve_python


def _problem(rng, n_drop=3):
    """A physical instance: SPD stiffness with linear droppers, a contact point."""
    n = 10
    a = rng.standard_normal((n, n))
    k = a @ a.T + n * np.eye(n)
    k_d, k_c, c_pan = 5.0, 8.0, 0.05
    g = []
    for j in range(n_drop):
        v = np.zeros(n)
        v[2 * j], v[2 * j + 1] = 1.0, -1.0  # s = u_a - u_b
        g.append(v)
        k += k_d * np.outer(v, v)
    g = np.array(g)
    h = rng.standard_normal(n)
    f = np.linalg.inv(k)
    w_cc = -k_c * (h @ f @ h + c_pan)
    w_dc = -k_d * (g @ f @ h)  # s per unit contact force
    w_cd = k_c * (g @ f @ h)  # contact CW displacement per unit correction (-g)
    w_dd = k_d * (g @ f @ g.T)
    scale = rng.uniform(0.5, 2.0)
    psi_c = scale * rng.standard_normal()
    psi_d = scale * rng.standard_normal(n_drop)
    return psi_c, psi_d, w_cc, w_cd, w_dc, w_dd


def _brute(psi_c, psi_d, w_cc, w_cd, w_dc, w_dd):
    """Unique solution of the LCP by trying every active set."""
    n = psi_d.size
    wmat = np.block([[np.array([[w_cc]]), w_cd[None, :]], [w_dc[:, None], w_dd]])
    psi = np.concatenate([[psi_c], psi_d])
    sols = []
    for mask in itertools.product([False, True], repeat=n + 1):
        m = np.array(mask)
        tau = np.zeros(n + 1)
        if m.any():
            sub = np.eye(m.sum()) - wmat[np.ix_(m, m)]
            tau[m] = np.linalg.solve(sub, psi[m])
        full = psi + wmat @ tau
        if np.all(tau[m] > -1e-12) and np.all(full[~m] <= 1e-12):
            sols.append(tau)
    assert len(sols) >= 1
    return sols[0]


@pytest.mark.parametrize("seed", range(200))
def test_active_set_matches_brute_force(seed):
    rng = np.random.default_rng(seed)
    prob = _problem(rng)
    ref = _brute(*prob)
    for prev in (np.zeros(0, int), np.array([0]), np.array([1, 2])):
        lam, tau, active = solve_python(*prob, prev)
        full = np.zeros(prob[1].size)
        full[active] = tau
        np.testing.assert_allclose(np.concatenate([[lam], full]), ref, atol=1e-10)
        mask = np.zeros(prob[1].size, bool)
        mask[prev] = True
        lam2, tau2, _ = solve_compiled(*prob, mask)
        np.testing.assert_allclose(np.concatenate([[lam2], tau2]), ref, atol=1e-10)
