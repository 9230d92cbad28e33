"""Accelerometer model: what an estimator actually gets from a sensor.

The plant produces a high-rate *truth* record (accelerations of the masses the
sensors sit on, relative to static equilibrium, m/s²). :class:`Accelerometer`
turns it into what a data logger records, in this order:

1. **Anti-alias low-pass** — causal Butterworth of order ``aa_order`` and
   cutoff ``aa_cutoff_hz`` (default a quarter of ``rate_hz``, i.e. half the
   Nyquist rate), applied on the truth at the truth rate, as the sensor's
   analogue front end would be. The analogue filter is driven by the truth
   interpolated linearly between its samples (first-order hold, as
   ``Pantograph.replay`` assumes for the force) and discretised exactly, so
   its phase (the lag) is the analogue one at any truth rate; the linear
   interpolation itself costs a factor ≈ sinc²(f / truth rate) in magnitude
   (1 - 1.3e-3 at 20 Hz for a 1 kHz truth, 1 - 1.3e-5 for 10 kHz). The filter
   starts at rest *at the first truth sample* (as if the sensor had seen that
   value for ever), so the record has no switch-on transient.
2. **Sampling** — every ``r``-th truth sample is picked, starting with the
   first (or with the truth sample ``start_index`` at which the logger is
   switched on mid-run), where ``r = truth rate / rate_hz`` must be an
   integer. A mid-run switch-on does not restart the filter: the analogue
   front end is powered before the logger records, so the filter has run on
   the whole truth and the first recorded sample carries no transient.
3. **Bias** ``bias`` (plus an optional random walk ``bias_walk``), **white
   noise** ``noise_rms`` per channel from a seeded ``numpy`` Generator, and
   **quantisation** to multiples of ``quantisation``.

**AC coupling** (``ac_order > 0``, IEPE / piezoelectric sensors): the
sensor's electronics high-pass the signal, an analogue Butterworth high-pass
of order ``ac_order`` and corner ``ac_corner_hz`` (a few tenths of a hertz on
common IEPE accelerometers; first order, a coupling capacitor, on most),
after the anti-alias filter, discretised exactly like it (FOH) at the truth
rate and started in its steady state (a constant input gives zero output).
The offset sits before the coupling, in the element and its amplifier, so a
constant ``bias`` never reaches the record (the sensor has been powered long
enough for the coupling to settle); the bias walk does, high-passed by the
same filter discretised at the sample rate and started at rest at the first
sample. DC-coupled sensors (MEMS, ``ac_order = 0``, the default) pass the
offset through unchanged. The noise is that of the logger, after the
coupling.

The anti-alias filter delays the signal. At low frequency the group delay of
an order-n Butterworth with cutoff f_c is ``1 / (2π f_c sin(π / 2n))``:
1.66 ms (1.7 samples at 1 kHz) for the defaults, i.e. 3.0° of phase at 5 Hz
and 12.0° at 20 Hz (:attr:`Accelerometer.delay_s` gives it); the filter's own
magnitude error there is below 1e-8 (the interpolation factor above aside).
Estimators see this lag as a real sensor would give it; nothing in the model
compensates it.

Not modelled: gravity (the truth is relative to static equilibrium, so a
constant 1 g is part of ``bias`` if wanted), cross-axis sensitivity, scale
factor error, saturation, temperature drift beyond the random walk.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal

from pantobench.plant import validate as check
from pantobench.plant.validate import InputError

#: Default anti-alias cutoff as a fraction of the sample rate (half the Nyquist rate).
AA_CUTOFF_FRACTION = 0.25

_RATE_RTOL = 1e-6  # relative tolerance on "uniform" time steps and integer rate ratios


def _scalar_or_channels(name: str, value, validator) -> float | tuple[float, ...]:
    arr = validator(name, value)
    if arr.ndim == 0:
        return float(arr)
    if arr.ndim != 1 or arr.size == 0:
        raise InputError(f"{name} must be a scalar or one value per channel, got {value!r}")
    return tuple(float(v) for v in arr)


def _per_channel(name: str, value, k: int) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 1 and arr.size != k:
        raise InputError(f"{name} has {arr.size} channel values but acc has {k} channels")
    return arr


def _antialias_sos(order: int, cutoff_hz: float, truth_rate: float,
                   btype: str = "lowpass") -> np.ndarray:
    """Analogue Butterworth discretised exactly for a linearly interpolated input (FOH)."""
    z, p, k = signal.butter(order, 2 * np.pi * cutoff_hz, btype=btype, analog=True,
                            output="zpk")
    ad, bd, cd, dd, _ = signal.cont2discrete(signal.zpk2ss(z, p, k), 1.0 / truth_rate,
                                             method="foh")
    return signal.zpk2sos(*signal.ss2zpk(ad, bd, cd, dd))


@dataclass(frozen=True, eq=False)
class SensorRecord:
    """What the logger recorded, and where it was sampled in the truth.

    Attributes
    ----------
    t : ndarray, shape (m,)
        Sample instants (s), a subset of the truth instants.
    acc : ndarray, shape (m, k) or (m,)
        Measured accelerations (m/s²), same number of dimensions as the truth.
    indices : ndarray of int, shape (m,)
        Truth indices of the samples: ``truth_t[indices] == t``.
    dt : float
        Sample time ``1 / rate_hz`` (s).
    truth_length : int
        Number of samples of the truth record the indices refer to.
    """

    t: np.ndarray
    acc: np.ndarray
    indices: np.ndarray
    dt: float
    truth_length: int

    def pick(self, x) -> np.ndarray:
        """Any other truth signal (e.g. the contact force) at the sample instants.

        Parameters
        ----------
        x : array_like, shape (truth_length, ...)
            A signal sampled at the truth instants.

        Returns
        -------
        ndarray, shape (m, ...)
            ``x[indices]``, unfiltered. Content of ``x`` above half the sensor
            rate aliases; low-pass it at the truth rate first if that matters
            (scoring low-passes at 20 Hz, far below it).
        """
        x = np.asarray(x)
        if x.ndim == 0 or x.shape[0] != self.truth_length:
            raise InputError(
                f"x must have {self.truth_length} truth samples, got shape {x.shape}"
            )
        return x[self.indices]


@dataclass(frozen=True)
class Accelerometer:
    """Accelerometer channel(s): anti-alias filter, sampling, bias, noise, quantisation.

    Parameters
    ----------
    rate_hz : float
        Sample rate (Hz). Default 1000, the framework's default dt = 1 ms.
    aa_order : int
        Order of the causal Butterworth anti-alias filter; 0 switches it off.
        Default 4 (24 dB/octave, a common analogue front end).
    aa_cutoff_hz : float or None
        Cutoff (-3 dB) of the anti-alias filter (Hz), below the Nyquist rate
        ``rate_hz / 2``. ``None`` (default) means ``AA_CUTOFF_FRACTION *
        rate_hz`` = 250 Hz at 1 kHz: 24 dB of attenuation at the Nyquist rate,
        38 dB at 750 Hz (which aliases onto 250 Hz), flat to 8.4e-10 at 20 Hz
        (magnitude ``1 - (20/250)^8 / 2``; 1.2e-14 at 5 Hz).
        Resolved in :attr:`cutoff_hz` so that ``replace(rate_hz=...)`` keeps
        the same fraction.
    noise_rms : float or tuple of float
        White-noise RMS per channel (m/s²), scalar or one per channel.
        Default 0.05 m/s², the framework's nominal sensor noise (also used by
        ``estimators.training.synthetic_training``).
    bias : float or tuple of float
        Constant offset per channel (m/s²). Default 0.
    bias_walk : float
        Bias random-walk intensity (m/s²/√s): the bias drifts by
        ``bias_walk * sqrt(dt)`` RMS per sample, starting from ``bias`` at the
        first sample. Default 0 (off).
    quantisation : float or None
        Quantisation step (m/s²); values are rounded to the nearest multiple.
        ``None`` (default) means no quantisation.
    ac_order : int
        Order of the AC coupling's Butterworth high-pass; 0 (default): a
        DC-coupled sensor (MEMS). IEPE sensors: 1 (a coupling capacitor).
    ac_corner_hz : float or None
        Corner (-3 dB) of the AC coupling (Hz), required when ``ac_order >
        0`` and below the anti-alias cutoff; ``None`` otherwise.
    zero_g_offset : float
        The data sheet's zero-g offset (m/s², the bound it states, e.g.
        0.5 for ±50 mg): what a user *knows* of the offset, unlike ``bias``,
        the offset itself, which no user knows. It is told to estimators
        and changes nothing in the record; the causal estimators remove
        offsets from the samples only when it is positive
        (:mod:`pantobench.estimators._offsets`). Default 0: a sensor without
        offset, or a record whose offsets were removed at standstill.
    """

    rate_hz: float = 1000.0
    aa_order: int = 4
    aa_cutoff_hz: float | None = None
    noise_rms: float | tuple[float, ...] = 0.05
    bias: float | tuple[float, ...] = 0.0
    bias_walk: float = 0.0
    quantisation: float | None = None
    ac_order: int = 0
    ac_corner_hz: float | None = None
    zero_g_offset: float = 0.0

    def __post_init__(self):
        rate = float(check.positive_array("rate_hz", self.rate_hz))
        object.__setattr__(self, "rate_hz", rate)
        order = self.aa_order
        if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or not (
            0 <= order <= 12
        ):
            raise InputError(f"aa_order must be an integer in 0..12, got {order!r}")
        object.__setattr__(self, "aa_order", int(order))
        if self.aa_cutoff_hz is not None:
            fc = float(check.positive_array("aa_cutoff_hz", self.aa_cutoff_hz))
            if fc >= rate / 2:
                raise InputError(
                    f"aa_cutoff_hz must be below the Nyquist rate {rate / 2:g} Hz, got {fc!r}"
                )
            object.__setattr__(self, "aa_cutoff_hz", fc)
        object.__setattr__(
            self, "noise_rms",
            _scalar_or_channels("noise_rms", self.noise_rms, check.non_negative_array),
        )
        object.__setattr__(self, "bias", _scalar_or_channels("bias", self.bias, check.finite_array))
        walk = check.non_negative_array("bias_walk", self.bias_walk)
        if walk.ndim != 0:
            raise InputError(f"bias_walk must be a scalar, got {self.bias_walk!r}")
        object.__setattr__(self, "bias_walk", float(walk))
        spec = check.non_negative_array("zero_g_offset", self.zero_g_offset)
        if spec.ndim != 0:
            raise InputError(f"zero_g_offset must be a scalar, got {self.zero_g_offset!r}")
        object.__setattr__(self, "zero_g_offset", float(spec))
        if self.quantisation is not None:
            q = check.positive_array("quantisation", self.quantisation)
            if q.ndim != 0:
                raise InputError(
                    f"quantisation must be a scalar or None, got {self.quantisation!r}"
                )
            object.__setattr__(self, "quantisation", float(q))
        self._check_ac(rate)

    def _check_ac(self, rate: float) -> None:
        order = self.ac_order
        if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or not (
            0 <= order <= 4
        ):
            raise InputError(f"ac_order must be an integer in 0..4, got {order!r}")
        object.__setattr__(self, "ac_order", int(order))
        if order == 0:
            if self.ac_corner_hz is not None:
                raise InputError("ac_corner_hz needs ac_order >= 1 (0 is a DC-coupled sensor)")
            return
        if self.ac_corner_hz is None:
            raise InputError("ac_order >= 1 needs ac_corner_hz (the AC coupling's corner, Hz)")
        fc = float(check.positive_array("ac_corner_hz", self.ac_corner_hz))
        top = self.cutoff_hz if self.aa_order else rate / 2
        if fc >= top:
            raise InputError(f"ac_corner_hz must be below {top:g} Hz (the anti-alias cutoff "
                             f"or the Nyquist rate), got {fc!r}")
        object.__setattr__(self, "ac_corner_hz", fc)

    # ---------------------------------------------------------------- helpers
    @classmethod
    def ideal(cls, rate_hz: float = 1000.0) -> Accelerometer:
        """A perfect sampler: no filter, no noise, no bias, no quantisation."""
        return cls(rate_hz=rate_hz, aa_order=0, noise_rms=0.0)

    @property
    def dt(self) -> float:
        """Sample time (s)."""
        return 1.0 / self.rate_hz

    @property
    def cutoff_hz(self) -> float:
        """Effective anti-alias cutoff (Hz): ``aa_cutoff_hz`` or its default."""
        if self.aa_cutoff_hz is not None:
            return self.aa_cutoff_hz
        return AA_CUTOFF_FRACTION * self.rate_hz

    @property
    def delay_s(self) -> float:
        """Low-frequency group delay of the anti-alias filter (s); 0 if off.

        ``1 / (2π f_c sin(π / 2n))`` for the analogue Butterworth of order n.
        """
        if self.aa_order == 0:
            return 0.0
        return 1.0 / (2 * np.pi * self.cutoff_hz * np.sin(np.pi / (2 * self.aa_order)))

    def sample_indices(self, t) -> np.ndarray:
        """Truth indices picked by this sensor for truth instants ``t``.

        Parameters
        ----------
        t : array_like, shape (n,)
            Uniformly spaced, increasing truth instants (s), at a rate that is
            an integer multiple of ``rate_hz``.

        Returns
        -------
        ndarray of int
            ``0, r, 2r, ...`` with ``r = truth rate / rate_hz``.
        """
        t = check.finite_array("t", t)
        return np.arange(0, t.size, self._ratio(t)[0])

    def _ratio(self, t: np.ndarray) -> tuple[int, float]:
        if t.ndim != 1 or t.size < 2:
            raise InputError(f"t must be 1-D with at least 2 samples, got shape {t.shape}")
        step = (t[-1] - t[0]) / (t.size - 1)
        if not step > 0:
            raise InputError(f"t must be increasing, got t[0]={t[0]!r}, t[-1]={t[-1]!r}")
        dev = np.abs(np.diff(t) - step).max()
        if dev > _RATE_RTOL * step:
            raise InputError(
                f"t must be uniformly sampled, step deviates by {dev:.3g} s from {step:.6g} s"
            )
        truth_rate = 1.0 / step
        ratio = truth_rate / self.rate_hz
        r = int(round(ratio))
        if r < 1 or abs(ratio - r) > _RATE_RTOL * ratio:
            raise InputError(
                f"truth rate {truth_rate:.6g} Hz must be an integer multiple of "
                f"rate_hz {self.rate_hz:.6g} Hz"
            )
        return r, truth_rate

    def antialias(self, t, acc) -> np.ndarray:
        """The anti-alias filter alone, at the truth rate (no sampling, no noise)."""
        t, acc = _check_record(t, acc)
        _, truth_rate = self._ratio(t)
        return self._filter(acc, truth_rate)

    def _filter(self, acc: np.ndarray, truth_rate: float) -> np.ndarray:
        out = acc.copy()
        if self.aa_order:
            out = _steady_sosfilt(_antialias_sos(self.aa_order, self.cutoff_hz, truth_rate),
                                  out)
        if self.ac_order:
            out = _steady_sosfilt(self._ac_sos(truth_rate), out)
        return out

    def _ac_sos(self, rate: float) -> np.ndarray:
        return _antialias_sos(self.ac_order, self.ac_corner_hz, rate, btype="highpass")

    # ---------------------------------------------------------------- measure
    def measure(self, t, acc, rng, *, start_index: int = 0) -> SensorRecord:
        """Sample a high-rate truth record as this accelerometer would.

        Parameters
        ----------
        t : array_like, shape (n,)
            Uniformly spaced truth instants (s); the truth rate must be an
            integer multiple of ``rate_hz``.
        acc : array_like, shape (n, k) or (n,)
            True accelerations (m/s²), one column per channel.
        rng : int, numpy.random.SeedSequence or numpy.random.Generator
            Source of the noise. An int or SeedSequence gives the same numbers
            every call; a Generator is advanced. Draw order: white noise
            ``(m, k)`` standard normals first, then the bias walk increments
            ``(m, k)`` only if ``bias_walk > 0`` — so the noise is the same for
            any ``noise_rms``/``bias``/``bias_walk`` (common random numbers).
            Noise is drawn for the recorded samples only, so the k-th
            recorded sample gets the k-th draw whatever ``start_index`` is.
        start_index : int
            Truth index of the first recorded sample (the logger's switch-on),
            0 by default. The anti-alias filter still runs from truth sample 0.

        Returns
        -------
        SensorRecord
            Sample instants, measured accelerations and the truth indices.
        """
        if rng is None:
            raise InputError("rng must be a seed, SeedSequence or Generator, got None")
        t, acc = _check_record(t, acc)
        r, truth_rate = self._ratio(t)
        gen = np.random.default_rng(rng)
        k = 1 if acc.ndim == 1 else acc.shape[1]
        noise_rms = _per_channel("noise_rms", self.noise_rms, k)
        bias = _per_channel("bias", self.bias, k)

        if (isinstance(start_index, bool) or not isinstance(start_index, (int, np.integer))
                or not 0 <= start_index < t.size):
            raise InputError(f"start_index must be an integer in 0..{t.size - 1}, "
                             f"got {start_index!r}")
        idx = np.arange(int(start_index), t.size, r)
        y = self._filter(acc, truth_rate)[idx]
        shape = y.shape
        y = y + bias + noise_rms * gen.standard_normal(shape)
        if self.ac_order:
            y = y - bias  # blocked by the coupling (see the module docstring)
        if self.bias_walk > 0:
            steps = gen.standard_normal(shape) * (self.bias_walk * np.sqrt(self.dt))
            steps[0] = 0.0
            walk = np.cumsum(steps, axis=0)
            if self.ac_order:
                walk = signal.sosfilt(self._ac_sos(self.rate_hz), walk, axis=0)
            y = y + walk
        if self.quantisation is not None:
            y = self.quantisation * np.round(y / self.quantisation)
        ts = t[idx]
        for arr in (ts, y, idx):
            arr.setflags(write=False)
        return SensorRecord(t=ts, acc=y, indices=idx, dt=self.dt, truth_length=t.size)

    def pick(self, t, x) -> tuple[np.ndarray, np.ndarray]:
        """Apply this sensor's sampling (no filter, no noise) to another truth signal.

        Parameters
        ----------
        t : array_like, shape (n,)
            Truth instants, as for :meth:`measure`.
        x : array_like, shape (n, ...)
            Any truth signal at those instants (e.g. the contact force).

        Returns
        -------
        t_s, x_s : ndarray
            The sample instants and ``x`` at them (same as
            ``SensorRecord.pick``).
        """
        t = check.finite_array("t", t)
        x = np.asarray(x)
        if x.ndim == 0 or x.shape[0] != t.size:
            raise InputError(f"x must have {t.size} samples like t, got shape {x.shape}")
        idx = self.sample_indices(t)
        return t[idx], x[idx]


def _steady_sosfilt(sos: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``sosfilt`` started in the steady state of a constant input ``x[0]``."""
    zi = signal.sosfilt_zi(sos)
    zi = zi.reshape(zi.shape + (1,) * (x.ndim - 1)) * x[0]
    return signal.sosfilt(sos, x, axis=0, zi=zi)[0]


def _check_record(t, acc) -> tuple[np.ndarray, np.ndarray]:
    """A truth record: finite ``t`` (n,) and ``acc`` (n,) or (n, k)."""
    t = check.finite_array("t", t)
    acc = check.finite_array("acc", acc)
    if acc.ndim not in (1, 2) or acc.shape[0] != t.size:
        raise InputError(f"acc must have shape ({t.size},) or ({t.size}, k) like t, "
                         f"got {acc.shape}")
    return t, acc
