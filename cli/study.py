"""``pantobench study NAME``: run or resume a study, then write its CSVs and report."""

from __future__ import annotations

import sys

from pantobench.cli._args import integer, labels


def add_parser(sub) -> None:
    """Add the ``study`` subcommand to ``sub``.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The top-level subparsers.
    """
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
    st.add_argument("--runs", type=integer("--runs"), metavar="N",
                    help="random draws per (speed, uncertainty) cell, >= 1 (default: the file's)")
    st.add_argument("--seed", type=integer("--seed"), metavar="N",
                    help="entropy of the study's numpy SeedSequence, >= 0 (default: the file's, "
                    "else fresh; recorded, and reused on resume)")
    st.add_argument("--estimators", type=labels, metavar="A,B",
                    help="score only these labels of the configured estimators; registered: "
                    f"{', '.join(estimators.names())}")
    where = st.add_mutually_exclusive_group()
    where.add_argument("--serial", action="store_true",
                       help="run every task in this process (tests, debugging)")
    where.add_argument("--workers", type=integer("--workers"), metavar="N",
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
    st.set_defaults(func=run, argv=None)


#: Default equivalence margin of ``--until-settled``: two estimators whose p95 dynamic
#: NRMSE provably differ by less than 1 % of the dynamic force's σ are equal for any
#: practical purpose (good estimators differ by 0.01-0.02 in the shipped studies).
SETTLE_MARGIN = 0.01


def _margin(text: str) -> float:
    import argparse

    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--until-settled margin must be a number, "
                                         f"got {text!r}") from None
    if not value > 0 or value != value or value == float("inf"):
        raise argparse.ArgumentTypeError(f"--until-settled margin must be > 0 and finite, "
                                         f"got {text!r}")
    return value


def _backend(args):
    from pantobench.studies import runner

    if args.serial:
        return runner.Backend("serial")
    if args.scheduler:
        return runner.Backend("scheduler", address=args.scheduler)
    return runner.Backend("local", workers=args.workers, dashboard=args.dashboard)


def run(args) -> int:
    """Run (or resume) the study, then export its CSVs and HTML report from the store.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed ``study`` options.

    Returns
    -------
    int
        0, or 1 when every estimator row failed (nothing was measured).
    """
    from pathlib import Path

    from pantobench.reporting.study import export
    from pantobench.studies import config, runner
    from pantobench.studies.store import Store

    cfg = config.load(args.name, args.config, quick=args.quick, runs=args.runs, seed=args.seed,
                      estimators=args.estimators)
    out = Path(args.out) if args.out else Path("reports") / cfg.study
    for note in cfg.lead_notes:
        print(f"note: {note}", file=sys.stderr)
    argv = list(sys.argv[1:] if args.argv is None else args.argv)
    res = runner.run_study(cfg, out, _backend(args), argv=argv, quiet=args.quiet,
                           until_settled=args.until_settled, restart=args.restart)
    store = Store(res["store"])
    try:
        files = export(out, store)
        stops = store.stops() if args.until_settled is not None else None
    finally:
        store.close()
    if res["moved"] is not None:
        print(f"moved the previous results to {res['moved']}")
    print(f"{cfg.study}: ran {res['ran']} tasks ({res['skipped']} already stored), "
          f"{res['failed']} failed estimator rows, {res['wall_s']:.1f} s")
    if stops is not None:
        for _, r in stops.iterrows():
            print(f"  {r['speed_kmh']:g} km/h, {r['uncertainty_pct']:g} %: {r['n_draws']} draws, "
                  f"{r['reason']}")
    for path in [res["store"], *files.values()]:
        print(f"wrote {path}")
    if res["failed"] and not res["scored"]:  # nothing was measured: not a result
        print(f"error: every estimator row failed ({res['failed']}); first: "
              f"{res['first_failure']}", file=sys.stderr)
        return 1
    return 0
