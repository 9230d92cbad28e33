"""The records the conformance checks score estimators on.

Two families, both simulated from a pantograph model in seconds (no catenary
run), both on seeds no estimator may train on:

* **In-distribution** (:func:`scoring_record`): ``synthetic_training`` with
  :data:`SCORING_SEED`: the generator estimators tune on (a flat 0.3-20 Hz
  Gaussian force, white noise), so a score here says the estimator works on
  data like its own tuning data and nothing more.
* **Out-of-distribution** (:func:`catenary_like_record`): what a line test
  gives and tuning records do not. The force has the span-passing periodicity
  of a catenary (the span frequency v/L and three harmonics) and a
  dropper-like impact at every dropper passage (a 45 ms raised-cosine pulse
  of random height, nine per 60 m span), over a smaller broadband part; the
  accelerations come from the *true* pantograph (the nominal one, or the
  deterministic all-+10 % corner of its parameters) through the default
  :class:`plant.sensors.Accelerometer` (4th-order anti-alias at 250 Hz, 0.05
  m/s² noise); and the logger is switched on mid-run, :data:`OOD_WARMUP` s
  after the force began, so no estimator starts from the state it assumes.
  It is scored over :data:`OOD_WINDOW` (s after the switch-on), low-passed at
  20 Hz, with :func:`estimators.scoring.dynamic_nrmse`.
* **Offset** (:func:`offset_record`): the catenary-like record with an
  accelerometer offset added, constant (:data:`BIAS`, opposite signs on the
  two channels) plus a random walk (:data:`BIAS_WALK`), as a MEMS sensor
  gives it and no data sheet states; the estimator is told the default
  sensor only.
* **Short lead** (:func:`lead_record`): one catenary-like run measured from
  :data:`LONG_LEAD` s before its scored window, and the same samples from
  :data:`SHORT_LEAD` s before it (the logger switched on later: the same
  noise at the same instants), so the two estimates differ only by what
  the later switch-on leaves in the window.
"""

from __future__ import annotations

import functools

import numpy as np

from pantobench.estimators.base import TrainingData
from pantobench.plant import Pantograph
from pantobench.plant.sensors import Accelerometer

#: Seed of the scoring records; distinct from every training seed.
SCORING_SEED = 424_242
#: Run-in of the in-distribution records dropped before scoring (s).
RUN_IN = 2.0
#: Train speed of the catenary-like record (km/h), span length (m) and dropper
#: positions in a span (m): the EN 50318:2002 reference geometry.
OOD_SPEED_KMH = 250.0
OOD_SPAN_M = 60.0
OOD_DROPPERS_M = tuple(4.5 + 6.375 * i for i in range(9))
#: Seconds the force runs before the logger is switched on; record length (s).
OOD_WARMUP = 3.0
OOD_DURATION = 12.0
#: Scored part of the OOD record (s after switch-on): 2 s to converge, 1 s run-out.
OOD_WINDOW = (2.0, 11.0)
#: Parameter perturbation of the "perturbed" OOD record (all +10 %).
OOD_PERTURBATION = 0.10
#: Offset of the offset record (m/s², frame then head: 10 mg, a common MEMS
#: zero-g offset) and its random walk (m/s²/√s).
BIAS = (0.1, -0.1)
BIAS_WALK = 0.01
#: The zero-g offset the data sheet of the offset record's sensor states
#: (m/s²; ±50 mg, a common MEMS bound): told to the estimator, the offset not.
ZERO_G_OFFSET = 0.5
#: Leads (s) of the short-lead record: the switch-on before the scored window,
#: long (every estimator has settled) and short (the one-second settling the
#: estimators are held to); length of the scored window (s).
LONG_LEAD = 5.0
SHORT_LEAD = 1.0
LEAD_WINDOW = 9.0


@functools.lru_cache(maxsize=8)
def scoring_record(model: Pantograph, dt: float) -> TrainingData:
    """In-distribution scoring record of ``model`` (seed :data:`SCORING_SEED`), cached."""
    from pantobench.estimators.training import synthetic_training

    return synthetic_training(model, dt, seed=SCORING_SEED)


def catenary_like_force(n: int, dt: float, rng: np.random.Generator, *, mean: float,
                        speed_kmh: float = OOD_SPEED_KMH) -> np.ndarray:
    """A contact force shaped like a catenary's: span harmonics, dropper impacts, noise.

    Parameters
    ----------
    n : int
        Number of samples.
    dt : float
        Sample time (s).
    rng : numpy.random.Generator
        Phases, impact heights and the broadband part.
    mean : float
        Mean force (N).
    speed_kmh : float
        Train speed: sets the span frequency ``v / 60 m`` and the dropper
        passing instants.

    Returns
    -------
    ndarray, shape (n,)
        About 21 N standard deviation, its power split about 30 / 15 / 35 /
        20 % over < 5, 5-10, 10-20 and > 20 Hz at 250 km/h (measured; the
        EN 50318 reference run at 250 km/h splits 23 / 13 / 47 / 17 %): the
        dropper passages carry the 10-20 Hz band where the sensor's lag
        matters most.
    """
    from scipy import signal

    v = speed_kmh / 3.6
    t = dt * np.arange(n)
    f_span = v / OOD_SPAN_M
    force = np.zeros(n)
    for h, amp in enumerate((12.0, 6.0, 3.0, 2.0), start=1):
        force += amp * np.cos(2 * np.pi * h * f_span * t + rng.uniform(0, 2 * np.pi))
    spans = int(np.ceil(t[-1] * v / OOD_SPAN_M)) + 1
    passes = (np.arange(spans)[:, None] * OOD_SPAN_M + np.asarray(OOD_DROPPERS_M)).ravel() / v
    width = 0.045  # about half the 92 ms dropper passing period at 250 km/h
    heights = rng.uniform(30.0, 70.0, passes.size)
    for t_i, h_i in zip(passes, heights, strict=True):
        sel = slice(int(t_i / dt), min(n, int((t_i + width) / dt) + 1))
        phase = (t[sel] - t_i) / width
        force[sel] += h_i * 0.5 * (1 - np.cos(2 * np.pi * np.clip(phase, 0, 1)))
    sos = signal.butter(4, [0.5, 40.0], btype="band", fs=1 / dt, output="sos")
    noise = signal.sosfiltfilt(sos, rng.standard_normal(n))
    force += 6.0 * noise / noise.std()
    return mean + force - force.mean()


