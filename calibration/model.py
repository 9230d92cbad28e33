"""Model frequency responses from the load-cell force to the two measured accelerations.

``H_c(ω) = G_c(ω) · A(ω) / L(ω)`` for channel ``c`` (frame side, head):

* ``G_c`` — the chain's acceleration per unit contact force, solved from
  ``(K - ω² M + iω C) X = b_P`` with ``b_P = -1`` on the head (``P`` pushes
  it down, :mod:`plant.pantograph`), ``G = -ω² X`` at the two top masses;
* ``A`` — the accelerometers' analogue Butterworth anti-alias filter from the
  sensor's data sheet (:class:`plant.sensors.Accelerometer`);
* ``L`` — the load cell's Butterworth conditioning filter
  (:class:`plant.rig.LoadCell`): the measured force is ``L·P``, so dividing
  by ``L`` refers the accelerations to the measured force.

Frequencies are the DFT lines of a periodic test, so the continuous-time
response holds exactly in the steady state and no discretisation enters.
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from pantobench.plant import Accelerometer, Pantograph
from pantobench.plant.rig import LoadCell


def butterworth(order: int, cutoff_hz: float, f_hz: np.ndarray) -> np.ndarray:
    """Analogue Butterworth response at ``f_hz``; ones for ``order == 0``.

    Parameters
    ----------
    order : int
        Filter order (0: no filter).
    cutoff_hz : float
        -3 dB frequency (Hz).
    f_hz : ndarray
        Frequencies (Hz).

    Returns
    -------
    ndarray of complex
    """
    if order == 0:
        return np.ones(f_hz.shape, complex)
    z, p, k = signal.butter(order, 2 * np.pi * cutoff_hz, analog=True, output="zpk")
    return signal.freqs_zpk(z, p, k, 2 * np.pi * f_hz)[1]


def chain_frf(masses, stiffness, damping, f_hz: np.ndarray) -> np.ndarray:
    """Accelerations of the two top masses per unit contact force ``P`` (m/s² / N).

    Parameters
    ----------
    masses, stiffness, damping : array_like, shape (N,)
        Chain parameters, frame first (:class:`plant.Pantograph` layout).
    f_hz : ndarray, shape (F,)
        Frequencies (Hz).

    Returns
    -------
    ndarray, shape (F, 2), complex
        Columns: mass ``N-2`` (frame side), mass ``N-1`` (head).
    """
    m, k, c = (np.asarray(v, float) for v in (masses, stiffness, damping))
    n = m.size
    w = 2 * np.pi * np.asarray(f_hz, float)
    z = k[None, :] + 1j * w[:, None] * c[None, :]  # link impedances (F, N)
    mat = np.zeros((w.size, n, n), complex)
    idx = np.arange(n)
    mat[:, idx, idx] = -(w**2)[:, None] * m[None, :] + z
    mat[:, idx[:-1], idx[:-1]] += z[:, 1:]
    mat[:, idx[:-1], idx[1:]] = -z[:, 1:]
    mat[:, idx[1:], idx[:-1]] = -z[:, 1:]
    rhs = np.zeros((w.size, n, 1), complex)
    rhs[:, -1, 0] = -1.0
    x = np.linalg.solve(mat, rhs)[:, -2:, 0]
    return -(w**2)[:, None] * x


def response(pantograph: Pantograph, sensor: Accelerometer, load_cell: LoadCell | None,
             f_hz: np.ndarray) -> np.ndarray:
    """``H_c(f)`` of the module docstring for a pantograph, sensor and load cell.

    Parameters
    ----------
    pantograph : plant.Pantograph
        The chain.
    sensor : plant.sensors.Accelerometer
        Gives the anti-alias filter.
    load_cell : plant.rig.LoadCell or None
        Gives the force channel's filter; ``None`` for an unfiltered force.
    f_hz : ndarray, shape (F,)
        Frequencies (Hz).

    Returns
    -------
    ndarray, shape (F, 2), complex
    """
    g = chain_frf(pantograph.masses, pantograph.stiffness, pantograph.damping, f_hz)
    return g * filters(sensor, load_cell, f_hz)[:, None]


def filters(sensor: Accelerometer, load_cell: LoadCell | None, f_hz: np.ndarray) -> np.ndarray:
    """``A(f) / L(f)``: the measurement chain's share of the response.

    Parameters
    ----------
    sensor : plant.sensors.Accelerometer
        Anti-alias filter of the accelerometers.
    load_cell : plant.rig.LoadCell or None
        Conditioning filter of the force; ``None``: none.
    f_hz : ndarray
        Frequencies (Hz).

    Returns
    -------
    ndarray of complex
    """
    a = butterworth(sensor.aa_order, sensor.cutoff_hz, f_hz)
    if load_cell is None or load_cell.order == 0:
        return a
    return a / butterworth(load_cell.order, load_cell.cutoff_hz, f_hz)
