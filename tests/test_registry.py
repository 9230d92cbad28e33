"""The estimator registry: built-ins, suggestions, runtime registration,
entry-point plugins (proved without pip, through a temporary ``*.dist-info``)
and ``pantobench estimators list``."""

from __future__ import annotations

import shutil
import textwrap
import tomllib
from pathlib import Path

import pytest

from pantobench import estimators
from pantobench.cli import main
from pantobench.estimators import ForceEstimator, registry
from pantobench.estimators.inertial import InertialCorrection

BUILTINS = ["luenberger-pso", "akf", "akf-rts", "gplfm", "uio", "jis", "inertial"]
PLUGIN_DIR = Path(__file__).resolve().parent / "plugin_example"


def test_names_list_the_seven_builtins_first():
    assert estimators.names()[:7] == BUILTINS


@pytest.mark.parametrize("name", BUILTINS)
def test_builtin_imports(name):
    cls = estimators.get(name)
    assert issubclass(cls, ForceEstimator)
    assert estimators.source(name) == "builtin"


def test_get_inertial():
    assert estimators.get("inertial") is InertialCorrection


@pytest.mark.parametrize("typo, suggestion", [("akf-rst", "akf-rts"), ("inertail", "inertial"),
                                              ("luenberger", "luenberger-pso")])
def test_unknown_name_suggests_the_closest(typo, suggestion):
    with pytest.raises(ValueError, match=f"did you mean '{suggestion}'"):
        estimators.get(typo)
    with pytest.raises(ValueError, match=f"unknown estimator '{typo}'"):
        estimators.source(typo)


def test_unknown_name_without_close_match_lists_known():
    with pytest.raises(ValueError, match="known: luenberger-pso, akf") as info:
        estimators.get("zzzz")
    assert "did you mean" not in str(info.value)


class RuntimeToy(InertialCorrection):
    """Registered at runtime by the tests."""


@pytest.fixture
def clean_runtime(monkeypatch):
    monkeypatch.setattr(registry, "_RUNTIME", {})


def test_register_at_runtime(clean_runtime):
    assert "runtime-toy" not in estimators.names()
    assert estimators.register("runtime-toy", RuntimeToy) is RuntimeToy
    assert estimators.names()[-1] == "runtime-toy"
    assert estimators.get("runtime-toy") is RuntimeToy
    assert estimators.source("runtime-toy") == "runtime"


def test_register_rejects_builtin_names_and_non_estimators(clean_runtime):
    with pytest.raises(ValueError, match="taken by a built-in"):
        estimators.register("akf", RuntimeToy)
    with pytest.raises(TypeError, match="not a ForceEstimator subclass"):
        estimators.register("not-an-estimator", dict)
    assert "not-an-estimator" not in estimators.names()


# ----------------------------------------------------------- entry points
def _install_dist_info(root: Path, dist: str, entry_points: dict[str, str]) -> None:
    """What pip leaves on sys.path for an installed package: METADATA + entry_points.txt."""
    info = root / f"{dist.replace('-', '_')}-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: 0.1\n")
    lines = "".join(f"{k} = {v}\n" for k, v in entry_points.items())
    (info / "entry_points.txt").write_text(f"[{registry.ENTRY_POINT_GROUP}]\n{lines}")


@pytest.fixture
def toy_plugin(tmp_path, monkeypatch):
    """A plugin distribution ``pbtoy-plugin`` providing ``toy-plugin``."""
    (tmp_path / "pbtoy_plugin.py").write_text(textwrap.dedent('''
        """A toy plugin estimator (test fixture)."""
        from pantobench.estimators.inertial import InertialCorrection

        class ToyPlugin(InertialCorrection):
            """Inertial correction under another name."""
    '''))
    _install_dist_info(tmp_path, "pbtoy-plugin", {"toy-plugin": "pbtoy_plugin:ToyPlugin"})
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(__import__("sys").modules, "pbtoy_plugin", raising=False)
    return "toy-plugin"


