"""Compiled core of :func:`estimators._yt.place_poles_yt` (numba).

The kernel-space construction, the Tits–Yang sweeps and the gain of
``scipy.signal.place_poles(method="YT")`` written out for numba, operation
for operation as in SciPy (same matrix products through BLAS, the same LAPACK
decompositions: QR, SVD and eigen-decomposition of the 2×2 update matrices,
the LU solves). The full ``Q`` of a tall matrix is the ``Q`` of the matrix
padded with zero columns (their Householder reflectors are the identity).
The determinant of the stopping rule is the product of the LU pivots (NumPy
forms it from their logarithms; the two differ in the last bits, which only
matters when the relative change sits exactly at ``rtol``).
``tests/test_pso.py`` measures how close the gains are to SciPy's.
"""

from __future__ import annotations

import numpy as np
from numba import njit

_SQRT_EPS = np.sqrt(np.spacing(1))


@njit(cache=True)
def _close(x, y):
    """``np.allclose(x, y)`` for finite arrays (NaN compares unequal)."""
    for k in range(x.size):
        if not abs(x.flat[k] - y.flat[k]) <= 1e-8 + 1e-5 * abs(y.flat[k]):
            return False
    return True


@njit(cache=True)
def _close_scalar(x, y):
    return abs(x - y) <= 1e-8 + 1e-5 * abs(y)


@njit(cache=True)
def _full_q(cols):
    """Full ``Q`` (n, n) of the QR of the tall complex matrix ``cols`` (n, k)."""
    n, k = cols.shape
    pad = np.zeros((n, n), dtype=np.complex128)
    pad[:, :k] = cols
    return np.linalg.qr(pad)[0]


@njit(cache=True)
def _norm(x):
    """``np.linalg.norm`` of a complex vector, as NumPy computes it."""
    re = np.ascontiguousarray(x.real)
    im = np.ascontiguousarray(x.imag)
    return np.sqrt(np.dot(re, re) + np.dot(im, im))


@njit(cache=True)
def _yt_real(ker, q, tm, i, j):
    n = tm.shape[0]
    u = np.ascontiguousarray(q[:, n - 2:n - 1])
    v = np.ascontiguousarray(q[:, n - 1:n])
    ki = np.ascontiguousarray(ker[i])
    kj = np.ascontiguousarray(ker[j])
    m = np.dot(np.dot(np.ascontiguousarray(ki.T), np.dot(u, np.ascontiguousarray(v.T))
                      - np.dot(v, np.ascontiguousarray(u.T))), kj)
    um, sm, vm = np.linalg.svd(m)
    mu1 = np.ascontiguousarray(um[:, 0:1])
    mu2 = np.ascontiguousarray(um[:, 1:2])
    nu1 = np.ascontiguousarray(vm[0:1, :].T)
    nu2 = np.ascontiguousarray(vm[1:2, :].T)
    tm_ij = np.empty((2 * n, 1), dtype=np.complex128)
    tm_ij[:n, 0] = tm[:, i]
    tm_ij[n:, 0] = tm[:, j]
    kmn = np.zeros((2 * n, 2), dtype=np.complex128)
    if not _close_scalar(sm[0], sm[1]):
        kmn = np.empty((2 * n, 1), dtype=np.complex128)
        kmn[:n] = np.dot(ki, mu1)
        kmn[n:] = np.dot(kj, nu1)
    else:
        kmn[:n] = np.dot(ki, np.hstack((mu1, mu2)))
        kmn[n:] = np.dot(kj, np.hstack((nu1, nu2)))
    new = np.dot(np.dot(kmn, np.ascontiguousarray(kmn.T)), tm_ij)
    if not _close(new, np.zeros_like(new)):
        new = np.sqrt(2.0) * new / _norm(new[:, 0])
        tm[:, i] = new[:n, 0]
        tm[:, j] = new[n:, 0]
    else:
        tm[:, i] = kmn[:n, 0]
        tm[:, j] = kmn[n:, 0]


