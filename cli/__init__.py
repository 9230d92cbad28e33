"""The ``pantobench`` command line: one module per subcommand over the public API.

=====================  ===========================================  ==========================
subcommand             what it does                                 module
=====================  ===========================================  ==========================
``validate en50318``   EN 50318:2002 reference case, both solvers   :mod:`.validate`
``simulate``           one coupled run and its EN 50317 statistics  :mod:`.simulate`
``estimators list``    the estimator registry and its plugins       :mod:`.estimators`
``study NAME``         run or resume a study, write its report      :mod:`.study`
``estimate FILE``      contact force of a user's recording          :mod:`.estimate`
=====================  ===========================================  ==========================

Bad input (:class:`pantobench.plant.validate.InputError`, and argparse's own
usage errors) ends with a one-line ``error: ...`` on stderr and exit status 2.
Any other exception is a bug and keeps its traceback (exit status 1).
"""

from __future__ import annotations

import argparse
import sys

from pantobench.plant.validate import InputError, first_line

#: Subcommand modules, in the order ``pantobench --help`` lists them.
SUBCOMMANDS = ("validate", "simulate", "estimators", "study", "estimate", "rig")


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("pantobench")
    except PackageNotFoundError:  # a source tree that was never installed
        return "unknown"


def build_parser() -> argparse.ArgumentParser:
    """The ``pantobench`` argument parser with every subcommand."""
    from importlib import import_module

    parser = argparse.ArgumentParser(prog="pantobench", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"pantobench {_version()}")
    sub = parser.add_subparsers(dest="command", required=True)
    for name in SUBCOMMANDS:
        import_module(f"{__name__}.{name}").add_parser(sub)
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
        for ``validate`` outside its bands, 130 when interrupted.
    """
    import warnings

    warnings.formatwarning = _one_line_warning
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse already printed a one-line usage error (or --help)
        return int(exc.code or 0) and 2
    if argv is not None and getattr(args, "argv", 0) is None:
        args.argv = list(argv)
    try:
        return int(args.func(args) or 0)
    except InputError as exc:  # bad input only: anything else is a bug with a traceback
        print(f"error: {first_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
