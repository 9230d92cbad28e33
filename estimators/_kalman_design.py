"""Design of the Kalman estimators: discretisation, steady state, the prior of the first sample.

* :func:`van_loan`: exact discretisation of ``x' = A x + G w`` (white noise
  of intensity ``Qc``) through one matrix exponential (Van Loan 1978). For an
  augmented force state this *is* the zero-order-hold discretisation of
  ``(A, B)``.
* :func:`stationary_covariance`: the covariance a stable continuous model
  settles to (continuous Lyapunov equation): the wide prior of a record
  switched on in operation.
* :class:`KalmanDesign`: the steady-state Kalman filter of ``x[k+1] = F x[k] +
  w``, ``z[k] = H x[k] + v`` (gain from the DARE, solved by
  :mod:`estimators._kalman_riccati`), its RTS smoother gain, the whitened
  working basis, and what a prior wider than the steady state adds: the
  prior excess ``ΔP0 = P0 - P_inf`` and the closed loop of the prior error
  with its information Gramian, from which the filter and the smoother
  correct the steady state for that prior exactly.

Filtering and smoothing with a design live in :mod:`estimators._kalman_filter`
and :mod:`estimators._kalman_smoother`; filterpy's plain loops, which prove
them, in :mod:`estimators._kalman_reference`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import linalg

from pantobench.estimators._kalman_riccati import (
    DETECTABILITY_TOL,
    _dare,
    _dare_residual,
    _sym,
    pbh_measures,
)


def van_loan(a, g, qc, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretisation of ``x' = a x + g w``, ``E[w(t) w(s)'] = qc δ(t - s)``.

    Parameters
    ----------
    a : array_like, shape (n, n)
        Continuous system matrix.
    g : array_like, shape (n, m)
        Noise input matrix.
    qc : array_like, shape (m, m)
        Spectral density (intensity) of the white noise ``w``.
    dt : float
        Sample time (s).

    Returns
    -------
    F : ndarray, shape (n, n)
        ``expm(a dt)``.
    Q : ndarray, shape (n, n)
        ``∫_0^dt expm(a s) g qc g' expm(a' s) ds`` (symmetrised).
    """
    a = np.atleast_2d(np.asarray(a, dtype=float))
    g = np.asarray(g, dtype=float).reshape(a.shape[0], -1)
    qc = np.atleast_2d(np.asarray(qc, dtype=float))
    n = a.shape[0]
    big = np.zeros((2 * n, 2 * n))
    big[:n, :n] = -a
    big[:n, n:] = g @ qc @ g.T
    big[n:, n:] = a.T
    e = linalg.expm(big * dt)
    f = e[n:, n:].T
    q = f @ e[:n, n:]
    return f, 0.5 * (q + q.T)


def stationary_covariance(a, g, qc) -> np.ndarray:
    """Stationary covariance ``Π`` of the stable model ``x' = a x + g w``.

    ``Π`` solves the Lyapunov equation ``a Π + Π a' + g qc g' = 0``.

    Raises
    ------
    ValueError
        If ``a`` has an eigenvalue with real part >= 0 (no stationary state).
    """
    a = np.atleast_2d(np.asarray(a, dtype=float))
    g = np.asarray(g, dtype=float).reshape(a.shape[0], -1)
    qc = np.atleast_2d(np.asarray(qc, dtype=float))
    worst = np.linalg.eigvals(a).real.max()
    if not worst < 0:
        raise ValueError(f"model has no stationary covariance: eigenvalue real part {worst:.3g}")
    return _sym(linalg.solve_continuous_lyapunov(a, -(g @ qc @ g.T)))