@njit(cache=True)
def _yt_complex(ker, q, tm, i, j):
    n = tm.shape[0]
    u = np.sqrt(2.0) * q[:, n - 2:n - 1] + 1j * (np.sqrt(2.0) * q[:, n - 1:n])
    u = np.ascontiguousarray(u)
    kp = np.ascontiguousarray(ker[i])
    ut = np.ascontiguousarray(u.T)
    m = np.dot(np.dot(np.ascontiguousarray(np.conj(kp.T)),
                      np.dot(u, np.conj(ut)) - np.dot(np.conj(u), ut)), kp)
    e_val, e_vec = np.linalg.eig(m)
    idx = np.argsort(np.abs(e_val))
    mu1 = np.ascontiguousarray(e_vec[:, idx[-1]:idx[-1] + 1])
    mu2 = np.ascontiguousarray(e_vec[:, idx[-2]:idx[-2] + 1])
    tm_ij = np.empty((n, 1), dtype=np.complex128)
    tm_ij[:, 0] = tm[:, i] + 1j * tm[:, j]
    if not _close_scalar(abs(e_val[idx[-1]]), abs(e_val[idx[-2]])):
        kmu = np.dot(kp, mu1)
    else:
        kmu = np.dot(kp, np.hstack((mu1, mu2)))
    new = np.dot(np.dot(kmu, np.ascontiguousarray(np.conj(kmu.T))), tm_ij)
    if not _close(new, np.zeros_like(new)):
        new = new / _norm(new[:, 0])
        tm[:, i] = new[:, 0].real
        tm[:, j] = new[:, 0].imag
    else:
        tm[:, i] = kmu[:, 0].real
        tm[:, j] = kmu[:, 0].imag


@njit(cache=True)
def yt_gain(a, u0, u1, z, poles, is_real, order, others, maxiter, rtol):
    """Gain of ``place_poles(a, b, poles, "YT")`` from the QR of ``b`` = [u0 u1] [z; 0].

    Parameters
    ----------
    a : ndarray, shape (n, n)
        State matrix.
    u0, u1 : ndarray, shape (n, r), (n, n - r)
        Range and null-space bases of ``b`` (full ``Q`` of its QR).
    z : ndarray, shape (r, m)
        The top rows of the QR's ``R``.
    poles : ndarray of complex, shape (n,)
        Poles in SciPy's order (real ones sorted, then conjugate pairs).
    is_real : ndarray of bool, shape (n,)
        Which poles are real.
    order, others : ndarray of int, shape (n_upd, 2), (n_upd, n - 2)
        Column pairs of a sweep and, for each, the remaining columns.
    maxiter : int
        Largest number of sweeps.
    rtol : float
        Relative change of ``|det X|`` that stops the sweeps.

    Returns
    -------
    ndarray, shape (m, n)
        The real gain ``K`` (``eig(a - b K) = poles``).
    """
    n = a.shape[0]
    r = u0.shape[1]
    u1t = np.ascontiguousarray(u1.T).astype(np.complex128)
    ker = np.empty((n, n, r), dtype=np.complex128)
    tm = np.empty((n, n), dtype=np.complex128)
    j = 0
    while j < n:
        shifted = a - poles[j] * np.eye(n)
        space = np.ascontiguousarray(np.dot(u1t, shifted).T)
        kj = np.ascontiguousarray(_full_q(space)[:, space.shape[1]:])
        tj = kj[:, 0].copy()
        for c in range(1, r):
            tj += kj[:, c]
        tj = tj / _norm(tj)
        ker[j] = kj
        if not is_real[j]:
            tm[:, j] = tj.real
            tm[:, j + 1] = tj.imag
            ker[j + 1] = kj
            j += 2
        else:
            tm[:, j] = tj
            j += 1
    for _ in range(maxiter):
        det_before = abs(np.linalg.det(tm))
        for k in range(order.shape[0]):
            i, jj = order[k, 0], order[k, 1]
            q = _full_q(np.ascontiguousarray(tm[:, others[k]]))
            if is_real[i]:
                _yt_real(ker, q, tm, i, jj)
            else:
                _yt_complex(ker, q, tm, i, jj)
        det_after = max(_SQRT_EPS, abs(np.linalg.det(tm)))
        if abs((det_after - det_before) / det_after) < rtol and det_after > _SQRT_EPS:
            break
    k = 0
    while k < n - 1:
        if not is_real[k]:
            rel = tm[:, k].copy()
            img = tm[:, k + 1].copy()
            tm[:, k] = rel - 1j * img
            tm[:, k + 1] = rel + 1j * img
            k += 1
        k += 1
    tmt = np.ascontiguousarray(tm.T)
    m = np.ascontiguousarray(np.linalg.solve(tmt, np.dot(np.diag(poles), tmt)).T)
    gain = np.linalg.solve(z.astype(np.complex128),
                           np.dot(np.ascontiguousarray(u0.T).astype(np.complex128), m - a))
    return (-gain).real.copy()