def test_entry_point_discovery(toy_plugin):
    assert toy_plugin in estimators.names()
    assert estimators.names()[:7] == BUILTINS
    cls = estimators.get(toy_plugin)
    assert cls.__name__ == "ToyPlugin" and issubclass(cls, ForceEstimator)
    assert estimators.source(toy_plugin) == "plugin:pbtoy-plugin"


def test_register_refuses_a_plugin_name(toy_plugin, clean_runtime):
    with pytest.raises(ValueError, match="'toy-plugin' is taken by the plugin pbtoy-plugin"):
        estimators.register(toy_plugin, RuntimeToy)
    assert estimators.get(toy_plugin).__name__ == "ToyPlugin"
    assert estimators.source(toy_plugin) == "plugin:pbtoy-plugin"
    assert estimators.register("toy-plugin-2", RuntimeToy) is RuntimeToy  # a free name is fine


def test_plugin_cannot_shadow_a_builtin(tmp_path, monkeypatch):
    _install_dist_info(tmp_path, "pbshadow", {"inertial": "json:JSONDecoder"})
    monkeypatch.syspath_prepend(str(tmp_path))
    assert estimators.names().count("inertial") == 1
    assert estimators.get("inertial") is InertialCorrection
    assert estimators.source("inertial") == "builtin"


def test_plugin_that_is_not_an_estimator_is_refused(tmp_path, monkeypatch):
    _install_dist_info(tmp_path, "pbbad", {"bad-plugin": "json:JSONDecoder"})
    monkeypatch.syspath_prepend(str(tmp_path))
    assert "bad-plugin" in estimators.names()
    with pytest.raises(TypeError, match="not a ForceEstimator subclass"):
        estimators.get("bad-plugin")


def test_plugin_example_entry_point_resolves(tmp_path, monkeypatch):
    """The example's pyproject entry point, installed as pip would, loads its class."""
    project = tomllib.loads((PLUGIN_DIR / "pyproject.toml").read_text())
    eps = project["project"]["entry-points"][registry.ENTRY_POINT_GROUP]
    assert eps == {"ls-inertia": "pantobench_example:LeastSquaresInertia"}
    for module in project["tool"]["setuptools"]["py-modules"]:
        shutil.copy(PLUGIN_DIR / f"{module}.py", tmp_path)
    _install_dist_info(tmp_path, project["project"]["name"], eps)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(__import__("sys").modules, "pantobench_example", raising=False)
    cls = estimators.get("ls-inertia")
    assert cls.__name__ == "LeastSquaresInertia"
    assert Path(__import__("sys").modules[cls.__module__].__file__).parent == tmp_path
    assert estimators.source("ls-inertia") == "plugin:pantobench-example"


# ----------------------------------------------------------- the CLI
def _capabilities(cls) -> str:
    tags = cls.all_tags()
    return ", ".join([("online" if tags["online"] else "offline")]
                     + [k for k in ("uses_prior", "needs_training", "stochastic") if tags[k]])


def test_cli_lists_every_estimator(toy_plugin, clean_runtime, capsys):
    estimators.register("runtime-toy", RuntimeToy)
    assert main(["estimators", "list"]) == 0
    out = capsys.readouterr().out
    lines = {line.split()[0]: line for line in out.splitlines()[1:]}
    assert out.splitlines()[0].split() == ["name", "source", "capabilities", "reference"]
    assert list(lines) == estimators.names()
    for name in estimators.names():
        line = lines[name]
        assert estimators.source(name) in line
        try:
            cls = estimators.get(name)
        except Exception:  # a built-in not written yet is listed, not hidden
            assert "(cannot load:" in line
            continue
        assert _capabilities(cls) in line
        assert cls.all_tags()["reference"] in line
    assert "plugin:pbtoy-plugin" in lines["toy-plugin"]
    assert "runtime" in lines["runtime-toy"]
    assert "online, uses_prior" in lines["inertial"]
