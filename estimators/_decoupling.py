"""Decoupling machinery shared by ``uio`` and ``jis`` (the two feedthrough-decoupling estimators).

Both estimators eliminate the unknown force through a direct feedthrough and
then face the same structural fact: the decoupled system keeps the double
invariant zero at s = 0 as an unobservable marginal pair (the integration
constants of the head position and velocity, with the chain below in its
static shape). This module holds what both need, so that neither imports
from the other (:mod:`estimators._lti` holds the LTI machinery all observers
share):

* :func:`decoupled_system` -- the input-free system ``x' = Ā x + E y``,
  ``Π y = C̄ x`` (continuous or sampled matrices alike);
* :func:`marginal_chain` and :func:`kalman_split` -- the marginal pair's
  invariant subspace (v1, v2) and the coordinates that separate it;
* :func:`leak_target` -- the regularising "leak" block that replaces the
  marginal Jordan block;
* :func:`raised_damping` -- default observable poles;
* :func:`startup_correction` -- the least-squares estimate of the unknown
  switch-on state along (v1, v2) for a record that starts mid-run.
"""

from __future__ import annotations

import numpy as np

from pantobench.estimators._lti import lti_simulate

#: Relative tolerance of the Jordan-chain checks.
CHAIN_RTOL = 1e-8
#: The marginal pair counts as isolated when its farther member is at most this
#: fraction of the distance of the next eigenvalue from ``eig`` (see
#: :func:`marginal_chain`).
ISOLATION_RATIO = 0.1
#: Damping ratio of a second-order Butterworth pair, 1/√2.
BUTTERWORTH_DAMPING = 2 ** -0.5


def decoupled_system(a, b, c, d):
    """``(Ā, E, Π, C̄)`` of the input-free system ``x' = Ā x + E y``, ``Π y = C̄ x``."""
    dpinv = np.linalg.pinv(d)
    proj = np.eye(d.shape[0]) - d @ dpinv
    u, s, _ = np.linalg.svd(proj)
    pi = u[:, s > 0.5].T  # orthonormal rows spanning range(I - D D⁺)
    return a - b @ dpinv @ c, b @ dpinv, pi, pi @ c


