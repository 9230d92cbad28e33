"""The 2-node Hermite element of a tensioned Euler-Bernoulli beam.

Stiffness = bending (EI, cubic Hermite shape functions) + geometric stiffness
of the tension T, both consistent; mass ρA consistent, or HRZ-lumped
(Hinton, Rock & Zienkiewicz 1976, Earthquake Eng. Struct. Dyn. 4(3)). These
are the standard element matrices of matrix structural analysis (e.g.
Przemieniecki, *Theory of Matrix Structural Analysis*, 1968);
``tests/test_catenary.py`` checks them against the analytic frequencies of a
pinned tensioned beam and the string limit.
"""

from __future__ import annotations

import numpy as np


def beam_element(h, ei, t, rho, lumped=False):
    """Hermite beam element matrices for element lengths ``h`` (array).

    Parameters
    ----------
    h : array_like, shape (e,)
        Element lengths (m).
    ei, t, rho : float
        Bending stiffness (N m²), tension (N), mass per length (kg/m).
    lumped : bool
        HRZ-lumped (diagonal) mass instead of the consistent one.

    Returns
    -------
    k, m : ndarray, shape (e, 4, 4)
        Element stiffness and mass; dofs (w1, θ1, w2, θ2).
    """
    h = np.asarray(h, dtype=float)[:, None, None]
    kb = np.array([[12, 6, -12, 6], [6, 4, -6, 2], [-12, -6, 12, -6], [6, 2, -6, 4]], float)
    hp = np.array([[0, 1, 0, 1], [1, 2, 1, 2], [0, 1, 0, 1], [1, 2, 1, 2]])  # powers of h
    k_bend = ei * kb * h ** (hp - 3)
    kg = np.array([[36, 3, -36, 3], [3, 4, -3, -1], [-36, -3, 36, -3], [3, -1, -3, 4]], float)
    k_geo = t / 30.0 * kg * h ** (hp - 1)
    mm = np.array([[156, 22, 54, -13], [22, 4, 13, -3], [54, 13, 156, -22],
                   [-13, -3, -22, 4]], float)
    m = rho / 420.0 * mm * h ** (hp + 1)
    if lumped:
        diag = np.einsum("eii->ei", m) * (420.0 / 312.0)
        m = np.zeros_like(m)
        idx = np.arange(4)
        m[:, idx, idx] = diag
    return k_bend + k_geo, m

