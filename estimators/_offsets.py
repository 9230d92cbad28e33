"""Unknown accelerometer offsets, removed from the samples of the causal estimators.

A DC-coupled accelerometer reads ``a + b``: the acceleration plus an unknown
offset per channel (a MEMS sensor's zero-g offset, 10 mg and more, or
gravity left in a channel), which may walk slowly. No user knows ``b`` and
the contract never tells it. What the data does tell: the pantograph's
motion is bounded, so its true acceleration has no lasting mean. Over the
samples up to ``t`` the measured velocity ``V(t) = ∫₀ᵗ (a + b) = v(t) - v(0)
+ b t`` is a bounded function plus the line ``b t``; the offset is the
line's slope, known to within about ``|v(t) - v(0)| / t``. This is much
better conditioned than fitting the
offset where it ends up, in the force estimate: there it competes with the
force's slow content (span passing, 0.46 Hz at 100 km/h), which is large,
while in the accelerations that same content is small (``a = ω² x``).

Two causal estimates of ``b̂[k]``, both weighing sample ``j`` by
``λ^(k-j)``, ``λ = exp(-dt / τ)``, ``τ = 1 / (2π f_c)`` (``f_c`` the
estimator's ``bias_corner``, so that a slow walk is followed over ``τ``):

* ``"mean"`` -- the weighted mean of the samples (the slope of ``V``
  through its value at the window's start; error ``(v(t) - v(t-τ)) / τ``);
* ``"line"`` -- the slope of the weighted least-squares line through ``V``
  (the unknown ``v(0)`` fitted too; error about ``v_amp / (ω τ²)`` for a
  motion of frequency ω, smaller than the mean's; in the first samples the
  line rests on few points and takes their own acceleration for the
  offset: through two points it is exact, so the first two corrected
  samples are zero).

Both are linear and reproduce a constant exactly, ``b̂(a + b) = b̂(a) + b``,
so the corrected samples ``a + b - b̂`` do not depend on a constant offset at
all (up to rounding): the estimators that use them score the same with
every constant offset (tested). What they cost on an offset-free record is
the error ``-b̂(a)`` their estimator sees as a slow acceleration; which form
costs less depends on how the estimator answers slow accelerations: ``akf``
(whose dummy measurement keeps the memory of the early samples long) takes
the mean, ``uio`` and ``jis`` (whose switch-on least squares absorbs the
early transient along the marginal pair) the line.
``benchmarks/bench_bias.py`` measures both costs per speed.
"""

from __future__ import annotations

import numpy as np

from pantobench.estimators._kalman_model import BIAS_CORNER
from pantobench.estimators._sensor import undo_ac_coupling
from pantobench.plant import validate as check

#: The two causal offset estimates (module docstring).
FORMS = ("mean", "line")
#: ``bias_corner="auto"``: offsets estimated when the told sensor's data sheet
#: states a zero-g offset (:func:`declared_corner`).
AUTO = "auto"

__all__ = ["AUTO", "BIAS_CORNER", "FORMS", "causal_input", "check_corner", "declared_corner",
           "offset_corner", "offset_estimate", "remove_offsets"]


def declared_corner(bias_corner, sensor) -> float | None:
    """``bias_corner`` with ``"auto"`` resolved against the told sensor.

    ``"auto"`` is :data:`BIAS_CORNER` when the sensor's data sheet states a
    zero-g offset (``sensor.zero_g_offset > 0``: the record may carry one)
    and None otherwise (no sensor told, or one without offsets: a record
    de-biased at standstill). Every estimator with offset handling resolves
    its ``bias_corner`` here: the causal ones for the estimate they remove
    from the samples, the smoothers for their offset states. Why the data
    sheet decides: the handling costs on an offset-free record (the causal
    estimate takes the motion's slow acceleration for an offset in the first
    seconds, the module docstring; the smoothers' states take a share of
    the motion, :mod:`estimators._kalman_model`), and an unhandled offset
    costs far more on a MEMS record; what a user knows is which of the two
    records they have. A number or None is returned as it is.

    Parameters
    ----------
    bias_corner : float, None or "auto"
        The estimator's ``bias_corner`` parameter (Hz).
    sensor : plant.sensors.Accelerometer or None
        The sensor the estimator was told.

    Returns
    -------
    float or None
    """
    if isinstance(bias_corner, str):
        if bias_corner != AUTO:
            raise ValueError(f"bias_corner must be a positive number, None or {AUTO!r}, "
                             f"got {bias_corner!r}")
        return BIAS_CORNER if sensor is not None and sensor.zero_g_offset > 0 else None
    return None if bias_corner is None else float(bias_corner)


def check_corner(bias_corner, sensor, dt: float) -> None:
    """At fit: the corner ``bias_corner`` resolves to (:func:`declared_corner`) is below Nyquist.

    Parameters
    ----------
    bias_corner : float, None or "auto"
        The estimator's ``bias_corner`` parameter (Hz).
    sensor : plant.sensors.Accelerometer or None
        The sensor the estimator was told.
    dt : float
        Sample time (s).
    """
    corner = declared_corner(bias_corner, sensor)
    if corner is not None:
        check.below_nyquist("bias_corner", corner, dt)


