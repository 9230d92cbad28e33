"""Compensation of the anti-alias filter's lag for estimators that read the force directly.

``luenberger-pso``, ``uio``, ``jis`` and ``inertial`` all read the force from
the top-mass equation, ``p̂ = -m_N a_N - (head suspension force)``, with the
*measured* head acceleration in it. Their methods have no place for the
anti-alias filter's states: with the filter in the model the direct
feedthrough D vanishes (the chain from force to logged acceleration has
relative degree 4), so the readout ``D⁺ (y - C x̂)``, the decoupling of
``uio`` and the feedthrough formulation of ``jis`` no longer exist (why the
no-feedthrough formulation is no way out is measured in :mod:`estimators.jis`).
``luenberger-pso``, ``uio`` and ``jis`` compensate the filter instead;
``inertial`` was measured worse with the compensation and ignores the sensor
(see its docstring).

The compensation
----------------
In the band the estimators are scored on (<= 20 Hz, far below the 250 Hz
cut-off of the default sensor) an order-n Butterworth low-pass is a pure delay
to first order: ``F(s) = 1 / B(s/ωc) = 1 - τ s + O(s²)``, ``τ = b1 / ωc`` the
low-frequency group delay (:attr:`plant.sensors.Accelerometer.delay_s`,
1.66 ms for the default sensor, i.e. 12° of phase at 20 Hz). Its first-order
inverse is the causal lead

    z_c[k] = z[k] + α (z[k] - z[k-1]),    α = τ / dt,

applied to each channel (``z[-1] = z[0]``). Then ``C(e^{jωdt}) F(jω) = 1 +
O((ω/ωc)²)``: the first-order (delay) error ``ωτ`` is gone and a
second-order residual is left (computed for the default sensor at 1 kHz by
:func:`residual`: 8.7e-5 at 1 Hz, 2.2e-3 at 5 Hz and 0.035 at 20 Hz, against
0.010, 0.052 and 0.209 uncompensated; the tests check these). The price is
broadband noise: the lead multiplies white noise by ``√((1 + α)² + α²)``
(3.1 for the default sensor), almost all of it above 20 Hz, where the
scoring low-pass removes it.

Why a first-order lead and not a full inverse: ``B(s/ωc)`` is of degree n,
a causal realisation needs n extra poles and amplifies the noise near
Nyquist by ``(ω/ωc)^n``; the first-order term already removes the whole
first-order (delay) error, which is what matters below 20 Hz.
"""

from __future__ import annotations

import numpy as np

from pantobench.plant.sensors import Accelerometer


def lead_alpha(sensor: Accelerometer | None, dt: float) -> float:
    """``α = τ / dt`` of the lag compensation; 0 without a sensor or filter."""
    if sensor is None or sensor.aa_order == 0:
        return 0.0
    return float(sensor.delay_s / dt)


def compensate(acc: np.ndarray, alpha: float) -> np.ndarray:
    """``z + α (z - z_prev)`` per channel (causal; the first sample is its own past).

    Returns a new array; ``alpha = 0`` returns a copy.
    """
    acc = np.asarray(acc, dtype=float)
    out = acc.copy()
    if alpha:
        out[1:] += alpha * (acc[1:] - acc[:-1])
    return out


def residual(sensor: Accelerometer, dt: float, freq_hz, compensated: bool = True) -> np.ndarray:
    """``|C(e^{jωdt}) F(jω) - 1|`` at ``freq_hz``: the relative error left by the filter."""
    from scipy import signal

    w = 2 * np.pi * np.asarray(freq_hz, dtype=float)
    b, a = signal.butter(sensor.aa_order, 2 * np.pi * sensor.cutoff_hz, analog=True)
    _, f = signal.freqs(b, a, worN=w)
    c = 1.0 + (lead_alpha(sensor, dt) * (1 - np.exp(-1j * w * dt)) if compensated else 0.0)
    return np.abs(c * f - 1.0)
