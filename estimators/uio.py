"""Unknown-input observer with direct feedthrough, regularised at s = 0.

Method
------
Decoupling in the manner of Darouach, Zasadzinski & Xu (1994, "Full-order
observers for linear systems with unknown inputs", IEEE Trans. Autom.
Control 39(3), 606-609), here for a system with direct feedthrough of the
unknown input. With ``x' = A x + B p``, ``y = C x + D p`` (deviation states,
p = P - F0) and rank D = 1 = number of unknown inputs, the head-acceleration
row gives the input exactly in terms of the state::

    p = D⁺ (y - C x)

Substituting it eliminates p from the dynamics, and the output component
orthogonal to D carries no p at all::

    x' = Ā x + B D⁺ y,    Ā = A - B D⁺ C
    ȳ  = Π y = C̄ x,       C̄ = Π C,  Π spans range(I - D D⁺)  (here: a_{N-1})

The observer runs on this decoupled system and returns
``P̂ = F0 + D⁺ (y - C x̂)`` -- the same top-mass equation as
:mod:`estimators.luenberger_pso`, but now the state error does not depend on
P at all (exact decoupling).

Strong detectability fails (what is regularised)
------------------------------------------------
The invariant zeros of (A, B, C, D) are the unobservable modes of (Ā, C̄):
a double zero at s = 0. Its Jordan chain is explicit: ``v1`` = the static
deflection shape of the chain under a constant contact force (positions, zero
velocities; normalised to a unit head displacement) with ``Ā v1 = 0``, and
``v2`` (velocities = the same shape, head position 0) with ``Ā v2 = v1``. No
gain moves these two modes: a constant or ramp force leaves every
acceleration unchanged. Unregularised, the state error along span(v1, v2)
integrates the sensor noise twice and drifts without bound.

Regularisation: in Kalman-decomposition coordinates ``x = T_o ξ_o + v1 ξ1 +
v2 ξ2`` the observer's copy of the marginal block ``[[0, 1], [0, 0]]`` is
replaced by ``[[0, 1], [-ω_c², -2ζ_c ω_c]]`` (a "leak": the estimated
static-shape coordinate and its rate are pulled back to the F0 equilibrium),
``ω_c = 2π corner``, ``ζ_c = leak_damping`` (default 1/√2, Butterworth). The
observable part is untouched. The closed-loop observer poles are exactly the
requested observable poles plus the leak pair (verified in ``fit``).

The price: the force component below the corner is lost. From P to P̂ the
noise-free estimator is approximately a second-order high-pass at the corner
(double zero at s = 0, so its mean is zero and the mean comes from F0); it is
not exactly the Butterworth high-pass because the leak acts on the static
shape coordinates, not on P. Measured at corner = 0.05 Hz (seed and
en50318-2mass): |T| ≈ 0.04 at 0.01 Hz, |T - 1| ≈ 0.04-0.08 at 1 Hz and
<= 0.007 at 5 Hz (tested, against 0.1, 0.15 and 0.02). A lower corner
keeps more of the band but lets twice-integrated sensor noise through (its variance grows roughly as
``1/f_c³``) and a constant accelerometer bias becomes a force offset that
grows as ``1/f_c²``.

Unknown start (switched on mid-run)
-----------------------------------
On a record that starts in motion the observer starts at ``x̂ = 0`` and its
error along (v1, v2) -- the head position and velocity at switch-on -- is
invisible to every measurement; the leak alone forgets it with its own time
constant (4.5 s at 0.05 Hz: a large mean error two seconds later).
With ``unknown_start=True`` (default) the switch-on state along (v1, v2) is
estimated by causal least squares under the leak's own prior, a dynamic
force of zero mean (:func:`estimators._decoupling.startup_correction`).

Choice of corner and start handling
-----------------------------------
Default ``corner = 0.05`` Hz with the least-squares start. Only a fast leak
(>= 0.2 Hz) or the least-squares start brings the mean error after a mid-run
switch-on to a few N; the fast leak roughly triples the error of a settled
estimator (its phase tail ``2 ζ_c f_c / f`` reaches the span-passing band),
while the least-squares start costs dynamic accuracy during the first
seconds only. 0.05 Hz gives the best settled accuracy short of 0.03 Hz,
whose bias sensitivity is about 3x worse (the offset grows as ``1/f_c²``;
see "Offsets" for what removes it). These trade-offs were chosen on
``synthetic_training`` records of the three presets (never the scoring
seeds); ``benchmarks/bench_bias.py`` and ``benchmarks/scenarios.py``
measure the offsets and the mid-run start on the EN 50318 replay.

Offsets
-------
Unknown accelerometer offsets (a MEMS sensor's zero-g offset, whose value is
never told) leave the samples before the observer when the told sensor's
data sheet states a zero-g offset (``bias_corner="auto"``, the default, is
then :data:`estimators._offsets.BIAS_CORNER`; a number forces it on, None
off; :func:`estimators._offsets.declared_corner`): each channel's offset is the
slope of the weighted least-squares line through its running integral over
the last ``1 / (2π bias_corner)`` seconds (:func:`estimators._offsets.remove_offsets`,
form ``"line"``: the motion is bounded, so the integrated acceleration is a
bounded velocity plus the unknown start velocity plus ``b t``). The estimate
reproduces a constant exactly, so the observer does not see a constant
offset at all, and it follows a walk slower than the corner. Without it, a
constant offset becomes a force offset through the leak (growing as
``1/f_c²``) and a transient after the switch-on. The price is the motion's
own slow acceleration, which the line takes for an offset: a few percent
at 200-300 km/h on the EN 50318 replay, more where the record is short and
the force has much power below 1 Hz (about 1.4x at 100 km/h, span passing
at 0.46 Hz; about 2x on the conformance suite's switch-on 1 s before the
window); the mean that ``akf`` uses costs this observer more
(``benchmarks/bench_bias.py`` prints both).
A sensor that states no zero-g offset (``zero_g_offset=0``, the default
accelerometer, or a record de-biased at standstill) pays none of this.

The sensor
----------
The method has no place for the anti-alias filter's states: with the
filter in the model the feedthrough D vanishes and with it the decoupling
(the force reaches the logged accelerations with relative degree 4). With a
``sensor`` the accelerations are lag-compensated first
(:mod:`estimators._lag`: a first-order lead of the filter's group delay,
1.66 ms for the default sensor), which roughly halves the settled error.
An AC-coupled sensor's high-pass is undone on the samples first
(:func:`estimators._sensor.undo_ac_coupling`, the exact inverse at ``dt``);
the constant its unknown initial state leaves is removed like an offset,
at ``bias_corner`` or the default :data:`estimators._offsets.BIAS_CORNER`
(:func:`estimators._offsets.offset_corner`).

Gain of the observable part
---------------------------
``K = T_o K_o`` with ``K_o`` placed on the observable pair ``(A_oo, C_o)``
(single output, so the gain is unique). Default poles: those of A_oo (the
chain below the head with the head held fixed) with their damping raised to
at least ``min_damping`` at unchanged natural frequency. The accuracy is
insensitive to it (``min_damping`` anywhere in 0.05-0.95 changes the score
little); the error budget is the leak and the noise.

Discretisation: exact first-order hold on the measurements, as in
:mod:`estimators.luenberger_pso`. Causal.

No variance: ``Estimate.variance`` is ``None``. A deterministic observer has
no noise model to give one, and its error is dominated by the leak and the
lead compensation, which are functions of the force, not noise.

The oracle twin (:meth:`~estimators.base.ForceEstimator.with_model`):
nothing is learned from data, so the twin is the observer designed on the
given model, default poles included.

Assumptions and known failure modes
-----------------------------------
- Exact decoupling needs the model: errors in m_N, k_N, c_N enter the force
  one to one through ``D⁺ (y - C x̂)``; errors in the lower chain enter the
  observable part.
- ``corner = 0`` disables the regularisation (marginal observer, for analysis
  and tests only: on noisy data the estimate drifts).
- The low band (below a few times the corner) is lost by construction.
- With the offset estimate (the default), the motion's slow acceleration it
  takes for an offset reaches the force through the leak (as an offset
  does, about ``1/f_c²``): the estimate's mean strays further from F0 (a few
  N more on the EN 50318 replay), so on some records the convergence
  criterion, which counts a persistent mean error, is not met
  (``benchmarks/bench_settle.py``, with and without it).

References
----------
Darouach, M., Zasadzinski, M., Xu, S. J. (1994). Full-order observers for
linear systems with unknown inputs. IEEE Transactions on Automatic Control
39(3), 606-609.
"""

