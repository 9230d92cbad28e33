"""Argument types and choice lists shared by the subcommands (one-line argparse errors)."""

from __future__ import annotations

import argparse


def integer(what: str):
    """An argparse type for an integer option named ``what``.

    Parameters
    ----------
    what : str
        The option's name, for the error message.

    Returns
    -------
    callable
    """
    def parse(text: str) -> int:
        try:
            return int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{what} must be an integer, got {text!r}") from None
    return parse


def speed(text: str) -> float:
    """An argparse type for a train speed in km/h.

    Parameters
    ----------
    text : str
        The command-line word.

    Returns
    -------
    float
    """
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"speed must be a number in km/h, got {text!r}") from None


def labels(text: str) -> list[str]:
    """An argparse type for a comma-separated list of labels.

    Parameters
    ----------
    text : str
        The command-line word, e.g. ``"akf,uio"``.

    Returns
    -------
    list of str
    """
    names = [t.strip() for t in text.split(",")]
    if not all(names):
        raise argparse.ArgumentTypeError(f"estimators must be comma-separated labels, got {text!r}")
    return names


def catenaries() -> list[str]:
    """Names of the catenary presets."""
    from pantobench.plant.catenary import PRESETS

    return list(PRESETS)


def pantographs() -> list[str]:
    """Names of the pantograph presets."""
    from pantobench.plant import preset_names

    return preset_names()
