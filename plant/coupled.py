"""Coupled pantograph-catenary run: one time loop, two catenary solvers.

Time integration is Newmark's average-acceleration rule (plant/newmark.py)
applied to catenary and pantograph alike. The only nonlinear elements are
local:

* the contact, a penalty spring ``λ = k_c max(0, δ)`` on the penetration
  ``δ = y_head - w_cw(x)`` that cannot pull (loss of contact is counted);
* the droppers, linear in the catenary matrices, whose force is cancelled by
  a correction ``τ = max(0, -(T0 + k_d s))`` when they would push
  (``s`` = MW minus CW displacement at the dropper, ``T0`` its static tension).

Each step first solves the linear predictor with no local forces, then the
small complementarity problem for the local forces exactly (active-set
iteration on the Newmark effective compliances), then superposes. The
catenary solver is either the sparse FE model (:class:`plant.fe.FESolver`,
the oracle) or the truncated modal model (:class:`plant.modal.ModalSolver`,
fast); both implement :class:`plant.solver.CatenarySolver`, whose docstring
gives the call order this loop follows. This module holds the run driver
(:func:`run`, :func:`default_x_start`), the pantograph's integrator and the
local complementarity solve; it imports the solvers, never the reverse.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse.linalg as spla

from pantobench.plant import validate as check
from pantobench.plant.catenary import Catenary
from pantobench.plant.fe import FESolver
from pantobench.plant.modal import ModalSolver
from pantobench.plant.newmark import BETA, GAMMA, MAX_DT, Newmark
from pantobench.plant.pantograph import Pantograph
from pantobench.plant.record import RunRecord
from pantobench.plant.solver import CatenarySolver, locate, locate_all
from pantobench.plant.validate import InputError

# re-exported: other layers and older code import these from here
__all__ = ["BETA", "GAMMA", "MAX_DT", "CatenarySolver", "FESolver", "ModalSolver", "Newmark",
           "PantographSolver", "default_x_start", "run"]


class PantographSolver:
    """The pantograph chain, deviations from static equilibrium under F0.

    Integrated with the same Newmark rule and step as the catenary; its
    compliance at the head per unit contact force enters the local solve.

    Parameters
    ----------
    panto : Pantograph
        The chain.
    nm : Newmark
        Integration constants of the run's step.
    """

    def __init__(self, panto: Pantograph, nm: Newmark):
        self.p = panto
        self.nm = nm
        self.m = panto.mass_matrix()
        self.k = panto.stiffness_matrix()
        self.c = panto.damping_matrix()
        keff = self.k + nm.a0 * self.m + nm.a1 * self.c
        self.keff_inv = np.linalg.inv(keff)
        n = panto.n
        self.b_p = panto.force_vectors()[0]
        self.compliance = float(self.b_p @ self.keff_inv @ self.b_p)  # head, per unit P
        self.u = np.zeros(n)
        self.v = np.zeros(n)
        self.a = np.zeros(n)

    def predictor(self, f0):
        """Newmark predictor of the next step with the contact force held at F0.

        Parameters
        ----------
        f0 : float
            Static uplift force F0 (N); the deviation force on the head is
            ``b_p (P - F0)``, here with ``P = 0``.

        Returns
        -------
        ndarray, shape (N,)
            Predicted mass displacements from static equilibrium (m).
        """
        rm, rc = self.nm.rhs(self.u, self.v, self.a)
        # P = F0 is the equilibrium: the deviation force is b_p (P - F0)
        return self.keff_inv @ (self.m @ rm + self.c @ rc - self.b_p * f0)

    def commit(self, u_new):
        """Accept ``u_new``; Newmark update of velocity and acceleration.

        Parameters
        ----------
        u_new : ndarray, shape (N,)
            Mass displacements of the new step (m).
        """
        self.v, self.a = self.nm.advance(u_new, self.u, self.v, self.a)
        self.u = u_new


def _solve_local(psi_lin_c, psi_lin_d, w_cc, w_cd, w_dc, w_dd, active_prev):
    """Active-set solution of τ = max(0, ψ_lin + W τ) for contact (c) and droppers (d).

    Returns (λ, τ for active droppers, active dropper indices).
    """
    contact = psi_lin_c > 0
    if active_prev.size == 0 and psi_lin_d.max() <= 0:
        # common case: no dropper near slack; contact alone is a scalar problem
        lam = psi_lin_c / (1.0 - w_cc) if contact else 0.0
        if lam == 0.0 or (psi_lin_d + w_dc * lam).max() <= 0:
            return lam, np.zeros(0), active_prev
    active = np.union1d(active_prev, np.flatnonzero(psi_lin_d > 0)).astype(int)
    for _ in range(50):
        na = active.size
        o = 1 if contact else 0
        lam, tau = 0.0, np.zeros(0)
        if na + o:
            mat = np.zeros((na + o, na + o))
            rhs = np.zeros(na + o)
            if contact:
                mat[0, 0] = w_cc
                rhs[0] = psi_lin_c
                mat[0, 1:] = w_cd[active]
                mat[1:, 0] = w_dc[active]
            mat[o:, o:] = w_dd[np.ix_(active, active)]
            rhs[o:] = psi_lin_d[active]
            sol = np.linalg.solve(np.eye(na + o) - mat, rhs)
            lam = sol[0] if contact else 0.0
            tau = sol[o:]
        psi_c = psi_lin_c + w_cc * lam + (w_cd[active] @ tau if na else 0.0)
        psi_d = psi_lin_d + w_dc * lam + (w_dd[:, active] @ tau if na else 0.0)
        new_contact = psi_c > 0 if contact else psi_c > 1e-12
        new_active = np.union1d(np.flatnonzero(psi_d > 0), active[tau > 0])
        if new_contact == contact and np.array_equal(new_active, active):
            return lam, tau, active
        contact, active = new_contact, new_active
    raise RuntimeError("contact/dropper active set did not converge in 50 iterations")


def run(catenary: Catenary, pantograph: Pantograph, speed_kmh: float, *, model: str = "modal",
        dt: float = 1.0e-3, x_start: float | None = None, x_end: float | None = None,
        window: tuple[float, float] | None = None, modal_fmax: float = 80.0,
        kernel: str = "compiled") -> RunRecord:
    """Run ``pantograph`` under ``catenary`` at a constant speed.

    Parameters
    ----------
    catenary, pantograph
        The plant.
    speed_kmh : float
        Train speed (km/h); must stay below the contact-wire wave speed.
    model : {"modal", "fe"}
        Catenary solver: truncated modal model (default) or the FE oracle.
    dt : float
        Time step (s), at most 2 ms; the contact point may not cross more than
        one element per step.
    x_start : float, optional
        Start of the pantograph's run (m). Default: the first dropper bay
        after one span from the line start at which the static uplift under
        F0 slackens no dropper (see :func:`default_x_start`).
    x_end : float, optional
        End of the run (m); default one span after the report window (at most
        half a span before the line end).
    window : (float, float), optional
        Report window (m); default the two central spans.
    modal_fmax : float
        Highest catenary mode kept by the modal model (Hz).
    kernel : {"compiled", "python"}
        Time loop of the modal model: the numba kernel (default) or the plain
        Python loop both solvers share (the FE oracle always uses it).

    Returns
    -------
    RunRecord
        Time series from the static state at ``x_start`` to ``x_end``.
    """
    check.choice("catenary model", model, ("modal", "fe"))
    check.choice("kernel", kernel, ("compiled", "python"))
    v = catenary.check_speed(speed_kmh)
    dt = float(check.positive_array("dt", dt))
    if dt > MAX_DT:
        raise InputError(f"dt {dt!r} s is too large for the integrator (max {MAX_DT} s)")
    h_min = float(np.min(np.diff(catenary.mesh.x)))
    if v * dt > h_min:
        raise InputError(f"dt {dt!r} s lets the contact point cross more than one element "
                         f"({v * dt:.3g} m > {h_min:.3g} m) per step")
    span, length = catenary.span, catenary.length
    window = _default_window(catenary) if window is None else window
    window = tuple(float(w) for w in check.finite_array("window", window).ravel())
    if len(window) != 2 or not 0 < window[0] < window[1] < length:
        raise InputError(f"window must be (start, stop) inside (0, {length!r}) m, got {window!r}")
    x0 = None if x_start is None else float(check.finite_array("x_start", x_start))
    x1 = (min(window[1] + span, length - span / 2) if x_end is None
          else float(check.finite_array("x_end", x_end)))
    if x0 is not None:
        if not (0 < x0 < x1 < length):
            raise InputError(f"run from x_start {x0!r} m to x_end {x1!r} m must lie inside "
                             f"(0, {length!r}) m")
        if x0 > window[0]:
            raise InputError(f"the run ({x0:g}-{x1:g} m) must cover the report window "
                             f"({window[0]:g}-{window[1]:g} m) and start before it")
    if not x1 < length:
        raise InputError(f"x_end {x1!r} m must lie inside (0, {length!r}) m")
    if x1 < window[1]:
        raise InputError(f"x_end {x1!r} m must not end the run before the end of the report "
                         f"window ({window[0]:g}-{window[1]:g} m)")
    modal_fmax = float(check.positive_array("modal_fmax", modal_fmax))
    nm = Newmark(dt)
    cat: CatenarySolver = (FESolver(catenary, nm) if model == "fe"
                           else ModalSolver(catenary, nm, fmax=modal_fmax))
    pan = PantographSolver(pantograph, nm)
    mesh = catenary.mesh
    static = mesh.static_state
    k_c = catenary.contact_stiffness
    f0 = pantograph.static_force

    # initial state: catenary statically loaded by F0 at x0, pantograph in equilibrium
    if x0 is None:
        x0, loc, w_static = _default_start(cat, catenary, window, f0)
    else:
        loc = locate(mesh, x0)
        w_static, s_static = cat.set_static_load(loc, f0)
        if _slackens(catenary, s_static):
            raise InputError(f"x_start {x0!r} m: the static uplift there slackens a dropper; "
                             "start the run between droppers")
    head0 = _static_height(mesh, static, np.array([x0]))[0] + w_static + f0 / k_c

    n_steps = int(np.floor((x1 - x0) / (v * dt))) + 1
    t = np.arange(n_steps) * dt
    xs = x0 + v * t
    n_p = pantograph.n
    force = np.zeros(n_steps)
    states = np.zeros((n_steps, 2 * n_p))
    accel = np.zeros((n_steps, n_p))
    uplift = np.zeros((n_steps, mesh.support_nodes.size))
    slack = np.zeros((n_steps, mesh.dropper_nodes.size), dtype=bool)
    force[0] = f0
    uplift[0] = cat.support_uplift(loc, f0, np.zeros(0), np.zeros(0, int))
    w0s = _static_height(mesh, static, xs)
    out = {"force": force, "states": states, "acc": accel, "uplift": uplift, "slack": slack}
    args = (pan, xs, w0s, head0, f0, k_c, catenary.dropper_stiffness, static.dropper_tension,
            out)
    if model == "modal" and kernel == "compiled":
        cat.integrate(*args)  # ModalSolver only: the compiled copy of _time_loop
    else:
        _time_loop(cat, *args)
    if np.isnan(force).any():
        raise RuntimeError("run diverged")
    return RunRecord(
        t=t, x=xs, contact_force=force, panto_states=states, panto_acc=accel,
        support_x=catenary.support_positions, support_uplift=uplift, dropper_slack=slack,
        window=window, speed_kmh=float(speed_kmh), dt=dt,
        catenary=catenary.name, pantograph=pantograph.name, model=model,
        static_force=f0,
    )


def default_x_start(catenary: Catenary, pantograph: Pantograph,
                    window: tuple[float, float] | None = None) -> float:
    """The start :func:`run` uses when ``x_start`` is not given.

    Rule: the midpoint of a dropper bay (between two adjacent droppers of one
    span), the first one after the first span of the line (clear of the
    anchoring at the line end), at which the static uplift of the contact
    wire under the static force F0 slackens no dropper; it must lie at or
    before the start of the report window (if no bay after the first span
    does, the bays before it are tried from the last one back).

    Why between droppers: the run starts from the static state under F0, and
    the linear static model is only valid with every dropper taut. At a
    support the wire is held only by the hinged steady arm, so F0 lifts it
    (27 mm on ``en50318-2002``) and with it the dropper next to the support,
    whose tension is small on a pre-sagged line: on ``benchmark-2015`` the
    support at 55 m and the first bay at 62.4 m both slacken it, the next bay
    does not. Defaults (default window, F0 = 120 N): 67.6875 m on
    ``en50318-2002`` (172 m of run-in before the window at 240 m),
    68.125 m on ``benchmark-2015`` (152 m before 220 m).

    Parameters
    ----------
    catenary, pantograph
        The plant (the pantograph only for its static force).
    window : (float, float), optional
        Report window (m); default the two central spans, as in :func:`run`.

    Returns
    -------
    float
        The start position (m).

    Notes
    -----
    Solved here with the stiffness matrix alone; :func:`run` applies the
    same rule with its solver's static state, which is the same ``K⁻¹ f``
    for both models (the modal model adds the static residual of the
    truncated modes), so both pick this position.
    """
    window = _default_window(catenary) if window is None else window
    cat = _StaticOnly(catenary)
    return _default_start(cat, catenary, window, pantograph.static_force)[0]


def _default_window(catenary: Catenary) -> tuple[float, float]:
    """The two central spans (m)."""
    mid = catenary.n_spans // 2
    return ((mid - 1) * catenary.span, (mid + 1) * catenary.span)


class _StaticOnly:
    """Static solve of the catenary alone (K u = f), for :func:`default_x_start`."""

    def __init__(self, catenary: Catenary):
        self.mesh = catenary.mesh
        self._lu = spla.splu(self.mesh.matrices[0].tocsc())
        self.cw_d = self.mesh.cw_dof(self.mesh.dropper_nodes)
        self.mw_d = self.mesh.mw_dof(self.mesh.dropper_nodes)

    def set_static_load(self, loc, force):
        _, idx, w = loc
        f = np.zeros(self.mesh.n_free)
        np.add.at(f, idx, w * force)
        u = self._lu.solve(f)
        return float(w @ u[idx]), u[self.mw_d] - u[self.cw_d]


def _slackens(catenary: Catenary, s_static) -> bool:
    """Whether a static dropper elongation ``s`` (MW minus CW) leaves a dropper slack."""
    tension = catenary.mesh.static_state.dropper_tension + catenary.dropper_stiffness * s_static
    return bool(np.any(tension < 0))


def _default_start(cat, catenary: Catenary, window, f0):
    """Apply the rule of :func:`default_x_start` with the solver ``cat``.

    Returns (x0, its location, the static CW displacement there) with ``cat``
    left in the static state under F0 at x0.
    """
    d = np.asarray(catenary.droppers)
    bays = ((np.arange(catenary.n_spans)[:, None] * catenary.span)
            + 0.5 * (d[1:] + d[:-1])[None, :]).ravel()
    bays = bays[bays <= window[0]]
    after = bays[bays >= catenary.span]
    for x in np.concatenate([after, bays[bays < catenary.span][::-1]]):
        loc = locate(catenary.mesh, float(x))
        w_static, s_static = cat.set_static_load(loc, f0)
        if not _slackens(catenary, s_static):
            return float(x), loc, w_static
    raise InputError(f"no dropper bay before the report window start {window[0]:g} m where "
                     f"the static uplift under F0 = {f0:g} N slackens no dropper; give x_start")


def _time_loop(cat: CatenarySolver, pan, xs, w0s, head0, f0, k_c, k_d, t0, out) -> None:
    """Run the time loop both catenary solvers share; fills the ``out`` arrays from step 1.

    The modal model also has a compiled copy, ``ModalSolver.integrate``.
    Calls ``cat`` in the order :class:`plant.solver.CatenarySolver` documents.
    """
    locs = locate_all(cat.mesh, xs)
    w_dd = -k_d * cat.dropper_block()
    active = np.zeros(0, int)
    n_p = pan.p.n
    for i in range(1, xs.size):
        loc = locs[i]
        u_lin = cat.predictor()
        z_lin = pan.predictor(f0)
        resp_c = cat.contact_response(loc)  # catenary response to a unit upward force
        # contact: psi = k_c (head0 + z_N - w0(x) - w_cw); unit lambda lifts the wire
        # (resp_c) and pushes the head down (pan.compliance)
        psi_c = k_c * (head0 + z_lin[-1] - w0s[i] - cat.cw_at(u_lin, loc))
        w_cc = -k_c * (cat.contact_self(loc, resp_c) + pan.compliance)
        # droppers: psi = -(T0 + k_d s); unit correction tau_j pushes CW up / MW down
        psi_d = -(t0 + k_d * cat.dropper_s(u_lin))
        w_dc = -k_d * cat.contact_s(loc, resp_c)
        w_cd = -k_c * cat.contact_cw_of_dropper(loc)
        lam, tau, active = _solve_local(psi_c, psi_d, w_cc, w_cd, w_dc, w_dd, active)
        cat.commit(cat.combine(u_lin, resp_c, lam, tau, active))
        pan.commit(z_lin + pan.keff_inv @ (pan.b_p * lam))
        out["force"][i] = lam
        out["states"][i, :n_p] = pan.u
        out["states"][i, n_p:] = pan.v
        out["acc"][i] = pan.a
        out["uplift"][i] = cat.support_uplift(loc, lam, tau, active)
        out["slack"][i, active] = True
        active = active[tau > 0]


def _static_height(mesh, static, xs):
    """Static CW height at positions ``xs`` (Hermite interpolation of the static state)."""
    e, _, w = mesh.cw_elements(xs)
    vals = np.stack([static.cw_height[e], static.cw_rotation[e],
                     static.cw_height[e + 1], static.cw_rotation[e + 1]], axis=1)
    return np.einsum("ij,ij->i", w, vals)
