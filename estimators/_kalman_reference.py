"""filterpy's plain loops: the reference every fast path is tested against.

:func:`filterpy_filter` is filterpy's ``KalmanFilter`` (``update(z[k])`` then
``predict()`` per sample, covariance propagated), :func:`filterpy_smoother`
its ``rts_smoother``. :func:`reference` runs both on a
:class:`~estimators._kalman_design.KalmanDesign` in its whitened working
basis from the design's prior ``N(x0, P0)``, and maps the results back to
physical units. In SI units filterpy's own loop drifts: its RTS smoother,
which inverts ``F P F' + Q`` with a condition number of 1e10-1e21, differs
from the whitened-basis result by up to 1e-4 N (benchmark-3mass, 10 s); in
the whitened basis it is the same filter in exact arithmetic, with the
round-off of a well-conditioned problem.
"""

from __future__ import annotations

import numpy as np

from pantobench.estimators._kalman_design import KalmanDesign


def reference(ss: KalmanDesign, z, x0=None, p0=None, *, smoother: bool = True):
    """The design's estimates from filterpy's plain loops (slow; for tests).

    Parameters
    ----------
    ss : KalmanDesign
        The design.
    z : array_like, shape (T, m)
        Measurements.
    x0, p0 : array_like, optional
        Prior of sample 0: default zeros and the design's ``P0``.
    smoother : bool
        Also run ``rts_smoother``.

    Returns
    -------
    x_post : ndarray, shape (T, n)
    p_post : ndarray, shape (T, n, n)
    x_smooth, p_smooth : ndarray or None
        RTS results (None with ``smoother=False``).
    """
    x0w = None if x0 is None else ss.T_inv @ np.asarray(x0, dtype=float)
    p0w = (ss.P_prior_w + ss.dP0_w if p0 is None
           else ss.T_inv @ np.asarray(p0) @ ss.T_inv.T)
    zw = np.asarray(z, dtype=float) / ss.w
    xs, ps, _ = filterpy_filter(ss.F_w, ss.H_w, ss.Q_w, ss.R_w, zw, x0w, p0w)
    tt = ss.T

    def back(xm, pm):
        return xm @ tt.T, np.einsum("ij,tjk,lk->til", tt, pm, tt)

    x_post, p_post = back(xs, ps)
    if not smoother:
        return x_post, p_post, None, None
    xsm, psm = filterpy_smoother(ss.F_w, ss.Q_w, xs, ps)
    x_s, p_s = back(xsm, psm)
    return x_post, p_post, x_s, p_s


def filterpy_filter(f, h, q, r, z, x0=None, p0=None, *, log_likelihood=False):
    """Plain filterpy ``KalmanFilter`` loop: ``update(z[k])`` then ``predict()``.

    Parameters
    ----------
    f, h, q, r : array_like
        Model matrices.
    z : array_like, shape (T, m)
        Measurements.
    x0, p0 : array_like, optional
        Prior of sample 0 (default zeros and the identity, as filterpy).

    Returns
    -------
    x_post : ndarray, shape (T, n)
    p_post : ndarray, shape (T, n, n)
    log_likelihood : float
        Sum of filterpy's per-sample innovation log-likelihoods (only with
        ``log_likelihood=True``, which is slow; NaN otherwise).
    """
    from filterpy.kalman import KalmanFilter

    f = np.asarray(f, dtype=float)
    h = np.asarray(h, dtype=float)
    z = np.asarray(z, dtype=float)
    n, m = f.shape[0], h.shape[0]
    kf = KalmanFilter(dim_x=n, dim_z=m)
    kf.F, kf.H = f.copy(), h.copy()
    kf.Q, kf.R = np.asarray(q, dtype=float).copy(), np.asarray(r, dtype=float).copy()
    kf.x = (np.zeros(n) if x0 is None else np.asarray(x0, dtype=float)).reshape(n, 1).copy()
    if p0 is not None:
        kf.P = np.asarray(p0, dtype=float).copy()
    xs = np.empty((z.shape[0], n))
    ps = np.empty((z.shape[0], n, n))
    ll = 0.0 if log_likelihood else np.nan
    for k in range(z.shape[0]):
        kf.update(z[k])
        xs[k] = kf.x[:, 0]
        ps[k] = kf.P
        if log_likelihood:
            ll += kf.log_likelihood
        kf.predict()
    return xs, ps, ll


def filterpy_smoother(f, q, xs, ps):
    """Apply filterpy's ``rts_smoother`` to filtered means and covariances.

    Returns
    -------
    x_smooth : ndarray, shape (T, n)
    p_smooth : ndarray, shape (T, n, n)
    """
    from filterpy.kalman import rts_smoother

    t_len = xs.shape[0]
    f = np.asarray(f, dtype=float)
    q = np.asarray(q, dtype=float)
    x_s, p_s, _, _ = rts_smoother(np.asarray(xs, dtype=float), np.asarray(ps, dtype=float),
                                  [f] * t_len, [q] * t_len)
    return x_s, p_s