def marginal_chain(abar, cbar, head: int, n_masses: int, eig: float = 0.0,
                   unit: float = 1.0, obs_rtol: float = CHAIN_RTOL):
    """Basis ``(v1, v2)`` of the unobservable marginal subspace of the decoupled system.

    Parameters
    ----------
    abar : ndarray
        Decoupled dynamics (continuous ``Ā`` with ``eig=0``, or sampled ``Ã``
        with ``eig=1``).
    cbar : ndarray
        Decoupled output rows ``C̄``.
    head : int
        Index of the head-position state (``N - 1``).
    n_masses : int
        N (positions are states ``0..N-1``, velocities ``N..2N-1``).
    eig : float
        Where the marginal pair sits: 0 (continuous) or 1 (discrete).
    unit : float
        Scale of ``v2``: ``(Ā - eig I) v2 = unit·v1 + (…) v2`` (1 in continuous
        time, ``dt`` in discrete time).
    obs_rtol : float
        Largest accepted ``||C̄ U|| / (||C̄|| ||U||)`` of the subspace basis U
        (unobservable in exact arithmetic in continuous time; the sampled
        model's second mode is observable at the O(dt²) level only).

    Returns
    -------
    v1, v2 : ndarray
        ``v1``: the static deflection shape (``(Ā - eig I) v1 = 0``, unit head
        displacement, zero velocities). ``v2``: the other direction of the
        2-dimensional invariant subspace of the two eigenvalues closest to
        ``eig``, with zero head position. In continuous time the pair is a
        Jordan block, ``Ā v2 = v1``; the ZOH-sampled model keeps one
        eigenvalue at exactly 1 and moves the other to ``1 - ε``.

    Notes
    -----
    Isolation criterion: the second-closest eigenvalue must be at most
    :data:`ISOLATION_RATIO` (0.1) times as far from ``eig`` as the third; the
    Schur sort then cuts at the geometric mean of the two distances, a margin
    of at least √10 on either side. In continuous time the pair is at 0 up to
    round-off (computed as exactly 0 for the presets; the third is the
    slowest other mode, 17-21 rad/s). After ZOH sampling one eigenvalue stays at
    exactly 1 and the other moves to ``1 - ε`` with ``ε = O(dt²)``, while the
    next ones are ``≈ ω dt`` away: the ratio grows like dt and stays far
    below 0.1 at any sample time for which the model is meaningful
    (``tests/test_observers.py`` checks it on the presets up to 20 ms).

    Raises
    ------
    RuntimeError
        If the two eigenvalues are not isolated near ``eig`` or the subspace
        is not in the kernel of ``C̄`` (the model lacks the double invariant
        zero this estimator regularises).
    """
    from scipy.linalg import schur

    ns = abar.shape[0]
    dist = np.sort(np.abs(np.linalg.eigvals(abar) - eig))
    if not (dist[2] > 0 and dist[1] <= ISOLATION_RATIO * dist[2]):
        raise RuntimeError(f"no isolated marginal eigenvalue pair at {eig} (distances "
                           f"{dist[:3].tolist()}); unexpected model structure")
    cut = np.sqrt(max(dist[1], 1e-300) * dist[2])
    _, z, sdim = schur(abar, output="real",
                       sort=lambda re, im: abs(complex(re, im) - eig) <= cut)
    if sdim != 2:
        raise RuntimeError(f"marginal invariant subspace has dimension {sdim}, expected 2")
    u = z[:, :2]
    scale = np.linalg.norm(cbar) * np.linalg.norm(u)
    if np.linalg.norm(cbar @ u) > obs_rtol * scale:
        raise RuntimeError("marginal subspace is observable from the decoupled output; "
                           "unexpected model structure")
    m = abar - eig * np.eye(ns)
    _, _, vt = np.linalg.svd(m @ u)
    v1 = u @ vt[-1]
    if abs(v1[head]) < 1e-12 * np.linalg.norm(v1):
        raise RuntimeError("marginal mode does not move the head; unexpected model structure")
    v1 = v1 / v1[head]
    if np.linalg.norm(m @ v1) > CHAIN_RTOL * np.linalg.norm(abar) * np.linalg.norm(v1):
        raise RuntimeError("no exact marginal eigenvector; unexpected model structure")
    if np.max(np.abs(v1[n_masses:])) > 1e-9 * np.max(np.abs(v1)):
        raise RuntimeError("marginal eigenvector has velocities; unexpected model structure")
    w = u - np.outer(v1, u[head])
    v2 = w[:, np.argmax(np.linalg.norm(w, axis=0))]
    # coordinates of m v2 in (v1, v2): m v2 = alpha v1 + beta v2
    coef = np.linalg.lstsq(np.column_stack([v1, v2]), m @ v2, rcond=None)[0]
    if abs(coef[0]) < 1e-300:
        raise RuntimeError("marginal pair is not coupled; unexpected model structure")
    v2 = v2 * (unit / coef[0])
    return v1, v2


def kalman_split(abar, v1, v2):
    """``T = [T_o, v1, v2]``, its inverse and ``n_o``: span(v1, v2) is Ā-invariant."""
    ns = abar.shape[0]
    q, _ = np.linalg.qr(np.column_stack([v1, v2]), mode="complete")
    t = np.column_stack([q[:, 2:], v1, v2])
    return t, np.linalg.inv(t), ns - 2


def leak_target(omega: float, zeta: float) -> np.ndarray:
    """Continuous leak block ``[[0, 1], [-ω², -2ζω]]`` that replaces ``[[0, 1], [0, 0]]``."""
    return np.array([[0.0, 1.0], [-omega**2, -2.0 * zeta * omega]])


def raised_damping(poles, min_damping: float) -> np.ndarray:
    """Poles with damping ratio raised to ``min_damping`` at the same |s|."""
    out = []
    for p in np.asarray(poles, dtype=complex):
        w = abs(p)
        z = -p.real / w if w > 0 else 1.0
        if p.imag == 0 or z >= min_damping:
            out.append(p)
            continue
        z = min_damping
        out.append(complex(-z * w, np.sign(p.imag) * w * np.sqrt(1 - z * z)))
    return np.array(out)


