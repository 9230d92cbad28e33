"""Compiled state recursion of the rig simulator (numba), see :func:`plant.rig._replay`."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def foh_states(phi, g0, g1, p):
    """``x[i] = phi x[i-1] + g0 p[i-1] + g1 p[i]`` from ``x[0] = 0``.

    Parameters
    ----------
    phi : ndarray, shape (s, s)
        State transition over one step.
    g0, g1 : ndarray, shape (s,)
        First-order-hold input columns of the step's start and end samples.
    p : ndarray, shape (n,)
        Input samples.

    Returns
    -------
    ndarray, shape (n, s)
    """
    n, s = p.size, phi.shape[0]
    x = np.zeros((n, s))
    for i in range(1, n):
        for r in range(s):
            acc = g0[r] * p[i - 1] + g1[r] * p[i]
            for q in range(s):
                acc += phi[r, q] * x[i - 1, q]
            x[i, r] = acc
    return x
