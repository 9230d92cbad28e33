"""Luenberger observer with PSO-chosen poles: the method pantobench starts from.

Method
------
A full-order Luenberger observer (Luenberger 1971, IEEE Trans. Autom.
Control 16(6)) of the pantograph chain driven by the two measured
accelerations::

    x̂' = A x̂ + L (y - C x̂),        x̂(0) = 0 (static equilibrium under F0)

on the deviation states of :meth:`plant.Pantograph.matrices` (the known static
input F0 is absorbed by working relative to the static equilibrium under F0,
so the known input of the deviation model is zero). The contact force is
read from the top-mass equation of motion ``m_N a_N = -P - k_N (y_N - y_{N-1})
- c_N (v_N - v_{N-1})`` (P compressive, pushing the head down), with the
*measured* head acceleration and the *observed* head-suspension deflection::

    P̂ = F0 + p̂,   p̂ = -m_N a_N - k_N (ŷ_N - ŷ_{N-1}) - c_N (v̂_N - v̂_{N-1})
                      = D⁺ (y - C x̂)

The 2N observer poles are chosen by particle swarm optimisation (Kennedy &
Eberhart 1995; :mod:`estimators._pso`) to minimise the dynamic RMSE of
``P - P̂`` (means removed, after a run-in) on a training record; with
``training=None`` the record is :func:`estimators.training.synthetic_training`
of the nominal model with a seed derived from ``random_state``.

Pole parameterisation (every candidate is stable)
-------------------------------------------------
A vector θ of 2N reals maps to ``(2N - n_real)/2`` second-order factors
``s² + 2ζωs + ω²`` and ``n_real`` real poles. A factor takes two entries
``(θ_a, θ_b)``: natural frequency ``ω = exp(θ_a)`` (rad/s) and damping ratio
``ζ = exp(θ_b)``;
``ζ < 1`` is a conjugate pair ``-ζω ± jω√(1-ζ²)``, ``ζ = 1`` a double real
pole, ``ζ > 1`` two real poles with geometric mean ω. A real pole is
``-exp(θ)`` (log rate). θ is clipped to ±30 first, so *every* real vector
gives poles with Re s < 0. The PSO searches the box ``freq_range`` (Hz) ×
``damping_range``; candidates with more than 2 (= number of outputs)
coinciding poles, failed or inaccurate placements and ill-conditioned gains
get cost +inf.

Defaults and why
----------------
- ``n_real = 2`` and ``damping_range = (0.05, 1.0)``: the best training costs
  put poles at or next to critically damped / coinciding real pairs (with a
  repeated pole the placed eigenvectors are fixed by the model instead of by
  the Tits–Yang robustness choice), and the PSO's absorbing wall at ζ = 1
  makes the critically damped double pole reachable. Pure conjugate pairs
  (``n_real = 0``) fail on the 2-mass reference pantograph
  (``en50318-2mass``) for most ``random_state`` on held-out records.
- ``freq_range = (0.05, 200) Hz``: a lower bound fits the training record
  better but does not score consistently better on held-out records; the
  tuned poles sit inside the box, not on its edge (the PSO chooses them, not
  the box). The conformance thresholds are measured with
  this range.
- Budget 30 x 40 = 1200 evaluations: smaller budgets stall on
  ``en50318-2mass`` for some seeds. Fit time and throughput:
  ``benchmarks/bench_pso.py``.
- PSO rather than a hand-placed pattern: the useful pole sets are far from a
  pattern (slow lightly damped pairs next to the model's zeros plus fast
  reals); a Butterworth pattern at any single bandwidth scores no better than
  the trivial ``P̂ = F0`` on held-out records and on the EN 50318 replay
  (``benchmarks/scenarios.py`` scores the tuned observer).

Each PSO run tunes on its own training record,
``synthetic_training(model, dt, seed=derived_seed(random_state, 0x4C50))``
(20 s, starting in motion after a 5 s warm-up, see
:mod:`pantobench.estimators.training`), measured through the ``sensor``
given to ``fit``, so the objective punishes poles too slow to forget the
unknown initial state.

Unknown start: the observer starts at x̂ = 0 and forgets the switch-on state
with its own poles; the PSO objective, computed on a record that starts in
motion, decides how fast, and on its records slow poles win. The switch-on
error that matters is mostly the head's velocity and position on its soft
suspension, which no measurement sees directly (started from the true state
the transient is gone). A least-squares start along those two directions (as
in ``uio``) shortens the transient at some speeds and lengthens it at
others; one along every state direction absorbs the force itself. The lever
that does bound the transient is ``settle_s``: every pole left of
``-4 / settle_s``. It costs the band below those poles, because the force is
an unmodelled disturbance whose low-frequency error the slowest poles set;
``benchmarks/bench_settle.py`` measures both variants side by side, and the
default keeps the unconstrained search.

Unknown offsets: an accelerometer offset (never told) enters as a step at
the switch-on and decays with the same slow poles. Told a sensor whose data
sheet states a zero-g offset (``bias_corner="auto"``, the default, with
``sensor.zero_g_offset > 0``), the observer runs on the samples less their
causal offset estimate, the weighted line of :mod:`estimators._offsets`
at ``bias_corner`` (0.03 Hz), as ``uio`` and ``jis`` do; the PSO tunes on
the training record through the same front end, so the poles it picks are
those that suit the corrected samples. The estimate reproduces a constant
exactly, so a constant offset then moves the force by rounding only. Its
price is on an offset-free record: the motion's slow acceleration taken for
an offset in the first seconds. It is paid only on a data sheet that states
an offset; told one that states none (a record de-biased at standstill), the
samples pass unchanged, bit for bit, and an offset in the record is not
removed. ``benchmarks/bench_bias.py`` measures both variants per speed on
the EN 50318 replay: at 100 km/h the estimate costs the offset-free record
and saves the 0.5 m/s² one, at 200-300 km/h it costs nothing or gains. The
``"line"`` form (:data:`OFFSET_FORM`) costs less than the ``"mean"`` form
at every speed measured. Two other remedies were measured and left out:
offset states placed by the PSO (tuned on training records with offsets)
end up as slow as the chain's poles, and a causal least-squares offset
estimate on the force absorbs the force's slow part.

The sensor
----------
The readout ``D⁺ (y - C x̂)`` needs the feedthrough that the anti-alias
filter removes, so the filter is not put into the model; with a ``sensor``
the accelerations are lag-compensated (:mod:`estimators._lag`, first-order
lead of the filter's 1.66 ms group delay) before the observer, in ``fit``'s
objective and in ``estimate`` alike (:func:`observer_input`).

An AC-coupled (IEPE) sensor is undone on the samples first
(:func:`estimators._sensor.undo_ac_coupling`, the coupling's exact inverse
at ``dt``, as in ``uio`` and ``jis``), in the objective on the training
record measured through the sensor and in ``estimate``: the observer's model
has no coupling, so fed the high-passed samples it reads the coupling's
phase lead and attenuation below a few tenths of a hertz as force
(``benchmarks/bench_bias.py``, IEPE row, measures both).
The inverse's unknown initial state leaves a constant per channel, which
enters like a small offset (its switch-on transient decays with the
observer's poles; its constant force error is the mean the dynamic scores
remove), and it turns the white noise into a slow random walk of intensity
``ω_c² noise_rms² dt`` per s. That constant is not removed (an IEPE data
sheet states no zero-g offset, so ``"auto"`` removes none; a number as
``bias_corner`` does): its transient decays with the observer's poles and
the constant force error it leaves is the mean the dynamic scores remove.
A DC-coupled sensor that states no zero-g offset passes its samples
unchanged, bit for bit.

Placement and verification
--------------------------
(:mod:`estimators._lti`, shared with ``uio``.) ``L = place(Aᵀ, Cᵀ, p)ᵀ`` by
the Tits–Yang algorithm, i.e. the routine ``control.place`` wraps
(``scipy.signal.place_poles(method="YT")``), with the robustness iterations
capped at :data:`~estimators._lti.YT_MAXITER`: ``control.place`` runs 30
iterations, which for complex pole sets rarely meet its tolerance and cost
several times more per candidate, while the gains differ by < 1e-3 relative
(tested). If YT refuses or misses, ``control.place_acker`` on a single
combined output is the fallback. Every gain is verified: the eigenvalues of
``A - LC`` must match the requested poles (assignment-matched, relative error
<= :data:`~estimators._lti.POLE_RTOL`), ``||L||`` <=
:data:`~estimators._lti.MAX_GAIN` and the eigenvector condition number <=
:data:`~estimators._lti.MAX_COND`; otherwise the gain is rejected
(``ValueError`` for poles passed by the user).

The search evaluates each generation as one batch
(:meth:`TuningProblem.objectives`): the compiled Tits–Yang kernel
(:mod:`pantobench.estimators._yt_kernel`, SciPy's algorithm, equal to
round-off) places every pole set and one compiled pass
(:mod:`pantobench.estimators._observer_kernel`) simulates all placeable
observers. The fitted gain ``gain_`` is placed by
:func:`pantobench.estimators._yt.place_poles_yt`, SciPy's arithmetic bit for
bit, and the fitted poles are bit-identical to a search with SciPy's
placement (tested, ``tests/test_pso.py``).

Discretisation
--------------
The continuous observer (a linear filter from y to x̂) is discretised
*exactly* at ``dt`` assuming the measured accelerations vary linearly between
samples (first-order hold, as :meth:`plant.Pantograph.replay` assumes of the
force), evaluated in the observer's modal coordinates. Why this and not a
discrete observer designed on the ZOH model: the PSO searches continuous
poles in Hz and damping, and exact discretisation keeps them exactly
(z = exp(s dt)) at any dt, and the first-order hold avoids the half-sample
delay a zero-order hold puts on the measurements (3.6° at 20 Hz at 1 kHz).
The filter is causal: x̂_k uses samples up to k.

No variance: ``Estimate.variance`` is ``None`` (a deterministic observer
has no noise model; its error is the band-pass compromise below).

The oracle twin (:meth:`~estimators.base.ForceEstimator.with_model`) keeps
the PSO's poles (what ``fit`` learned from training data) and places them
on the given model; ``cost_`` stays the training cost of the fitted model.

Assumptions and known failure modes
-----------------------------------
- P is an *unmodelled disturbance*: ``e' = (A - LC) e + (B - LD) P``. No
  stable L makes ``B - LD`` vanish (the invariant zeros at s = 0 forbid it),
  so PSO can only pick a band-pass compromise; the error is concentrated at
  low frequency and varies strongly from record to record, and is larger
  than that of the decoupling estimators ``uio``/``jis``
  (``tests/test_observers.py`` holds the thresholds).
- The objective is rugged (narrow valleys where poles coincide), so the
  result depends on ``random_state`` and small budgets can stall.
- The mean force is invisible in accelerations; it comes only from F0.
- Model error: above the head resonance P ≈ -m_N a_N, so a relative error
  in m_N shows up one to one in the force.
- The tuned poles are specific to the training record's force spectrum
  (band-limited 0.3-20 Hz by default).
"""