#: Length (s) over which :func:`startup_responses` normalises each response to
#: unit energy: the first second after the switch-on, where the fit works. A
#: fixed span (not the record) keeps the estimate at sample k independent of
#: the record's length.
STARTUP_NORM_S = 1.0
#: Ridge of :func:`startup_correction` in those normalised units (see there).
STARTUP_RIDGE = 1e-10


def startup_responses(phi, h, directions, n: int, dt: float) -> np.ndarray:
    """Force responses of an observer to a unit initial error along each direction.

    Parameters
    ----------
    phi : ndarray, shape (m, m)
        Discrete transition of the observer's state (``s_{k+1} = Φ s_k + ...``).
    h : ndarray, shape (1, m)
        Force readout row of the observer's state.
    directions : ndarray, shape (m, r)
        Initial-state directions (the marginal pair ``(v1, v2)``).
    n : int
        Record length.
    dt : float
        Sample time (s).

    Returns
    -------
    ndarray, shape (r, n)
        ``g_i[k] = h Φ^k u_i``, each scaled to unit energy over the first
        :data:`STARTUP_NORM_S` seconds (the scale of a direction does not
        change the fit; this keeps the normal equations well scaled).
    """
    k_norm = max(1, int(round(STARTUP_NORM_S / dt)))
    g = np.vstack([lti_simulate(phi, None, max(n, k_norm), directions[:, i], c=h)[0]
                   for i in range(directions.shape[1])])
    energy = np.sqrt(np.sum(g[:, :k_norm] ** 2, axis=1, keepdims=True))
    return (g / np.where(energy > 0, energy, 1.0))[:, :n]


def startup_correction(p0, responses) -> np.ndarray:
    """Remove the unknown switch-on state along the marginal pair, causally.

    An observer started at ``x̂ = 0`` on a record that begins mid-run carries
    an initial error along the marginal pair (v1, v2) that no measurement can
    correct (those directions are unobservable: a constant or ramp force
    leaves every acceleration unchanged). Its force estimate is then
    ``p̂⁰[k] = p[k] + g[k]ᵀ θ + noise`` with the known responses ``g``
    (:func:`startup_responses`) and the unknown switch-on state θ. The only
    information about θ is the same prior the leak uses: the dynamic force
    has zero mean. So at each sample k, θ is estimated by least squares from
    the estimate so far, ``θ̂_k = argmin Σ_{j<=k} (p̂⁰[j] - g[j]ᵀ θ)²``, and
    ``p̂[k] = p̂⁰[k] - g[k]ᵀ θ̂_k``. Causal (θ̂_k uses samples <= k), computed
    with cumulative sums (no loop); as the record grows θ̂ settles and
    ``g[k]`` decays with the leak, so the correction vanishes at the leak's
    pace.

    Parameters
    ----------
    p0 : ndarray, shape (n,)
        Dynamic force estimate of the observer started at zero (N).
    responses : ndarray, shape (r, n)
        ``g`` of :func:`startup_responses`.

    Returns
    -------
    ndarray, shape (n,)
        The corrected dynamic estimate. The first sample is ~0 (the estimate
        starts at the prior F0): with one sample, the fit explains all of it.
    """
    g = np.asarray(responses, dtype=float)
    p0 = np.asarray(p0, dtype=float)
    r = g.shape[0]
    normal = np.cumsum(g[:, None, :] * g[None, :, :], axis=-1)  # (r, r, n)
    rhs = np.cumsum(g * p0[None, :], axis=-1)  # (r, n)
    normal = np.moveaxis(normal, 2, 0) + STARTUP_RIDGE * np.eye(r)
    theta = np.linalg.solve(normal, np.moveaxis(rhs, 1, 0)[..., None])[..., 0]  # (n, r)
    return p0 - np.einsum("kr,rk->k", theta, g)