@dataclass(frozen=True)
class KalmanDesign:
    """Steady-state Kalman filter and RTS smoother of a linear Gaussian model.

    The model is ``x[k+1] = F x[k] + w``, ``z[k] = H x[k] + v``,
    ``cov(w) = Q``, ``cov(v) = R``, with the prior ``x[0] ~ N(x0, P0)`` of
    the first sample.

    Build with :meth:`design`. Convention (the filterpy loops'): at sample
    ``k`` update with ``z[k]`` first, then predict to ``k + 1``.

    Working basis
    -------------
    All computation runs in a *whitened* state basis ``x = T xw`` with
    ``T T' = P_prior`` (Cholesky) and scaled measurements ``z = w * zw``,
    ``w = sqrt(diag(R))``, where the steady-state predicted covariance is the
    identity. In SI units ``P_prior`` has a condition number of 1e10-1e21
    (pantograph positions of ~1e-2 m with relative deflections known to
    ~1e-6 m, force derivatives of 1e5 N/s²); the RTS gain ``P_post F'
    P_prior^-1`` would lose many digits to round-off. Filter and smoother are
    equivariant under an invertible change of state basis, so this changes
    nothing but the round-off. Attributes are in physical units; ``*_w`` ones
    are in the working basis.

    The prior
    ---------
    ``P0 = P_prior + ΔP0`` with ``ΔP0 >= 0`` (``dP0_w`` in the working
    basis; zero: the prior is the steady state itself, a fixed point of the
    Riccati recursion, and the steady-state paths are exact from sample 0).
    For a wider prior the filter and the smoother add a closed-form
    correction driven by the steady-state innovations
    (:mod:`estimators._kalman_filter`, :mod:`estimators._kalman_smoother`),
    exact as well.

    Attributes
    ----------
    F, H, Q, R : ndarray
        The model.
    P_prior, P_post : ndarray, shape (n, n)
        Steady-state predicted and filtered covariances.
    K : ndarray, shape (n, m)
        Kalman gain ``P_prior H' S^-1``.
    S : ndarray, shape (m, m)
        Innovation covariance ``H P_prior H' + R``.
    G : ndarray, shape (n, n)
        RTS smoother gain ``P_post F' P_prior^-1`` (NaN without smoother).
    P_smooth : ndarray, shape (n, n)
        Smoothed covariance far from both ends of the record.
    P0 : ndarray, shape (n, n)
        Prior covariance of the first sample.
    T, T_inv : ndarray, shape (n, n)
        Working basis ``x = T xw``.
    w : ndarray, shape (m,)
        Measurement scales.
    F_w, H_w, Q_w, R_w, K_w, G_w, P_prior_w, P_post_w, P_smooth_w, dP0_w : ndarray
        The same in the working basis (``P_prior_w`` is the identity).
    A_w : ndarray, shape (n, n)
        Closed loop of the prior error ``F (I - K H)``, working basis.
    O_w : ndarray, shape (n, n)
        Its information Gramian ``Σ_j A'^j H' S^-1 H A^j`` (to infinity).
    """

    F: np.ndarray
    H: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    P_prior: np.ndarray
    P_post: np.ndarray
    K: np.ndarray
    S: np.ndarray
    G: np.ndarray
    P_smooth: np.ndarray
    P0: np.ndarray
    T: np.ndarray
    T_inv: np.ndarray
    w: np.ndarray
    F_w: np.ndarray
    H_w: np.ndarray
    Q_w: np.ndarray
    R_w: np.ndarray
    K_w: np.ndarray
    G_w: np.ndarray
    P_prior_w: np.ndarray
    P_post_w: np.ndarray
    P_smooth_w: np.ndarray
    dP0_w: np.ndarray
    A_w: np.ndarray
    O_w: np.ndarray

    @property
    def dim(self) -> int:
        return self.F.shape[0]

    @property
    def wide_prior(self) -> bool:
        """Whether the prior is wider than the steady state (``ΔP0 != 0``)."""
        return bool(np.any(self.dP0_w))

    @classmethod
    def design(cls, f, h, q, r, *, prior=None, smoother: bool = True) -> KalmanDesign:
        """Solve the DARE, check the result, and set up the prior.

        Three DARE solves: in SI units (only to find the state scales), in
        the diagonally scaled basis (to find ``T``), and in the whitened
        basis, refined by Newton steps and checked (relative residual <= 1e-10).

        Parameters
        ----------
        f, h, q, r : array_like
            Discrete model.
        prior : array_like, shape (n, n), optional
            Prior covariance wanted for the first sample (e.g. a
            :func:`stationary_covariance`). The design uses ``P0 = P_prior +
            [prior - P_prior]_+``: the part of ``prior`` above the steady
            state (projection onto the positive semidefinite cone in the
            working basis), so that ``ΔP0 >= 0`` (the closed-form corrections
            need it). ``None``: ``P0 = P_prior``.
        smoother : bool
            Also compute the RTS gain and the smoothed covariance.

        Raises
        ------
        ValueError
            If the pair (F, H) is not detectable (a mode on or outside the unit
            circle that the PBH test finds unobservable, e.g. a random-walk
            force without a dummy measurement), the Riccati solver fails, its
            solution is inaccurate, or the closed loop is not stable.
        """
        f, h, q, r = (np.atleast_2d(np.asarray(v, dtype=float)) for v in (f, h, q, r))
        n = f.shape[0]
        for lam, measure in pbh_measures(f, h):
            if abs(lam) >= 1.0 - 1e-12 and measure < DETECTABILITY_TOL:
                raise ValueError(
                    f"pair (F, H) is not detectable: the mode at eigenvalue {lam:.6g} is "
                    f"unobservable (PBH measure {measure:.3g} < {DETECTABILITY_TOL:g})")
        w = np.sqrt(np.diag(r))
        rw = _sym(r / np.outer(w, w))
        hsc = h / w[:, None]

        def in_basis(t, t_inv):
            return t_inv @ f @ t, hsc @ t, _sym(t_inv @ q @ t_inv.T)

        p1 = _dare(f, hsc, q, rw, refine=False, strict=False)
        t = np.sqrt(np.diag(p1))
        if not np.all(t > 0):
            raise ValueError("Riccati solution has a zero or negative variance")
        fs, hs, qs = in_basis(np.diag(t), np.diag(1.0 / t))
        p2 = _dare(fs, hs, qs, rw, refine=False)
        try:
            chol = linalg.cholesky(p2, lower=True)
        except np.linalg.LinAlgError:
            raise ValueError("Riccati solution is not positive definite") from None
        tb = t[:, None] * chol
        tb_inv = linalg.solve_triangular(chol, np.diag(1.0 / t), lower=True)
        fw, hw, qw = in_basis(tb, tb_inv)
        pw = _dare(fw, hw, qw, rw, refine=True)
        resid = _dare_residual(fw, hw, qw, rw, pw)
        if resid > 1e-10:
            raise ValueError(f"Riccati solution is inaccurate: relative residual {resid:.3g}")
        sw = hw @ pw @ hw.T + rw
        kw = linalg.solve(sw, hw @ pw, assume_a="pos").T
        ikh = np.eye(n) - kw @ hw
        pw_post = _sym(ikh @ pw @ ikh.T + kw @ rw @ kw.T)  # Joseph form, as filterpy
        acl = fw @ ikh
        rho = np.abs(np.linalg.eigvals(acl)).max()
        if not rho < 1.0:
            raise ValueError(f"steady-state filter is not stable: spectral radius {rho!r}")
        if smoother:
            gw = linalg.solve(pw, fw @ pw_post, assume_a="pos").T  # P_post F' P^-1
            pw_s = _sym(linalg.solve_discrete_lyapunov(gw, pw_post - gw @ pw @ gw.T))
        else:
            gw = pw_s = np.full_like(f, np.nan)
        if prior is None:
            dp0w = np.zeros((n, n))
        else:  # the excess over the steady state, projected onto the PSD cone
            ev, vec = np.linalg.eigh(_sym(tb_inv @ np.asarray(prior, dtype=float) @ tb_inv.T)
                                     - pw)
            dp0w = _sym((vec * np.maximum(ev, 0.0)) @ vec.T)
        # information Gramian of the prior error: sum_j A'^j H' S^-1 H A^j
        hsh = hw.T @ linalg.solve(sw, hw, assume_a="pos")
        o_w = _sym(linalg.solve_discrete_lyapunov(acl.T, hsh))

        def phys(pm):
            return _sym(tb @ pm @ tb.T)

        return cls(
            F=f, H=h, Q=q, R=r,
            P_prior=phys(pw), P_post=phys(pw_post), K=tb @ kw / w[None, :],
            S=sw * np.outer(w, w), G=tb @ gw @ tb_inv, P_smooth=phys(pw_s),
            P0=phys(pw + dp0w), T=tb, T_inv=tb_inv, w=w,
            F_w=fw, H_w=hw, Q_w=qw, R_w=rw, K_w=kw, G_w=gw,
            P_prior_w=pw, P_post_w=pw_post, P_smooth_w=pw_s, dP0_w=dp0w, A_w=acl, O_w=o_w,
        )