from __future__ import annotations

from numbers import Integral, Real

import numpy as np

from pantobench.estimators import _pso
from pantobench.estimators._constraints import NON_NEGATIVE, POSITIVE, SEED, Interval, Options
from pantobench.estimators._lag import compensate, lead_alpha
from pantobench.estimators._lti import (
    MAX_COND,
    LinearFilter,
    check_poles,
    foh_weights,
    force_readout,
    place_observer,
)
from pantobench.estimators._offsets import AUTO, check_corner, declared_corner, remove_offsets
from pantobench.estimators._sensor import check_undoable, undo_ac_coupling
from pantobench.estimators.base import Estimate, ForceEstimator, TrainingData
from pantobench.estimators.training import synthetic_training
from pantobench.plant import Pantograph
from pantobench.plant import validate as check
from pantobench.plant.sensors import Accelerometer

#: Clip applied to the parameter vector before mapping it to poles.
THETA_CLIP = 30.0
#: Decays (time constants) within the settling time: ``e^-4`` is the 2 % settling
#: criterion of classical control design (t_s = 4 / (ζ ω_n), e.g. Franklin, Powell &
#: Emami-Naeini, Feedback Control of Dynamic Systems, § 3.4).
SETTLING_DECAYS = 4.0
#: Form of the offsets' causal estimate (:mod:`estimators._offsets`): the line,
#: as ``uio`` and ``jis``; the mean cost 1.1-2.5x more on an offset-free record
#: at 100-300 km/h (``benchmarks/bench_bias.py``, "on:mean").
OFFSET_FORM = "line"


