"""Unknown-input observer with direct feedthrough, regularised at s = 0.

Method
------
Decoupling in the manner of Darouach, Zasadzinski & Xu (1994, "Full-order
observers for linear systems with unknown inputs", IEEE Trans. Autom.
Control 39(3), 606-609), here for a system with direct feedthrough of the
unknown input. With ``x' = A x + B p``, ``y = C x + D p`` (deviation states,
p = P - F0) and rank D = 1 = number of unknown inputs, the head-acceleration
row gives the input exactly in terms of the state::

    p = D⁺ (y - C x)

Substituting it eliminates p from the dynamics, and the output component
orthogonal to D carries no p at all::

    x' = Ā x + B D⁺ y,    Ā = A - B D⁺ C
    ȳ  = Π y = C̄ x,       C̄ = Π C,  Π spans range(I - D D⁺)  (here: a_{N-1})

The observer runs on this decoupled system and returns
``P̂ = F0 + D⁺ (y - C x̂)`` -- the same top-mass equation as
:mod:`estimators.luenberger_pso`, but now the state error does not depend on
P at all (exact decoupling).

Strong detectability fails (what is regularised)
------------------------------------------------
The invariant zeros of (A, B, C, D) are the unobservable modes of (Ā, C̄):
a double zero at s = 0. Its Jordan chain is explicit: ``v1`` = the static
deflection shape of the chain under a constant contact force (positions, zero
velocities; normalised to a unit head displacement) with ``Ā v1 = 0``, and
``v2`` (velocities = the same shape, head position 0) with ``Ā v2 = v1``. No
gain moves these two modes: a constant or ramp force leaves every
acceleration unchanged. Unregularised, the state error along span(v1, v2)
integrates the sensor noise twice and drifts without bound.

Regularisation: in Kalman-decomposition coordinates ``x = T_o ξ_o + v1 ξ1 +
v2 ξ2`` the observer's copy of the marginal block ``[[0, 1], [0, 0]]`` is
replaced by ``[[0, 1], [-ω_c², -2ζ_c ω_c]]`` (a "leak": the estimated
static-shape coordinate and its rate are pulled back to the F0 equilibrium),
``ω_c = 2π corner``, ``ζ_c = leak_damping`` (default 1/√2, Butterworth). The
observable part is untouched. The closed-loop observer poles are exactly the
requested observable poles plus the leak pair (verified in ``fit``).

The price: the force component below the corner is lost. From P to P̂ the
noise-free estimator is approximately a second-order high-pass at the corner
(double zero at s = 0, so its mean is zero and the mean comes from F0); it is
not exactly the Butterworth high-pass because the leak acts on the static
shape coordinates, not on P. Measured at corner = 0.05 Hz (seed and
en50318-2mass): |T| ≈ 0.04 at 0.01 Hz, |T - 1| ≈ 0.04-0.08 at 1 Hz and
<= 0.007 at 5 Hz (tested). A lower corner keeps more of the band but lets
twice-integrated sensor noise through (its variance grows roughly as
``1/f_c³``). Default ``corner = 0.05 Hz``, chosen as the lowest mean dynamic
NRMSE over 60 s records of all three presets among 0.02-0.1 Hz; which
records (seeds) that comparison used is not recorded. Re-checked
on ``synthetic_training(model, 1e-3, seed=s, duration=60)`` for seeds
s = 0, 1, 2 (never the conformance scoring seed 424242 nor the test seed
2024), mean (max) over the 9 preset x seed records: 0.02 Hz 0.067 (0.156),
0.03 Hz 0.063 (0.108), 0.05 Hz 0.075 (0.090), 0.07 Hz 0.098 (0.117), 0.1 Hz
0.134 (0.160). On these records 0.03 Hz has the lowest mean and 0.05 Hz the
lowest worst case; the default stays at 0.05 Hz (the conformance thresholds
are measured with it). A constant
accelerometer bias is integrated by the leak into a constant force offset
(the mean error, not the dynamic part; measured 5-19 N for 0.01 m/s² on
a_N): de-bias the accelerations first.

Gain of the observable part
---------------------------
``K = T_o K_o`` with ``K_o`` placed on the observable pair ``(A_oo, C_o)``
(single output, so the gain is unique). Default poles: those of A_oo (the
chain below the head with the head held fixed) with their damping raised to
at least ``min_damping`` at unchanged natural frequency. The accuracy is
insensitive to it (measured: ``min_damping`` 0.05-0.95 changes the mean
60 s-record NRMSE by <= 0.011; re-checked on the seed 0-2 records above:
0.0743-0.0774); the error budget is the leak and the noise.

Discretisation: exact first-order hold on the measurements, as in
:mod:`estimators.luenberger_pso`. Causal.

Assumptions and known failure modes
-----------------------------------
- Exact decoupling needs the model: errors in m_N, k_N, c_N enter the force
  one to one through ``D⁺ (y - C x̂)``; errors in the lower chain enter the
  observable part.
- ``corner = 0`` disables the regularisation (marginal observer, for analysis
  and tests only: on noisy data the estimate drifts).
- The low band (below a few times the corner) is lost by construction.
"""

