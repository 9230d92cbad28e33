"""A small, seeded, vectorised particle swarm optimiser.

Method
------
Global-best particle swarm optimisation (Kennedy & Eberhart 1995, "Particle
swarm optimization", Proc. IEEE ICNN, 1942-1948) in the constant-inertia form
of Shi & Eberhart (1998) with the constriction coefficients of Clerc &
Kennedy (2002, IEEE Trans. Evol. Comput. 6(1)); the two forms coincide for
``inertia = chi = 0.7298`` and ``c_cognitive = c_social = chi * 2.05 =
1.49618``, the values of the "standard PSO" used as defaults here::

    v <- w v + c1 r1 (pbest - x) + c2 r2 (gbest - x)     r1, r2 ~ U(0, 1)^d
    x <- x + v

Details that matter for reproducibility:

- every random number comes from one ``numpy.random.Generator`` seeded with
  ``random_state``, so a run is fully determined by its seed (and the
  objective);
- the initial positions are uniform in the box, the initial velocities
  uniform in ``±v_max`` times the box width; velocities are clamped to
  ``±v_max`` times the width in every step;
- positions leaving the box are put back on the wall and the offending
  velocity component is set to zero (absorbing walls);
- non-finite objective values are treated as ``+inf`` (rejected candidates);
- the swarm is updated synchronously: all particles move, then all are
  evaluated, then personal and global bests are updated (ties keep the older
  best). The objective may be evaluated for the whole swarm at once
  (``vectorized=True``: ``fun(X)`` with ``X`` of shape (n_particles, d)).

Budget: exactly ``n_particles * n_iter`` objective evaluations; iteration 0
evaluates the initial swarm.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from pantobench.plant import validate as check

#: Constriction factor of Clerc & Kennedy (2002) for phi = 4.1.
CHI = 0.7298437881283576
#: Acceleration coefficient chi * 2.05.
C_STANDARD = CHI * 2.05


@dataclass(frozen=True)
class PSOResult:
    """Outcome of :func:`minimize`.

    Attributes
    ----------
    x : ndarray, shape (d,)
        Best position found.
    fun : float
        Objective at ``x``.
    history : ndarray, shape (n_iter,)
        Best objective value after each iteration (non-increasing).
    nfev : int
        Number of objective evaluations (``n_particles * n_iter``).
    nit : int
        Number of iterations.
    """

    x: np.ndarray
    fun: float
    history: np.ndarray
    nfev: int
    nit: int


def minimize(fun: Callable, bounds, *, n_particles: int = 30, n_iter: int = 50,
             random_state: int | None = 0, inertia: float = CHI,
             c_cognitive: float = C_STANDARD, c_social: float = C_STANDARD,
             v_max: float = 0.5, x0=None, vectorized: bool = False) -> PSOResult:
    """Minimise ``fun`` over a box with a global-best particle swarm.

    Parameters
    ----------
    fun : callable
        ``fun(x) -> float`` for ``x`` of shape (d,), or with ``vectorized=True``
        ``fun(X) -> array (n,)`` for ``X`` of shape (n, d).
    bounds : array_like, shape (d, 2)
        Lower and upper bound of every coordinate (lower < upper).
    n_particles, n_iter : int
        Swarm size and number of iterations (iteration 0 evaluates the
        initial swarm); the budget is ``n_particles * n_iter`` evaluations.
    random_state : int or None
        Seed of the generator (``None``: fresh entropy, not reproducible).
    inertia, c_cognitive, c_social : float
        ``w``, ``c1``, ``c2`` of the velocity update (defaults: constriction).
    v_max : float
        Velocity clamp as a fraction of the box width (> 0).
    x0 : array_like, shape (d,), optional
        A start point; it replaces the first particle of the initial swarm
        (clipped to the box).
    vectorized : bool
        Whether ``fun`` takes the whole swarm at once.

    Returns
    -------
    PSOResult
    """
    b = np.array(bounds, dtype=float)
    if b.ndim != 2 or b.shape[1] != 2 or b.shape[0] < 1:
        raise ValueError(f"bounds must have shape (d, 2), got {b.shape}")
    if not np.isfinite(b).all() or np.any(b[:, 1] <= b[:, 0]):
        raise ValueError(f"bounds must be finite with lower < upper, got {b.tolist()!r}")
    n_particles = check.integer("n_particles", n_particles, 2)
    n_iter = check.integer("n_iter", n_iter, 1)
    for name, val in (("inertia", inertia), ("c_cognitive", c_cognitive),
                      ("c_social", c_social)):
        check.non_negative(name, val)
    v_max = check.positive("v_max", v_max)

    lo, hi = b[:, 0], b[:, 1]
    width = hi - lo
    d = lo.size
    vlim = v_max * width
    rng = np.random.default_rng(random_state)

    def evaluate(pos: np.ndarray) -> np.ndarray:
        if vectorized:
            out = np.asarray(fun(pos.copy()), dtype=float).reshape(-1)
            if out.size != pos.shape[0]:
                raise ValueError(f"vectorized fun returned {out.size} values for "
                                 f"{pos.shape[0]} particles")
        else:
            out = np.array([float(fun(p.copy())) for p in pos])
        out[~np.isfinite(out)] = np.inf
        return out

    x = lo + width * rng.random((n_particles, d))
    if x0 is not None:
        start = np.asarray(x0, dtype=float).reshape(-1)
        if start.size != d or not np.isfinite(start).all():
            raise ValueError(f"x0 must be {d} finite numbers, got {x0!r}")
        x[0] = np.clip(start, lo, hi)
    v = vlim * (2.0 * rng.random((n_particles, d)) - 1.0)

    cost = evaluate(x)
    pbest, pcost = x.copy(), cost.copy()
    g = int(np.argmin(pcost))
    gbest, gcost = pbest[g].copy(), float(pcost[g])
    history = [gcost]
    for _ in range(1, n_iter):
        r1 = rng.random((n_particles, d))
        r2 = rng.random((n_particles, d))
        v = inertia * v + c_cognitive * r1 * (pbest - x) + c_social * r2 * (gbest - x)
        np.clip(v, -vlim, vlim, out=v)
        x = x + v
        out_lo, out_hi = x < lo, x > hi
        x = np.where(out_lo, lo, np.where(out_hi, hi, x))
        v[out_lo | out_hi] = 0.0
        cost = evaluate(x)
        better = cost < pcost
        pbest[better], pcost[better] = x[better], cost[better]
        g = int(np.argmin(pcost))
        if pcost[g] < gcost:
            gbest, gcost = pbest[g].copy(), float(pcost[g])
        history.append(gcost)
    return PSOResult(x=gbest, fun=gcost, history=np.array(history),
                     nfev=n_particles * n_iter, nit=n_iter)
