"""The accelerometer's data sheet as a model: what sensor-aware estimators add.

A :class:`plant.sensors.Accelerometer` filters each channel with a causal
analogue Butterworth of order ``n`` and cut-off ``f_c`` before sampling it, and
adds white noise of ``noise_rms`` (and rounding to ``quantisation``). A
sensor-aware estimator puts the filter into its model:

    x'   = A x + B p                        pantograph (2N states), force p
    xf_i' = Af xf_i + Bf (C_i x + D_i p)    anti-alias filter of channel i (n states)
    z_i  = Cf xf_i + v_i                    what the logger records

:func:`antialias_ss` realises the filter from the normalised prototype
as a cascade of second-order sections (one per conjugate pole pair), so its
matrices stay O(ω_c) instead of the O(ω_c⁴) coefficients of a companion form
at 250 Hz. :func:`sensor_chain`
builds the combined continuous model; any exact discretisation of it (ZOH of
the force, or Van Loan with a force model) then carries the filter's lag.
:func:`noise_variance` is the per-channel variance of the measurement noise
the data sheet implies (white noise plus the uniform rounding error
``q² / 12``). Bias is not on a data sheet and is not used.
"""

from __future__ import annotations

import numpy as np

from plant.sensors import Accelerometer

#: Fallback white-noise std (m/s²) an estimator assumes without a sensor.
DEFAULT_NOISE_RMS = 0.05


def antialias_ss(sensor: Accelerometer) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Continuous state space ``(Af, Bf, Cf)`` of one channel's anti-alias filter.

    Parameters
    ----------
    sensor : plant.sensors.Accelerometer
        The sensor; ``aa_order = 0`` gives empty matrices (no filter).

    Returns
    -------
    Af : ndarray, shape (n, n)
        Cascade of unit-DC-gain sections, the last one's first state is the output.
    Bf : ndarray, shape (n, 1)
    Cf : ndarray, shape (1, n)
        Unit DC gain, no feedthrough (a Butterworth low-pass is strictly proper).
    """
    n = sensor.aa_order
    if n == 0:
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0))
    wc = 2.0 * np.pi * sensor.cutoff_hz
    # Butterworth poles wc·exp(iθ), θ = π/2 + π(2k+1)/(2n): a cascade of unit-DC-gain
    # sections, each x1' = wc x2, x2' = wc (u - x1 - 2ζ x2) (output x1), plus
    # x' = wc (u - x) for odd n; every entry is O(wc).
    zetas = [np.sin(np.pi * (2 * k + 1) / (2 * n)) for k in range(n // 2)]
    a = np.zeros((n, n))
    b = np.zeros((n, 1))
    row = 0
    feed = None  # index of the previous section's output state
    for zeta in zetas:
        i1, i2 = row, row + 1
        a[i1, i2] = wc
        a[i2, i1] = -wc
        a[i2, i2] = -2.0 * zeta * wc
        if feed is None:
            b[i2, 0] = wc
        else:
            a[i2, feed] = wc
        feed, row = i1, row + 2
    if n % 2:
        a[row, row] = -wc
        if feed is None:
            b[row, 0] = wc
        else:
            a[row, feed] = wc
        feed = row
    c = np.zeros((1, n))
    c[0, feed] = 1.0
    return a, b, c


def sensor_chain(a, b, c, d, sensor: Accelerometer | None):
    """Pantograph plus anti-alias filters on every output channel.

    Parameters
    ----------
    a, b, c, d : ndarray
        Continuous pantograph model ``x' = a x + b p``, ``y = c x + d p``
        (``Pantograph.matrices()``), ``m`` output channels.
    sensor : plant.sensors.Accelerometer or None
        ``None`` or ``aa_order = 0``: the model is returned unchanged.

    Returns
    -------
    a2, b2, c2, d2 : ndarray
        The chain from ``p`` to the filtered outputs; states ``[x, xf_1, ...,
        xf_m]``; ``d2`` is zero when there is a filter.
    """
    a, b, c, d = (np.atleast_2d(np.asarray(v, dtype=float)) for v in (a, b, c, d))
    if sensor is None or sensor.aa_order == 0:
        return a, b, c, d
    af, bf, cf = antialias_ss(sensor)
    n, m, nf = a.shape[0], c.shape[0], af.shape[0]
    size = n + m * nf
    a2 = np.zeros((size, size))
    b2 = np.zeros((size, b.shape[1]))
    c2 = np.zeros((m, size))
    a2[:n, :n] = a
    b2[:n] = b
    for i in range(m):
        sl = slice(n + i * nf, n + (i + 1) * nf)
        a2[sl, sl] = af
        a2[sl, :n] = bf @ c[i:i + 1]
        b2[sl] = bf @ d[i:i + 1]
        c2[i, sl] = cf[0]
    return a2, b2, c2, np.zeros_like(d)


def noise_variance(sensor: Accelerometer | None, channels: int = 2,
                   default: float = DEFAULT_NOISE_RMS) -> np.ndarray:
    """Per-channel measurement-noise variance (m²/s⁴) the data sheet implies.

    ``noise_rms²`` plus ``quantisation² / 12`` (uniform rounding error);
    ``default²`` per channel without a sensor. A floor of 1e-12 m²/s⁴ keeps
    a noise-free sensor from making the Kalman design singular.
    """
    if sensor is None:
        return np.full(channels, default ** 2)
    rms = np.broadcast_to(np.asarray(sensor.noise_rms, dtype=float), (channels,))
    var = rms ** 2 + (0.0 if sensor.quantisation is None else sensor.quantisation ** 2 / 12)
    return np.maximum(var, 1e-12)