# ------------------------------------------------------------------- poles
def poles_from_vector(theta, n_real: int = 0) -> np.ndarray:
    """Map any real vector to stable observer poles (rad/s).

    Parameters
    ----------
    theta : array_like, shape (n_poles,)
        ``[log ω_1, log ζ_1, ..., log ω_m, log ζ_m, log r_1, ..., log r_n_real]``.
    n_real : int
        Number of real poles (even, <= n_poles).

    Returns
    -------
    ndarray of complex, shape (n_poles,)
        The second-order factors first (for ζ < 1 the conjugate pair with the
        positive imaginary part first; for ζ >= 1 two real poles), then the
        real poles; every entry has a strictly negative real part.
    """
    th = np.clip(np.asarray(theta, dtype=float).ravel(), -THETA_CLIP, THETA_CLIP)
    n_pairs = (th.size - n_real) // 2
    if n_real < 0 or n_real > th.size or (th.size - n_real) % 2:
        raise ValueError(f"n_real must be even and between 0 and {th.size}, got {n_real!r}")
    w = np.exp(th[0:2 * n_pairs:2])
    zeta = np.exp(th[1:2 * n_pairs:2])
    root = np.sqrt(np.abs(1.0 - zeta) * (1.0 + zeta))
    under = zeta < 1.0
    fast = -w * (zeta + root)  # overdamped: the two real roots, product w²,
    slow = -w / (zeta + root)  # computed without cancellation
    first = np.where(under, -zeta * w + 1j * w * root, fast + 0j)
    second = np.where(under, -zeta * w - 1j * w * root, slow + 0j)
    pairs = np.stack([first, second], axis=1).ravel()
    real = -np.exp(th[2 * n_pairs:]) + 0j
    return np.concatenate([pairs, real])


