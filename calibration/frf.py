"""Measured frequency responses of a periodic rig test, with their noise covariance.

Method (Pintelon & Schoukens, *System Identification: A Frequency Domain
Approach*, 2nd ed., 2012, sections 2.4 and 7.2): the record is cut into its
periods; the first ``discard`` periods, which hold the start-up transient, are
dropped; the DFT of every remaining period gives, on each line ``k``, the
force ``U_p(k)`` and the two accelerations ``Y_p(k)``. Because the excitation
repeats exactly, the period means ``Ū, Ȳ`` carry the system's steady-state
response without leakage, and the scatter between periods is the noise
alone. Its 3×3 complex sample covariance (force, frame-side, head) is pooled
over a moving window of :data:`POOL_LINES` neighbouring lines — the noise
spectrum is assumed smooth over that band, which holds for white or gently
coloured sensor noise — and divided by the number of periods for the
covariance of the means.

Lines used in the fit are those where the mean force stands
:data:`MIN_FORCE_SNR` times above its own noise: there the first-order
errors-in-variables weighting of :mod:`calibration.identify` is accurate, and
unexcited lines (which carry only noise) drop out, whatever the excitation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pantobench.plant.validate import InputError

#: Lines per moving window of the pooled noise covariance (odd).
POOL_LINES = 21
#: A line enters the fit when ``|Ū| / std(Ū)`` exceeds this.
MIN_FORCE_SNR = 10.0


@dataclass(frozen=True, eq=False)
class MeasuredFRF:
    """Period-averaged spectra on the excited lines.

    Attributes
    ----------
    f_hz : ndarray, shape (F,)
        Line frequencies (Hz).
    u : ndarray, shape (F,), complex
        Mean force spectrum.
    y : ndarray, shape (F, 2), complex
        Mean acceleration spectra (frame side, head).
    cov : ndarray, shape (F, 3, 3), complex
        Noise covariance of ``(u, y1, y2)`` at each line (of the means).
    periods : int
        Periods averaged.
    dof : int
        Degrees of freedom of each pooled covariance.
    """

    f_hz: np.ndarray
    u: np.ndarray
    y: np.ndarray
    cov: np.ndarray
    periods: int
    dof: int

    @property
    def h(self) -> np.ndarray:
        """Measured responses ``Ȳ / Ū``, shape (F, 2)."""
        return self.y / self.u[:, None]

    @property
    def h_std(self) -> np.ndarray:
        """First-order standard deviation of :attr:`h`, shape (F, 2)."""
        h = self.h
        var = np.stack([self.cov[:, 1 + c, 1 + c].real + np.abs(h[:, c])**2 * self.cov[:, 0, 0].real
                        - 2 * (h[:, c].conj() * self.cov[:, 1 + c, 0]).real for c in (0, 1)], 1)
        return np.sqrt(np.clip(var, 0, None)) / np.abs(self.u)[:, None]


def _pool(c: np.ndarray, width: int) -> np.ndarray:
    """Moving average of ``c`` (lines, ...) over ``width`` lines, shrinking at the ends."""
    kernel = np.ones(width)
    flat = c.reshape(c.shape[0], -1)
    num = np.stack([np.convolve(flat[:, j], kernel, mode="same") for j in range(flat.shape[1])],
                   1)
    den = np.convolve(np.ones(c.shape[0]), kernel, mode="same")
    return (num / den[:, None]).reshape(c.shape)


def measured_frf(force: np.ndarray, acc: np.ndarray, dt: float, period_s: float,
                 discard: int = 1, f_max_hz: float | None = None) -> MeasuredFRF:
    """Period-averaged spectra and their noise covariance (module docstring).

    Parameters
    ----------
    force : ndarray, shape (n,)
        Measured force (N).
    acc : ndarray, shape (n, 2)
        Measured accelerations (m/s²).
    dt : float
        Sample time (s).
    period_s : float
        Excitation period (s); a whole number of samples.
    discard : int
        Leading periods dropped (the transient).
    f_max_hz : float, optional
        Highest line used (Hz); default all below half the sample rate.

    Returns
    -------
    MeasuredFRF

    Raises
    ------
    InputError
        If the period is not a whole number of samples, fewer than 3 periods
        remain, or no line is excited.
    """
    m = int(round(period_s / dt))
    if m < 4 or abs(m * dt - period_s) > 1e-6 * period_s:
        raise InputError(f"period {period_s:g} s is not a whole number of samples of {dt:g} s")
    periods = force.size // m - discard
    if periods < 3:
        raise InputError(f"record holds {force.size // m} periods of {period_s:g} s; need "
                         f"at least {discard + 3} ({discard} discarded for the transient)")
    sl = slice(discard * m, (discard + periods) * m)
    z = np.stack([force[sl], acc[sl, 0], acc[sl, 1]], 0).reshape(3, periods, m)
    spec = np.fft.rfft(z, axis=2)  # (3, P, lines)
    mean = spec.mean(axis=1)
    dev = spec - mean[:, None, :]
    scat = np.einsum("ipk,jpk->kij", dev, dev.conj()) / (periods - 1)
    cov = _pool(scat, POOL_LINES) / periods
    f = np.arange(mean.shape[1]) / (m * dt)
    with np.errstate(divide="ignore", invalid="ignore"):  # noise-free lines: inf, unexcited 0/0
        snr = np.nan_to_num(np.abs(mean[0]) / np.sqrt(cov[:, 0, 0].real), nan=0.0)
    keep = (f > 0) & (snr > MIN_FORCE_SNR)
    if f_max_hz is not None:
        keep &= f <= f_max_hz
    if keep.sum() < 3:
        raise InputError(f"only {int(keep.sum())} lines of the force stand {MIN_FORCE_SNR:g}x "
                         "above its noise: no usable excitation (is the period right?)")
    return MeasuredFRF(f_hz=f[keep], u=mean[0, keep], y=mean[1:, keep].T, cov=cov[keep],
                       periods=periods, dof=(periods - 1) * POOL_LINES)
