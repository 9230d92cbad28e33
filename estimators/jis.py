"""Joint input-state estimation with direct feedthrough (Gillijns & De Moor 2007).

Method
------
S. Gillijns and B. De Moor, "Unbiased minimum-variance input and state
estimation for linear discrete-time systems with direct feedthrough",
Automatica 43(5), 934-937, 2007, on the zero-order-hold discretisation of
the deviation model (p = P - F0)::

    x_{k+1} = Φ x_k + Γ p_k + w_k,     y_k = C x_k + D p_k + v_k

with rank D = 1 = number of unknown inputs. One step (time update,
input estimation, measurement update)::

    x⁻_k = Φ x_{k-1} + Γ p̂_{k-1}
    P⁻_k = [Φ Γ] [[P^x, P^xd], [P^dx, P^d]]_{k-1} [Φ Γ]ᵀ + Q
    R̃_k = C P⁻_k Cᵀ + R,   P^d_k = (Dᵀ R̃⁻¹ D)⁻¹,   M_k = P^d_k Dᵀ R̃⁻¹
    p̂_k = M_k (y_k - C x⁻_k)                              (weighted LS input)
    K_k = P⁻_k Cᵀ R̃⁻¹
    x_k = x⁻_k + K_k (y_k - C x⁻_k - D p̂_k)
    P^x_k = P⁻_k - K_k (R̃_k - D P^d_k Dᵀ) K_kᵀ,   P^xd_k = -K_k D P^d_k

The estimate is P̂_k = F0 + p̂_k. It is causal: p̂_k uses y up to k (through
the feedthrough).

The gain recursion does not depend on the data, so ``fit`` iterates it to
convergence and ``estimate`` applies the converged, time-invariant gains
(the steady-state filter, started at x_0 = 0: the static equilibrium under
F0). The recursion is started at the DARE solution of the equivalent Kalman
filter of the decoupled system (p eliminated through the feedthrough, see
:func:`decoupled_riccati`) and iterated until the gains are stationary; the
tests check that this equals the recursion run from P⁻ = 0 (~2.5·10⁴ steps)
when ``process_noise = 0``.
The time-varying transient from a known initial state is not reproduced; it
is over within the run-in (the unknown start is handled below).

The oracle twin (:meth:`~estimators.base.ForceEstimator.with_model`):
nothing is learned from data, so it is the estimator designed on the given
model.

What the variance is (and why no band is offered)
-------------------------------------------------
``Estimate.variance`` is ``None``. The converged model-based P^d is kept
as ``force_variance_`` (N²): the variance of the noise-driven part of the
input error under the model (white accelerometer noise through the weighted
least-squares input estimate ``M``), nothing else. It leaves out the errors
that dominate the estimate: the leak's loss of the force below a few times
the corner (with its ``2 ζ_c f_c / f`` phase tail), the residual of the
lead that approximates the anti-alias filter, the ZOH model of a force
that varies between samples, and the least-squares switch-on estimate. These
are functions of the unknown force, not noise: without a prior on the force
spectrum (this estimator has none) they have no variance, so a band built
from P^d alone is not a 95 % band: returned as the variance, it covered well
under half of the samples, the error's RMS several times ``√P^d``
(``benchmarks/bench_coverage.py`` measures the coverage of every estimator
that returns a variance).

Regularisation of the marginal mode
-----------------------------------
As for :mod:`estimators.uio`: the input-free decoupled system ``Ã = Φ - Γ D⁺
C`` keeps the double invariant zero at s = 0 as a pair of eigenvalues next to
z = 1 (the invariant zeros of the sampled model, verified in the tests): one
exactly at 1 (the static deflection shape v1 under a constant contact force
is an equilibrium of the sampled model too), the other at ``1 - ε`` with
``ε = O(dt²)``, not a double eigenvalue.
Their 2-dimensional invariant subspace span(v1, v2) is unobservable from the
decoupled output to O(dt²) (``||C̄ U|| / (||C̄|| ||U||)`` is accepted up to
1e-4, tested), so the filter has a (near-)marginal
mode it cannot correct (strong detectability fails) and its covariance grows
without bound. The model the filter uses is changed only on that block: in
the basis (v1, v2), v2 scaled so that ``(Ã - I) v2 = dt v1 - ε v2``, the
marginal block ``[[1, dt], [0, 1 - ε]]`` (≈ ``exp([[0, 1], [0, 0]] dt)`` to
O(dt²)) is replaced by ``exp([[0, 1], [-ω_c², -2ζ_c ω_c]] dt)`` (ω_c = 2π
corner), i.e. the exact discretisation of the continuous leak of
:mod:`estimators.uio`. The corner must be below the Nyquist rate ``0.5/dt``.
The price is the same: the force below the corner is lost (a second-order
high-pass of the dynamic force at ``corner``, default 0.05 Hz, with its
``2 ζ_c f_c / f`` phase tail); the mean comes from F0.

Noise model: R = ``acc_noise_std``² I if given, else the sensor's data sheet
(:func:`estimators._sensor.noise_variance`; 0.05 m/s² without a sensor); Q =
``process_noise``² dt on each mass's velocity (white unmodelled
accelerations; default 0: the nominal model is exact).

Unknown start: as :mod:`estimators.uio` (same corner, same least-squares
estimate of the switch-on state along (v1, v2),
:func:`estimators._decoupling.startup_correction`, on the steady-state
filter's own response; the trade-off of the corner is in
:mod:`pantobench.estimators.uio`).

Offsets: as :mod:`estimators.uio` (``bias_corner``, by default on when the
told sensor states a zero-g offset: each channel's causal line-fit offset
estimate leaves the samples before the filter,
:func:`estimators._offsets.remove_offsets`; the same cost: a few percent at
high speed, about 1.4-2x on a short record with much force
below 1 Hz).

The sensor: why the anti-alias filter is *not* in the model
-----------------------------------------------------------
The sound Kalman-family design would carry the filter's states (4 per channel)
in the model, exactly discretised. Then D = 0 and the formulation with direct
feedthrough (Automatica 43(5)) no longer applies; the no-feedthrough one
(Gillijns & De Moor, Automatica 43(1) 111-116, 2007) estimates ``p_{k-1}``
from ``y_k`` and needs the system to be strongly detectable for a one-step
delay. It is not: the ZOH-sampled chain force -> logged head acceleration has
relative degree 4 in continuous time, and its sampling zero sits at z = -3.88
(1 kHz, default sensor; -3.89 on ``en50318-2mass``), outside the unit circle.
With the augmented model the decoupled system keeps that mode (barely
observable through the other channel), the gain recursion converges slowly or
not at all, and the resulting filter is far worse than the trivial
``P̂ = F0``. A longer delay (fixed-lag input estimation) would avoid the zero but is
a different estimator. So this estimator keeps the feedthrough model and, with
a ``sensor``, applies the documented lag compensation of
:mod:`estimators._lag` to the accelerations (a first-order lead of the
filter's 1.66 ms group delay): an approximation of the filter, not a model of
it, which roughly halves the error through the default sensor on all three
presets. An AC-coupled sensor is undone first, as in :mod:`estimators.uio`
(:func:`estimators._sensor.undo_ac_coupling`; the constant its unknown
initial state leaves is removed like an offset).

Assumptions and known failure modes
-----------------------------------
- ZOH model of a force that varies between samples: a modelling error of
  order dt·dP/dt in the state propagation (small at 1 kHz).
- Model errors in m_N, k_N, c_N enter the force one to one (through the
  feedthrough), as for every model-based inversion.
- ``force_variance_`` assumes the model and the noise levels are right and
  owns the noise part of the error only (above): no band is returned.
- A constant accelerometer bias becomes a constant force offset through the
  leak unless the offsets are removed (``bias_corner``; as in
  :mod:`pantobench.estimators.uio`; ``benchmarks/bench_bias.py``); the
  removal's own error strays the mean a few N further from F0, as in
  ``uio`` (``benchmarks/bench_settle.py``).
- The anti-alias filter is approximated by a lead, not modelled (above);
  its residual is 3.5 % of the force at 20 Hz (tested).

References
----------
Gillijns, S., De Moor, B. (2007). Unbiased minimum-variance input and state
estimation for linear discrete-time systems with direct feedthrough.
Automatica 43(5), 934-937.

Gillijns, S., De Moor, B. (2007). Unbiased minimum-variance input and state
estimation for linear discrete-time systems. Automatica 43(1), 111-116.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm

from pantobench.estimators._constraints import NON_NEGATIVE, POSITIVE, Options
from pantobench.estimators._decoupling import (
    BUTTERWORTH_DAMPING,
    decoupled_system,
    kalman_split,
    leak_target,
    marginal_chain,
)
from pantobench.estimators._decoupling_estimator import DecouplingEstimator
from pantobench.estimators._kalman_riccati import dare
from pantobench.estimators._lag import lead_alpha
from pantobench.estimators._lti import LinearFilter, zoh
from pantobench.estimators._offsets import AUTO
from pantobench.estimators._sensor import noise_variance
from pantobench.estimators.base import Estimate

__all__ = ["JointInputStateEstimator", "gdm_steady_state", "decoupled_riccati"]


def gdm_steady_state(phi, gam, c, d, q, r, *, p0=None, tol: float = 1e-11,
                     max_iter: int = 200_000):
    """Iterate the Gillijns–De Moor gain recursion until the gains are stationary.

    Parameters
    ----------
    phi, gam, c, d : ndarray
        Sampled model.
    q, r : ndarray
        Process and measurement noise covariances.
    p0 : ndarray, optional
        Starting predicted state covariance P⁻ (default ``q``: the known
        initial state plus one step of process noise).
    tol : float
        Convergence: relative change of both gains between steps <= ``tol``.
    max_iter : int
        Iteration cap.

    Returns
    -------
    m_gain, k_gain, p_d, n_iter
        Input gain M, state gain K, input variance P^d and the number of
        iterations.

    Raises
    ------
    RuntimeError
        If the gains have not converged within ``max_iter`` steps.
    """
    p_pred = np.array(q if p0 is None else p0, dtype=float)
    big = np.hstack([phi, gam])
    m_old = k_old = None
    change = np.inf
    for it in range(1, max_iter + 1):
        rt = c @ p_pred @ c.T + r
        ri = np.linalg.inv(rt)
        p_d = np.linalg.inv(d.T @ ri @ d)
        m_gain = p_d @ d.T @ ri
        k_gain = p_pred @ c.T @ ri
        p_x = p_pred - k_gain @ (rt - d @ p_d @ d.T) @ k_gain.T
        p_xd = -k_gain @ d @ p_d
        joint = np.block([[p_x, p_xd], [p_xd.T, p_d]])
        p_pred = big @ joint @ big.T + q
        p_pred = 0.5 * (p_pred + p_pred.T)
        if m_old is not None:
            dm = np.linalg.norm(m_gain - m_old) / np.linalg.norm(m_gain)
            dk = np.linalg.norm(k_gain - k_old) / max(np.linalg.norm(k_gain), 1e-300)
            change = max(dm, dk)
            if change <= tol:
                return m_gain, k_gain, p_d, it
        m_old, k_old = m_gain, k_gain
    raise RuntimeError(f"Gillijns-De Moor gains did not converge in {max_iter} steps "
                       f"(last relative change {change:.2g})")


def decoupled_riccati(phi, gam, c, d, q, r):
    """Predicted covariance of the Kalman filter of the input-free decoupled system.

    With ``p = D⁺ (y - C x - v)`` substituted, ``x_{k+1} = Ã x_k + Γ D⁺ y_k + w_k
    - Γ D⁺ v_k`` and ``Π y_k = C̄ x_k + Π v_k``: a standard filtering problem
    with correlated noises, solved by the project's DARE
    (:func:`estimators._kalman_riccati.dare`: Schur, the doubling fallback,
    Newton refinement). Without process noise (the
    default) the converged GDM recursion coincides with it (tested: 2 GDM
    steps instead of ~2.5·10⁴ from P⁻ = 0); with process noise it is only a
    start point (the recursion then still runs on the order of 10⁴ steps).

    Parameters
    ----------
    phi, gam, c, d : ndarray
        Sampled model: state transition Φ, input matrix Γ, output matrix C
        and feedthrough D (as in :func:`gdm_steady_state`).
    q, r : ndarray
        Process and measurement noise covariances.

    Returns
    -------
    ndarray
        Stationary predicted state covariance P⁻ of the decoupled system.
    """
    atil, e, pi, cbar = decoupled_system(phi, gam, c, d)
    dpinv = np.linalg.pinv(d)
    qbar = q + gam @ dpinv @ r @ dpinv.T @ gam.T
    rbar = pi @ r @ pi.T
    sbar = -gam @ dpinv @ r @ pi.T
    return dare(atil, cbar, qbar, rbar, s=sbar)


class JointInputStateEstimator(DecouplingEstimator):
    """Gillijns–De Moor joint input-state estimator with feedthrough, regularised.

    Parameters
    ----------
    corner : float
        Corner frequency of the leak on the marginal mode (Hz, > 0).
        Default 0.05 Hz.
    leak_damping : float
        Damping ratio of the leak pair (default 1/√2).
    acc_noise_std : float or None
        Accelerometer white-noise std assumed by the filter, both channels
        (m/s², > 0; the same parameter as in ``akf`` and ``gplfm``).
        ``None`` (default): R from the sensor's data sheet given to ``fit``
        (:func:`estimators._sensor.noise_variance`: noise and quantisation),
        0.05 m/s² without one; a value overrides the data sheet.
    process_noise : float
        RMS of white unmodelled accelerations on each mass (m/s² per √Hz
        scale: Q = q² dt on the velocities; default 0).
    unknown_start : bool
        The record may start mid-run (default True): least-squares estimate
        of the switch-on state along the marginal pair
        (:func:`estimators._decoupling.startup_correction`), as in ``uio``.
    bias_corner : float, None or "auto"
        Unknown accelerometer offsets, removed from the samples as in
        ``uio`` (causal line-fit estimate with forgetting at this corner,
        Hz); ``None``: no offset estimate. ``"auto"`` (default):
        :data:`estimators._offsets.BIAS_CORNER` if the told sensor states a
        zero-g offset, else none (:func:`estimators._offsets.declared_corner`).

    Attributes
    ----------
    input_gain_ : ndarray, shape (1, 2)
        Converged M (force from the innovation).
    state_gain_ : ndarray, shape (2N, 2)
        Converged K.
    force_variance_ : float
        Converged model-based variance of the force estimate (N²): the
        noise-driven part only, without the leak, lead and start-up biases,
        so not returned as ``Estimate.variance`` (see the module docstring).
    n_iter_ : int
        Steps of the gain recursion until convergence.
    chain_ : ndarray, shape (2N, 2)
        The marginal pair (v1, v2) of the sampled decoupled model.
    lead_alpha_ : float
        Coefficient of the anti-alias lag compensation (:mod:`estimators._lag`);
        0 without a sensor.

    Examples
    --------
    >>> from pantobench.estimators import get
    >>> from pantobench.plant import Pantograph
    >>> from pantobench.plant.sensors import Accelerometer
    >>> est = get("jis")()
    >>> est = est.fit(Pantograph.preset("seed"), 1e-3, sensor=Accelerometer())  # doctest: +SKIP
    """

    tags = {  # what differs from base.TAG_DEFAULTS
        "uses_sensor": True,
        "reference": "Gillijns & De Moor 2007, Automatica 43(5) 934-937",
    }

    _parameter_constraints = {
        "corner": [POSITIVE], "leak_damping": [POSITIVE], "acc_noise_std": [None, POSITIVE],
        "process_noise": [NON_NEGATIVE], "unknown_start": ["boolean"],
        "bias_corner": [None, POSITIVE, Options((AUTO,))],
    }

    def __init__(self, corner=0.05, leak_damping=BUTTERWORTH_DAMPING, acc_noise_std=None,
                 process_noise=0.0, unknown_start=True, bias_corner=AUTO):
        self.corner = corner
        self.leak_damping = leak_damping
        self.acc_noise_std = acc_noise_std
        self.process_noise = process_noise
        self.unknown_start = unknown_start
        self.bias_corner = bias_corner

    def _design_on(self, model, dt, sensor):
        # nothing is learned from data: gains and covariances are the model's
        corner, zeta = float(self.corner), float(self.leak_damping)
        sigma = None if self.acc_noise_std is None else float(self.acc_noise_std)
        qn = float(self.process_noise)
        a, b, c, d = model.matrices()
        n, ns = model.n, a.shape[0]
        phi, gam = zoh(a, b, dt)
        atil, _, _, cbar = decoupled_system(phi, gam, c, d)
        v1, v2 = marginal_chain(atil, cbar, head=n - 1, n_masses=n, eig=1.0, unit=dt,
                                obs_rtol=1e-4)
        t, tinv, no = kalman_split(atil, v1, v2)
        omega = 2 * np.pi * corner
        target = expm(leak_target(omega, zeta) * dt)
        marginal = (tinv @ atil @ t)[no:, no:]
        phi_r = phi - t[:, no:] @ (marginal - target) @ tinv[no:, :]
        q = np.zeros((ns, ns))
        q[n:, n:] = qn**2 * dt * np.eye(n)
        # R: acc_noise_std if given, else the data sheet's noise (white + quantisation;
        # 0.05 m/s² without a sensor), as in akf and gplfm
        r = (np.diag(noise_variance(sensor, c.shape[0])) if sigma is None
             else sigma**2 * np.eye(c.shape[0]))
        try:
            p0 = decoupled_riccati(phi_r, gam, c, d, q, r)
        except (ValueError, np.linalg.LinAlgError):
            p0 = None  # the plain recursion from P⁻ = Q still converges, only slower
        m_gain, k_gain, p_d, n_iter = gdm_steady_state(phi_r, gam, c, d, q, r, p0=p0)
        kp = k_gain @ (np.eye(c.shape[0]) - d @ m_gain)
        ell = phi_r @ kp + gam @ m_gain
        f = phi_r - ell @ c
        lam = np.abs(np.linalg.eigvals(f))
        if lam.max() >= 1.0:
            raise RuntimeError(f"steady-state filter is not stable (|z| = {lam.max():.6f})")
        self.input_gain_ = m_gain
        self.state_gain_ = k_gain
        self.force_variance_ = float(p_d[0, 0])
        self.n_iter_ = n_iter
        self.chain_ = np.column_stack([v1, v2])
        self.lead_alpha_ = lead_alpha(sensor, dt)
        self.system_ = (f, ell, np.vstack([-m_gain @ c, np.eye(ns) - kp @ c]),
                        np.vstack([m_gain, kp]))

    def _estimate(self, acc: np.ndarray, static_force: float) -> Estimate:
        f, ell, h, j = self.system_
        filt = LinearFilter.from_discrete(f, ell, np.zeros_like(ell), h, j)
        out = filt.run(self._input(acc))
        p = self._corrected(out[:, 0], (f, h[:1]) if self.unknown_start else None)
        # no variance: P^d leaves out the biases that dominate the error (module docstring)
        return Estimate(force=static_force + p, states=out[:, 1:])
