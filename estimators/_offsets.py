"""Unknown accelerometer offsets, removed from the samples of the causal estimators.

A DC-coupled accelerometer reads ``a + b``: the acceleration plus an unknown
offset per channel (a MEMS sensor's zero-g offset, 10 mg and more, or
gravity left in a channel), which may walk slowly. No user knows ``b`` and
the contract never tells it. What the data does tell: the pantograph's
motion is bounded, so its true acceleration has no lasting mean. Over the
samples up to ``t`` the measured velocity ``V(t) = ∫₀ᵗ (a + b) = v(t) - v(0)
+ b t`` is a bounded function plus the line ``b t``; the offset is the
line's slope, known to within about ``|v(t) - v(0)| / t`` (a few hundredths
of a m/s² after a few seconds on the EN 50318 replay, whose head velocity
swings ±0.1-0.5 m/s). This is much better conditioned than fitting the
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
  motion of frequency ω, smaller than the mean's, but noisier in the first
  tenths of a second, when the line rests on few samples).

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

#: The two causal offset estimates (module docstring).
FORMS = ("mean", "line")


def _weighted_sums(x: np.ndarray, lam: float) -> np.ndarray:
    """``s[k] = Σ_{j<=k} λ^(k-j) x[j]`` along axis 0 (one recursive pass)."""
    from scipy.signal import lfilter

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
    """
    acc = np.asarray(acc, dtype=float)
    lam = float(np.exp(-2.0 * np.pi * float(corner_hz) * float(dt)))
    ones = np.ones((acc.shape[0], 1))
    s0 = _weighted_sums(ones, lam)
    if form == "mean":
        return _weighted_sums(acc, lam) / s0
    if form != "line":
        raise ValueError(f"form must be one of {FORMS}, got {form!r}")
    # time from the first sample: the sums stay well scaled on long records
    t = np.arange(acc.shape[0], dtype=float)[:, None] * dt
    vel = np.cumsum(acc, axis=0) * dt
    s1, s2 = _weighted_sums(t, lam), _weighted_sums(t * t, lam)
    sv, stv = _weighted_sums(vel, lam), _weighted_sums(t * vel, lam)
    den = s0 * s2 - s1 * s1
    slope = np.empty_like(acc)
    ok = den[:, 0] > 0.0
    slope[ok] = (s0[ok] * stv[ok] - s1[ok] * sv[ok]) / den[ok]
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
    if corner_hz is None:
        return acc
    return acc - offset_estimate(acc, dt, corner_hz, form)
