"""``pantobench estimate``: the contact force from a user's own acceleration recording.

The command reads a recording (:func:`pantobench.userfiles.read_recording`), a
pantograph (preset or TOML, :func:`pantobench.userfiles.resolve_pantograph`),
optionally a sensor data sheet (:func:`pantobench.userfiles.load_sensor`) and a
prior on the mean force; fits every requested estimator once on the nominal
pantograph; runs it over the record in overlapping chunks
(:func:`estimate_chunked`); and writes to one folder, atomically:

* ``force.csv``: ``t_s``, ``filled`` (1 where the sample was interpolated)
  and per estimator ``P_<name>_N`` (and ``var_<name>_N2`` where the
  estimator gives a posterior variance);
* ``statistics.csv``: the EN 50317 statistics of each estimate after the
  20 Hz low-pass (:func:`estimators.scoring.statistics`) over the whole
  record or ``--start``/``--stop``, with the prior used; with ``--speed``
  the study's evidence on each estimator and the consensus check
  (:mod:`pantobench.estimate.recommend`), with ``--speed`` and ``--system``
  the EN 50367 criteria with margins (:mod:`pantobench.estimate.acceptance`);
* ``index.html``: a self-contained report
  (:func:`pantobench.reporting.estimate_page.render_report`) whose first
  screen says which estimate to report, whether it passes EN 50367 and
  whether the input is sane (:mod:`pantobench.estimate.input_checks`).

and the marker file :data:`MARKER`, so a later run may replace what this
command wrote but never a folder of anything else (``--force`` overrides).

Every input is validated before the output folder is created, so bad input
(one-line :class:`plant.validate.InputError`) leaves nothing behind.

Channel means. The accelerations must be relative to static equilibrium;
a logger records gravity (9.81 m/s² on a vertical axis) and offsets too. The
mean of a true acceleration over a record of T seconds is its change of
velocity over T, at most ``2 V / T`` for vertical speeds below
:data:`MEAN_V_MAX` = V. A channel mean above that bound cannot be motion, so
by default (``--mean auto``) it is removed and the removed values reported;
a mean within it is kept (also reported), because it is real: removing the
0.007 m/s² mean of an 8 s synthetic record moves ``akf``'s mean error from
-0.6 N to -5.4 N. ``--mean remove`` always removes, ``--mean refuse``
refuses a channel mean above the bound. The force's mean comes from the
prior, as for every estimate.

Filled samples. A run of interpolated samples longer than
:data:`FILL_WARN_S` (half a period of the 20 Hz top of the EN 50317 band,
which interpolation cannot restore) gets a warning with its measured effect:
each estimator is run a second time with that run held at its last sample
instead of interpolated, and the largest difference of the two estimates
over the :data:`FILL_EFFECT_S` seconds after the run is reported.

Chunking. Estimators keep no state between ``estimate`` calls and converge
from an unknown start, so a long record is cut into chunks of ``chunk_s``
seconds (default 120 s), each run with ``overlap_s`` seconds (default 60 s)
of the preceding record as a warm-up that is discarded. Offline estimators
(the smoothers ``akf-rts``, ``gplfm``) also need the future: their chunks get
``offline_overlap_s`` seconds (default 60 s) on both sides, since the backward
pass starts from an unknown end in the same way. Memory is bounded by one
call: an estimator's ``estimate`` holds about 0.04-2.2 kB per sample (states,
gains, covariances; the most, ``akf``, ~2.2 kB; the smoothers ~1.4 kB, far
more than the ``n × states × 8`` bytes of their smoothed states alone), so an
online call of 180 s (120 s chunk + 60 s warm-up) needs at most ~0.40 GB and
an offline one of 240 s ~0.34 GB, instead of ~8 GB and ~5 GB for a whole
hour. The outputs themselves (8 bytes per sample per force or variance
column) are kept whole.
Accuracy of the joins: the online estimators forget a wrong start through
their slowest modes, the 0.05 Hz drift corners and, when the sensor states a
zero-g offset, the 5.3 s memory of the offset estimate
(``estimators._offsets``), which ``akf``'s loose dummy stretches: on a 200 s
record in 30 s chunks its chunked force differs from
the one-shot force by up to ~5 N after 30 s of warm-up, ~0.6 N after 45 s
and ~0.03 N after 60 s (``uio``: 0.16, 0.02, 0.003 N), hence the 60 s. The
smoothers forget more slowly (``gplfm``'s nearly unobservable slow wander:
~1 N after 30 s, ~0.08 N after 60 s), hence their longer overlap.
``tests/test_estimate_chunks.py`` checks 0.25 N (1 % of a typical σ) for every
registered estimator.
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pantobench import userfiles
from pantobench.estimate import acceptance, input_checks, recommend
from pantobench.estimate import uncertainty as estimate_uncertainty
from pantobench.plant.validate import InputError
from pantobench.reporting.estimate_page import filtered_forces, render_report

DEFAULT_OUT = "reports/estimate"
#: Chunk length and warm-up overlap of :func:`estimate_chunked` (s).
DEFAULT_CHUNK_S = 120.0
DEFAULT_OVERLAP_S = 60.0
#: Warm-up and look-ahead of offline estimators' chunks (s), see the module docstring.
DEFAULT_OFFLINE_OVERLAP_S = 60.0
#: EN 50367 mean-force target for AC lines, Fm = a v² + b (v in km/h, N).
EN50367_AC = (0.00097, 70.0)
#: Relative disagreement allowed between the sensor's rate and the data's.
RATE_RTOL = 1e-3
#: Shortest record accepted (s): estimators need about 2 s to converge.
MIN_DURATION_S = 1.0
#: What to do with each channel's mean (module docstring).
MEAN_CHOICES = ("auto", "remove", "refuse")
#: Largest vertical speed of the pantograph's top masses (m/s) a record's mean
#: may come from: their uplift speeds in EN 50318 runs are a few tenths of m/s.
MEAN_V_MAX = 0.5
#: File that marks an output folder as written by this command.
MARKER = ".pantobench-estimate"
#: A fill longer than this (s) gets a warning with its measured effect.
FILL_WARN_S = 0.025
#: Seconds after a fill over which its effect is measured (and warm-up before it).
FILL_EFFECT_S = 2.0


# ------------------------------------------------------------------ inputs
@dataclass
class Job:
    """Validated inputs of one ``estimate`` run (nothing written yet).

    Attributes
    ----------
    recording : pantobench.userfiles.Recording
        The accelerations on a uniform grid.
    pantograph : plant.Pantograph
        The nominal model the estimators are fitted on.
    pantograph_source : str
        Preset name or TOML path as given.
    sensor : plant.sensors.Accelerometer or None
        The data sheet handed to ``fit`` (``None``: ideal sampler).
    sensor_source : str or None
        Its TOML path.
    prior_force, prior_source : float, str
        Prior mean force (N) and where it comes from (:func:`prior_force`).
    names : list of str
        Estimators to run.
    window : ndarray of bool
        Samples the statistics are taken over; ``window_s`` its first and
        last time (s).
    out : Path
        Output folder (not created yet).
    chunk_s, overlap_s, offline_overlap_s : float
        Chunking of :func:`estimate_chunked` (s), see the module docstring.
    notes : list of str
        Warnings about the input, printed and shown in the report.
    uncertainty, draws, draw_seed : calibration.ModelUncertainty or None, int, int
        The pantograph TOML's ``[uncertainty]`` and how many models to draw
        from it with which seed (:mod:`pantobench.estimate.uncertainty`).
    speed_kmh : float or None
        Train speed (``--speed``).
    recommendation : recommend.Recommendation or None
        The evidence read at that speed (:func:`recommend.recommend`).
    limits : acceptance.Limits or None
        EN 50367 limits (``--speed`` and ``--system``).
    input_warnings : list of str
        Clipping and dead channels (:mod:`pantobench.estimate.input_checks`).
    """

    recording: userfiles.Recording
    pantograph: object
    pantograph_source: str
    sensor: object
    sensor_source: str | None
    prior_force: float
    prior_source: str
    names: list
    window: np.ndarray
    window_s: tuple
    out: Path
    chunk_s: float = DEFAULT_CHUNK_S
    overlap_s: float = DEFAULT_OVERLAP_S
    offline_overlap_s: float = DEFAULT_OFFLINE_OVERLAP_S
    notes: list = field(default_factory=list)
    uncertainty: object = None  # calibration.ModelUncertainty from the TOML, see below
    draws: int = 0
    draw_seed: int = 0
    speed_kmh: float | None = None
    recommendation: object = None
    limits: object = None
    input_warnings: list = field(default_factory=list)

    @property
    def dt(self) -> float:
        """Sample time the estimators are fitted for (s)."""
        return self.sensor.dt if self.sensor is not None else self.recording.dt


def prior_force(pantograph, force: float | None = None, curve: str | None = None,
                speed_kmh: float | None = None) -> tuple[float, str]:
    """The prior mean contact force handed to the estimators, and where it comes from.

    Parameters
    ----------
    pantograph : plant.Pantograph
        Its ``static_force`` is the default.
    force : float, optional
        An explicit prior (N).
    curve : {"en50367-ac"}, optional
        EN 50367 AC target ``Fm = 0.00097 v² + 70`` N at ``speed_kmh``.
    speed_kmh : float, optional
        Train speed (km/h); used with ``curve`` (ignored otherwise).

    Returns
    -------
    (float, str)
    """
    if force is not None and curve is not None:
        raise InputError("give --prior-force or --prior, not both")
    if force is not None:
        if not np.isfinite(force):
            raise InputError(f"--prior-force must be a finite number of N, got {force!r}")
        return float(force), "--prior-force"
    if curve is not None:
        if curve != "en50367-ac":
            raise InputError(f"unknown --prior {curve!r} (known: en50367-ac)")
        if speed_kmh is None or not (np.isfinite(speed_kmh) and speed_kmh > 0):
            raise InputError(f"--prior en50367-ac needs --speed KMH > 0, got {speed_kmh!r}")
        a, b = EN50367_AC
        return a * speed_kmh**2 + b, f"EN 50367 AC: {a:g} v² + {b:g} N at {speed_kmh:g} km/h"
    return pantograph.static_force, f"static_force of pantograph {pantograph.name!r}"


def estimator_names(spec: str) -> list[str]:
    """Registered estimator names from ``"a,b"`` or ``"all"`` (unknown names: InputError)."""
    from pantobench import estimators
    from pantobench.plant.validate import choice

    if spec.strip() == "all":  # a broken plugin is warned about and left out
        return estimators.available()
    names = [s.strip() for s in spec.split(",") if s.strip()]
    if not names:
        raise InputError("--estimators is empty; give names or 'all'")
    for name in names:
        choice("estimator", name, estimators.names())
        estimators.get(name)  # a broken plugin named explicitly: one line, before any output
    return list(dict.fromkeys(names))


def _sensor(path, recording) -> tuple[object, str | None]:
    if path is None:
        return None, None
    sensor = userfiles.load_sensor(path)
    if abs(sensor.rate_hz / recording.rate_hz - 1.0) > RATE_RTOL:
        raise InputError(f"sensor rate {sensor.rate_hz:g} Hz ({path}) disagrees with the "
                         f"data's {recording.rate_hz:.6g} Hz ({recording.path})")
    return sensor, str(path)


def _window(recording, start, stop) -> tuple[np.ndarray, tuple]:
    t = recording.t
    lo = t[0] if start is None else float(start)
    hi = t[-1] if stop is None else float(stop)
    if not (np.isfinite(lo) and np.isfinite(hi)):
        raise InputError(f"--start/--stop must be finite, got {lo!r}, {hi!r}")
    if lo > t[-1] or hi < t[0]:
        raise InputError(f"--start/--stop {lo:g}..{hi:g} s lie outside the record "
                         f"({t[0]:g} to {t[-1]:g} s)")
    if lo >= hi:
        raise InputError(f"--start {lo:g} s must be before --stop {hi:g} s")
    mask = (t >= lo) & (t <= hi)
    if mask.sum() < 2:
        raise InputError(f"--start/--stop {lo:g}..{hi:g} s select fewer than 2 samples")
    return mask, (float(t[mask][0]), float(t[mask][-1]))


def _out_dir(path, force: bool = False) -> Path:
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {str(out)!r} exists and is not a folder")
    if (out.is_dir() and not force and not (out / MARKER).exists()
            and any(out.iterdir())):
        raise InputError(f"--out {str(out)!r} is not empty and was not written by "
                         "pantobench estimate; give an empty or new folder, or --force")
    return out


def _positive(name: str, value: float) -> float:
    if not (np.isfinite(value) and value > 0):
        raise InputError(f"{name} must be a number > 0, got {value!r}")
    return float(value)


def prepare(args) -> Job:
    """Validate every input of ``args`` (the parsed command line); writes nothing."""
    chunk_s = _positive("--chunk", args.chunk)
    for flag, value in (("--overlap", args.overlap), ("--offline-overlap", args.offline_overlap)):
        if not (np.isfinite(value) and value >= 0):
            raise InputError(f"{flag} must be a number >= 0, got {value!r}")
    names = estimator_names(args.estimators)
    rec = userfiles.read_recording(args.acc_file, userfiles.parse_columns(args.columns),
                                   rate_hz=args.rate, g=args.g, fill=args.fill,
                                   max_fill=args.max_fill,
                                   time_unit=getattr(args, "time_unit", None))
    rec, mean_note = remove_means(rec, getattr(args, "mean", "auto"))
    if rec.n * rec.dt < MIN_DURATION_S:
        raise InputError(f"{rec.path}: record is {rec.n * rec.dt:g} s long; need at least "
                         f"{MIN_DURATION_S:g} s (estimators converge in about 2 s)")
    pan = userfiles.resolve_pantograph(args.pantograph)
    sensor, sensor_source = _sensor(args.sensor, rec)
    force, source = prior_force(pan, args.prior_force, args.prior, args.speed)
    window, window_s = _window(rec, args.start, args.stop)
    job = Job(recording=rec, pantograph=pan, pantograph_source=str(args.pantograph),
              sensor=sensor, sensor_source=sensor_source, prior_force=force,
              prior_source=source, names=names, window=window, window_s=window_s,
              out=_out_dir(args.out, getattr(args, "force", False)), chunk_s=chunk_s,
              overlap_s=float(args.overlap), offline_overlap_s=float(args.offline_overlap))
    job.notes.append(mean_note)
    job.uncertainty = estimate_uncertainty.load_uncertainty(args.pantograph, pan)
    job.draws = estimate_uncertainty.check_draws(
        getattr(args, "draws", estimate_uncertainty.DEFAULT_DRAWS))
    job.draw_seed = getattr(args, "draw_seed", estimate_uncertainty.DEFAULT_DRAW_SEED)
    _conditions(job, args)
    job.input_warnings = input_checks.input_warnings(rec)
    job.notes += job.input_warnings
    return job


def _conditions(job: Job, args) -> None:
    """Speed, evidence and EN 50367 system of ``args`` into ``job`` (checked, nothing written)."""
    speed, system = args.speed, getattr(args, "system", None)
    evidence = getattr(args, "evidence", None)
    if speed is None:
        for flag, value in (("--system", system), ("--evidence", evidence)):
            if value is not None:
                raise InputError(f"{flag} needs --speed KMH (the train speed of the record)")
        return
    if not (np.isfinite(speed) and speed > 0):
        raise InputError(f"--speed must be a number of km/h > 0, got {speed!r}")
    job.speed_kmh = float(speed)
    job.recommendation = recommend.recommend(recommend.load_evidence(evidence), speed)
    if system is not None:
        job.limits = acceptance.limits(system, speed)


def mean_bound(rec) -> float:
    """Largest channel mean a true acceleration can have over the record (m/s²)."""
    return 2.0 * MEAN_V_MAX / (rec.n * rec.dt)


def remove_means(rec, policy: str = "auto"):
    """The recording with gravity and offsets removed per ``policy``, and the note saying so.

    Parameters
    ----------
    rec : pantobench.userfiles.Recording
        As read.
    policy : {"auto", "remove", "refuse"}
        ``"auto"``: remove the channel means if either exceeds
        :func:`mean_bound`; ``"remove"``: always; ``"refuse"``: InputError
        if either exceeds it (module docstring).

    Returns
    -------
    (Recording, str)
    """
    from dataclasses import replace

    if policy not in MEAN_CHOICES:
        raise InputError(f"--mean must be one of {', '.join(MEAN_CHOICES)}, got {policy!r}")
    means = rec.acc.mean(axis=0)
    bound = mean_bound(rec)
    text = ", ".join(f"{role} {m:.4g} m/s²" for role, m in zip(("frame", "head"), means,
                                                                 strict=True))
    big = [role for role, m in zip(("frame", "head"), means, strict=True) if abs(m) > bound]
    why = (f"more than a true acceleration averages over {rec.n * rec.dt:g} s "
           f"({bound:.3g} m/s²)")
    if big and policy == "refuse":
        raise InputError(f"{rec.path}: channel means {text}: the {' and '.join(big)} channel "
                         f"mean is {why}: gravity or an offset; remove it, or use --mean auto")
    if policy == "remove" or big:
        return (replace(rec, acc=rec.acc - means),
                f"note: removed each channel's mean ({text}"
                f"{'; ' + why if big else ''}): gravity and offsets; the force's mean comes "
                "from the prior")
    return rec, f"note: channel means kept ({text}: within {bound:.3g} m/s², real motion)"


# -------------------------------------------------------------- estimation
@dataclass
class EstimatorRun:
    """One estimator's output on the record and what produced it.

    Attributes
    ----------
    name, source : str
        Registry name and origin (``builtin``, ``plugin:<dist>``, ``runtime``).
    params, tags : dict
        ``get_params()`` of the fitted estimator and its class tags.
    force : ndarray, shape (n,)
        Estimated contact force (N).
    variance : ndarray, shape (n,) or None
        Posterior variance of the force (N²) where the estimator gives one.
    fit_s, estimate_s : float
        Wall time of the fit (or of reading it from the cache) and of the
        chunked estimate (s).
    fitted : estimators.ForceEstimator or None
        The fitted estimator (its tuned design is reused on drawn models).
    fit_cached : bool
        Whether the fit came from the fit cache (:func:`studies.runcache.cached_fit`).
    fill_effects : list of (int, int, float)
        :func:`fill_effects`: measured effect of each long fill (N).
    """

    name: str
    source: str
    params: dict
    tags: dict
    force: np.ndarray
    variance: np.ndarray | None
    fit_s: float
    estimate_s: float
    fitted: object = None
    fit_cached: bool = False
    fill_effects: list = field(default_factory=list)


def _bounds(n: int, chunk: int) -> np.ndarray:
    """Chunk edges: ``ceil(n / chunk)`` chunks of (nearly) equal length."""
    count = max(1, int(np.ceil(n / chunk)))
    return np.linspace(0, n, count + 1).round().astype(int)


def estimate_chunked(est, acc: np.ndarray, static_force: float, chunk: int, overlap: int,
                     lookahead: int = 0) -> tuple[np.ndarray, np.ndarray | None]:
    """Run a fitted estimator over ``acc`` in overlapping chunks.

    Parameters
    ----------
    est : estimators.ForceEstimator
        Fitted.
    acc : ndarray, shape (n, 2)
        The whole record.
    static_force : float
        Prior mean force (N).
    chunk : int
        Samples kept from each call.
    overlap : int
        Samples before each chunk run as a discarded warm-up.
    lookahead : int
        Samples after each chunk run and discarded (offline estimators).

    Returns
    -------
    force : ndarray, shape (n,)
    variance : ndarray, shape (n,) or None
    """
    n = acc.shape[0]
    force = np.empty(n)
    variance = None  # NaN where a chunk gave none: never uninitialised memory
    edges = _bounds(n, chunk)
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        lo, hi = max(0, a - overlap), min(n, b + lookahead)
        out = est.estimate(acc[lo:hi], static_force)
        force[a:b] = out.force[a - lo:b - lo]
        if out.variance is not None:
            if variance is None:
                variance = np.full(n, np.nan)
            variance[a:b] = out.variance[a - lo:b - lo]
        del out  # the chunk's states: memory stays bounded by one chunk
    return force, variance


def run_estimator(name: str, job: Job) -> EstimatorRun:
    """Fit estimator ``name`` on the job's pantograph and sensor and run it over the record.

    The fit comes from the fit cache the studies use (:mod:`studies.runcache`,
    keyed by class, parameters, pantograph, dt, sensor and code) when an
    earlier call or study made it; classes registered at runtime are always
    fitted.

    Parameters
    ----------
    name : str
        Registry name (default parameters).
    job : Job
        The validated inputs.

    Returns
    -------
    EstimatorRun
    """
    from pantobench import estimators
    from pantobench.studies.runcache import cached_fit

    cls = estimators.get(name)
    t0 = time.perf_counter()
    # the studies' fit cache: the same pantograph, sensor and parameters are fitted once
    est, cached = cached_fit(cls, {}, job.pantograph, job.dt, job.sensor)
    fit_s = time.perf_counter() - t0
    tags = cls.all_tags()
    overlap = int(round((job.overlap_s if tags["online"] else job.offline_overlap_s) / job.dt))
    t0 = time.perf_counter()
    force, variance = estimate_chunked(est, job.recording.acc, job.prior_force,
                                       chunk=max(2, int(round(job.chunk_s / job.dt))),
                                       overlap=overlap,
                                       lookahead=0 if tags["online"] else overlap)
    estimate_s = time.perf_counter() - t0
    return EstimatorRun(name=name, source=estimators.source(name), params=est.get_params(),
                        tags=tags, force=force, variance=variance, fit_s=fit_s,
                        estimate_s=estimate_s, fitted=est, fit_cached=cached,
                        fill_effects=fill_effects(est, job))


def fill_effects(est, job: Job) -> list[tuple[int, int, float]]:
    """Measured effect of each fill longer than :data:`FILL_WARN_S` on one estimate.

    The record around the run (:data:`FILL_EFFECT_S` before and after, plus
    the estimator's warm-up) is estimated again with the run held at its last
    good sample instead of interpolated; the effect is the largest difference
    of the two estimates after the run, where a correct fill would leave none.

    Parameters
    ----------
    est : estimators.ForceEstimator
        Fitted.
    job : Job
        The record and its fills.

    Returns
    -------
    list of (int, int, float)
        ``(start, stop, max |ΔP| in N)`` per long run.
    """
    rec, out = job.recording, []
    n_warn = FILL_WARN_S / job.dt
    span = int(round(FILL_EFFECT_S / job.dt))
    online = est.all_tags()["online"]
    warm = int(round((job.overlap_s if online else job.offline_overlap_s) / job.dt))
    for a, b in rec.fill_runs:
        if b - a <= n_warn:
            continue
        lo, hi = max(0, a - span - warm), min(rec.n, b + span + (0 if online else warm))
        seg = rec.acc[lo:hi]
        held = seg.copy()
        held[a - lo:b - lo] = rec.acc[a - 1]
        p1 = est.estimate(seg, job.prior_force).force
        p2 = est.estimate(held, job.prior_force).force
        after = slice(b - lo, min(hi, b + span) - lo)
        out.append((a, b, float(np.max(np.abs(p1[after] - p2[after]), initial=0.0))))
    return out


# ------------------------------------------------------------------ outputs
#: Rows of ``force.csv`` formatted per block: bounds the text buffer, not the result.
CSV_BLOCK_ROWS = 100_000


def force_columns(runs: list[EstimatorRun]) -> list[tuple[str, np.ndarray]]:
    """The estimate columns of ``force.csv``: ``P_<name>_N`` and ``var_<name>_N2``."""
    cols = []
    for r in runs:
        cols.append((f"P_{r.name}_N", r.force))
        if r.variance is not None:
            cols.append((f"var_{r.name}_N2", r.variance))
    return cols


def write_force_csv(fh, t: np.ndarray, runs: list[EstimatorRun],
                    filled: np.ndarray | None = None) -> None:
    """Write ``force.csv`` to the text file ``fh``, block by block.

    Forces with 17 significant digits (``%.17g``: every float64 reads back
    exactly), time with 15; ``np.savetxt`` per block is ~4x faster than
    ``DataFrame.to_csv`` and never copies the whole table.

    Parameters
    ----------
    fh : text file
        Open for writing.
    t : ndarray, shape (n,)
        Sample times (s).
    runs : list of EstimatorRun
        The estimates, columns in this order.
    filled : ndarray of bool, shape (n,), optional
        Interpolated samples: the ``filled`` column (1) (default: none).
    """
    cols = force_columns(runs)
    mark = np.zeros(t.size) if filled is None else np.asarray(filled, dtype=float)
    fh.write(",".join(["t_s", "filled"] + [name for name, _ in cols]) + "\n")
    fmt = ["%.15g", "%d"] + ["%.17g"] * len(cols)
    for a in range(0, t.size, CSV_BLOCK_ROWS):
        b = min(t.size, a + CSV_BLOCK_ROWS)
        block = np.column_stack([t[a:b], mark[a:b]] + [values[a:b] for _, values in cols])
        np.savetxt(fh, block, fmt=fmt, delimiter=",")


def statistics_table(runs: list[EstimatorRun], job: Job, filtered: np.ndarray | None = None):
    """``statistics.csv`` as a DataFrame: EN 50317 statistics of each estimate, and more.

    Numbers only (no timings), so the same inputs give the same file.

    Parameters
    ----------
    runs : list of EstimatorRun
        The estimates.
    job : Job
        Gives the sample time, the window, the prior, the recommendation and
        the EN 50367 limits.
    filtered : ndarray, shape (n, k), optional
        The 20 Hz low-passed estimates (computed when not given).

    Returns
    -------
    pandas.DataFrame
        One row per estimator: ``mean_N``, ``std_N``, ``stat_max_N``,
        ``stat_min_N``, ``max_N``, ``min_N``, ``kurtosis``,
        ``loss_of_contact_pct``, the window and ``prior_force_N``; with a
        recommendation ``recommended`` (the role the study names it best
        for, else empty), ``study_role``, ``study_p95`` and the consensus
        check's ``consensus_rms_N``, ``consensus_bound_N``,
        ``consensus_flag``; with EN 50367 limits the columns of
        :func:`acceptance.evaluate`.
    """
    import pandas as pd

    from pantobench.estimators.scoring import statistics

    rows = []
    for r in runs:
        st = statistics(r.force, job.dt, window=job.window).as_dict()
        row = {"estimator": r.name, **{_stat_column(k): v for k, v in st.items()},
               "window_start_s": job.window_s[0], "window_stop_s": job.window_s[1],
               "prior_force_N": job.prior_force}
        if job.limits is not None:
            row.update(acceptance.evaluate(st["mean"], st["std"], st["max"], job.limits))
        rows.append(row)
    table = pd.DataFrame(rows)
    rec = job.recommendation
    if rec is not None:
        if filtered is None:
            filtered = filtered_forces(runs, job.dt)
        best = {p.best: role for role, p in rec.picks.items()}
        checks = recommend.consensus(filtered, [r.name for r in runs], job.window, rec.p95,
                                     job.dt)
        table["recommended"] = [best.get(r.name, "") for r in runs]
        table["study_role"] = [rec.role_of.get(r.name, "") for r in runs]
        for key in ("study_p95", "consensus_rms_N", "consensus_bound_N", "consensus_flag",
                    "consensus_note"):
            table[key] = [c[key] for c in checks]
    return table


def _stat_column(key: str) -> str:
    return key if key in ("kurtosis", "loss_of_contact_pct") else f"{key}_N"


def write_outputs(job: Job, runs: list[EstimatorRun], versions: dict) -> list[Path]:
    """Write ``force.csv``, ``statistics.csv`` and ``index.html`` atomically into ``job.out``."""
    from pantobench.plant.io import atomic_write

    filtered = filtered_forces(runs, job.dt)
    stats = statistics_table(runs, job, filtered)
    html = render_report(job, runs, stats, versions, filtered=filtered)
    rec = job.recording
    atomic_write(job.out / MARKER, lambda fh: fh.write("written by pantobench estimate\n"),
                 mode="w")
    return [
        atomic_write(job.out / "force.csv",
                     lambda fh: write_force_csv(fh, rec.t, runs, rec.filled_mask), mode="w"),
        atomic_write(job.out / "statistics.csv", lambda fh: stats.to_csv(fh, index=False),
                     mode="w"),
        atomic_write(job.out / "index.html", lambda fh: fh.write(html), mode="w"),
    ]


def versions() -> dict[str, str]:
    """Versions of Python, pantobench and the numerical libraries, for the report."""
    import platform
    from importlib import metadata

    out = {"python": platform.python_version()}
    for dist in ("pantobench", "numpy", "scipy", "pandas", "matplotlib", "seaborn"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = "not installed"
    return out


# --------------------------------------------------------------- the command
def _describe(job: Job) -> list[str]:
    rec = job.recording
    cols = ", ".join(f"{k}={v}" for k, v in rec.columns.items() if v is not None)
    lines = [f"{rec.path}: {rec.n} samples at {rec.rate_hz:g} Hz "
             f"({rec.n * rec.dt:g} s), units {rec.units}",
             f"columns: {cols}" + (f" (guessed: {', '.join(rec.guessed)}; override with "
                                   "--columns)" if rec.guessed else "")]
    lines += rec.filled
    lines.append(f"pantograph: {job.pantograph.name} ({job.pantograph.n} masses, "
                 f"F0 {job.pantograph.static_force:g} N)")
    lines.append(f"sensor: {job.sensor_source}" if job.sensor is not None else
                 "sensor: none given; estimators assume an ideal sampler (no anti-alias "
                 "filter; noise from each estimator's own parameters)")
    lines.append(f"prior mean force: {job.prior_force:.2f} N ({job.prior_source})")
    rec = job.recommendation
    if rec is not None:
        lines.append(f"evidence: {rec.evidence.source}; {rec.cell.reason}")
        lines += [f"  {role}: {pick.sentence}" for role, pick in rec.picks.items()]
    if job.limits is not None:
        lines.append(f"EN 50367 acceptance: {job.limits.label}")
    return lines


def run(args) -> int:
    """Carry out ``pantobench estimate`` for parsed ``args``; returns the exit status."""
    job = prepare(args)
    for line in _describe(job):
        print(line)
    for note in job.notes:
        print(note, file=sys.stderr)
    from pantobench.studies.runner import one_blas_thread

    runs = []
    with one_blas_thread():  # small-matrix work: one thread per process, as the study workers
        for name in job.names:
            runs.append(run_estimator(name, job))
            r = runs[-1]
            print(f"  {name:<16} fit {r.fit_s:7.2f} s{' (cached)' if r.fit_cached else '':9}"
                  f"   estimate {r.estimate_s:7.2f} s")
            for a, b, effect in r.fill_effects:
                note = (f"warning: {name}: the fill of samples {a}..{b - 1} "
                        f"({(b - a) * job.dt:g} s) moves the estimate by up to {effect:.3g} N "
                        f"in the {FILL_EFFECT_S:g} s after it (against holding the last sample)")
                job.notes.append(note)
                print(note, file=sys.stderr)
        paths = write_outputs(job, runs, versions())
        if job.uncertainty is not None:
            print(f"model uncertainty: {job.draws} models drawn from [uncertainty] (seed "
                  f"{job.draw_seed})")
            uruns = estimate_uncertainty.run_draws(job, runs, job.uncertainty, job.draws,
                                                   job.draw_seed)
            paths += estimate_uncertainty.write(job, uruns, job.draws, job.draw_seed,
                                                job.pantograph_source)
    for path in paths:
        print(f"wrote {path}")
    return 0


def _float(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``estimate`` subcommand to ``subparsers`` (``func=run``)."""
    p = subparsers.add_parser(
        "estimate", help="estimate the contact force from your own acceleration recording",
        description="Estimate the contact force from a recording of the accelerations of the "
        "two top masses (frame-side, head) with every requested estimator; writes force.csv, "
        "statistics.csv and index.html.")
    p.add_argument("acc_file", metavar="ACC_FILE",
                   help="recording: .csv (header row) or .npz; .parquet only with pyarrow")
    p.add_argument("--pantograph", required=True, metavar="NAME|FILE.toml",
                   help="preset name or a TOML file with masses, stiffness, damping (frame to "
                   "head), static_force")
    p.add_argument("--sensor", metavar="FILE.toml",
                   help="accelerometer data sheet (rate_hz, [antialias], noise_rms); without "
                   "it the estimators assume an ideal sampler")
    p.add_argument("--estimators", default="all", metavar="a,b|all",
                   help="estimator names, comma-separated, or all (default)")
    prior = p.add_mutually_exclusive_group()
    prior.add_argument("--prior-force", type=_float, metavar="N",
                       help="prior mean contact force (default: the pantograph's static_force)")
    prior.add_argument("--prior", choices=["en50367-ac"],
                       help="prior from the EN 50367 AC curve 0.00097 v² + 70 N (needs --speed)")
    p.add_argument("--speed", type=_float, metavar="KMH",
                   help="train speed: the --prior curve's speed, the study cell the "
                   "recommendation is read from and, with --system, the EN 50367 limits")
    p.add_argument("--system", choices=list(acceptance.SYSTEMS),
                   help="power supply system for the EN 50367 acceptance (needs --speed)")
    p.add_argument("--evidence", metavar="DIR|verdict.csv",
                   help="a study's output folder or verdict.csv the recommendation is read "
                   "from (default: the shipped robustness study's; needs --speed)")
    p.add_argument("--columns", metavar="t=...,a_frame=...,a_head=...",
                   help="column names of time, frame-side and head acceleration (default: "
                   "guessed from common names)")
    p.add_argument("--rate", type=_float, metavar="HZ",
                   help="sample rate; required without a time column")
    p.add_argument("--g", action="store_true", help="accelerations are in g (x 9.80665)")
    p.add_argument("--time-unit", choices=list(userfiles.TIME_UNITS),
                   help="unit of the time column (default: ms if its name ends in ms, else s)")
    p.add_argument("--mean", choices=MEAN_CHOICES, default="auto",
                   help="auto (default): subtract the channel means when one is larger than "
                   f"motion allows (2 x {MEAN_V_MAX:g} m/s / record length: gravity, offsets); "
                   "remove: always; refuse: stop instead")
    p.add_argument("--fill", choices=userfiles.FILL_CHOICES, default="none",
                   help="none: NaNs and time gaps are errors (default); interpolate: fill runs "
                   "of up to --max-fill missing samples linearly, reported")
    p.add_argument("--max-fill", type=int, default=userfiles.DEFAULT_MAX_FILL, metavar="N",
                   help=f"longest run --fill interpolate fills (default "
                   f"{userfiles.DEFAULT_MAX_FILL} samples)")
    p.add_argument("--start", type=_float, metavar="S", help="statistics from this time (s)")
    p.add_argument("--stop", type=_float, metavar="S", help="statistics up to this time (s)")
    p.add_argument("--chunk", type=_float, default=DEFAULT_CHUNK_S, metavar="S",
                   help=f"chunk length for long records (default {DEFAULT_CHUNK_S:g} s)")
    p.add_argument("--overlap", type=_float, default=DEFAULT_OVERLAP_S, metavar="S",
                   help=f"discarded warm-up before each chunk (default {DEFAULT_OVERLAP_S:g} s)")
    p.add_argument("--offline-overlap", type=_float, default=DEFAULT_OFFLINE_OVERLAP_S,
                   metavar="S", help="warm-up and look-ahead of offline estimators' chunks "
                   f"(default {DEFAULT_OFFLINE_OVERLAP_S:g} s)")
    p.add_argument("--draws", type=int, default=estimate_uncertainty.DEFAULT_DRAWS, metavar="N",
                   help="models drawn from the pantograph TOML's [uncertainty] (default "
                   f"{estimate_uncertainty.DEFAULT_DRAWS})")
    p.add_argument("--draw-seed", type=int, default=estimate_uncertainty.DEFAULT_DRAW_SEED,
                   metavar="N", help="seed of those draws (default "
                   f"{estimate_uncertainty.DEFAULT_DRAW_SEED})")
    p.add_argument("--out", default=DEFAULT_OUT, metavar="DIR",
                   help=f"output folder (default {DEFAULT_OUT}/); a non-empty folder is "
                   "refused unless this command wrote it")
    p.add_argument("--force", action="store_true",
                   help="write into a non-empty --out that this command did not write")
    p.set_defaults(func=run)
    return p
