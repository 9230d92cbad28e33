"""``pantobench validate en50318``: the EN 50318:2002 reference case and its bands."""

from __future__ import annotations

import sys

from pantobench.cli._args import speed


def add_parser(sub) -> None:
    """Add the ``validate`` subcommand to ``sub``.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The top-level subparsers.
    """
    val = sub.add_parser("validate", help="validate the coupled simulation")
    val_sub = val.add_subparsers(dest="validate_case", required=True)
    en = val_sub.add_parser("en50318", help="EN 50318:2002 reference case")
    en.add_argument("--speed", type=speed, nargs="+", default=[250.0, 300.0],
                    metavar="KMH", help="speeds in km/h (default 250 300)")
    en.add_argument("--model", choices=["modal", "fe"], default="modal",
                    help="catenary solver: modal (fast, default) or fe (the FE oracle)")
    en.add_argument("--dt", type=float, default=1.0e-3, help="time step in s (default 0.001)")
    en.add_argument("--json", metavar="PATH", help="write the results as JSON")
    en.set_defaults(func=run)


def run(args) -> int:
    """Run the reference case at each speed; exit 1 if any statistic leaves its band.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed ``validate en50318`` options.

    Returns
    -------
    int
    """
    from pantobench.plant.validation import format_table, run_case, write_json

    cases = [run_case(s, model=args.model, dt=args.dt) for s in args.speed]
    print(format_table(cases))
    if args.json:
        print(f"wrote {write_json(cases, args.json)}")
    failed = [f"{c.speed_kmh:g} km/h" for c in cases if not c.passed]
    if failed:
        print(f"outside the EN 50318 bands at {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0