def vector_bounds(n_poles: int, n_real: int, freq_range, damping_range) -> np.ndarray:
    """PSO search box in θ-space for frequencies (Hz) and damping ratios."""
    lo_f, hi_f = (np.log(2 * np.pi * float(f)) for f in freq_range)
    lo_z, hi_z = (float(np.log(z)) for z in damping_range)
    n_pairs = (n_poles - n_real) // 2
    return np.array([(lo_f, hi_f), (lo_z, hi_z)] * n_pairs + [(lo_f, hi_f)] * n_real)


# --------------------------------------------------------------- estimator
def _check_random_state(value) -> None:
    if value is not None:
        check.integer("random_state", value, 0)


def observer_input(acc, sensor: Accelerometer | None, dt: float,
                   bias_corner=None, form: str = OFFSET_FORM) -> np.ndarray:
    """The accelerations the observer runs on: AC coupling undone, offsets removed, lag compensated.

    The same front end as ``uio`` and ``jis``
    (:meth:`estimators._decoupling_estimator.DecouplingEstimator._input`), in
    ``fit``'s objective and in ``estimate`` alike (module docstring, "The
    sensor" and "Unknown offsets").

    Parameters
    ----------
    acc : array_like, shape (n, 2)
        Logged accelerations (m/s²).
    sensor : plant.sensors.Accelerometer or None
        The sensor the record was measured with.
    dt : float
        Sample time (s).
    bias_corner : float, None or "auto"
        The estimator's ``bias_corner``: the offsets' causal estimate
        (:func:`estimators._offsets.remove_offsets`, of form ``form``) at the
        corner it resolves to (:func:`estimators._offsets.declared_corner`);
        None (default): no offsets removed.
    form : {"line", "mean"}
        Form of the offset estimate (:data:`OFFSET_FORM`).

    Returns
    -------
    ndarray, shape (n, 2)
    """
    acc = remove_offsets(undo_ac_coupling(acc, sensor, dt), dt,
                         declared_corner(bias_corner, sensor), form)
    return compensate(acc, lead_alpha(sensor, dt))


