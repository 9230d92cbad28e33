"""FE discretisation of a catenary: nodes, dof numbering, assembled K and M.

Contact wire (CW) and messenger wire (MW) share the nodes; every dropper and
support is a node, and elements are at most ``Catenary.element_length``
long. Each wire is a chain of Hermite beam elements (plant/beam.py); the
droppers are linear springs between the CW and MW nodes (their slack is
handled by the run, plant/coupled.py), clamp masses are lumped at the
dropper nodes and the steady arms (mass, vertical spring) at the interior
supports. The MW is fixed at every support, the CW pinned at the line ends.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np
import scipy.sparse as sp

from pantobench.plant.beam import beam_element
from pantobench.plant.statics import StaticState, static_state


class Mesh:
    """FE discretisation of a :class:`Catenary` (same nodes for CW and MW).

    Dof numbering interleaves the two wires node by node so K and M are
    narrow-banded: node i has CW dofs (4i, 4i+1) = (w, θ) and MW dofs
    (4i+2, 4i+3). Fixed dofs are removed; ``free`` maps them.

    Parameters
    ----------
    cat : Catenary
        The line to discretise.

    Attributes
    ----------
    x : ndarray, shape (n_nodes,)
        Node positions along the line (m), ascending.
    support_nodes, dropper_nodes : ndarray of int
        Node index of each support and each dropper, in line order.
    fixed : ndarray of int
        Fixed full dofs: the MW at every support, the CW at the line ends.
    free : ndarray of int
        Full dof index of each free dof.
    full_to_free : ndarray of int, shape (n_full,)
        Free index of each full dof, -1 if fixed.
    n_full, n_free : int
        Number of full and of free dofs.
    """

    def __init__(self, cat):
        self.cat = cat
        keys = np.unique(np.round(np.concatenate([cat.support_positions,
                                                  cat.dropper_positions]), 9))
        xs = [keys[:1]]
        for a, b in zip(keys[:-1], keys[1:], strict=True):
            n = max(1, int(np.ceil((b - a) / cat.element_length - 1e-9)))
            xs.append(np.linspace(a, b, n + 1)[1:])
        self.x = np.concatenate(xs)
        self.n_nodes = self.x.size
        self.support_nodes = np.array([self.node_of(p) for p in cat.support_positions])
        self.dropper_nodes = np.array([self.node_of(p) for p in cat.dropper_positions])
        ndof = 4 * self.n_nodes
        fixed = set()
        for j, n in enumerate(self.support_nodes):
            fixed.add(4 * n + 2)  # MW fixed at every support
            if j in (0, len(self.support_nodes) - 1):
                fixed.add(4 * n)  # CW pinned at the line ends
        self.fixed = np.array(sorted(fixed))
        mask = np.ones(ndof, bool)
        mask[self.fixed] = False
        self.free = np.flatnonzero(mask)
        self.full_to_free = -np.ones(ndof, int)
        self.full_to_free[self.free] = np.arange(self.free.size)
        self.n_full = ndof
        self.n_free = self.free.size

    # -------------------------------------------------------------- helpers
    def node_of(self, pos: float) -> int:
        """Index of the node nearest to ``pos`` (m)."""
        return int(np.argmin(np.abs(self.x - pos)))

    def cw_dof(self, node) -> np.ndarray:
        """Free index of the CW displacement dof ``w`` at ``node`` (int or array), -1 if fixed."""
        return self.full_to_free[4 * np.asarray(node)]

    def mw_dof(self, node) -> np.ndarray:
        """Free index of the MW displacement dof ``w`` at ``node`` (int or array), -1 if fixed."""
        return self.full_to_free[4 * np.asarray(node) + 2]

    @cached_property
    def matrices(self) -> tuple[sp.csc_matrix, sp.csc_matrix]:
        """Stiffness and consistent mass of the free dofs (droppers, steady arms included)."""
        return self._assemble(lumped=False)

    @cached_property
    def matrices_lumped(self) -> tuple[sp.csc_matrix, sp.csc_matrix]:
        """Stiffness and HRZ-lumped (diagonal) mass of the free dofs.

        HRZ lumping (Hinton, Rock & Zienkiewicz 1976): the diagonal of the
        consistent element mass scaled so the translational terms sum to the
        element mass: ρh/2 per node, ρh³/78 per rotation.
        """
        return self._assemble(lumped=True)

    def _assemble(self, lumped: bool):
        cat = self.cat
        rows, cols, kv, mv = [], [], [], []
        h = np.diff(self.x)
        for wire, off in ((cat.contact_wire, 0), (cat.messenger, 2)):
            ke, me = beam_element(h, wire.bending_stiffness, wire.tension,
                                   wire.mass_per_length, lumped=lumped)
            e = np.arange(h.size)
            dofs = np.stack([4 * e + off, 4 * e + off + 1, 4 * (e + 1) + off,
                             4 * (e + 1) + off + 1], axis=1)
            rows.append(np.repeat(dofs, 4, axis=1).ravel())
            cols.append(np.tile(dofs, (1, 4)).ravel())
            kv.append(ke.ravel())
            mv.append(me.ravel())
        # droppers: spring between CW and MW nodes; clamp masses
        kd = cat.dropper_stiffness
        for n in self.dropper_nodes:
            c, m = 4 * n, 4 * n + 2
            rows.append(np.array([c, c, m, m]))
            cols.append(np.array([c, m, c, m]))
            kv.append(np.array([kd, -kd, -kd, kd]))
            mv.append(np.zeros(4))
            rows.append(np.array([c, m]))
            cols.append(np.array([c, m]))
            kv.append(np.zeros(2))
            mv.append(np.array([cat.clamp_mass_cw, cat.clamp_mass_mw]))
        # steady arms at interior supports
        for n in self.support_nodes[1:-1]:
            rows.append(np.array([4 * n]))
            cols.append(np.array([4 * n]))
            kv.append(np.array([cat.steady_arm_stiffness]))
            mv.append(np.array([cat.steady_arm_mass]))
        r, c = np.concatenate(rows), np.concatenate(cols)
        shape = (self.n_full, self.n_full)
        k = sp.coo_matrix((np.concatenate(kv), (r, c)), shape=shape).tocsc()
        m = sp.coo_matrix((np.concatenate(mv), (r, c)), shape=shape).tocsc()
        f = self.free
        return k[f][:, f].tocsc(), m[f][:, f].tocsc()

    def damping(self) -> sp.csc_matrix:
        """Rayleigh damping matrix ``α M + β K`` of the free dofs (consistent mass)."""
        k, m = self.matrices
        return (self.cat.rayleigh_alpha * m + self.cat.rayleigh_beta * k).tocsc()

    def cw_element(self, pos: float) -> tuple[int, np.ndarray, np.ndarray]:
        """Contact-wire element holding ``pos``, its CW dofs and Hermite weights.

        Parameters
        ----------
        pos : float
            Position along the line (m), between 0 and the line length.

        Returns
        -------
        e : int
            Element index (between nodes ``e`` and ``e + 1``).
        dofs : ndarray of int, shape (4,)
            Free indices of (w, θ) at node ``e`` and at node ``e + 1``, -1 if fixed.
        weights : ndarray, shape (4,)
            Hermite weights: the CW displacement at ``pos`` is their dot product
            with the values of those dofs (zero at a fixed dof).
        """
        e, idx, w = self.cw_elements(np.array([pos], dtype=float))
        return int(e[0]), idx[0], w[0]

    def cw_elements(self, pos: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Vectorised :meth:`cw_element` over an array of positions.

        Parameters
        ----------
        pos : array_like, shape (n,)
            Positions along the line (m).

        Returns
        -------
        e : ndarray of int, shape (n,)
            Element index of each position.
        dofs : ndarray of int, shape (n, 4)
            Free CW dofs of each element, -1 if fixed.
        weights : ndarray, shape (n, 4)
            Hermite weights of each position.
        """
        pos = np.asarray(pos, dtype=float)
        e = np.clip(np.searchsorted(self.x, pos, side="right") - 1, 0, self.n_nodes - 2)
        h = self.x[e + 1] - self.x[e]
        s = (pos - self.x[e]) / h
        w = np.stack([1 - 3 * s**2 + 2 * s**3, h * (s - 2 * s**2 + s**3),
                      3 * s**2 - 2 * s**3, h * (-s**2 + s**3)], axis=1)
        full = np.stack([4 * e, 4 * e + 1, 4 * (e + 1), 4 * (e + 1) + 1], axis=1)
        return e, self.full_to_free[full], w

    @cached_property
    def cw_free_dofs(self) -> np.ndarray:
        """Free dofs of the CW (w and θ of every node), in node order."""
        full = np.stack([4 * np.arange(self.n_nodes), 4 * np.arange(self.n_nodes) + 1], 1)
        idx = self.full_to_free[full.ravel()]
        return idx[idx >= 0]

    @cached_property
    def static_state(self) -> StaticState:
        """Static equilibrium under gravity (:func:`plant.statics.static_state`), built once."""
        return static_state(self)
