"""|P̂/P| over frequency: Welch cross-spectral (H1) transfer estimate of an estimator.

With T the true and E the estimated force over the report window, the H1
estimate ``H(f) = S_TE(f) / S_TT(f)`` (Welch, Hann segments, 50 % overlap,
means removed per segment) is the gain an estimator applies to the part of
the force it tracks; ``|H| = 1`` is a perfect estimate, below 1 it misses
force, above 1 it exaggerates. Where the truth has little power the ratio
is noise; the coherence ``|S_TE|² / (S_TT S_EE)`` says where, and the report
draws the gain faint where it is below :data:`MIN_COHERENCE`. Both signals
are used unfiltered (the band shown, 0.5-20 Hz, sits below the sensor's
anti-alias cutoff).

Report windows are short (two spans: about 1.3 s at 300 km/h), so the
segment length is chosen from the window, not fixed: half the window, which
gives three overlapping segments, the fewest that still average. The
frequency resolution is then ``1 / segment length``; frequencies below it are
not shown, and the report states the resolution per speed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal

#: Band shown (Hz).
F_MIN_HZ, F_MAX_HZ = 0.5, 20.0
#: Below this coherence of truth and estimate the gain estimate is not trusted.
MIN_COHERENCE = 0.5


@dataclass(frozen=True)
class Transfer:
    """An H1 transfer magnitude estimate and how it was made.

    Attributes
    ----------
    freq_hz, gain, coherence : ndarray
        Frequencies (Hz), |S_TE / S_TT| and the coherence at them, within the
        band shown.
    df_hz : float
        Frequency resolution (Hz), ``1 / segment_s``.
    segment_s : float
        Welch segment length (s).
    segments : int
        Number of segments averaged.
    """

    freq_hz: np.ndarray
    gain: np.ndarray
    coherence: np.ndarray
    df_hz: float
    segment_s: float
    segments: int


def _span(window) -> slice:
    idx = np.flatnonzero(np.asarray(window, dtype=bool))
    if idx.size < 8:
        raise ValueError(f"report window too short for a spectrum ({idx.size} samples)")
    return slice(int(idx[0]), int(idx[-1]) + 1)


def transfer_magnitude(truth, estimate, dt, window) -> Transfer:
    """H1 estimate of |P̂/P| over the report window.

    Parameters
    ----------
    truth, estimate : array_like, shape (n,)
        True and estimated force (N) of one record.
    dt : float
        Sample time (s).
    window : array_like of bool, shape (n,)
        Report window; its first to last sample are used.

    Returns
    -------
    Transfer
    """
    span = _span(window)
    x = np.asarray(truth, dtype=float)[span]
    y = np.asarray(estimate, dtype=float)[span]
    fs = 1.0 / float(dt)
    nperseg = x.size // 2
    kw = {"fs": fs, "nperseg": nperseg, "noverlap": nperseg // 2, "detrend": "constant"}
    f, s_xy = signal.csd(x, y, **kw)
    _, s_xx = signal.welch(x, **kw)
    _, s_yy = signal.welch(y, **kw)
    df = fs / nperseg
    keep = (f >= max(F_MIN_HZ, df)) & (f <= F_MAX_HZ) & (s_xx > 0) & (s_yy > 0)
    s_xy, s_xx, s_yy = s_xy[keep], s_xx[keep], s_yy[keep]
    segments = 1 + (x.size - nperseg) // (nperseg - nperseg // 2)
    return Transfer(freq_hz=f[keep], gain=np.abs(s_xy) / s_xx,
                    coherence=np.abs(s_xy) ** 2 / (s_xx * s_yy), df_hz=float(df),
                    segment_s=nperseg / fs, segments=int(segments))
