"""CLI house rules: only InputError (and argparse errors) become ``error: ...`` / exit 2;
every option's help names its unit or its choices, taken from the registries."""

from __future__ import annotations

import pytest

from pantobench import cli, estimators
from pantobench.cli import estimators as cli_estimators
from pantobench.plant import preset_names
from pantobench.plant.catenary import PRESETS
from pantobench.studies import config


def test_input_error_is_one_line_exit_2(capsys, monkeypatch):
    from pantobench.plant.validate import InputError

    def bad(args):
        raise InputError("the value is wrong\nsecond line never shown")

    monkeypatch.setattr(cli_estimators, "run", bad)
    assert cli.main(["estimators", "list"]) == 2
    assert capsys.readouterr().err == "error: the value is wrong\n"


@pytest.mark.parametrize("exc", [RuntimeError("bug"), ValueError("bug"), KeyError("bug")])
def test_other_exceptions_keep_their_traceback(monkeypatch, exc):
    def broken(args):
        raise exc

    monkeypatch.setattr(cli_estimators, "run", broken)
    with pytest.raises(type(exc)):
        cli.main(["estimators", "list"])


def test_argparse_errors_exit_2(capsys):
    assert cli.main(["study"]) == 2
    assert cli.main(["study", "robustness", "--runs", "many"]) == 2
    assert cli.main(["study", "robustness", "--serial", "--workers", "2"]) == 2
    assert "Traceback" not in capsys.readouterr().err


def _help(argv, capsys) -> str:
    with pytest.raises(SystemExit):
        cli.build_parser().parse_args([*argv, "--help"])
    return " ".join(capsys.readouterr().out.split())


def test_help_lists_registry_choices_and_units(capsys):
    text = _help(["study"], capsys)
    for name in estimators.names():
        assert name in text
    for name in config.available():
        assert name in text
    for option in ("--runs", "--seed", "--workers", "--scheduler", "--out", "--quiet",
                   "--quick", "--config", "--estimators", "--serial", "--dashboard"):
        assert option in text
    sim = _help(["simulate"], capsys)
    for name in [*preset_names(), *PRESETS]:
        assert name in sim
    assert "km/h" in sim and "in s" in sim
    val = _help(["validate", "en50318"], capsys)
    assert "km/h" in val and "in s" in val


def test_simulate_bad_extension_is_input_error(capsys):
    assert cli.main(["simulate", "--speed", "250", "--out", "x.txt"]) == 2
    assert "must end in .csv or .npz" in capsys.readouterr().err
