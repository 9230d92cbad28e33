"""The ``pantobench`` command line.

Every failure of user input ends with a one-line ``error: ...`` on stderr and
exit status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import sys


def _cmd_estimators_list(args) -> int:
    import estimators

    rows = []
    for name in estimators.names():
        try:
            cls = estimators.get(name)
        except Exception as exc:  # a broken plugin must not hide the others
            rows.append((name, estimators.source(name), f"(cannot load: {exc})", ""))
            continue
        tags = cls.all_tags()
        caps = ", ".join(
            [("online" if tags["online"] else "offline")]
            + [k for k in ("uses_prior", "needs_training", "stochastic") if tags[k]]
        )
        rows.append((name, estimators.source(name), caps, str(tags["reference"])))
    widths = [max(len(r[i]) for r in rows + [("name", "source", "capabilities", "")])
              for i in range(3)]
    head = ("name", "source", "capabilities")
    print("  ".join(f"{h:<{w}}" for h, w in zip(head, widths, strict=True)) + "  reference")
    for r in rows:
        print(f"{r[0]:<{widths[0]}}  {r[1]:<{widths[1]}}  {r[2]:<{widths[2]}}  {r[3]}")
    return 0


def _cmd_validate(args) -> int:
    from plant.validation import format_table, run_case, write_json

    cases = [run_case(speed, model=args.model, dt=args.dt) for speed in args.speed]
    print(format_table(cases))
    if args.json:
        print(f"wrote {write_json(cases, args.json)}")
    failed = [f"{c.speed_kmh:g} km/h" for c in cases if not c.passed]
    if failed:
        print(f"outside the EN 50318 bands at {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


def _cmd_simulate(args) -> int:
    from plant import Catenary, Pantograph
    from plant.drive import simulate

    from .scoring import statistics

    for flag, value in (("--out", args.out), ("--sensor-out", args.sensor_out)):
        if value and not value.lower().endswith((".csv", ".npz")):
            raise ValueError(f"{flag} must end in .csv or .npz, got {value!r}")
    cat = Catenary.preset(args.catenary)
    pan = Pantograph.preset(args.pantograph)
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
        print(f"wrote {_save_sensor(data, args.sensor_out)}")
    return 0


def _save_sensor(data, path):
    from pathlib import Path

    import numpy as np
    import pandas as pd

    from plant._io import atomic_write

    path = Path(path)
    cols = {"t_s": data.t, "acc_1_m_s2": data.acc[:, 0], "acc_2_m_s2": data.acc[:, 1],
            "force_true_N": data.force, "in_window": data.in_window}
    if path.suffix.lower() == ".csv":
        return atomic_write(path, lambda fh: pd.DataFrame(cols).to_csv(fh, index=False),
                            mode="w")
    return atomic_write(path, lambda fh: np.savez_compressed(
        fh, static_force=data.static_force, dt=data.dt, **cols))


def _speed(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"speed must be a number in km/h, got {text!r}") from None
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="pantobench", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    val = sub.add_parser("validate", help="validate the coupled simulation")
    val_sub = val.add_subparsers(dest="validate_case", required=True)
    en = val_sub.add_parser("en50318", help="EN 50318:2002 reference case")
    en.add_argument("--speed", type=_speed, nargs="+", default=[250.0, 300.0],
                    metavar="KMH", help="speeds in km/h (default 250 300)")
    en.add_argument("--model", choices=["modal", "fe"], default="modal")
    en.add_argument("--dt", type=float, default=1.0e-3, help="time step (s)")
    en.add_argument("--json", metavar="PATH", help="write the results as JSON")
    en.set_defaults(func=_cmd_validate)

    sim = sub.add_parser("simulate", help="one coupled run and its EN 50317 statistics")
    sim.add_argument("--catenary", default="en50318-2002")
    sim.add_argument("--pantograph", default="en50318-2mass")
    sim.add_argument("--speed", type=_speed, required=True, metavar="KMH")
    sim.add_argument("--model", choices=["modal", "fe"], default="modal")
    sim.add_argument("--mode", choices=["replay", "coupled"], default="coupled",
                     help="coupled: this pantograph runs under the catenary; replay: the "
                     "EN 50318 reference pantograph's force drives it")
    sim.add_argument("--dt", type=float, default=1.0e-3, help="time step (s)")
    sim.add_argument("--seed", type=int, default=0, help="sensor noise seed")
    sim.add_argument("--out", metavar="FILE", help="write the run record (.csv or .npz)")
    sim.add_argument("--sensor-out", metavar="FILE",
                     help="write the measured accelerations and true force (.csv or .npz)")
    sim.set_defaults(func=_cmd_simulate)

    est = sub.add_parser("estimators", help="the estimator registry")
    est_sub = est.add_subparsers(dest="estimators_command", required=True)
    est_sub.add_parser("list", help="list registered estimators").set_defaults(
        func=_cmd_estimators_list)
    return parser


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    return f"warning: {message}\n"


def main(argv: list[str] | None = None) -> int:
    import warnings

    warnings.formatwarning = _one_line_warning
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse already printed a one-line usage error
        return int(exc.code or 0) and 2
    try:
        return int(args.func(args) or 0)
    except (ValueError, TypeError, FileNotFoundError, KeyError) as exc:
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"error: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
