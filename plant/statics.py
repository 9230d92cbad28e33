"""Static equilibrium of the catenary under gravity: the state runs start from.

The CW is held at its design height (pre-sag profile, zero for EN 50318) at
dropper and support points, sagging under its own weight in between; the
reactions at the dropper points are the dropper tensions (plus clamp
weights) and load the MW, whose static shape follows (each wire a tensioned
beam, plant/beam.py, with the heights imposed by Lagrange multipliers).
Dynamic runs are displacements from this state.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from pantobench.plant.beam import beam_element
from pantobench.plant.validate import InputError

#: Standard gravity (m/s²) used for wire and clamp weights.
GRAVITY = 9.81


@dataclass(frozen=True)
class StaticState:
    """Static equilibrium under gravity.

    Attributes
    ----------
    x : ndarray
        Node positions (m).
    cw_height, mw_height : ndarray
        Static heights of CW (relative to the support level) and of the MW
        (relative to its supports) at the nodes (m).
    dropper_tension : ndarray
        Static dropper tensions (N), all > 0.
    steady_arm_force : ndarray
        Static vertical reactions at the steady arms (N).
    cw_rotation : ndarray
        Static CW slope at the nodes (rad), for Hermite interpolation.
    """

    x: np.ndarray
    cw_height: np.ndarray
    mw_height: np.ndarray
    dropper_tension: np.ndarray
    steady_arm_force: np.ndarray
    cw_rotation: np.ndarray


def _wire_static(mesh, wire, point_nodes, point_loads,
                 constrained_nodes, heights):
    """Statics of one wire: gravity + point loads, w prescribed at constrained nodes.

    Returns (w at nodes, θ at nodes, reactions at constrained nodes, upwards).
    """
    h = np.diff(mesh.x)
    ke, _ = beam_element(h, wire.bending_stiffness, wire.tension, wire.mass_per_length)
    n = 2 * mesh.n_nodes
    e = np.arange(h.size)
    dofs = np.stack([2 * e, 2 * e + 1, 2 * e + 2, 2 * e + 3], axis=1)
    k = sp.coo_matrix((ke.ravel(), (np.repeat(dofs, 4, axis=1).ravel(),
                                    np.tile(dofs, (1, 4)).ravel())), shape=(n, n)).tocsc()
    q = -wire.mass_per_length * GRAVITY
    fe = np.stack([q * h / 2, q * h**2 / 12, q * h / 2, -q * h**2 / 12], axis=1)
    f = np.zeros(n)
    np.add.at(f, dofs.ravel(), fe.ravel())
    np.add.at(f, 2 * np.asarray(point_nodes), point_loads)
    cons = 2 * np.asarray(constrained_nodes)
    g = sp.coo_matrix((np.ones(cons.size), (np.arange(cons.size), cons)),
                      shape=(cons.size, n)).tocsc()
    big = sp.bmat([[k, g.T], [g, None]]).tocsc()
    sol = spla.spsolve(big, np.concatenate([f, heights]))
    u, lam = sol[:n], sol[n:]
    return u[0::2], u[1::2], -lam


def static_state(mesh) -> StaticState:
    """Static state of ``mesh``'s catenary (raises if a dropper cannot be taut)."""
    cat = mesh.cat
    dn, sn = mesh.dropper_nodes, mesh.support_nodes
    g = GRAVITY
    # CW: supported at dropper nodes and supports at the design height
    cons = np.concatenate([sn, dn])
    heights = cat.presag_profile(mesh.x[cons])
    cw_w, cw_t, reac = _wire_static(mesh, cat.contact_wire, dn,
                                    -cat.clamp_mass_cw * g * np.ones(dn.size), cons, heights)
    steady = reac[: sn.size]
    tension = reac[sn.size:]
    if np.any(tension <= 0):
        raise InputError(f"static dropper tension {tension.min():.3g} N <= 0: geometry "
                               "cannot hang with every dropper taut")
    mw_w, _, _ = _wire_static(mesh, cat.messenger, dn,
                              -(tension + cat.clamp_mass_mw * g), sn, np.zeros(sn.size))
    return StaticState(mesh.x, cw_w, mw_w, tension, steady, cw_t)
