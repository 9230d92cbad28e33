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

An AC-coupled (IEPE) sensor adds its high-pass after the anti-alias filter
(:func:`ac_coupling_ss`, order ``ac_order``, corner ``ac_corner_hz``);
:func:`front_end_ss` is the series of the two, one channel's whole analogue
front end, and :func:`sensor_chain` puts it on every channel. Its states
carry the coupling's memory of the slow acceleration, so the high-pass is in
the model exactly as the lag is. Estimators without the filter's states in
their model (``uio``, ``jis``, which compensate the anti-alias lag instead,
:mod:`estimators._lag`) undo the coupling on the samples
(:func:`undo_ac_coupling`).
"""

from __future__ import annotations

import numpy as np

from pantobench.plant.sensors import Accelerometer
from pantobench.plant.validate import InputError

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


def ac_coupling_ss(sensor: Accelerometer):
    """Continuous state space ``(Ah, Bh, Ch, Dh)`` of one channel's AC coupling.

    Parameters
    ----------
    sensor : plant.sensors.Accelerometer
        The sensor; ``ac_order = 0`` (DC-coupled) gives empty matrices and
        ``Dh = 1``.

    Returns
    -------
    Ah, Bh, Ch, Dh : ndarray
        Butterworth high-pass of order ``ac_order`` at ``ac_corner_hz``
        (scipy's analogue prototype; its corner is a few tenths of a hertz,
        so the companion form's entries stay O(1)); ``Dh = 1``.
    """
    from scipy import signal

    n = sensor.ac_order
    if n == 0:
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.ones((1, 1))
    num, den = signal.butter(n, 2.0 * np.pi * sensor.ac_corner_hz, btype="highpass",
                             analog=True)
    a, b, c, d = signal.tf2ss(num, den)
    return a, b, c, d


def undo_ac_coupling(acc, sensor: Accelerometer | None, dt: float) -> np.ndarray:
    """The accelerations before the sensor's AC coupling, up to its unknown initial state.

    The exact inverse of the coupling discretised at ``dt`` for a linearly
    interpolated input (first-order hold, as :mod:`plant.sensors` filters
    the truth): the coupling's zeros at ``z = 1`` become ``ac_order`` poles
    there, so the inverse integrates the samples ``ac_order`` times with
    weights ``ω_c``, ``ω_c²``, ... The coupling's state at the switch-on
    (its memory of the slow acceleration before it) is unknown and the
    inverse starts at zero, so what it returns is the acceleration plus a
    polynomial of degree ``ac_order - 1`` in time (for the usual first order:
    a constant, which the causal estimators' offset estimate, ``bias_corner``, removes
    like a DC-coupled sensor's offset; without it, it is small: the
    acceleration's content below the corner). The integration also turns
    the white noise into a random walk of intensity ``ω_c² noise_rms² dt``
    per s for the first order (0.006 m/s² after 4 s at 0.3 Hz, 0.05 m/s²,
    1 kHz), far below the force's accelerations.

    Parameters
    ----------
    acc : array_like, shape (n, channels)
        Logged accelerations (m/s²).
    sensor : plant.sensors.Accelerometer or None
        The sensor; ``None`` or a DC-coupled one returns a copy of ``acc``.
    dt : float
        Sample time (s).

    Returns
    -------
    ndarray, shape (n, channels)
    """
    from scipy import signal

    acc = np.array(acc, dtype=float)
    if sensor is None or not sensor.ac_order:
        return acc
    check_undoable(sensor)
    a, b, c, d = ac_coupling_ss(sensor)
    ad, bd, cd, dd, _ = signal.cont2discrete((a, b, c, d), float(dt), method="foh")
    z, p, k = signal.ss2zpk(ad, bd, cd, dd)
    # the coupling's zeros at z = 1 are exact: root-finding leaves them a hair off,
    # and an inverse pole just outside the unit circle grows without bound
    z = np.asarray(z, dtype=complex)
    z[np.argsort(np.abs(z - 1.0))[:sensor.ac_order]] = 1.0
    return signal.sosfilt(signal.zpk2sos(p, np.real_if_close(z), 1.0 / k), acc, axis=0)


def check_undoable(sensor: Accelerometer | None) -> None:
    """Refuse an AC coupling :func:`undo_ac_coupling` cannot undo honestly.

    Undoing a coupling of order ``n`` integrates the samples ``n`` times:
    the unknown initial state leaves a polynomial of degree ``n - 1`` and the
    noise becomes an ``n``-fold integrated walk. For ``n = 1`` (the IEPE
    sensors the project models) that is a constant, which the estimators'
    offset handling removes, and a slow walk far below the force's
    accelerations; for ``n >= 2`` a ramp and a growing walk no estimator
    here removes. Estimators that carry the coupling's states in their model
    (``akf-rts``) take any order.

    Parameters
    ----------
    sensor : plant.sensors.Accelerometer or None
        The sensor told to the estimator.

    Raises
    ------
    InputError
        If the sensor's AC coupling is of order 2 or more.
    """
    if sensor is not None and sensor.ac_order > 1:
        raise InputError(f"this estimator undoes first-order AC couplings only (the sensor's is "
                         f"of order {sensor.ac_order}); use akf-rts, which models the coupling, "
                         f"or a first-order sensor")


def without_ac_coupling(sensor: Accelerometer | None) -> Accelerometer | None:
    """The same sensor DC-coupled: what a model sees after :func:`undo_ac_coupling`.

    Parameters
    ----------
    sensor : plant.sensors.Accelerometer or None
        The sensor (returned as it is when ``None`` or DC-coupled).

    Returns
    -------
    plant.sensors.Accelerometer or None
    """
    if sensor is None or not sensor.ac_order:
        return sensor
    from dataclasses import replace

    return replace(sensor, ac_order=0, ac_corner_hz=None)


def front_end_ss(sensor: Accelerometer):
    """One channel's analogue front end: anti-alias filter, then the AC coupling.

    Parameters
    ----------
    sensor : plant.sensors.Accelerometer
        The sensor.

    Returns
    -------
    A, B, C, D : ndarray
        States ``[anti-alias (aa_order), coupling (ac_order)]``; ``D = 0``
        with an anti-alias filter (strictly proper), ``1`` without one.
    """
    af, bf, cf = antialias_ss(sensor)
    ah, bh, ch, dh = ac_coupling_ss(sensor)
    na, nh = af.shape[0], ah.shape[0]
    a = np.zeros((na + nh, na + nh))
    a[:na, :na] = af
    a[na:, na:] = ah
    if na == 0:
        return ah, bh, ch, dh
    a[na:, :na] = bh @ cf
    b = np.vstack([bf, np.zeros((nh, 1))])
    c = np.hstack([dh @ cf, ch])
    return a, b, c, np.zeros((1, 1))


def sensor_chain(a, b, c, d, sensor: Accelerometer | None):
    """Pantograph plus anti-alias filters on every output channel.

    Parameters
    ----------
    a, b, c, d : ndarray
        Continuous pantograph model ``x' = a x + b p``, ``y = c x + d p``
        (``Pantograph.matrices()``), ``m`` output channels.
    sensor : plant.sensors.Accelerometer or None
        ``None``, or neither an anti-alias filter nor an AC coupling: the
        model is returned unchanged.

    Returns
    -------
    a2, b2, c2, d2 : ndarray
        The chain from ``p`` to the filtered outputs; states ``[x, xf_1, ...,
        xf_m]`` (:func:`front_end_ss` per channel); ``d2`` is zero when there
        is an anti-alias filter.
    """
    a, b, c, d = (np.atleast_2d(np.asarray(v, dtype=float)) for v in (a, b, c, d))
    if sensor is None or (sensor.aa_order == 0 and sensor.ac_order == 0):
        return a, b, c, d
    af, bf, cf, df = front_end_ss(sensor)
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
        c2[i, :n] = df[0, 0] * c[i]
    return a2, b2, c2, df[0, 0] * d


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