def derived_seed(random_state, tag: int) -> int:
    """A training-record seed derived from ``random_state`` and a per-method tag."""
    ss = np.random.SeedSequence([0 if random_state is None else int(random_state), tag])
    return int(ss.generate_state(1)[0])


class TrainingCost:
    """Dynamic RMSE of ``P - P̂`` on a training record, for any observer gain.

    Attributes
    ----------
    training : TrainingData
        The record the cost is measured on.
    """

    def __init__(self, model: Pantograph, dt: float, training: TrainingData, k0: int,
                 bias_corner=None, form: str = OFFSET_FORM):
        self.model, self.dt, self.training, self._k0 = model, dt, training, k0
        self._a, _, self._c, _ = model.matrices()
        self._h, self._j = force_readout(model)
        # the estimator sees the front end's accelerations: so does its objective
        self._acc = observer_input(training.acc, training.sensor, dt, bias_corner, form)
        truth = np.asarray(training.force, dtype=float)[k0:]
        self._truth = truth - truth.mean()

    def cost_of_gain(self, gain) -> float:
        """Dynamic RMSE (N) of P - P̂ after the run-in, means removed."""
        a, c = self._a, self._c
        filt = LinearFilter.from_continuous(a - gain @ c, gain, self._h, self._j, self.dt)
        est = filt.run(self._acc)[self._k0:, 0]
        if not np.isfinite(est).all():
            return np.inf
        return float(np.sqrt(np.mean((self._truth - (est - est.mean())) ** 2)))

    def costs_of_gains(self, gains) -> np.ndarray:
        """:meth:`cost_of_gain` of many gains, simulated as one compiled batch.

        Each observer is brought to the modal form :class:`LinearFilter` runs
        (same eigen-decomposition, FOH weights and conjugate-pair folding) and
        all of them are run by :func:`estimators._observer_kernel.batch_costs`;
        an observer whose eigenvector basis is too ill-conditioned for the
        modal form takes :meth:`cost_of_gain` (the plain loop) instead. Equal
        to :meth:`cost_of_gain` up to summation order.

        Parameters
        ----------
        gains : sequence of ndarray, shape (2N, 2)
            Observer gains.

        Returns
        -------
        ndarray, shape (len(gains),)
            Dynamic RMSE (N) of each; ``inf`` where the estimate is not finite.
        """
        from pantobench.estimators._observer_kernel import (
            batch_costs,  # numba import deferred to the first fit
        )

        out = np.empty(len(gains))
        forms, where = [], []
        for i, gain in enumerate(gains):
            form = self._modal_form(gain)
            if form is None:
                out[i] = self.cost_of_gain(gain)
            else:
                forms.append(form)
                where.append(i)
        if forms:
            width = max(f[0].size for f in forms)
            mu, b0, b1, h, j = (np.zeros((len(forms), width) + f.shape[1:], dtype=f.dtype)
                                for f in forms[0])
            for k, form in enumerate(forms):
                for dst, src in zip((mu, b0, b1, h, j), form, strict=True):
                    dst[k, :src.shape[0]] = src
            j = j[:, 0, :].real.copy()
            out[where] = batch_costs(mu, b0, b1, h, j, self._acc, self._truth, self._k0,
                                     np.empty(self._acc.shape[0]))
        return out

    def _modal_form(self, gain):
        """``(mu, b0, b1, h, j)`` of the observer as :class:`LinearFilter` runs it, or None."""
        f = self._a - gain @ self._c
        lam, vecs = np.linalg.eig(f)
        cond = np.linalg.cond(vecs)
        if not (np.isfinite(cond) and cond <= MAX_COND):
            return None
        w0, w1 = foh_weights(lam * self.dt)
        bm = np.linalg.solve(vecs, gain.astype(complex))
        mu = np.exp(lam * self.dt)
        keep = mu.imag >= 0  # one of each conjugate pair, counted twice in the read-out
        weight = np.where(mu.imag[keep] > 0, 2.0, 1.0)
        h = (self._h @ vecs[:, keep])[0] * weight
        j = np.zeros((h.size, self._j.shape[1]), dtype=complex)
        j[0] = self._j[0]
        return (mu[keep], ((w0 * self.dt)[:, None] * bm)[keep],
                ((w1 * self.dt)[:, None] * bm)[keep], h, j)


