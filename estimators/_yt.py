"""Tits–Yang robust pole placement: ``scipy.signal.place_poles`` arithmetic, less overhead.

Why
---
The PSO of ``luenberger-pso`` places 1 200 pole sets per fit. On the 6-state
pantograph ``scipy.signal.place_poles(method="YT")`` spends about 10 ms a
placement, nearly all of it in Python-level overhead around 2×2 and 6×4
LAPACK calls (``np.allclose``, ``np.delete``, the workspace queries and
finiteness checks of ``scipy.linalg.qr``). :func:`place_poles_yt` is the same
algorithm, step for step and call for call, so its gains are *bit-identical*
to SciPy's (``tests/test_pso.py`` checks ``assert_array_equal`` over random
pole sets) at a fraction of the cost:

- the same LAPACK routines on the same operands: ``?geqrf``/``?orgqr``
  (``?ungqr``) through :func:`scipy.linalg.get_lapack_funcs`, with the
  workspace size SciPy's query returns (cached per shape), and NumPy's
  ``svd``, ``eig``, ``det``, ``solve`` and ``dot`` exactly as SciPy calls
  them;
- ``np.allclose(x, y)`` replaced by the same test written out
  (``|x - y| <= 1e-8 + 1e-5 |y|`` everywhere), with ``np.allclose`` itself
  when a value is not finite (where the two could differ);
- the update order of the YT sweep computed by SciPy's own rules.

Reference: A. L. Tits and Y. Yang, "Globally convergent algorithms for robust
pole assignment by state feedback", IEEE Trans. Autom. Control 41(10), 1996;
the implementation mirrored is ``scipy/signal/_ltisys.py`` (SciPy 1.17,
BSD-3-Clause). Cases this module does not mirror (a square full-rank input
matrix, an odd number of real poles, which SciPy handles with a KNV0 step)
are passed to SciPy itself, so the result is SciPy's in every case.

Failure modes: as SciPy, ``ValueError`` for poles that are not closed under
conjugation, repeated more than ``rank(B)`` times, or that make the transfer
matrix singular; ``numpy.linalg.LinAlgError`` from the inner decompositions.
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy.linalg import get_lapack_funcs
from scipy.signal import place_poles

_SQRT_EPS = np.sqrt(np.spacing(1))
_LWORK: dict = {}


def _close(x, y) -> bool:
    """``np.allclose(x, y)`` with its default tolerances, cheaply for finite values."""
    x = np.asarray(x)
    y = np.asarray(y)
    if not (np.isfinite(x).all() and np.isfinite(y).all()):
        return bool(np.allclose(x, y))
    return bool((np.abs(x - y) <= 1e-8 + 1e-5 * np.abs(y)).all())


def _qr_q(a: np.ndarray, with_r: bool = False):
    """The full ``Q`` of ``scipy.linalg.qr(a, mode="full")`` for a tall ``a`` (M >= N).

    With ``with_r``, ``(Q, R)`` as SciPy returns them.
    """
    a = np.asarray(a)
    geqrf, orgqr = get_lapack_funcs(("geqrf", "orgqr"), (a,))
    m, n = a.shape
    key = (a.dtype.char, m, n)
    if key not in _LWORK:  # SciPy queries the workspace on every call; the size is fixed
        lw_qr = geqrf(a, lwork=-1)[-2][0].real.astype(np.int_)
        qr, tau = geqrf(a, lwork=lw_qr)[:2]
        qqr = np.empty((m, m), dtype=qr.dtype.char)
        qqr[:, :n] = qr
        lw_q = orgqr(qqr, tau, lwork=-1)[-2][0].real.astype(np.int_)
        _LWORK[key] = (lw_qr, lw_q)
    lw_qr, lw_q = _LWORK[key]
    qr, tau, _, info = geqrf(a, lwork=lw_qr)
    if info < 0:
        raise ValueError(f"illegal value in {-info}th argument of internal geqrf")
    qqr = np.empty((m, m), dtype=qr.dtype.char)
    qqr[:, :n] = qr
    q, _, info = orgqr(qqr, tau, lwork=lw_q, overwrite_a=1)
    if info < 0:
        raise ValueError(f"illegal value in {-info}th argument of internal gorgqr/gungqr")
    return (q, np.triu(qr)) if with_r else q


def _order_complex_poles(poles: np.ndarray) -> np.ndarray:
    """Real poles sorted, then each conjugate pair (negative imaginary part first)."""
    ordered = np.sort(poles[np.isreal(poles)])
    im_poles = []
    for p in np.sort(poles[np.imag(poles) < 0]):
        if np.conj(p) in poles:
            im_poles.extend((p, np.conj(p)))
    ordered = np.hstack((ordered, im_poles))
    if poles.shape[0] != len(ordered):
        raise ValueError("Complex poles must come with their conjugates")
    return ordered


def _update_order(nb_real: int, n_poles: int) -> np.ndarray:
    """Column pairs of one YT sweep, by SciPy's rules (even ``nb_real`` only)."""
    hnb = nb_real // 2
    order = [[nb_real], [1]] if nb_real > 0 else [[], []]
    r_comp = np.arange(nb_real + 1, n_poles + 1, 2)
    r_p = np.arange(1, hnb + nb_real % 2)
    order[0].extend(2 * r_p)
    order[1].extend(2 * r_p + 1)
    order[0].extend(r_comp)
    order[1].extend(r_comp + 1)
    r_p = np.arange(1, hnb + 1)
    order[0].extend(2 * r_p - 1)
    order[1].extend(2 * r_p)
    order[0].extend(r_comp)
    order[1].extend(r_comp + 1)
    for j in np.arange(2, hnb + nb_real % 2):
        for i in range(1, hnb + 1):
            order[0].append(i)
            order[1].append(i + j)
    order[0].extend(r_comp)
    order[1].extend(r_comp + 1)
    for j in np.arange(2, hnb + nb_real % 2):
        for i in range(hnb + 1, nb_real + 1):
            idx = i + j
            if idx > nb_real:
                idx = i + j - nb_real
            order[0].append(i)
            order[1].append(idx)
    order[0].extend(r_comp)
    order[1].extend(r_comp + 1)
    for i in range(1, hnb + 1):
        order[0].append(i)
        order[1].append(i + hnb)
    order[0].extend(r_comp)
    order[1].extend(r_comp + 1)
    return np.array(order).T - 1


