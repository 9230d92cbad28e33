"""The ``pantobench`` command line: ``validate``, ``simulate``, ``estimators list``, ``study``.

Bad input (:class:`plant.validate.InputError`, and argparse's own usage
errors) ends with a one-line ``error: ...`` on stderr and exit status 2.
Any other exception is a bug and keeps its traceback (exit status 1).
"""

from __future__ import annotations

import argparse
import sys

from pantobench.plant.validate import InputError


def _cmd_estimators_list(args) -> int:
    from pantobench import estimators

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
    from pantobench.plant.validation import format_table, run_case, write_json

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
        print(f"wrote {_save_sensor(data, args.sensor_out)}")
    return 0


def _save_sensor(data, path):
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


def _cmd_study(args) -> int:
    from pathlib import Path

    from pantobench.studies import config, runner

    cfg = config.load(args.name, args.config, quick=args.quick, runs=args.runs, seed=args.seed,
                      estimators=args.estimators)
    if args.serial:
        backend = runner.Backend("serial")
    elif args.scheduler:
        backend = runner.Backend("scheduler", address=args.scheduler)
    else:
        backend = runner.Backend("local", workers=args.workers, dashboard=args.dashboard)
    out = Path(args.out) if args.out else Path("reports") / cfg.study
    for note in cfg.lead_notes:
        print(f"note: {note}", file=sys.stderr)
    res = runner.run_study(cfg, out, backend, argv=list(sys.argv[1:] if args.argv is None
                                                        else args.argv), quiet=args.quiet,
                           until_settled=args.until_settled, restart=args.restart)
    if res["moved"] is not None:
        print(f"moved the previous results to {res['moved']}")
    print(f"{cfg.study}: ran {res['ran']} tasks ({res['skipped']} already stored), "
          f"{res['failed']} failed estimator rows, {res['wall_s']:.1f} s")
    if args.until_settled is not None:
        from pantobench.studies.store import Store

        for _, r in Store(res["store"]).stops().iterrows():
            print(f"  {r['speed_kmh']:g} km/h, {r['uncertainty_pct']:g} %: {r['n_draws']} draws, "
                  f"{r['reason']}")
    for path in [res["store"], *res["files"].values()]:
        print(f"wrote {path}")
    if res["failed"] and not res["scored"]:  # nothing was measured: not a result
        print(f"error: every estimator row failed ({res['failed']}); first: "
              f"{res['first_failure']}", file=sys.stderr)
        return 1
    return 0


def _labels(text: str) -> list[str]:
    names = [t.strip() for t in text.split(",")]
    if not all(names):
        raise argparse.ArgumentTypeError(f"estimators must be comma-separated labels, got {text!r}")
    return names


def _int(what: str):
    def parse(text: str) -> int:
        try:
            return int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{what} must be an integer, got {text!r}") from None
    return parse


def _catenaries() -> list[str]:
    from pantobench.plant.catenary import PRESETS

    return list(PRESETS)


def _pantographs() -> list[str]:
    from pantobench.plant import preset_names

    return preset_names()


def _add_study(sub) -> None:
    from pantobench import estimators
    from pantobench.studies.config import available

    st = sub.add_parser(
        "study", help="run (or resume) a study into reports/NAME/",
        description="Run a study declared in studies/configs/NAME.toml (or --config FILE) "
        "into a SQLite store plus CSV and HTML report; rerun with the same arguments to "
        "resume after an interruption.")
    st.add_argument("name", metavar="NAME",
                    help=f"study name; shipped: {', '.join(available())} (any name with --config)")
    st.add_argument("--config", metavar="FILE", help="TOML file declaring the study "
                    "(default studies/configs/NAME.toml)")
    st.add_argument("--quick", action="store_true",
                    help="the file's [quick] version: all estimators and speeds, few draws")
    st.add_argument("--runs", type=_int("--runs"), metavar="N",
                    help="random draws per (speed, uncertainty) cell, >= 1 (default: the file's)")
    st.add_argument("--seed", type=_int("--seed"), metavar="N",
                    help="entropy of the study's numpy SeedSequence, >= 0 (default: the file's, "
                    "else fresh; recorded, and reused on resume)")
    st.add_argument("--estimators", type=_labels, metavar="A,B",
                    help="score only these labels of the configured estimators; registered: "
                    f"{', '.join(estimators.names())}")
    where = st.add_mutually_exclusive_group()
    where.add_argument("--serial", action="store_true",
                       help="run every task in this process (tests, debugging)")
    where.add_argument("--workers", type=_int("--workers"), metavar="N",
                       help="worker processes of the embedded Dask LocalCluster, >= 1 "
                       "(default: the CPU count)")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="address of a running Dask scheduler, e.g. tcp://host:8786 "
                       "(connect timeout 5 s)")
    st.add_argument("--dashboard", action="store_true",
                    help="serve the Dask dashboard of the embedded cluster (port 8787)")
    st.add_argument("--until-settled", nargs="?", const=SETTLE_MARGIN, type=_margin,
                    metavar="MARGIN",
                    help="draw in rounds per cell until every recommendation is settled "
                    "or tied within MARGIN (p95 dynamic NRMSE, default "
                    f"{SETTLE_MARGIN:g}), or --runs is reached")
    st.add_argument("--out", metavar="DIR", help="output folder (default reports/NAME)")
    st.add_argument("--restart", action="store_true",
                    help="move an existing output folder aside (NAME.old-TIME) and start "
                    "anew, instead of resuming it")
    st.add_argument("--quiet", action="store_true", help="no progress bar")
    st.set_defaults(func=_cmd_study, argv=None)


