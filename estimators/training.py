"""Synthetic training records for estimators that tune (PSO, GP hyperparameters).

An estimator fitted with ``training=None`` calls :func:`synthetic_training`:
the record is simulated from the *nominal* model with its own seed, so it can
never overlap the data the estimator is scored on.

Two properties make the records resemble what estimators are scored on:

* **Through the sensor.** Given the ``sensor`` an estimator is fitted with,
  the accelerations pass through its anti-alias filter, sampling, noise and
  quantisation (:meth:`plant.sensors.Accelerometer.measure`), so tuning sees
  the lag the scoring data has.
* **Switched on mid-run.** The force and the pantograph run for ``warmup``
  seconds before the record starts, so the record begins in the stationary
  response (positions and velocities away from equilibrium) and not at rest:
  an objective computed on it punishes observer poles too slow to forget an
  unknown initial state. ``warmup = 0`` gives the old at-rest start.
"""

from __future__ import annotations

import numpy as np
from scipy import signal

from pantobench.estimators.base import TrainingData
from pantobench.plant import Pantograph
from pantobench.plant.sensors import Accelerometer

#: Default run time before a training record starts (s): three time constants of
#: the slowest pantograph mode of the presets (the overdamped EN 50318 frame,
#: about 1.6 s) pass before the first sample.
DEFAULT_WARMUP = 5.0


def band_limited_force(n: int, dt: float, rng: np.random.Generator, *, mean: float,
                       std: float = 25.0, band: tuple[float, float] = (0.3, 20.0)) -> np.ndarray:
    """Gaussian force with a flat spectrum in ``band`` (Hz), given mean and std (N).

    A stand-in for a catenary contact force: most of its power is in 0.5-20 Hz
    (span passing and dropper frequencies), which is what EN 50317 scores.

    Parameters
    ----------
    n : int
        Number of samples.
    dt : float
        Sample time (s).
    rng : numpy.random.Generator
        Source of the white noise that is filtered.
    mean, std : float
        Mean and standard deviation of the result (N).
    band : (float, float)
        Pass band (Hz) of the order-4 Butterworth band-pass (zero phase).

    Returns
    -------
    ndarray, shape (n,)
    """
    nyq = 0.5 / dt
    sos = signal.butter(4, [band[0] / nyq, min(band[1] / nyq, 0.99)], btype="band", output="sos")
    w = signal.sosfiltfilt(sos, rng.standard_normal(n + 2000))[1000:-1000]
    return mean + std * (w - w.mean()) / w.std()


def synthetic_training(model: Pantograph, dt: float, *, seed: int = 0, duration: float = 20.0,
                       noise_rms: float | None = None, static_force: float | None = None,
                       sensor: Accelerometer | None = None,
                       warmup: float = DEFAULT_WARMUP) -> TrainingData:
    """Training record: band-limited force -> ``model.replay`` -> sensor.

    Parameters
    ----------
    model : Pantograph
        The nominal model the designer has.
    dt : float
        Sample time (s).
    seed : int
        Seed of this record's generator (kept apart from any scoring seed).
    duration : float
        Length of the record (s), after the warm-up.
    noise_rms : float, optional
        White-noise RMS (m/s²) of an ideal sampler, used without a
        ``sensor``; default 0.05 m/s², the plant's default sensor noise. Not
        allowed together with ``sensor`` (the sensor states its own noise).
    static_force : float, optional
        Mean force; defaults to ``model.static_force``.
    sensor : plant.sensors.Accelerometer, optional
        Measure the accelerations with this sensor (anti-alias filter,
        sampling at its rate, which must be ``1 / dt``, noise, quantisation);
        ``None``: ideal sampling plus white noise of ``noise_rms``.
    warmup : float
        Seconds the force drives the pantograph before the record starts (the
        record starts in motion); 0 starts at the static equilibrium.

    Returns
    -------
    TrainingData
        With ``sensor`` recorded, so ``fit`` can refuse a mismatch.
    """
    if sensor is not None and noise_rms is not None:
        raise ValueError("give noise_rms or sensor, not both: the sensor states its own noise")
    if sensor is not None and not np.isclose(sensor.dt, dt, rtol=1e-9, atol=0.0):
        raise ValueError(f"sensor rate {sensor.rate_hz:g} Hz disagrees with dt {dt!r} s")
    if not (np.isfinite(warmup) and warmup >= 0):
        raise ValueError(f"warmup must be a finite number >= 0, got {warmup!r}")
    rng = np.random.default_rng(np.random.SeedSequence([seed, 0x7A1]))
    f0 = model.static_force if static_force is None else float(static_force)
    n = int(round(duration / dt))
    skip = int(round(warmup / dt))
    force = band_limited_force(n + skip, dt, rng, mean=f0)
    _, acc = model.replay(dt, force - f0 + model.static_force)
    if sensor is None:
        rms = 0.05 if noise_rms is None else float(noise_rms)
        acc = acc[skip:] + rms * rng.standard_normal((n, acc.shape[1]))
    else:
        filtered = sensor.antialias(dt * np.arange(n + skip), acc)[skip:]
        # the data sheet only: a bias is not known to whoever tunes an estimator
        zero = Accelerometer(rate_hz=sensor.rate_hz, aa_order=0, noise_rms=sensor.noise_rms,
                             quantisation=sensor.quantisation)
        acc = np.array(zero.measure(dt * np.arange(n), filtered, rng).acc)
    return TrainingData(acc=acc, force=force[skip:].copy(), dt=dt, static_force=f0,
                        sensor=sensor)