def _yt_real(ker_pole, q, tm, i, j) -> None:
    """Update columns i, j of ``tm`` for a pair of real poles (YT section 6.1)."""
    u = q[:, -2, np.newaxis]
    v = q[:, -1, np.newaxis]
    m = np.dot(np.dot(ker_pole[i].T, np.dot(u, v.T) - np.dot(v, u.T)), ker_pole[j])
    um, sm, vm = np.linalg.svd(m)
    mu1, mu2 = um.T[:2, :, np.newaxis]
    nu1, nu2 = vm[:2, :, np.newaxis]
    tm_ij = np.vstack((tm[:, i, np.newaxis], tm[:, j, np.newaxis]))
    if not _close(sm[0], sm[1]):
        kmn = np.vstack((np.dot(ker_pole[i], mu1), np.dot(ker_pole[j], nu1)))
    else:
        kij = np.vstack((np.hstack((ker_pole[i], np.zeros(ker_pole[i].shape))),
                         np.hstack((np.zeros(ker_pole[j].shape), ker_pole[j]))))
        kmn = np.dot(kij, np.vstack((np.hstack((mu1, mu2)), np.hstack((nu1, nu2)))))
    new = np.dot(np.dot(kmn, kmn.T), tm_ij)
    n = tm.shape[0]
    if not _close(new, 0):
        new = np.sqrt(2) * new / np.linalg.norm(new)
        tm[:, i] = new[:n, 0]
        tm[:, j] = new[n:, 0]
    else:
        tm[:, i] = kmn[:n, 0]
        tm[:, j] = kmn[n:, 0]