#: Default equivalence margin of ``--until-settled``: two estimators whose p95 dynamic
#: NRMSE provably differ by less than 1 % of the dynamic force's σ are equal for any
#: practical purpose (good estimators differ by 0.01-0.02 in the shipped studies).
SETTLE_MARGIN = 0.01


def _margin(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--until-settled margin must be a number, "
                                         f"got {text!r}") from None
    if not value > 0 or value != value or value == float("inf"):
        raise argparse.ArgumentTypeError(f"--until-settled margin must be > 0 and finite, "
                                         f"got {text!r}")
    return value


def _speed(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"speed must be a number in km/h, got {text!r}") from None
    return value


def build_parser() -> argparse.ArgumentParser:
    """The ``pantobench`` argument parser with every subcommand."""
    parser = argparse.ArgumentParser(prog="pantobench", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    val = sub.add_parser("validate", help="validate the coupled simulation")
    val_sub = val.add_subparsers(dest="validate_case", required=True)
    en = val_sub.add_parser("en50318", help="EN 50318:2002 reference case")
    en.add_argument("--speed", type=_speed, nargs="+", default=[250.0, 300.0],
                    metavar="KMH", help="speeds in km/h (default 250 300)")
    en.add_argument("--model", choices=["modal", "fe"], default="modal",
                    help="catenary solver: modal (fast, default) or fe (the FE oracle)")
    en.add_argument("--dt", type=float, default=1.0e-3, help="time step in s (default 0.001)")
    en.add_argument("--json", metavar="PATH", help="write the results as JSON")
    en.set_defaults(func=_cmd_validate)

    sim = sub.add_parser("simulate", help="one coupled run and its EN 50317 statistics")
    sim.add_argument("--catenary", default="en50318-2002", metavar="NAME",
                     help=f"catenary preset, one of {', '.join(_catenaries())} "
                     "(default en50318-2002)")
    sim.add_argument("--pantograph", default="en50318-2mass", metavar="NAME|FILE.toml",
                     help=f"pantograph preset, one of {', '.join(_pantographs())}, or a "
                     "pantograph TOML file (default en50318-2mass)")
    sim.add_argument("--speed", type=_speed, required=True, metavar="KMH",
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
    sim.set_defaults(func=_cmd_simulate)

    est = sub.add_parser("estimators", help="the estimator registry")
    est_sub = est.add_subparsers(dest="estimators_command", required=True)
    est_sub.add_parser("list", help="list registered estimators").set_defaults(
        func=_cmd_estimators_list)
    _add_study(sub)
    from pantobench.estimate import add_parser as add_estimate

    add_estimate(sub)
    from pantobench.cli.rig import add_parsers as add_rig

    add_rig(sub)
    return parser


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    return f"warning: {message}\n"


def main(argv: list[str] | None = None) -> int:
    """Run one ``pantobench`` command.

    Parameters
    ----------
    argv : list of str, optional
        Arguments without the program name; default ``sys.argv[1:]``.

    Returns
    -------
    int
        Exit status: 0 on success, 2 for bad input (one line on stderr), 1
        for ``validate`` outside its bands or a study whose every estimator
        row failed, 130 when interrupted.
    """
    import warnings

    warnings.formatwarning = _one_line_warning
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse already printed a one-line usage error
        return int(exc.code or 0) and 2
    if argv is not None and getattr(args, "argv", 0) is None:
        args.argv = list(argv)
    try:
        return int(args.func(args) or 0)
    except InputError as exc:  # bad input only: anything else is a bug with a traceback
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"error: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
