"""``pantobench estimators list``: the registry, built-ins and plugins, with capabilities."""

from __future__ import annotations

from pantobench.plant.validate import first_line


def add_parser(sub) -> None:
    """Add the ``estimators`` subcommand to ``sub``.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The top-level subparsers.
    """
    est = sub.add_parser("estimators", help="the estimator registry")
    est_sub = est.add_subparsers(dest="estimators_command", required=True)
    est_sub.add_parser("list", help="list registered estimators").set_defaults(func=run)


def _row(name: str) -> tuple[str, str, str, str]:
    from pantobench import estimators

    try:
        cls = estimators.get(name)
    except Exception as exc:  # a broken plugin must not hide the others
        return name, estimators.source(name), f"(cannot load: {first_line(exc)})", ""
    tags = cls.all_tags()
    caps = ", ".join([("online" if tags["online"] else "offline")]
                     + [k for k in ("uses_prior", "needs_training", "stochastic") if tags[k]])
    return name, estimators.source(name), caps, str(tags["reference"])


def run(args) -> int:
    """Print one line per registered estimator.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options (none).

    Returns
    -------
    int
    """
    from pantobench import estimators

    head = ("name", "source", "capabilities", "")
    rows = [_row(name) for name in estimators.names()]
    widths = [max(len(r[i]) for r in [head, *rows]) for i in range(3)]
    for r in [head[:3] + ("reference",), *rows]:
        print("  ".join(f"{r[i]:<{widths[i]}}" for i in range(3)) + f"  {r[3]}")
    return 0