@functools.lru_cache(maxsize=16)
def catenary_like_record(model: Pantograph, dt: float, perturbed: bool) -> tuple:
    """Out-of-distribution scoring record: truth, measured accelerations, window.

    Parameters
    ----------
    model : Pantograph
        The nominal model the estimator is fitted on.
    dt : float
        Sample time (s) of the default sensor's rate (1 ms).
    perturbed : bool
        Drive the all-+10 % corner of ``model`` (:meth:`Pantograph.perturbed`)
        instead of the nominal pantograph; the estimator still gets the
        nominal ``model.static_force`` as its F0 prior.

    Returns
    -------
    force : ndarray, shape (n,)
        True contact force at the samples (N).
    acc : ndarray, shape (n, 2)
        Measured accelerations (read-only; copy before handing them out).
    window : ndarray of bool, shape (n,)
        Samples scored (:data:`OOD_WINDOW`).
    sensor : plant.sensors.Accelerometer
        The sensor the record was measured with (the default one).
    """
    sensor = Accelerometer(rate_hz=1.0 / dt)
    truth = model.perturbed(OOD_PERTURBATION, corner=True) if perturbed else model
    rng = np.random.default_rng(np.random.SeedSequence([SCORING_SEED, 0x0D0]))
    skip = int(round(OOD_WARMUP / dt))
    n = skip + int(round(OOD_DURATION / dt))
    force = catenary_like_force(n, dt, rng, mean=model.static_force)
    _, acc = truth.replay(dt, force - model.static_force + truth.static_force)
    rec = sensor.measure(dt * np.arange(n), acc, rng, start_index=skip)
    t = dt * np.arange(n - skip)
    window = (t >= OOD_WINDOW[0] - 1e-9 * dt) & (t < OOD_WINDOW[1] - 1e-9 * dt)
    out_force = force[skip:].copy()
    for arr in (out_force, window):
        arr.setflags(write=False)
    return out_force, rec.acc, window, sensor


@functools.lru_cache(maxsize=8)
def offset_record(model: Pantograph, dt: float) -> tuple:
    """The nominal catenary-like record with an unknown accelerometer offset.

    Parameters
    ----------
    model : Pantograph
        The nominal model.
    dt : float
        Sample time (s).

    Returns
    -------
    force, acc, window :
        As :func:`catenary_like_record` (nominal truth); ``acc`` with the
        constant :data:`BIAS` and a :data:`BIAS_WALK` random walk starting at
        it (seeded, independent of the record's noise).
    acc_clean : ndarray, shape (n, 2)
        The same accelerations without the offset.
    """
    force, acc, window, _ = catenary_like_record(model, dt, False)
    rng = np.random.default_rng(np.random.SeedSequence([SCORING_SEED, 0xB1A5]))
    steps = rng.standard_normal(acc.shape) * (BIAS_WALK * np.sqrt(dt))
    steps[0] = 0.0
    biased = acc + np.asarray(BIAS) + np.cumsum(steps, axis=0)
    biased.setflags(write=False)
    return force, biased, window, acc


@functools.lru_cache(maxsize=8)
def lead_record(model: Pantograph, dt: float) -> tuple:
    """One catenary-like run seen from a long and a short lead before its window.

    The force (:func:`catenary_like_force`, its own seed) drives the nominal
    ``model`` for :data:`OOD_WARMUP` s before the logger is switched on;
    then :data:`LONG_LEAD` s of lead, the :data:`LEAD_WINDOW` s scored and
    a 1 s run-out, through the default sensor. The short-lead record is the
    same samples from :data:`SHORT_LEAD` s before the window.

    Parameters
    ----------
    model : Pantograph
        The nominal model (also the truth).
    dt : float
        Sample time (s).

    Returns
    -------
    force : ndarray, shape (n,)
        True contact force of the long-lead record (N).
    acc : ndarray, shape (n, 2)
        Its measured accelerations (read-only).
    window : ndarray of bool, shape (n,)
        The scored samples.
    skip : int
        Samples of the long record before the short one's switch-on:
        ``acc[skip:]`` is the short-lead record, ``window[skip:]`` its window.
    """
    sensor = Accelerometer(rate_hz=1.0 / dt)
    rng = np.random.default_rng(np.random.SeedSequence([SCORING_SEED, 0x1EAD]))
    warm = int(round(OOD_WARMUP / dt))
    lead, scored = int(round(LONG_LEAD / dt)), int(round(LEAD_WINDOW / dt))
    n = warm + lead + scored + int(round(1.0 / dt))
    force = catenary_like_force(n, dt, rng, mean=model.static_force)
    _, acc = model.replay(dt, force)
    rec = sensor.measure(dt * np.arange(n), acc, rng, start_index=warm)
    window = np.zeros(n - warm, dtype=bool)
    window[lead:lead + scored] = True
    out_force = force[warm:].copy()
    for arr in (out_force, window):
        arr.setflags(write=False)
    return out_force, rec.acc, window, int(round((LONG_LEAD - SHORT_LEAD) / dt))
