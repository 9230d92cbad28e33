"""Compiled training cost of a batch of modal observers (numba): the PSO's inner loop.

Each candidate observer of ``luenberger-pso`` is a linear filter from the two
accelerations to the force, already in modal form (one first-order complex
recursion per eigenvalue, one eigenvalue of each conjugate pair, exactly as
:meth:`estimators._lti.LinearFilter.run` evaluates it)::

    z[0] = 0,   z[k+1] = mu z[k] + B0 u[k] + B1 u[k+1]
    p̂[k] = Re(h · z[k]) + j · u[k]

with ``h`` carrying the factor 2 of a conjugate pair. The kernel runs one
candidate after the other over the whole record and returns the dynamic RMSE
of ``P - P̂`` after the run-in (means removed, two passes over the estimate),
the cost :meth:`estimators.luenberger_pso.TrainingCost.cost_of_gain`
computes with NumPy and ``scipy.signal.lfilter``. Only the summation order
differs, so the two agree to round-off (``tests/test_pso.py``).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def batch_costs(mu, b0, b1, h, j, u, truth, k0, est):
    """Training cost of every observer of a batch.

    Parameters
    ----------
    mu : ndarray of complex, shape (n_obs, n_modes)
        Discrete eigenvalues (one per conjugate pair; unused slots 0).
    b0, b1 : ndarray of complex, shape (n_obs, n_modes, n_in)
        Modal input weights of the sample at the start and end of a step.
    h : ndarray of complex, shape (n_obs, n_modes)
        Modal read-out of the force (twice the eigenvector row for a pair).
    j : ndarray, shape (n_obs, n_in)
        Feedthrough of the inputs to the force.
    u : ndarray, shape (n, n_in)
        Inputs (lag-compensated accelerations).
    truth : ndarray, shape (n - k0,)
        True force after the run-in, its mean removed.
    k0 : int
        Run-in samples left out of the cost.
    est : ndarray, shape (n,)
        Work array (overwritten).

    Returns
    -------
    ndarray, shape (n_obs,)
        Dynamic RMSE (N); ``inf`` where the estimate is not finite.
    """
    n_obs, n_modes = mu.shape
    n, n_in = u.shape
    out = np.empty(n_obs)
    z = np.zeros(n_modes, dtype=np.complex128)
    for o in range(n_obs):
        z[:] = 0.0
        for k in range(n):
            acc = 0.0
            for i in range(n_in):
                acc += j[o, i] * u[k, i]
            for m in range(n_modes):
                acc += (h[o, m] * z[m]).real
            est[k] = acc
            if k + 1 < n:
                for m in range(n_modes):
                    drive = 0j
                    for i in range(n_in):
                        drive += b0[o, m, i] * u[k, i] + b1[o, m, i] * u[k + 1, i]
                    z[m] = mu[o, m] * z[m] + drive
        mean = 0.0
        for k in range(k0, n):
            mean += est[k]
        mean /= n - k0
        sq = 0.0
        for k in range(k0, n):
            d = truth[k - k0] - (est[k] - mean)
            sq += d * d
        out[o] = np.sqrt(sq / (n - k0)) if np.isfinite(sq) else np.inf
    return out
