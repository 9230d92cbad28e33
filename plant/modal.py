"""Fast modal catenary: the modes of the whole line, computed once per geometry.

An implementation independent of the FE oracle in its discretisation: the
modes come from the same mesh but with the HRZ-lumped (diagonal) mass matrix,
and only the modes up to ``fmax`` are kept; each mode is integrated with the
same Newmark rule, so the cost per step is O(number of modes). Rayleigh
damping is diagonal in the modal basis (ζ_i = α/(2ω_i) + βω_i/2). Dropper
slack and the moving contact enter as local corrections (plant/solver.py,
plant/coupled.py).

Modes are cached on disk (``$PANTOBENCH_CACHE`` or ``~/.cache/pantobench``),
keyed by a hash of every catenary field that changes K or M.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
from dataclasses import asdict
from pathlib import Path

import numpy as np
import scipy.linalg as sl
import scipy.sparse as sp

from pantobench.plant.catenary import Catenary
from pantobench.plant.io import atomic_write
from pantobench.plant.newmark import GAMMA, Newmark
from pantobench.plant.solver import CatenarySolver

_CACHE_VERSION = 2
_MODE_FIELDS = ("n_spans", "span", "droppers", "contact_wire", "messenger", "dropper_stiffness",
                "clamp_mass_cw", "clamp_mass_mw", "steady_arm_mass", "steady_arm_stiffness",
                "element_length")


def cache_dir() -> Path:
    """Directory of the mode cache: ``$PANTOBENCH_CACHE``, else ``~/.cache/pantobench``."""
    return Path(os.environ.get("PANTOBENCH_CACHE", Path.home() / ".cache" / "pantobench"))


def _code_fingerprint(source: str) -> str:
    """The code of ``source`` without its docstrings and comments, as a stable string.

    The source is parsed (comments and layout vanish), every docstring (the
    leading string constant of a module, class or function body) is dropped,
    and the tree is dumped without line numbers, so a docstring or comment
    edit keeps the fingerprint while any change to the code alters it.
    """
    import ast
    import textwrap

    tree = ast.parse(textwrap.dedent(source))
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
                    and isinstance(body[0].value.value, str):
                node.body = body[1:] or [ast.Pass()]
    return ast.dump(tree, include_attributes=False)


def _key(cat: Catenary, fmax: float) -> str:
    """Content key of the mode cache for ``cat`` and ``fmax``.

    Hashes the catenary fields, fmax, the assembled K and M themselves and the
    code (:func:`_code_fingerprint`: docstrings and comments left out) of the
    functions computing the cached data, so a code change in the element
    matrices or the residual never reuses stale modes, and a documentation
    edit does not recompute them.
    """
    d = asdict(cat)
    payload = json.dumps({k: d[k] for k in _MODE_FIELDS} | {"fmax": float(fmax),
                         "v": _CACHE_VERSION}, sort_keys=True, default=str)
    h = hashlib.sha256(payload.encode())
    for mat in cat.mesh.matrices_lumped:
        h.update(mat.data.tobytes())
        h.update(mat.indices.tobytes())
    h.update(_code_key().encode())
    return h.hexdigest()[:20]


@functools.lru_cache(maxsize=1)
def _code_key() -> str:
    """Fingerprints of the functions computing the cached data (fixed for a process)."""
    import inspect

    return "".join(_code_fingerprint(inspect.getsource(fn))
                   for fn in (modes, residual, cached_modal_data))


def modes(cat: Catenary, fmax: float) -> tuple[np.ndarray, np.ndarray]:
    """Natural frequencies and mass-normalised mode shapes up to ``fmax``, lumped mass.

    Solves the eigenproblem of the stiffness and the HRZ-lumped mass
    (:attr:`plant.mesh.Mesh.matrices_lumped`) on the free dofs, keeping every
    mode with ω ≤ 2π ``fmax``.

    Parameters
    ----------
    cat : Catenary
        The line.
    fmax : float
        Highest natural frequency kept (Hz).

    Returns
    -------
    omega : ndarray, shape (n_modes,)
        Natural angular frequencies ω (rad/s), ascending.
    phi : ndarray, shape (n_free, n_modes)
        Mode shapes, normalised so that ``phi.T @ M @ phi`` is the identity.
    """
    k, m = cat.mesh.matrices_lumped
    d = 1.0 / np.sqrt(m.diagonal())
    a = (sp.diags(d) @ k @ sp.diags(d)).toarray()
    lam, vec = sl.eigh(a, subset_by_value=(-np.inf, (2 * np.pi * fmax) ** 2), driver="evr",
                       overwrite_a=True)
    return np.sqrt(np.clip(lam, 0.0, None)), vec * d[:, None]


def residual(cat: Catenary, omega: np.ndarray, phi: np.ndarray) -> dict[str, np.ndarray]:
    """Static residual flexibility of the truncated modes (mode-acceleration method).

    The modes above ``fmax`` respond quasi-statically to the 0-20 Hz loads
    that matter, so their share of the displacement under a local force is
    (K⁻¹ - Φ Ω⁻² Φᵀ) f, added instantaneously to the outputs. Without it the
    truncated wire is locally too stiff under the contact.

    Parameters
    ----------
    cat : Catenary
        The line.
    omega : ndarray, shape (n_modes,)
        Natural angular frequencies of the kept modes (rad/s), from :func:`modes`.
    phi : ndarray, shape (n_free, n_modes)
        Their mass-normalised mode shapes.

    Returns
    -------
    dict of str to ndarray
        The residuals needed per step, per unit generalised force: ``blocks``
        (n_elements, 4, 4), CW on CW over each element's dofs (contact on
        contact); ``s_contact`` (n_droppers, n_cw) and ``sup_contact``
        (n_supports, n_cw), dropper s and support uplift per unit force at
        each CW dof; ``s_drop`` (n_droppers, n_droppers), ``cw_drop``
        (n_cw, n_droppers) and ``sup_drop`` (n_supports, n_droppers), the
        same per unit dropper correction; and ``cw_pos`` (n_free,), the CW
        position of each free dof (-1 off the CW).
    """
    import scipy.sparse.linalg as spla

    mesh = cat.mesh
    k, _ = mesh.matrices_lumped
    lu = spla.splu(k.tocsc())
    cw = mesh.cw_free_dofs
    cwpos = -np.ones(mesh.n_free, int)
    cwpos[cw] = np.arange(cw.size)
    inv_w2 = 1.0 / omega**2
    cwd = mesh.cw_dof(mesh.dropper_nodes)
    mwd = mesh.mw_dof(mesh.dropper_nodes)
    sup = mesh.cw_dof(mesh.support_nodes)
    sup_ok = sup >= 0
    sup_c = np.where(sup_ok, sup, 0)
    s_phi = phi[mwd] - phi[cwd]
    # unit contact forces at every CW dof, solved in chunks of columns so the
    # dense K⁻¹ block never sits in memory whole
    ne = mesh.n_nodes - 1
    elem_dofs = np.stack([mesh.cw_element(0.5 * (mesh.x[e] + mesh.x[e + 1]))[1]
                          for e in range(ne)])  # ne x 4 free dofs, -1 if fixed
    blocks = np.zeros((ne, 4, 4))
    s_c = np.zeros((cwd.size, cw.size))
    sup_cres = np.zeros((sup.size, cw.size))
    chunk = 256
    phi_w = phi * inv_w2
    for c0 in range(0, cw.size, chunk):
        cols = np.arange(c0, min(c0 + chunk, cw.size))
        rhs = np.zeros((mesh.n_free, cols.size))
        rhs[cw[cols], np.arange(cols.size)] = 1.0
        res = lu.solve(rhs) - phi_w @ phi[cw[cols]].T  # n_free x chunk
        s_c[:, cols] = res[mwd] - res[cwd]
        sup_cres[:, cols] = np.where(sup_ok[:, None], res[sup_c], 0.0)
        for a in range(4):  # block entries whose column dof falls in this chunk
            pa = cwpos[np.where(elem_dofs[:, a] >= 0, elem_dofs[:, a], 0)]
            hit = (elem_dofs[:, a] >= 0) & (pa >= c0) & (pa < c0 + cols.size)
            for b in range(4):
                ok = hit & (elem_dofs[:, b] >= 0)
                blocks[ok, b, a] = res[elem_dofs[ok, b], pa[ok] - c0]
    # unit dropper corrections (CW up, MW down)
    b = np.zeros((mesh.n_free, cwd.size))
    b[cwd, np.arange(cwd.size)] = 1.0
    b[mwd, np.arange(cwd.size)] = -1.0
    y = lu.solve(b)
    modal_d = phi_w @ (-s_phi.T)
    res_d = y - modal_d
    return {
        "cw_pos": cwpos,
        "blocks": blocks,
        "s_contact": s_c,
        "sup_contact": sup_cres,  # n_sup x n_cw
        "s_drop": res_d[mwd] - res_d[cwd],
        "cw_drop": res_d[cw],
        "sup_drop": np.where(sup_ok[:, None], res_d[sup_c], 0.0),
    }


def cached_modal_data(cat: Catenary, fmax: float) -> dict[str, np.ndarray]:
    """What the modal solver needs for ``cat`` up to ``fmax`` Hz, cached on disk.

    Read from the cache (:func:`cache_dir`) if present, else computed (about a
    minute for the EN 50318 line) and stored atomically; the last one is also
    kept in memory for the next run in the same process (read-only arrays). Mode shapes are kept
    only where the solver reads them: the CW dofs (``phi_cw``, by CW
    position), the dropper s (``s_phi``) and the supports (``phi_sup``).

    Parameters
    ----------
    cat : Catenary
        The line.
    fmax : float
        Highest natural frequency kept (Hz).

    Returns
    -------
    dict of str to ndarray
        ``omega`` (rad/s), ``phi_cw``, ``s_phi``, ``phi_sup`` and the static
        residual tables of :func:`residual` (``cw_pos``, ``blocks``,
        ``s_drop``, ``cw_drop``, ``sup_drop``, and ``s_contact_t`` and
        ``sup_contact_t``, the transposes of ``s_contact`` and
        ``sup_contact``).
    """
    path = cache_dir() / f"modal-{_key(cat, fmax)}.npz"
    if path in _LOADED:
        return dict(_LOADED[path])
    if path.exists():
        with np.load(path) as data:
            return _remember(path, {k: data[k] for k in data.files})
    mesh = cat.mesh
    omega, phi = modes(cat, fmax)
    res = residual(cat, omega, phi)
    sup = mesh.cw_dof(mesh.support_nodes)
    out = {
        "omega": omega,
        "phi_cw": np.ascontiguousarray(phi[mesh.cw_free_dofs]),
        "s_phi": phi[mesh.mw_dof(mesh.dropper_nodes)] - phi[mesh.cw_dof(mesh.dropper_nodes)],
        "phi_sup": np.where((sup >= 0)[:, None], phi[np.where(sup >= 0, sup, 0)], 0.0),
        "cw_pos": res["cw_pos"],
        "blocks": res["blocks"],
        "s_contact_t": np.ascontiguousarray(res["s_contact"].T),  # n_cw x n_drop
        "sup_contact_t": np.ascontiguousarray(res["sup_contact"].T),  # n_cw x n_sup
        "s_drop": res["s_drop"],
        "cw_drop": res["cw_drop"],  # n_cw x n_drop
        "sup_drop": res["sup_drop"],
    }
    atomic_write(path, lambda fh: np.savez(fh, **out))
    return _remember(path, out)


#: The last modal data read or computed in this process, by cache path: a study
#: runs many coupled runs on one line, and reading ~100 MB of npz costs more than
#: a run's time loop. One entry, arrays read-only (solvers only read them).
_LOADED: dict[Path, dict[str, np.ndarray]] = {}


def _remember(path: Path, data: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    for arr in data.values():
        arr.flags.writeable = False
    _LOADED.clear()
    _LOADED[path] = data
    return dict(data)


class ModalSolver(CatenarySolver):
    """Truncated modal catenary, a :class:`plant.solver.CatenarySolver`.

    Everything is indexed by CW position (``cw_pos`` maps a free dof to it);
    the modal part of each local compliance is computed per step from the mode
    shapes (O(modes)), the static residual part read from cached tables.

    Parameters
    ----------
    cat : Catenary
        The line.
    nm : Newmark
        Integration constants of the run's step.
    fmax : float
        Highest mode kept (Hz).

    Notes
    -----
    :meth:`contact_response` keeps the mode shapes at the contact point and
    their dropper elongations; :meth:`cw_at`, :meth:`contact_s` and
    :meth:`contact_cw_of_dropper` reuse them for the same location object,
    so each step must call :meth:`contact_response` first (the call order of
    :class:`plant.solver.CatenarySolver`). The last two raise otherwise.
    """

    name = "modal"

    def __init__(self, cat: Catenary, nm: Newmark, fmax: float = 80.0):
        self.mesh = cat.mesh
        self.nm = nm
        data = cached_modal_data(cat, fmax)
        self.omega2 = data["omega"] ** 2
        self.n = self.omega2.size
        self.cdamp = cat.rayleigh_alpha + cat.rayleigh_beta * self.omega2
        self.keff = self.omega2 + nm.a0 + nm.a1 * self.cdamp
        self.phi_cw = data["phi_cw"]
        self.s_phi = data["s_phi"]  # dropper s = MW - CW, per mode
        self.phi_sup = data["phi_sup"]  # line ends are pinned: zero rows
        self.cw_pos = data["cw_pos"].clip(0)
        self.blocks = data["blocks"]
        self.res_s_contact_t = data["s_contact_t"]
        self.res_cw_drop = data["cw_drop"]
        self.res_sup_contact_t = data["sup_contact_t"]
        self.res_sup_drop = data["sup_drop"]
        # modal responses to unit dropper corrections (push CW up, MW down)
        self.fb_drop = (-self.s_phi / self.keff).T  # modes x droppers
        self.s_block_total = self.s_phi @ self.fb_drop + data["s_drop"]
        self.q = np.zeros(self.n)
        self.qd = np.zeros(self.n)
        self.qdd = np.zeros(self.n)
        self._loc = None  # location of the last contact_response (see Notes)

    @property
    def u(self):
        """Modal coordinates (the solver's unknowns)."""
        return self.q

    def _same_step(self, loc, what: str) -> None:
        if loc is not self._loc:
            raise RuntimeError(f"ModalSolver.{what} needs contact_response(loc) for the same "
                               "location first (call order of plant.solver.CatenarySolver)")

    def _phic(self, loc):
        return loc[2] @ self.phi_cw[self.cw_pos[loc[1]]]

    def set_static_load(self, loc, force):
        """Static state under ``force`` at the contact point.

        The modal part is set in q; the static residual of the truncated modes
        is added to the returned CW displacement and dropper s.
        """
        w, pos = loc[2], self.cw_pos[loc[1]]
        phic = self._phic(loc)
        self.q = phic * force / self.omega2
        cw = float(phic @ self.q) + force * float(w @ self.blocks[loc[0]] @ w)
        s = self.s_phi @ self.q + force * (w @ self.res_s_contact_t[pos])
        return cw, s

    def predictor(self):
        """Newmark predictor per mode with no load."""
        rm, rc = self.nm.rhs(self.q, self.qd, self.qdd)
        return (rm + self.cdamp * rc) / self.keff

    def contact_response(self, loc):
        """Modal response to a unit contact force; keeps the mode shapes at ``loc``."""
        self._loc, phic = loc, self._phic(loc)
        resp = phic / self.keff
        self._phic_cur, self._s_resp = phic, self.s_phi @ resp
        return resp

    def cw_at(self, q, loc):
        """CW displacement at ``loc`` (modal part only: the caller adds residuals)."""
        phic = self._phic_cur if loc is self._loc else self._phic(loc)
        return float(phic @ q)

    def contact_self(self, loc, resp_c):
        """CW displacement at ``loc`` per unit contact force, static residual included."""
        w = loc[2]
        return self.cw_at(resp_c, loc) + float(w @ self.blocks[loc[0]] @ w)

    def contact_s(self, loc, resp_c):
        """Dropper s per unit contact force (called after contact_response(loc))."""
        self._same_step(loc, "contact_s")
        return self._s_resp + loc[2] @ self.res_s_contact_t[self.cw_pos[loc[1]]]

    def dropper_s(self, q):
        """Dropper elongations of the modal coordinates ``q``."""
        return self.s_phi @ q

    def dropper_block(self):
        """Dropper s per unit dropper correction (modal part + static residual)."""
        return self.s_block_total

    def contact_cw_of_dropper(self, loc):
        """CW displacement at the contact per unit dropper correction.

        The modal part is -s per unit contact force (reciprocity), so this must
        follow ``contact_response(loc)``; the static residual is added.
        """
        self._same_step(loc, "contact_cw_of_dropper")
        return -self._s_resp + loc[2] @ self.res_cw_drop[self.cw_pos[loc[1]]]

    def commit(self, q_new):
        """Accept ``q_new``; Newmark update per mode."""
        self.qd, self.qdd = self.nm.advance(q_new, self.q, self.qd, self.qdd)
        self.q = q_new

    def support_uplift(self, loc, lam, tau, active):
        """CW uplift at the supports.

        The modes plus the static residual of the step's contact force and
        dropper corrections.
        """
        up = self.phi_sup @ self.q + lam * (loc[2] @ self.res_sup_contact_t[self.cw_pos[loc[1]]])
        if active.size:
            up += self.res_sup_drop[:, active] @ tau
        return up

    def integrate(self, pan, xs, w0s, head0, f0, k_c, k_d, t0, out) -> None:
        """Run the whole time loop in the compiled kernel (plant/_modal_kernel.py).

        The compiled copy of the Python loop of :func:`plant.coupled.run`. It
        starts from the current states (the static state set by
        :meth:`set_static_load`), fills ``out`` from step 1 on and works on
        copies of the states: neither this solver nor ``pan`` is advanced.

        Parameters
        ----------
        pan : plant.coupled.PantographSolver
            The pantograph, at its initial state.
        xs : ndarray, shape (n_steps,)
            Contact-point position at each step (m).
        w0s : ndarray, shape (n_steps,)
            Static CW height at ``xs`` (m).
        head0 : float
            Initial height of the contact mass (m), on the same reference as
            ``w0s``: the static CW height plus its static uplift plus the
            penetration ``F0 / k_c``.
        f0 : float
            Static uplift force F0 (N).
        k_c : float
            Contact stiffness (N/m).
        k_d : float
            Dropper stiffness (N/m).
        t0 : ndarray, shape (n_droppers,)
            Static dropper tensions (N).
        out : dict of str to ndarray
            The preallocated ``force`` (n_steps,), ``states`` (n_steps, 2N),
            ``acc`` (n_steps, N), ``uplift`` (n_steps, n_supports) and
            ``slack`` (n_steps, n_droppers) arrays, filled in place.
        """
        from pantobench.plant._modal_kernel import (
            modal_loop,  # numba import deferred to the first run
        )

        nm = self.nm
        e, idx, w = self.mesh.cw_elements(xs)
        fixed = idx < 0
        pos = np.where(fixed, 0, self.cw_pos[np.where(fixed, 0, idx)])
        w = np.where(fixed, 0.0, w)
        nmc = np.array([nm.a0, nm.a1, nm.a2, nm.a3, nm.a4, nm.a5, nm.dt, GAMMA])
        # dropper-space response to a unit force on each CW dof the contact visits
        visited, pos_resp = np.unique(pos, return_inverse=True)
        s_resp = (self.phi_cw[visited] / self.keff) @ self.s_phi.T
        modal_loop(self.q.copy(), self.qd.copy(), self.qdd.copy(), pan.u.copy(), pan.v.copy(),
                   pan.a.copy(), nmc, self.keff, self.cdamp, self.phi_cw, self.s_phi,
                   np.ascontiguousarray(self.fb_drop.T), self.res_cw_drop,
                   self.res_s_contact_t, self.s_block_total, self.blocks, self.phi_sup,
                   self.res_sup_contact_t, self.res_sup_drop, e, pos, w, w0s, float(head0),
                   pan.m, pan.c, pan.keff_inv, pan.b_p, float(pan.compliance), float(f0),
                   float(k_c), float(k_d), t0, np.ascontiguousarray(s_resp),
                   pos_resp.reshape(pos.shape), out["force"], out["states"], out["acc"],
                   out["uplift"], out["slack"])
