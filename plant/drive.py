"""What an estimator is scored on: the two ways to drive an estimation pantograph.

* ``replay`` (the seed method's own procedure): the contact force of a coupled
  run (reference pantograph under the catenary) drives the estimation
  pantograph, whose accelerations the sensors then measure.
* ``coupled``: the estimation pantograph itself runs under the catenary.

Either way the accelerometer model turns the true accelerations of the two top
masses into what an estimator gets, and the true force is picked at the same
instants.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pantobench.plant import validate as check
from pantobench.plant.catenary import Catenary
from pantobench.plant.coupled import run
from pantobench.plant.pantograph import Pantograph
from pantobench.plant.record import RunRecord
from pantobench.plant.sensors import Accelerometer
from pantobench.plant.validate import InputError


@dataclass(frozen=True)
class EstimationData:
    """Measured accelerations with the truth at the same instants.

    Attributes
    ----------
    t, acc : ndarray (n,), (n, 2)
        Sample times (s) and measured accelerations of the two top masses.
    force : ndarray (n,)
        True contact force at the sample times (N).
    states : ndarray (n, 2N)
        True pantograph states at the sample times.
    dt : float
        Sample time (s).
    static_force : float
        F0 of the estimation pantograph (the prior handed to estimators).
    in_window : ndarray (n,) of bool
        Samples in the report window (central spans).
    mode : str
        ``"replay"`` or ``"coupled"``.
    start_s : float
        Time of the first sample after the run's first sample (s): 0.0 unless
        the logger was switched on mid-run (``measure(..., start=...)``).
    """

    t: np.ndarray
    acc: np.ndarray
    force: np.ndarray
    states: np.ndarray
    dt: float
    static_force: float
    in_window: np.ndarray
    mode: str
    start_s: float = 0.0


def window_start_s(record: RunRecord) -> float:
    """Time of the first report-window sample, in seconds after the run's first sample.

    Lets a caller switch the logger on a set time before the window, e.g.
    ``measure(..., start=window_start_s(record) - 2.0)``.

    Parameters
    ----------
    record : RunRecord
        A coupled run.

    Returns
    -------
    float
        ``t`` of the first sample with ``in_window`` minus ``t[0]`` (s).
    """
    inside = np.flatnonzero(record.in_window)
    if inside.size == 0:
        raise InputError(f"record has no sample in its report window {record.window!r}")
    return float(record.t[inside[0]] - record.t[0])


def _scalar(name: str, value, unit: str) -> float:
    """A finite real scalar, or a one-line ValueError naming ``name``."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number in {unit}, got {value!r}") from None
    if arr.ndim != 0:
        raise InputError(f"{name} must be a scalar in {unit}, got {value!r}")
    return float(check.finite_array(name, arr))


def _start_index(record: RunRecord, start, start_position) -> int:
    """Truth index of the first kept sample for ``start`` (s) or ``start_position`` (m)."""
    if start is not None and start_position is not None:
        raise InputError(f"give start or start_position, not both (got start={start!r}, "
                         f"start_position={start_position!r})")
    if start is None and start_position is None:
        return 0
    if start is not None:
        s = _scalar("start", start, "seconds")
        duration = float(record.t[-1] - record.t[0])
        if not 0.0 <= s <= duration:
            raise InputError(f"start {s!r} s lies outside the run (0 to {duration:g} s)")
        # first truth instant at or after start; 1e-6 of a step absorbs round-off in t
        i0 = int(np.searchsorted(record.t - record.t[0], s - 1e-6 * record.dt))
    else:
        s = _scalar("start_position", start_position, "metres")
        x0, x1 = float(record.x[0]), float(record.x[-1])
        if not x0 <= s <= x1:
            raise InputError(f"start_position {s!r} m lies outside the run "
                             f"({x0:g} to {x1:g} m)")
        step = float(record.x[1] - record.x[0]) if record.x.size > 1 else 0.0
        i0 = int(np.searchsorted(record.x, s - 1e-6 * step))
    inside = np.flatnonzero(record.in_window)
    if inside.size and i0 >= inside[0]:
        what = f"start {s!r} s" if start is not None else f"start_position {s!r} m"
        raise InputError(f"{what} is at or after the beginning of the report window "
                         f"({window_start_s(record):g} s, {record.window[0]:g} m): the window "
                         "must follow the start")
    return min(i0, record.t.size - 1)