def offset_corner(bias_corner, sensor) -> float | None:
    """Forgetting corner (Hz) of a causal estimator's offset estimate, or None for none.

    ``bias_corner`` when it resolves to a number (:func:`declared_corner`).
    Otherwise :data:`BIAS_CORNER` (the Kalman family's offset-state
    bandwidth, memory 1/(2π·0.03) = 5.3 s) for an AC-coupled sensor
    (``sensor.ac_order > 0``): the estimators undo its coupling on the
    samples (:func:`estimators._sensor.undo_ac_coupling`), whose unknown
    initial state leaves a constant on each channel, which is removed like
    an offset. ``None`` otherwise (no offsets estimated).

    Parameters
    ----------
    bias_corner : float, None or "auto"
        The estimator's ``bias_corner`` parameter (Hz).
    sensor : plant.sensors.Accelerometer or None
        The sensor the estimator was told.

    Returns
    -------
    float or None
    """
    corner = declared_corner(bias_corner, sensor)
    if corner is not None:
        return corner
    if sensor is not None and sensor.ac_order:
        return BIAS_CORNER
    return None


def causal_input(acc, sensor, dt: float, bias_corner: float | None, form: str) -> np.ndarray:
    """The samples a causal estimator runs on: AC coupling undone, offsets removed.

    Parameters
    ----------
    acc : array_like, shape (n, channels)
        Logged accelerations (m/s²).
    sensor : plant.sensors.Accelerometer or None
        The sensor the estimator was told.
    dt : float
        Sample time (s).
    bias_corner : float or None
        The estimator's ``bias_corner`` (:func:`offset_corner`).
    form : {"mean", "line"}
        The offset estimate (:func:`offset_estimate`).

    Returns
    -------
    ndarray, shape (n, channels)
    """
    return remove_offsets(undo_ac_coupling(acc, sensor, dt), dt,
                          offset_corner(bias_corner, sensor), form)


def _check_form(form: str) -> None:
    if form not in FORMS:
        raise ValueError(f"form must be one of {FORMS}, got {form!r}")


def _weighted_sums(x: np.ndarray, lam: float, delayed: float = 0.0) -> np.ndarray:
    """``s[k] = λ s[k-1] + x[k]`` along axis 0, or ``λ s[k-1] + delayed·x[k-1]`` when given."""
    from scipy.signal import lfilter

    if delayed:
        return lfilter([0.0, lam * delayed], [1.0, -lam], x, axis=0)
    return lfilter([1.0], [1.0, -lam], x, axis=0)


def offset_estimate(acc, dt: float, corner_hz: float, form: str) -> np.ndarray:
    """Causal estimate ``b̂[k]`` of each channel's offset from the samples up to ``k``.

    Parameters
    ----------
    acc : array_like, shape (n, channels)
        Logged accelerations (m/s²), an AC coupling already undone.
    dt : float
        Sample time (s).
    corner_hz : float
        Forgetting corner ``f_c`` (Hz): memory ``τ = 1 / (2π f_c)``.
    form : {"mean", "line"}
        The weighted mean of the samples, or the weighted least-squares
        slope of their running integral (module docstring).

    Returns
    -------
    ndarray, shape (n, channels)
        ``b̂``; its first sample is the first measurement (one sample explains
        itself).

    Raises
    ------
    ValueError
        If ``acc`` is not two-dimensional or ``form`` is unknown.
    """
    acc = np.asarray(acc, dtype=float)
    if acc.ndim != 2:
        raise ValueError(f"acc must be (samples, channels), got shape {acc.shape}")
    _check_form(form)
    lam = float(np.exp(-2.0 * np.pi * float(corner_hz) * float(dt)))
    s0 = _weighted_sums(np.ones((acc.shape[0], 1)), lam)
    if form == "mean":
        return _weighted_sums(acc, lam) / s0
    # the line V = c + b t through the running integral, in the age u = t_k - t_j
    # of each sample (V = c' - b u): the weighted sums of u and u² stay bounded
    # by the memory τ however long the record, so the normal equations do not
    # lose digits as t grows (what rounding remains comes from the running
    # integral itself); the slope is minus the slope in u
    vel = np.cumsum(acc, axis=0) * dt
    s1 = _weighted_sums(s0, lam, delayed=dt)  # Σ λ^(k-j) u_j
    s2 = _weighted_sums(2.0 * dt * s1 + dt * dt * s0, lam, delayed=1.0)  # Σ λ^(k-j) u_j²
    sv = _weighted_sums(vel, lam)
    suv = _weighted_sums(sv, lam, delayed=dt)  # Σ λ^(k-j) u_j V_j
    den = s0 * s2 - s1 * s1
    slope = np.empty_like(acc)
    ok = den[:, 0] > 0.0
    slope[ok] = -(s0[ok] * suv[ok] - s1[ok] * sv[ok]) / den[ok]
    slope[~ok] = acc[~ok]  # the first sample: no line through one point
    return slope


def remove_offsets(acc, dt: float, corner_hz: float | None, form: str) -> np.ndarray:
    """The samples with their causal offset estimate removed, ``a - b̂``.

    Parameters
    ----------
    acc : array_like, shape (n, channels)
        Logged accelerations (m/s²), an AC coupling already undone.
    dt : float
        Sample time (s).
    corner_hz : float or None
        Forgetting corner (Hz, :func:`offset_estimate`); ``None`` returns a
        copy of ``acc`` (no offsets estimated).
    form : {"mean", "line"}
        See :func:`offset_estimate`.

    Returns
    -------
    ndarray, shape (n, channels)
    """
    acc = np.array(acc, dtype=float)
    _check_form(form)
    if corner_hz is None:
        return acc
    return acc - offset_estimate(acc, dt, corner_hz, form)
