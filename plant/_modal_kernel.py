"""Compiled time loop of the modal model (numba).

The same algorithm as the Python loop of :func:`plant.coupled.run` (``_time_loop``) driving a
:class:`plant.modal.ModalSolver`: Newmark predictor per mode, the contact /
dropper complementarity problem solved by the same active-set iteration,
superposition, Newmark update. ``tests/test_coupled.py`` proves the two loops
equal; the benchmark shows this kernel is what reaches the speed target (the
Python loop spends most of its time in interpreter overhead).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _solve_local(psi_c, psi_d, w_cc, w_cd, w_dc, w_dd, active_prev):
    nd = psi_d.size
    tau = np.zeros(nd)
    contact = psi_c > 0.0
    if not active_prev.any() and psi_d.max() <= 0.0:
        lam = psi_c / (1.0 - w_cc) if contact else 0.0
        if lam == 0.0 or (psi_d + w_dc * lam).max() <= 0.0:
            return lam, tau, np.zeros(nd, np.bool_)
    active = active_prev | (psi_d > 0.0)
    for _ in range(50):
        idx = np.flatnonzero(active)
        na = idx.size
        o = 1 if contact else 0
        size = na + o
        lam = 0.0
        tau[:] = 0.0
        if size > 0:
            mat = np.zeros((size, size))
            rhs = np.zeros(size)
            if contact:
                mat[0, 0] = w_cc
                rhs[0] = psi_c
                for a in range(na):
                    mat[0, 1 + a] = w_cd[idx[a]]
                    mat[1 + a, 0] = w_dc[idx[a]]
            for a in range(na):
                rhs[o + a] = psi_d[idx[a]]
                for b in range(na):
                    mat[o + a, o + b] = w_dd[idx[a], idx[b]]
            sol = np.linalg.solve(np.eye(size) - mat, rhs)
            lam = sol[0] if contact else 0.0
            for a in range(na):
                tau[idx[a]] = sol[o + a]
        psi_c_new = psi_c + w_cc * lam + np.dot(w_cd, tau)
        psi_d_new = psi_d + w_dc * lam + w_dd @ tau
        new_contact = psi_c_new > 0.0 if contact else psi_c_new > 1e-12
        new_active = (psi_d_new > 0.0) | (active & (tau > 0.0))
        if new_contact == contact and (new_active == active).all():
            return lam, tau, active
        contact = new_contact
        active = new_active
    raise RuntimeError("contact/dropper active set did not converge in 50 iterations")


@njit(cache=True)
def modal_loop(q, qd, qdd, z, zd, zdd, nmc, keff, cdamp, phi_cw, s_phi, fb_drop_t, res_cwd,
               res_sct, s_block, blocks, phi_sup, sup_c, sup_d, elem, pos, wts, w0s, head0, pm, pc,
               pk_inv, b_p, pan_comp, f0, k_c, k_d, t0, s_resp, pos_resp,
               out_force, out_states, out_acc, out_uplift, out_slack):
    """Integrate from step 1 to the end; arrays ``out_*`` are filled in place.

    ``nmc`` = (a0, a1, a2, a3, a4, a5, dt, γ) Newmark constants; ``pos``/``wts``
    the CW dof positions and Hermite weights of the contact point per step;
    ``res_*`` the static-residual tables of plant/modal.py (by CW position).
    ``s_resp[pos_resp[i, k]]`` is ``s_phi @ (phi_cw[pos[i, k]] / keff)``, the
    dropper-space response to a unit force on that CW dof, tabulated once per
    run: it replaces the second half of the per-step product with the dropper
    mode shapes (the kernel's dominant cost, a stream of ``s_phi`` from L3).
    """
    a0, a1, a2, a3, a4, a5, dt, gam = nmc
    n_steps = out_force.size
    n = q.size
    npn = z.size
    nd = s_phi.shape[0]
    active = np.zeros(nd, np.bool_)
    w_dd = -k_d * s_block
    q_lin = np.empty(n)
    resp_c = np.empty(n)
    for i in range(1, n_steps):
        w = wts[i]
        p = pos[i]
        r0, r1, r2, r3 = phi_cw[p[0]], phi_cw[p[1]], phi_cw[p[2]], phi_cw[p[3]]
        c_lin = 0.0
        c_self = 0.0
        for m in range(n):  # fused: modal predictor, contact mode shape, its dots
            ql = (a0 * q[m] + a2 * qd[m] + a3 * qdd[m]
                  + cdamp[m] * (a1 * q[m] + a4 * qd[m] + a5 * qdd[m])) / keff[m]
            pc_m = w[0] * r0[m] + w[1] * r1[m] + w[2] * r2[m] + w[3] * r3[m]
            rc_m = pc_m / keff[m]
            q_lin[m] = ql
            resp_c[m] = rc_m
            c_lin += pc_m * ql
            c_self += pc_m * rc_m
        r = pm @ (a0 * z + a2 * zd + a3 * zdd) + pc @ (a1 * z + a4 * zd + a5 * zdd) - b_p * f0
        z_lin = pk_inv @ r
        blk = blocks[elem[i]]
        psi_c = k_c * (head0 + z_lin[npn - 1] - w0s[i] - c_lin)
        w_cc = -k_c * (c_self + np.dot(w, blk @ w) + pan_comp)
        pr = pos_resp[i]
        s_lin = s_phi @ q_lin
        s_unit = w[0] * s_resp[pr[0]] + w[1] * s_resp[pr[1]] + w[2] * s_resp[pr[2]] \
            + w[3] * s_resp[pr[3]]
        psi_d = -(t0 + k_d * s_lin)
        s_c = s_unit + w[0] * res_sct[p[0]] + w[1] * res_sct[p[1]] + w[2] * res_sct[p[2]] \
            + w[3] * res_sct[p[3]]
        # reciprocity: the modal part of the CW displacement per unit correction is -s_c
        cd = -s_unit + w[0] * res_cwd[p[0]] + w[1] * res_cwd[p[1]] + w[2] * res_cwd[p[2]] \
            + w[3] * res_cwd[p[3]]
        lam, tau, act = _solve_local(psi_c, psi_d, w_cc, -k_c * cd, -k_d * s_c, w_dd, active)
        for m in range(n):
            q_lin[m] += lam * resp_c[m]
        for j in range(nd):
            if act[j]:
                q_lin += tau[j] * fb_drop_t[j]
        for m in range(n):  # Newmark update, q_lin now holds the new displacement
            qdd_new = a0 * (q_lin[m] - q[m]) - a2 * qd[m] - a3 * qdd[m]
            qd[m] += dt * ((1 - gam) * qdd[m] + gam * qdd_new)
            qdd[m] = qdd_new
            q[m] = q_lin[m]
        z_new = z_lin + pk_inv @ (b_p * lam)
        zdd_new = a0 * (z_new - z) - a2 * zd - a3 * zdd
        zd = zd + dt * ((1 - gam) * zdd + gam * zdd_new)
        zdd = zdd_new
        z = z_new
        out_force[i] = lam
        out_states[i, :npn] = z
        out_states[i, npn:] = zd
        out_acc[i] = zdd
        sc = w[0] * sup_c[p[0]] + w[1] * sup_c[p[1]] + w[2] * sup_c[p[2]] + w[3] * sup_c[p[3]]
        out_uplift[i] = phi_sup @ q + lam * sc + sup_d @ tau
        out_slack[i] = act
        active = act & (tau > 0.0)
