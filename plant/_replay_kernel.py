"""Compiled first-order-hold recursion of :meth:`plant.Pantograph.replay` (numba).

``x[0] = 0``, ``x[i] = Φ x[i-1] + G0 p[i-1] + G1 p[i]``: the exact
discretisation of a linear state space driven by an input that varies
linearly between samples, and the outputs ``y[i] = C x[i] + D p[i]`` in the
same pass. Run in the physical basis (no eigenvector change of basis), so the
result is the plain matrix recursion evaluated in another summation order:
equal to the NumPy loop to round-off, whatever the conditioning of the
pantograph's modes (overdamped, rigid or repeated).
"""

from __future__ import annotations

from numba import njit


@njit(cache=True)
def foh_states(phi, g0, g1, c, d, p, x, y):
    """Fill ``x`` (n, ns) with the FOH recursion from ``x[0] = 0`` and ``y`` with the outputs.

    Parameters
    ----------
    phi : ndarray, shape (ns, ns)
        State transition matrix over one sample.
    g0, g1 : ndarray, shape (ns,)
        Input weights of the sample at the start and at the end of the step.
    c : ndarray, shape (ny, ns)
        Output matrix.
    d : ndarray, shape (ny,)
        Feedthrough of the input.
    p : ndarray, shape (n,)
        Input samples.
    x : ndarray, shape (n, ns)
        States (overwritten).
    y : ndarray, shape (n, ny)
        Outputs (overwritten).
    """
    n, ns = x.shape
    ny = y.shape[1]
    for i in range(n):
        pb = p[i]
        if i == 0:
            for r in range(ns):
                x[0, r] = 0.0
        else:
            pa = p[i - 1]
            for r in range(ns):
                acc = g0[r] * pa + g1[r] * pb
                for k in range(ns):
                    acc += phi[r, k] * x[i - 1, k]
                x[i, r] = acc
        for o in range(ny):
            acc = d[o] * pb
            for k in range(ns):
                acc += c[o, k] * x[i, k]
            y[i, o] = acc