from __future__ import annotations

import numpy as np

from plant import Pantograph
from plant.sensors import Accelerometer

from . import _validate as check
from ._lti import POLE_RTOL, LinearFilter, force_readout, place_observer, pole_mismatch
from .base import Estimate, ForceEstimator, TrainingData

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
    next ones are ``≈ ω dt`` away: the ratio grows like dt (measured on the
    presets: 2-7e-4 at 1 ms, 0.4-1.3e-3 at 2 ms, 1-3.3e-3 at 5 ms, 2-6.5e-3
    at 10 ms, 4-13e-3 at 20 ms), far below 0.1 at any sample time for which the
    model is meaningful. (The earlier bound of 1e-3 refused 2 ms and above.)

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


class UnknownInputObserver(ForceEstimator):
    """Unknown-input observer with feedthrough and a documented leak at s = 0.

    Parameters
    ----------
    corner : float
        Corner frequency of the leak on the two marginal modes (Hz); 0 disables
        the regularisation (marginal observer). Default 0.05 Hz.
    leak_damping : float
        Damping ratio of the leak pair (default 1/√2).
    poles : array_like of complex, optional
        The 2N-2 poles of the observable part (rad/s). Default: the
        open-loop observable poles with damping raised to ``min_damping``.
    min_damping : float
        See ``poles`` (default 0.7).

    Attributes
    ----------
    gain_ : ndarray, shape (2N, 1)
        Gain on the decoupled output ``Π y``.
    poles_ : ndarray of complex
        All 2N closed-loop observer poles (observable part, then the leak pair).
    chain_ : ndarray, shape (2N, 2)
        The Jordan chain (v1, v2) of the double invariant zero at s = 0.
    """

    tags = {
        "online": True,
        "uses_prior": True,
        "needs_training": False,
        "stochastic": False,
        "reference": "Darouach, Zasadzinski & Xu 1994 (IEEE TAC 39(3)); feedthrough decoupling",
    }

    def __init__(self, corner=0.05, leak_damping=BUTTERWORTH_DAMPING, poles=None,
                 min_damping=0.7):
        self.corner = corner
        self.leak_damping = leak_damping
        self.poles = poles
        self.min_damping = min_damping

    def _fit(self, model: Pantograph, dt: float, training: TrainingData | None,
             sensor: Accelerometer | None) -> None:
        corner = check.below_nyquist("corner", check.non_negative("corner", self.corner), dt)
        zeta = check.positive("leak_damping", self.leak_damping)
        a, b, c, d = model.matrices()
        n = model.n
        abar, e, pi, cbar = decoupled_system(a, b, c, d)
        v1, v2 = marginal_chain(abar, cbar, head=n - 1, n_masses=n)
        t, tinv, no = kalman_split(abar, v1, v2)
        at = tinv @ abar @ t
        a_oo, c_o = at[:no, :no], (cbar @ t)[:, :no]
        if self.poles is None:
            zmin = check.bounded("min_damping", self.min_damping, 0.0, 1.0)
            p_o = raised_damping(np.linalg.eigvals(a_oo), zmin)
        else:
            p_o = np.asarray(self.poles, dtype=complex).ravel()
            if p_o.size != no:
                raise ValueError(f"poles must list {no} poles (2N-2), got {p_o.size}")
        k_o = place_observer(a_oo, c_o, p_o)
        omega = 2 * np.pi * corner
        delta = t[:, no:] @ (at[no:, no:] - leak_target(omega, zeta)) @ tinv[no:, :]
        gain = t[:, :no] @ k_o
        f = abar - delta - gain @ cbar
        g = e + gain @ pi
        leak_poles = np.roots([1.0, 2 * zeta * omega, omega**2]).astype(complex)
        poles = np.concatenate([p_o, leak_poles])
        if corner > 0:
            miss = pole_mismatch(np.linalg.eigvals(f), poles)
            if miss > 10 * POLE_RTOL:
                raise RuntimeError(f"regularised observer misses its poles by {miss:.2g} "
                                   f"(relative)")
        self.gain_ = gain
        self.poles_ = poles
        self.chain_ = np.column_stack([v1, v2])
        self.system_ = (f, g)

    def _estimate(self, acc: np.ndarray, static_force: float) -> Estimate:
        f, g = self.system_
        h, j = force_readout(self.model_)
        filt = LinearFilter.from_continuous(f, g, h, j, self.dt_)
        out, states = filt.run(acc, states=True)
        return Estimate(force=static_force + out[:, 0], states=states)
