"""The FE oracle: the sparse catenary model integrated on every dof.

Hermite beams with consistent mass (plant/mesh.py), Rayleigh damping and
Newmark's average-acceleration rule (plant/newmark.py) on all free dofs,
one sparse LU of the effective stiffness per run. Slow but free of modal
truncation and mass lumping, so the modal model is checked against it
(``tests/test_physics_slow.py``).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse.linalg as spla

from pantobench.plant.newmark import Newmark
from pantobench.plant.solver import CatenarySolver


class FESolver(CatenarySolver):
    """Sparse FE catenary (consistent mass), Newmark on every dof: the oracle.

    Parameters
    ----------
    cat : Catenary
        The line.
    nm : Newmark
        Integration constants of the run's step.
    """

    name = "fe"

    def __init__(self, cat, nm: Newmark):
        mesh = cat.mesh
        self.mesh = mesh
        self.k, self.m = mesh.matrices
        self.c = mesh.damping()
        self.nm = nm
        keff = (self.k + nm.a0 * self.m + nm.a1 * self.c).tocsc()
        self._lu = spla.splu(keff)
        self._static_lu = spla.splu(self.k.tocsc())
        n = mesh.n_free
        self.u = np.zeros(n)
        self.v = np.zeros(n)
        self.a = np.zeros(n)
        self.cw_d = mesh.cw_dof(mesh.dropper_nodes)
        self.mw_d = mesh.mw_dof(mesh.dropper_nodes)
        # responses to unit dropper forces b_j = e_cw - e_mw (push CW up, MW down)
        b = np.zeros((n, self.cw_d.size))
        cols = np.arange(self.cw_d.size)
        b[self.cw_d, cols] = 1.0
        b[self.mw_d, cols] = -1.0
        self.fb_drop = self._lu.solve(b)
        self.sup_dofs = mesh.cw_dof(mesh.support_nodes)

    def set_static_load(self, loc, force):
        """Set the displacement to the static state ``K u = f`` under ``force`` at ``loc``.

        Parameters
        ----------
        loc : tuple
            Contact-point location ``(element, dofs, weights)`` of
            :func:`plant.solver.locate`.
        force : float
            Upward force on the CW at ``loc`` (N).

        Returns
        -------
        cw : float
            CW displacement at ``loc`` (m).
        s : ndarray, shape (n_droppers,)
            Dropper elongations, MW minus CW (m).
        """
        _, idx, w = loc
        f = np.zeros(self.mesh.n_free)
        np.add.at(f, idx, w * force)
        self.u = self._static_lu.solve(f)
        return self.cw_at(self.u, loc), self.dropper_s(self.u)

    def predictor(self):
        """Newmark predictor: ``K_eff⁻¹ (M rm + C rc)`` with no load."""
        rm, rc = self.nm.rhs(self.u, self.v, self.a)
        return self._lu.solve(self.m @ rm + self.c @ rc)

    def contact_response(self, loc):
        """``K_eff⁻¹`` applied to a unit upward force at the contact point."""
        _, idx, w = loc
        f = np.zeros(self.mesh.n_free)
        np.add.at(f, idx, w)
        return self._lu.solve(f)

    def cw_at(self, u, loc):
        """CW displacement at the contact point (Hermite interpolation)."""
        return float(loc[2] @ u[loc[1]])

    def dropper_s(self, u):
        """Dropper elongations MW minus CW."""
        return u[self.mw_d] - u[self.cw_d]

    def response_s(self, resp):
        """Dropper elongations s for a response vector (or matrix of columns)."""
        return resp[self.mw_d] - resp[self.cw_d]

    def commit(self, u_new):
        """Accept ``u_new``; Newmark update of velocity and acceleration."""
        self.v, self.a = self.nm.advance(u_new, self.u, self.v, self.a)
        self.u = u_new

    def support_uplift(self, loc, lam, tau, active):
        """CW displacement at the supports (0 at the pinned line ends)."""
        return np.where(self.sup_dofs >= 0, self.u[self.sup_dofs], 0.0)

    def contact_self(self, loc, resp_c):
        """CW displacement at the contact point per unit contact force."""
        return self.cw_at(resp_c, loc)

    def contact_s(self, loc, resp_c):
        """Dropper s per unit contact force."""
        return self.response_s(resp_c)

    def dropper_block(self):
        """Dropper s per unit dropper correction (droppers x droppers)."""
        return self.response_s(self.fb_drop)

    def contact_cw_of_dropper(self, loc):
        """CW displacement at the contact point per unit dropper correction."""
        return loc[2] @ self.fb_drop[loc[1], :]
