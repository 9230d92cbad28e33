"""Compiled first-order-hold recursion of :meth:`plant.Pantograph.replay` (numba).

``x[0] = 0``, ``x[i] = Φ x[i-1] + G0 p[i-1] + G1 p[i]``: the exact
discretisation of a linear state space driven by an input that varies
linearly between samples. Run in the physical basis (no eigenvector change of
basis), so the result is the plain matrix recursion evaluated in another
summation order: equal to the NumPy loop to round-off, whatever the
conditioning of the pantograph's modes (overdamped, rigid or repeated).
"""

from __future__ import annotations

from numba import njit


@njit(cache=True)
def foh_states(phi, g0, g1, p, x):
    """Fill ``x`` (n, ns) with the FOH recursion from ``x[0] = 0``; returns ``x``.

    Parameters
    ----------
    phi : ndarray, shape (ns, ns)
        State transition matrix over one sample.
    g0, g1 : ndarray, shape (ns,)
        Input weights of the sample at the start and at the end of the step.
    p : ndarray, shape (n,)
        Input samples.
    x : ndarray, shape (n, ns)
        Output array (overwritten).

    Returns
    -------
    ndarray, shape (n, ns)
        ``x``.
    """
    n, ns = x.shape
    if n == 0:
        return x
    x[0, :] = 0.0
    for i in range(1, n):
        pa = p[i - 1]
        pb = p[i]
        for r in range(ns):
            acc = g0[r] * pa + g1[r] * pb
            for k in range(ns):
                acc += phi[r, k] * x[i - 1, k]
            x[i, r] = acc
    return x
