"""``pantobench estimate FILE``: the contact force of a user's recording."""

from __future__ import annotations


def add_parser(sub) -> None:
    """Add the ``estimate`` subcommand to ``sub``.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The top-level subparsers.
    """
    from pantobench.estimate import add_parser as add_estimate

    add_estimate(sub)