class TuningProblem(TrainingCost):
    """The PSO objective of :class:`LuenbergerPSO`: poles -> verified gain -> training cost.

    Attributes
    ----------
    bounds : ndarray, shape (2N, 2)
        Search box in parameter space (see :func:`poles_from_vector`).
    n_real : int
        Real poles in the parameterisation.
    shift : float
        Decay rate (1/s, >= 0) added to every pole: all poles have
        ``Re s <= -shift`` (:meth:`poles`).
    training : TrainingData
        The record the cost is measured on.
    """

    def __init__(self, model: Pantograph, dt: float, training: TrainingData, k0: int,
                 n_real: int, bounds: np.ndarray, shift: float = 0.0, bias_corner=None,
                 form: str = OFFSET_FORM):
        super().__init__(model, dt, training, k0, bias_corner, form)
        self.n_real, self.bounds, self.shift = n_real, bounds, float(shift)

    def poles(self, theta) -> np.ndarray:
        """The observer poles of a parameter vector: ``poles_from_vector(theta) - shift``."""
        return poles_from_vector(theta, self.n_real) - self.shift

    def objective(self, theta) -> float:
        """Cost of the poles ``poles(theta)``; +inf if they cannot be placed."""
        try:
            gain = place_observer(self._a, self._c, self.poles(theta))
        except ValueError:
            return np.inf
        return self.cost_of_gain(gain)

    def objectives(self, thetas) -> np.ndarray:
        """:meth:`objective` of every row of ``thetas``, the observers simulated as one batch.

        The PSO's vectorised objective: each pole set is placed (by the
        compiled Tits–Yang kernel, equal to SciPy's placement to round-off)
        and verified as in :meth:`objective`, then all placeable ones are run
        together by :meth:`TrainingCost.costs_of_gains`. Equal to
        :meth:`objective` up to that round-off.

        Parameters
        ----------
        thetas : array_like, shape (n_particles, 2N)
            Parameter vectors (see :func:`poles_from_vector`).

        Returns
        -------
        ndarray, shape (n_particles,)
            Costs (N); ``inf`` for pole sets that cannot be placed.
        """
        thetas = np.atleast_2d(np.asarray(thetas, dtype=float))
        out = np.full(thetas.shape[0], np.inf)
        gains, where = [], []
        for i, theta in enumerate(thetas):
            try:
                gains.append(place_observer(self._a, self._c, self.poles(theta),
                                            compiled=True))
                where.append(i)
            except ValueError:
                continue
        if gains:
            out[where] = self.costs_of_gains(gains)
        return out