from __future__ import annotations

from numbers import Real

import numpy as np

from pantobench.estimators._constraints import NON_NEGATIVE, POSITIVE, Interval, Options
from pantobench.estimators._decoupling import (
    BUTTERWORTH_DAMPING,
    decoupled_system,
    kalman_split,
    leak_target,
    marginal_chain,
    raised_damping,
)
from pantobench.estimators._decoupling_estimator import DecouplingEstimator
from pantobench.estimators._lag import lead_alpha
from pantobench.estimators._lti import (
    POLE_RTOL,
    LinearFilter,
    force_readout,
    place_observer,
    pole_mismatch,
)
from pantobench.estimators._offsets import AUTO
from pantobench.estimators.base import Estimate
from pantobench.plant import validate as check

__all__ = ["UnknownInputObserver"]

class UnknownInputObserver(DecouplingEstimator):
    """Unknown-input observer with feedthrough and a documented leak at s = 0.

    Parameters
    ----------
    corner : float
        Corner frequency of the leak on the two marginal modes (Hz); 0 disables
        the regularisation (marginal observer). Default 0.05 Hz.
    leak_damping : float
        Damping ratio of the leak pair (default 1/√2).
    poles : array_like of complex, optional
        The 2N-2 poles of the observable part (rad/s). Default: the
        open-loop observable poles with damping raised to ``min_damping``.
    min_damping : float
        See ``poles`` (default 0.7).
    unknown_start : bool
        The record may start mid-run (default True): estimate the switch-on
        state along the marginal pair by causal least squares
        (:func:`estimators._decoupling.startup_correction`). ``False``
        starts the observer at the F0 equilibrium and leaves the switch-on
        error to the leak (4.5 s time constant at the default corner).
    bias_corner : float, None or "auto"
        Unknown accelerometer offsets (see "Offsets" in the module
        docstring): the forgetting corner (Hz) of each channel's causal
        offset estimate, removed from the samples before the observer, so
        that a bias walk slower than it is followed. ``None``: no offset
        estimate. ``"auto"`` (default): :data:`estimators._offsets.BIAS_CORNER`
        if the told sensor states a zero-g offset (``zero_g_offset > 0``),
        else none.

    Attributes
    ----------
    gain_ : ndarray, shape (2N, 1)
        Gain on the decoupled output ``Π y``.
    poles_ : ndarray of complex
        All 2N closed-loop observer poles (observable part, then the leak pair).
    chain_ : ndarray, shape (2N, 2)
        The Jordan chain (v1, v2) of the double invariant zero at s = 0.
    lead_alpha_ : float
        Coefficient of the anti-alias lag compensation applied to the
        accelerations (:mod:`estimators._lag`); 0 without a sensor.

    Examples
    --------
    >>> from pantobench.estimators import get
    >>> from pantobench.plant import Pantograph
    >>> from pantobench.plant.sensors import Accelerometer
    >>> est = get("uio")(corner=0.05)
    >>> est = est.fit(Pantograph.preset("seed"), 1e-3, sensor=Accelerometer())  # doctest: +SKIP
    """

    tags = {  # what differs from base.TAG_DEFAULTS
        "uses_sensor": True,
        "reference": "Darouach, Zasadzinski & Xu 1994 (IEEE TAC 39(3)); feedthrough decoupling",
    }

    _parameter_constraints = {
        "corner": [NON_NEGATIVE], "leak_damping": [POSITIVE], "poles": [None, "array-like"],
        "min_damping": [Interval(Real, 0.0, 1.0, closed="neither")],
        "unknown_start": ["boolean"], "bias_corner": [None, POSITIVE, Options((AUTO,))],
    }

    def __init__(self, corner=0.05, leak_damping=BUTTERWORTH_DAMPING, poles=None,
                 min_damping=0.7, unknown_start=True, bias_corner=AUTO):
        self.corner = corner
        self.leak_damping = leak_damping
        self.poles = poles
        self.min_damping = min_damping
        self.unknown_start = unknown_start
        self.bias_corner = bias_corner

    def _design_on(self, model, dt, sensor):
        # nothing is learned from data: the whole observer is the model's (default poles too)
        corner, zeta = float(self.corner), float(self.leak_damping)
        a, b, c, d = model.matrices()
        n = model.n
        abar, e, pi, cbar = decoupled_system(a, b, c, d)
        v1, v2 = marginal_chain(abar, cbar, head=n - 1, n_masses=n)
        t, tinv, no = kalman_split(abar, v1, v2)
        at = tinv @ abar @ t
        a_oo, c_o = at[:no, :no], (cbar @ t)[:, :no]
        if self.poles is None:
            zmin = check.bounded("min_damping", self.min_damping, 0.0, 1.0)
            p_o = raised_damping(np.linalg.eigvals(a_oo), zmin)
        else:
            p_o = np.asarray(self.poles, dtype=complex).ravel()
            if p_o.size != no:
                raise ValueError(f"poles must list {no} poles (2N-2), got {p_o.size}")
        k_o = place_observer(a_oo, c_o, p_o)
        omega = 2 * np.pi * corner
        delta = t[:, no:] @ (at[no:, no:] - leak_target(omega, zeta)) @ tinv[no:, :]
        gain = t[:, :no] @ k_o
        f = abar - delta - gain @ cbar
        g = e + gain @ pi
        leak_poles = np.roots([1.0, 2 * zeta * omega, omega**2]).astype(complex)
        poles = np.concatenate([p_o, leak_poles])
        if corner > 0:
            miss = pole_mismatch(np.linalg.eigvals(f), poles)
            if miss > 10 * POLE_RTOL:
                raise RuntimeError(f"regularised observer misses its poles by {miss:.2g} "
                                   f"(relative)")
        self.gain_ = gain
        self.poles_ = poles
        self.chain_ = np.column_stack([v1, v2])
        self.system_ = (f, g)
        self.lead_alpha_ = lead_alpha(sensor, dt)

    def _estimate(self, acc: np.ndarray, static_force: float) -> Estimate:
        from scipy.linalg import expm

        f, g = self.system_
        h, j = force_readout(self.model_)
        filt = LinearFilter.from_continuous(f, g, h, j, self.dt_)
        out, states = filt.run(self._input(acc), states=True)
        start = (expm(f * self.dt_), h) if self.unknown_start and self.corner > 0 else None
        return Estimate(force=static_force + self._corrected(out[:, 0], start),
                        states=states)
