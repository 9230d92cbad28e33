"""The installed layout: one ``pantobench`` namespace, one top-level folder per layer,
and the layer contracts of import-linter (data flows plant -> estimators -> studies ->
reporting -> estimate -> CLI, never back)."""

import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
SETUPTOOLS = PYPROJECT["tool"]["setuptools"]


def _layer_folders() -> set[str]:
    skip = {"tests", "benchmarks", "docs", "examples", "reports"}
    return {p.parent.name for p in ROOT.glob("*/__init__.py") if p.parent.name not in skip}


def test_every_layer_folder_is_mapped_into_the_namespace():
    mapped = {folder: pkg for pkg, folder in SETUPTOOLS["package-dir"].items()}
    assert set(mapped) == _layer_folders()
    assert all(pkg == f"pantobench.{folder}" for folder, pkg in mapped.items())


def test_package_list_names_every_subpackage():
    expected = set()
    for pkg, folder in SETUPTOOLS["package-dir"].items():
        for init in (ROOT / folder).rglob("__init__.py"):
            rel = init.parent.relative_to(ROOT / folder)
            expected.add(".".join([pkg, *rel.parts]))
    assert set(SETUPTOOLS["packages"]) == expected


def test_import_linter_knows_every_layer():
    linter = PYPROJECT["tool"]["importlinter"]
    assert set(linter["root_packages"]) == set(SETUPTOOLS["package-dir"])
    layered = {name.strip() for contract in linter["contracts"] if contract["type"] == "layers"
               for layer in contract["layers"] for name in layer.split("|")}
    assert layered == set(SETUPTOOLS["package-dir"])


def test_layer_contracts_hold():
    exe = Path(sys.executable).with_name("lint-imports")
    if not exe.exists():
        pytest.fail("lint-imports is missing from the environment (dev extra: import-linter)")
    res = subprocess.run([str(exe), "--no-cache"], cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 0, res.stdout[-3000:]


def test_old_top_level_names_are_not_importable():
    res = subprocess.run([sys.executable, "-c", "import plant"], cwd="/", capture_output=True,
                         text=True)
    assert res.returncode != 0 and "No module named 'plant'" in res.stderr


@pytest.mark.slow  # a wheel build in an isolated environment: ~1 min
def test_a_fresh_install_puts_only_pantobench_at_top_level(tmp_path):
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps",
                    "--target", str(target), str(ROOT)], check=True)
    top = {p.name for p in target.iterdir() if not p.name.endswith((".dist-info", ".egg-info"))}
    assert top - {"bin"} == {"pantobench"}
    assert not (target / "pantobench" / "__init__.py").exists()  # an implicit namespace
    assert (target / "pantobench" / "reporting" / "templates" / "report.html.j2").exists()
    assert (target / "pantobench" / "studies" / "configs" / "robustness.toml").exists()


def test_readme_is_a_front_door_whose_links_resolve():
    import re

    for page in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        text = page.read_text()
        for target in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", text):
            if "://" in target:
                continue
            assert (page.parent / target).exists(), f"{page.name} links to missing {target}"
    assert len((ROOT / "README.md").read_text().splitlines()) <= 150