def _yt_complex(ker_pole, q, tm, i, j) -> None:
    """Update columns i, j (real, imaginary part) of ``tm`` for a conjugate pair (YT 6.2)."""
    ur = np.sqrt(2) * q[:, -2, np.newaxis]
    ui = np.sqrt(2) * q[:, -1, np.newaxis]
    u = ur + 1j * ui
    kp = ker_pole[i]
    m = np.dot(np.dot(np.conj(kp.T), np.dot(u, np.conj(u).T) - np.dot(np.conj(u), u.T)), kp)
    e_val, e_vec = np.linalg.eig(m)
    idx = np.argsort(np.abs(e_val))
    mu1 = e_vec[:, idx[-1], np.newaxis]
    mu2 = e_vec[:, idx[-2], np.newaxis]
    tm_ij = tm[:, i, np.newaxis] + 1j * tm[:, j, np.newaxis]
    if not _close(np.abs(e_val[idx[-1]]), np.abs(e_val[idx[-2]])):
        kmu = np.dot(kp, mu1)
    else:
        kmu = np.dot(kp, np.hstack((mu1, mu2)))
    new = np.dot(np.dot(kmu, np.conj(kmu.T)), tm_ij)
    if not _close(new, 0):
        new = new / np.linalg.norm(new)
        tm[:, i] = np.real(new[:, 0])
        tm[:, j] = np.imag(new[:, 0])
    else:
        tm[:, i] = np.real(kmu[:, 0])
        tm[:, j] = np.imag(kmu[:, 0])


def _yt_loop(ker_pole, tm, poles, maxiter: int, rtol: float) -> None:
    """At most ``maxiter`` YT sweeps over ``tm`` (in place), SciPy's stopping rule."""
    n = tm.shape[1]
    order = _update_order(int(np.isreal(poles).sum()), len(poles))
    others = [np.array([k for k in range(n) if k not in (i, j)]) for i, j in order]
    real = np.isreal(poles)
    for _ in range(maxiter):
        det_before = np.abs(np.linalg.det(tm))
        for (i, j), keep in zip(order, others, strict=True):
            q = _qr_q(tm[:, keep])
            (_yt_real if real[i] else _yt_complex)(ker_pole, q, tm, i, j)
        det_after = max(_SQRT_EPS, np.abs(np.linalg.det(tm)))
        if np.abs((det_after - det_before) / det_after) < rtol and det_after > _SQRT_EPS:
            return