class LuenbergerPSO(ForceEstimator):
    """Luenberger observer whose poles are tuned by particle swarm optimisation.

    Parameters
    ----------
    poles : array_like of complex, optional
        Observer poles (rad/s, 2N of them, stable, at most 2 coinciding). ``None``
        (default) tunes them by PSO on the training record. Given poles are
        placed as they are: the PSO parameters below are then not used (nor
        checked) and no training record is simulated.
    n_real : int
        Number of real poles in the PSO parameterisation (even); the rest are
        second-order factors. Default 2.
    n_particles, n_iter : int
        PSO swarm size and iterations; the budget is their product
        (default 30 x 40 = 1200 observer simulations of a 20 s record).
    freq_range : (float, float)
        PSO search range of natural frequencies / real-pole rates (Hz).
    damping_range : (float, float)
        PSO search range of the damping ratios (> 0; above 1 a factor is a pair
        of real poles). Default (0.05, 1.0).
    run_in : float
        Seconds (>= 0) dropped at the start of the training record before
        scoring; at least 10 samples must remain.
    settle_s : float or None
        Settling time (s) every tuned pole must meet: the PSO's poles are
        shifted left by ``4 / settle_s`` (:data:`SETTLING_DECAYS`), so every
        error mode, an unknown switch-on state's included, has decayed to
        ``e^-4`` (2 %) within ``settle_s`` (per mode: the error's norm can be
        up to the eigenvector matrix's condition number larger, and a double
        pole adds ``t e^-σt``). Ignored with given ``poles``. Default ``None``: no
        constraint (the search of ``freq_range`` alone). The constraint
        costs the observer the band below the shifted poles (the force is an
        unmodelled disturbance, so the slowest poles set the low-frequency
        corner): ``benchmarks/bench_settle.py`` measures it side by side.
    random_state : int >= 0 or None
        Seed of the PSO and of the synthetic training record (``None``: the
        record of seed 0, the PSO from fresh entropy, not reproducible).
    bias_corner : float, None or "auto"
        Corner (Hz) of the offsets' causal estimate removed from the samples
        (module docstring, "Unknown offsets"). ``"auto"`` (default): at
        :data:`estimators._offsets.BIAS_CORNER` when the told sensor's data
        sheet states a zero-g offset, none otherwise
        (:func:`estimators._offsets.declared_corner`); a number forces it,
        ``None`` switches it off.

    Attributes
    ----------
    poles_ : ndarray of complex
        Continuous-time observer poles (rad/s).
    gain_ : ndarray, shape (2N, 2)
        Observer gain L.
    history_ : ndarray
        Best training cost after each PSO iteration (empty if poles were given).
    cost_ : float
        Training cost of the final gain: dynamic RMSE of P - P̂ (N). With
        given ``poles`` it is measured on the ``training`` record passed to
        ``fit``, and is NaN without one.
    nfev_ : int
        Objective evaluations spent.
    lead_alpha_ : float
        Coefficient of the anti-alias lag compensation applied to the
        accelerations (:mod:`estimators._lag`); 0 without a sensor.

    References
    ----------
    Luenberger, D. G. (1971). An introduction to observers. IEEE Transactions
    on Automatic Control 16(6), 596-602.

    Kennedy, J., Eberhart, R. (1995). Particle swarm optimization. Proc. IEEE
    International Conference on Neural Networks, 1942-1948.

    Examples
    --------
    >>> from pantobench.estimators import get
    >>> from pantobench.plant import Pantograph
    >>> from pantobench.plant.sensors import Accelerometer
    >>> est = get("luenberger-pso")(random_state=0)
    >>> est = est.fit(Pantograph.preset("seed"), 1e-3, sensor=Accelerometer())  # doctest: +SKIP
    """

    tags = {
        "online": True,
        "uses_prior": True,
        "needs_training": True,
        "stochastic": True,
        "uses_sensor": True,
        "reference": "Luenberger 1971 (IEEE TAC 16(6)); Kennedy & Eberhart 1995 (PSO)",
    }

    _SEED_TAG = 0x4C50
    _offset_form = OFFSET_FORM  # the offsets' causal estimate (module docstring)

    _parameter_constraints = {
        "poles": [None, "array-like"], "n_real": [Interval(Integral, 0, None)],
        "n_particles": [Interval(Integral, 2, None)], "n_iter": [Interval(Integral, 1, None)],
        "freq_range": ["array-like"], "damping_range": ["array-like"],
        "run_in": [NON_NEGATIVE], "settle_s": [None, Interval(Real, 0.0, None,
                                                             closed="neither")],
        "random_state": [None, SEED],
        "bias_corner": [None, POSITIVE, Options((AUTO,))],
    }

    def __init__(self, poles=None, n_real=2, n_particles=30, n_iter=40,
                 freq_range=(0.05, 200.0), damping_range=(0.05, 1.0), run_in=2.0,
                 settle_s=None, random_state=0, bias_corner=AUTO):
        self.poles = poles
        self.n_real = n_real
        self.n_particles = n_particles
        self.n_iter = n_iter
        self.freq_range = freq_range
        self.damping_range = damping_range
        self.run_in = run_in
        self.settle_s = settle_s
        self.random_state = random_state
        self.bias_corner = bias_corner

    # ------------------------------------------------------------------ fit
    def _run_in_samples(self, dt: float, training: TrainingData) -> int:
        run_in = check.non_negative("run_in", self.run_in)
        k0 = int(round(run_in / dt))
        if k0 > training.acc.shape[0] - 10:
            raise ValueError(f"run_in must leave at least 10 training samples "
                             f"({training.acc.shape[0]} in the record), got {self.run_in!r}")
        return k0

    def _training(self, model: Pantograph, dt: float, training: TrainingData | None,
                  sensor: Accelerometer | None) -> TrainingData:
        if training is not None:
            return training
        return synthetic_training(model, dt, seed=derived_seed(self.random_state,
                                                               self._SEED_TAG), sensor=sensor)

    def tuning_problem(self, model: Pantograph, dt: float,
                       training: TrainingData | None = None,
                       sensor: Accelerometer | None = None) -> TuningProblem:
        """The PSO objective ``fit`` minimises (for benchmarks and comparisons).

        ``training=None`` gives the same synthetic record ``fit`` would use
        (measured through ``sensor``).

        Parameters
        ----------
        model : plant.Pantograph
            The nominal pantograph.
        dt : float
            Sample time (s).
        training : TrainingData, optional
            The record to tune on (default: a synthetic one, as in ``fit``).
        sensor : plant.sensors.Accelerometer, optional
            The accelerometer's data sheet the training record is measured
            through.

        Returns
        -------
        TuningProblem
            The objective, with its run-in length and the PSO search bounds.
        """
        _check_random_state(self.random_state)
        training = self._training(model, dt, training, sensor)
        k0 = self._run_in_samples(dt, training)
        ns = 2 * model.n
        n_real = check.integer("n_real", self.n_real, 0)
        if n_real > ns or n_real % 2:
            raise ValueError(f"n_real must be even and <= {ns}, got {self.n_real!r}")
        bounds = vector_bounds(ns, n_real,
                               check.interval("freq_range", self.freq_range, 0.0, np.inf),
                               check.interval("damping_range", self.damping_range, 0.0, np.inf))
        settle = self.settle_s
        shift = 0.0 if settle is None else SETTLING_DECAYS / check.positive("settle_s", settle)
        return TuningProblem(model, dt, training, k0, n_real, bounds, shift=shift,
                             bias_corner=self.bias_corner, form=self._offset_form)

    def _fit(self, model: Pantograph, dt: float, training: TrainingData | None,
             sensor: Accelerometer | None) -> None:
        check_undoable(sensor)
        check_corner(self.bias_corner, sensor, dt)
        if self.poles is not None:
            # no tuning: the PSO parameters are not used and no record is simulated
            self.poles_ = check_poles(self.poles, 2 * model.n)
            self._design_on(model, dt, sensor)
            self.history_ = np.array([])
            self.nfev_ = 0
            self.cost_ = float("nan")
            if training is not None:
                k0 = self._run_in_samples(dt, training)
                self.cost_ = TrainingCost(model, dt, training, k0, self.bias_corner,
                                          self._offset_form).cost_of_gain(self.gain_)
            return
        check.integer("n_particles", self.n_particles, 2)
        check.integer("n_iter", self.n_iter, 1)
        problem = self.tuning_problem(model, dt, training, sensor)
        res = _pso.minimize(problem.objectives, problem.bounds, n_particles=self.n_particles,
                            n_iter=self.n_iter, random_state=self.random_state, vectorized=True)
        if not np.isfinite(res.fun):
            raise RuntimeError("PSO found no placeable pole set; widen freq_range/damping_range")
        self.poles_ = problem.poles(res.x)
        self._design_on(model, dt, sensor)
        self.history_ = res.history
        self.nfev_ = res.nfev
        self.cost_ = res.fun

    def _design_on(self, model, dt, sensor):
        # the poles are what the PSO learned (kept); the gain placing them is the model's
        a, _, c, _ = model.matrices()
        self.lead_alpha_ = lead_alpha(sensor, dt)
        self.gain_ = place_observer(a, c, self.poles_)

    # ------------------------------------------------------------- estimate
    def _filter(self) -> LinearFilter:
        a, _, c, _ = self.model_.matrices()
        h, j = force_readout(self.model_)
        return LinearFilter.from_continuous(a - self.gain_ @ c, self.gain_, h, j, self.dt_)

    def _estimate(self, acc: np.ndarray, static_force: float) -> Estimate:
        # the front end the PSO tuned through (its lead is lead_alpha_)
        acc = observer_input(acc, self.sensor_, self.dt_, self.bias_corner, self._offset_form)
        out, states = self._filter().run(acc, states=True)
        return Estimate(force=static_force + out[:, 0], states=states)