def measure(record: RunRecord, pantograph: Pantograph, sensor: Accelerometer, rng,
            mode: str = "replay", start: float | None = None, *,
            start_position: float | None = None) -> EstimationData:
    """Sensor data for ``pantograph`` from a coupled-run ``record``.

    Parameters
    ----------
    record : RunRecord
        The coupled run (its contact force and, in coupled mode, its states).
    pantograph : Pantograph
        The estimation pantograph.
    sensor : Accelerometer
        The accelerometers on its two top masses.
    rng : int, numpy.random.SeedSequence or numpy.random.Generator
        Source of the sensor noise (see :meth:`Accelerometer.measure`).
    mode : {"replay", "coupled"}
        ``"replay"``: the record's contact force drives ``pantograph``;
        ``"coupled"``: the record must come from ``pantograph`` itself.
    start : float, optional
        Switch the logger on mid-run, ``start`` seconds after the run's first
        sample (the first truth instant at or after it); before the report
        window. Default: record from the first sample.
    start_position : float, optional
        The same, given as the position along the line (m) at which the
        logger is switched on; exclusive with ``start``.

    Returns
    -------
    EstimationData
        Starting with the pantograph in motion at the switch-on instant.

    Notes
    -----
    A mid-run start changes only which samples are kept: the pantograph is
    driven (replay) or was run (coupled) from the run's first sample, and the
    sensor's anti-alias filter runs on the whole truth, as an analogue front
    end powered before the logger is switched on. Truth force, states and
    window are sliced at the same instants. Sensor noise is drawn for the
    kept samples only, so for a given seed the k-th kept sample gets the same
    noise draw whatever ``start`` is (the noise sequence is tied to the
    record's sample number, not to the instant along the line).
    """
    check.choice("drive mode", mode, ("replay", "coupled"))
    i0 = _start_index(record, start, start_position)
    if mode == "replay":
        states, acc = pantograph.replay(record.dt, record.contact_force)
    else:
        if record.pantograph != pantograph.name:
            raise InputError(f"coupled mode needs a record of pantograph {pantograph.name!r}, "
                             f"got one of {record.pantograph!r}")
        states, acc = record.panto_states, record.acc
    rec = sensor.measure(record.t, acc, rng, start_index=i0)
    return EstimationData(
        t=rec.t, acc=np.array(rec.acc), force=rec.pick(record.contact_force),
        states=rec.pick(states), dt=rec.dt, static_force=pantograph.static_force,
        in_window=rec.pick(record.in_window).astype(bool), mode=mode,
        start_s=float(rec.t[0] - record.t[0]),
    )


def simulate(catenary: Catenary, pantograph: Pantograph, speed_kmh: float, *,
             mode: str = "replay", reference: Pantograph | None = None,
             sensor: Accelerometer | None = None, seed: int = 0, model: str = "modal",
             dt: float = 1.0e-3, start: float | None = None,
             start_position: float | None = None) -> tuple[RunRecord, EstimationData]:
    """Coupled run plus measurement in one call.

    Parameters
    ----------
    catenary : Catenary
        The line.
    pantograph : Pantograph
        The estimation pantograph.
    speed_kmh : float
        Train speed (km/h).
    mode : {"replay", "coupled"}
        In replay mode the coupled run uses ``reference`` and its force drives
        ``pantograph``; in coupled mode ``pantograph`` itself runs.
    reference : Pantograph, optional
        Pantograph of the coupled run in replay mode; default the EN 50318
        reference pantograph ``en50318-2mass``.
    sensor : Accelerometer, optional
        Default ``Accelerometer()``.
    seed : int
        Seed of the sensor noise.
    model : {"modal", "fe"}
        Catenary solver of the coupled run.
    dt : float
        Time step of the coupled run (s).
    start, start_position : float, optional
        Mid-run switch-on of the logger, passed to :func:`measure`.

    Returns
    -------
    record : RunRecord
        The coupled run.
    data : EstimationData
        What an estimator gets.
    """
    check.choice("drive mode", mode, ("replay", "coupled"))
    sensor = Accelerometer() if sensor is None else sensor
    if mode == "replay":
        source = Pantograph.preset("en50318-2mass") if reference is None else reference
    else:
        source = pantograph
    record = run(catenary, source, speed_kmh, model=model, dt=dt)
    data = measure(record, pantograph, sensor, np.random.default_rng(seed), mode=mode,
                   start=start, start_position=start_position)
    return record, data