def place_poles_yt(a, b, poles, maxiter: int = 30, rtol: float = 1e-3,
                   compiled: bool = False) -> np.ndarray:
    """Gain ``K`` with ``eig(A - B K) = poles``, as ``place_poles(..., "YT").gain_matrix``.

    Parameters
    ----------
    a : ndarray, shape (n, n)
        State matrix (used as given, as SciPy does).
    b : ndarray, shape (n, m)
        Input matrix.
    poles : array_like, shape (n,)
        Requested poles, closed under conjugation.
    maxiter : int
        Largest number of YT sweeps (>= 1).
    rtol : float
        Relative change of ``|det X|`` below which the sweeps stop (<= 1).
    compiled : bool
        Run the sweeps in the numba kernel :func:`estimators._yt_kernel.yt_gain`
        (about ten times faster; the same algorithm through other BLAS/LAPACK
        bindings, so equal to SciPy's gain only to round-off amplified by the
        conditioning of the placement, typically 1e-12 and at worst about 1e-6
        relative on the pantograph observers) instead of the NumPy mirror
        (bit-identical to SciPy).

    Returns
    -------
    ndarray, shape (m, n)
        The real gain matrix.

    Raises
    ------
    ValueError
        As ``scipy.signal.place_poles``: poles not in conjugate pairs, a pole
        repeated more than ``rank(B)`` times, or a singular transfer matrix.
    """
    a = np.asarray(a)
    b = np.asarray(b)
    poles = np.asarray(poles)
    n = a.shape[0]
    if (a.ndim != 2 or b.ndim != 2 or poles.ndim != 1 or a.shape[1] != n
            or b.shape[0] != n or len(poles) != n or maxiter < 1 or rtol > 1):
        return _scipy(a, b, poles, maxiter, rtol)
    poles = _order_complex_poles(poles)
    rank_b = np.linalg.matrix_rank(b)
    for p in poles:
        if sum(p == poles) > rank_b:
            raise ValueError("at least one of the requested pole is repeated "
                             "more than rank(B) times")
    if b.shape[0] == rank_b or rank_b < 2 or int(np.isreal(poles).sum()) % 2:
        return _scipy(a, b, poles, maxiter, rtol)
    u, r_full = _qr_q(b, with_r=True)
    u0, u1, z = u[:, :rank_b], u[:, rank_b:], r_full[:rank_b, :]
    if compiled and a.dtype == np.float64 and b.dtype == np.float64:
        from pantobench.estimators._yt_kernel import yt_gain

        order = _update_order(int(np.isreal(poles).sum()), len(poles))
        others = np.array([[k for k in range(n) if k not in (i, j)] for i, j in order])
        try:
            return yt_gain(np.ascontiguousarray(a), np.ascontiguousarray(u0),
                           np.ascontiguousarray(u1), np.ascontiguousarray(z),
                           poles.astype(complex), np.isreal(poles), order, others,
                           int(maxiter), float(rtol))
        except np.linalg.LinAlgError as exc:
            raise ValueError("The poles you've chosen can't be placed. Check the "
                             "controllability matrix and try another set of poles") from exc
    ker_pole, cols = [], []
    skip = False
    for j in range(n):
        if skip:
            skip = False
            continue
        space = np.dot(u1.T, a - poles[j] * np.eye(n)).T
        kj = _qr_q(space)[:, space.shape[1]:]
        tj = np.sum(kj, axis=1)[:, np.newaxis]
        tj = tj / np.linalg.norm(tj)
        if ~np.isreal(poles[j]):
            cols.append(np.hstack([np.real(tj), np.imag(tj)]))
            ker_pole.extend([kj, kj])
            skip = True
        else:
            cols.append(tj)
            ker_pole.append(kj)
    tm = np.hstack(cols) if len(cols) > 1 else cols[0]
    _yt_loop(ker_pole, tm, poles, maxiter, rtol)
    return _gain(tm, poles, a, u0, z)


def _gain(tm, poles, a, u0, z) -> np.ndarray:
    """``K`` from the transfer matrix ``X``: ``A + B K = X diag(p) X^-1`` (sign flipped)."""
    tm = tm.astype(complex)
    idx = 0
    while idx < poles.shape[0] - 1:
        if ~np.isreal(poles[idx]):
            rel = tm[:, idx].copy()
            img = tm[:, idx + 1]
            tm[:, idx] = rel - 1j * img
            tm[:, idx + 1] = rel + 1j * img
            idx += 1
        idx += 1
    try:
        m = np.linalg.solve(tm.T, np.dot(np.diag(poles), tm.T)).T
        gain = np.linalg.solve(z, np.dot(u0.T, m - a))
    except np.linalg.LinAlgError as exc:
        raise ValueError("The poles you've chosen can't be placed. Check the controllability "
                         "matrix and try another set of poles") from exc
    return np.real(-gain)


def _scipy(a, b, poles, maxiter, rtol) -> np.ndarray:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # convergence notes: callers verify the gain
        return place_poles(a, b, poles, method="YT", maxiter=maxiter, rtol=rtol).gain_matrix
