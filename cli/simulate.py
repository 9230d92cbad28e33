"""``pantobench simulate``: one coupled run, its EN 50317 statistics and optional files."""

from __future__ import annotations

from pantobench.cli._args import catenaries, pantographs, speed
from pantobench.plant.validate import InputError


def add_parser(sub) -> None:
    """Add the ``simulate`` subcommand to ``sub``.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The top-level subparsers.
    """
    sim = sub.add_parser("simulate", help="one coupled run and its EN 50317 statistics")
    sim.add_argument("--catenary", default="en50318-2002", metavar="NAME",
                     help=f"catenary preset, one of {', '.join(catenaries())} "
                     "(default en50318-2002)")
    sim.add_argument("--pantograph", default="en50318-2mass", metavar="NAME|FILE.toml",
                     help=f"pantograph preset, one of {', '.join(pantographs())}, or a "
                     "pantograph TOML file (default en50318-2mass)")
    sim.add_argument("--speed", type=speed, required=True, metavar="KMH",
                     help="train speed in km/h")
    sim.add_argument("--model", choices=["modal", "fe"], default="modal",
                     help="catenary solver: modal (fast, default) or fe (the FE oracle)")
    sim.add_argument("--mode", choices=["replay", "coupled"], default="coupled",
                     help="coupled: this pantograph runs under the catenary; replay: the "
                     "EN 50318 reference pantograph's force drives it")
    sim.add_argument("--dt", type=float, default=1.0e-3, help="time step in s (default 0.001)")
    sim.add_argument("--seed", type=int, default=0, help="sensor noise seed (integer, default 0)")
    sim.add_argument("--out", metavar="FILE", help="write the run record (.csv or .npz)")
    sim.add_argument("--sensor-out", metavar="FILE",
                     help="write the measured accelerations and true force (.csv or .npz)")
    sim.set_defaults(func=run)


def run(args) -> int:
    """Run the simulation and print its statistics; write the requested files.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed ``simulate`` options.

    Returns
    -------
    int
    """
    from pantobench.estimators.scoring import statistics
    from pantobench.plant import Catenary
    from pantobench.plant.drive import simulate
    from pantobench.userfiles import resolve_pantograph

    for flag, value in (("--out", args.out), ("--sensor-out", args.sensor_out)):
        if value and not value.lower().endswith((".csv", ".npz")):
            raise InputError(f"{flag} must end in .csv or .npz, got {value!r}")
    cat = Catenary.preset(args.catenary)
    pan = resolve_pantograph(args.pantograph)
    record, data = simulate(cat, pan, args.speed, mode=args.mode, model=args.model,
                            dt=args.dt, seed=args.seed)
    st = statistics(record.contact_force, record.dt, window=record.in_window)
    print(f"{cat.name} / {record.pantograph} at {args.speed:g} km/h ({args.model} model), "
          f"window {record.window[0]:g}-{record.window[1]:g} m, 20 Hz low-pass")
    for key, value in st.as_dict().items():
        print(f"  {key:<20} {value:10.2f}")
    print(f"  {'uplift_support_mm':<20} {1000 * record.max_support_uplift():10.2f}")
    print(f"  {'dropper_slack_events':<20} {record.dropper_slack_events():10d}")
    if args.out:
        print(f"wrote {record.save(args.out)}")
    if args.sensor_out:
        print(f"wrote {save_measurement(data, args.sensor_out)}")
    return 0


def save_measurement(data, path):
    """Write measured accelerations and the true force atomically (.csv or .npz).

    Parameters
    ----------
    data : pantobench.plant.drive.EstimationData
        What :func:`pantobench.plant.drive.simulate` measured.
    path : path-like
        Target file; its suffix picks the format.

    Returns
    -------
    pathlib.Path
    """
    from pathlib import Path

    import numpy as np
    import pandas as pd

    from pantobench.plant.io import atomic_write

    path = Path(path)
    cols = {"t_s": data.t, "acc_1_m_s2": data.acc[:, 0], "acc_2_m_s2": data.acc[:, 1],
            "force_true_N": data.force, "in_window": data.in_window}
    if path.suffix.lower() == ".csv":
        return atomic_write(path, lambda fh: pd.DataFrame(cols).to_csv(fh, index=False),
                            mode="w")
    return atomic_write(path, lambda fh: np.savez_compressed(
        fh, static_force=data.static_force, dt=data.dt, **cols))
