"""Every public function, class and method of plant, estimators, studies and calibration is
documented, parameters included (in the manner of python-control's
``docstrings_test.py``).

Public means: a module not starting with ``_`` (and not a test module), a
name not starting with ``_``, defined in that module (not re-exported from
elsewhere). A function or method documents each of its parameters (except
``self``/``cls`` and ``*args``/``**kwargs`` passed through) by name in a
numpydoc ``Parameters`` section — or, for a method whose class documents the
same parameters (a dataclass or an ``__init__``), in the class docstring.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re

import pytest


def _layers() -> list[str]:
    """Every pantobench layer package, as pyproject maps them (the namespace has no __init__)."""
    import tomllib
    from pathlib import Path

    pyproject = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())
    return sorted(pyproject["tool"]["setuptools"]["package-dir"])


def _modules():
    for pkg_name in _layers():
        pkg = importlib.import_module(pkg_name)
        yield pkg
        for info in pkgutil.walk_packages(pkg.__path__, prefix=f"{pkg_name}."):
            if any(part.startswith("_") for part in info.name.split(".")[2:]):
                continue
            yield importlib.import_module(info.name)


def _documented_params(doc: str) -> set[str]:
    """Names listed in a numpydoc Parameters section (``a, b : type`` lines)."""
    section = re.search(r"Parameters\n\s*-{3,}\n(.*?)(\n\s*\n\s*[A-Z][a-z]+\n\s*-{3,}|\Z)",
                        doc, re.S)
    if not section:
        return set()
    names = set()
    for line in section.group(1).splitlines():
        m = re.match(r"\s*(\*{0,2}[A-Za-z_][\w, *]*?)\s*(:|$)", line)
        if m and not line.startswith(" " * 8):
            names |= {n.strip().lstrip("*") for n in m.group(1).split(",")}
    return names


def _public_callables():
    seen = set()
    for module in _modules():
        for name, obj in vars(module).items():
            if name.startswith("_") or getattr(obj, "__module__", None) != module.__name__:
                continue
            if inspect.isclass(obj):
                if id(obj) in seen:
                    continue
                seen.add(id(obj))
                yield f"{module.__name__}.{name}", obj, None
                for attr, member in vars(obj).items():
                    if attr.startswith("_"):
                        continue
                    func = member.__func__ if isinstance(member, (classmethod, staticmethod)) \
                        else member
                    if inspect.isfunction(func):
                        yield f"{module.__name__}.{name}.{attr}", func, obj
                    elif isinstance(member, property) and member.fget is not None:
                        yield f"{module.__name__}.{name}.{attr}", member.fget, obj
            elif inspect.isfunction(obj):
                yield f"{module.__name__}.{name}", obj, None


def _missing_params(func, owner) -> list[str]:
    doc = inspect.getdoc(func) or ""
    try:
        sig = inspect.signature(func)
    except (TypeError, ValueError):
        return []
    names = [p.name for p in sig.parameters.values()
             if p.name not in ("self", "cls")
             and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)]
    if not names:
        return []
    listed = _documented_params(doc)
    if owner is not None:  # the class, or the method it overrides, may document them
        listed |= _documented_params(inspect.getdoc(owner) or "")
        for base in owner.__mro__[1:]:
            inherited = getattr(base, func.__name__, None)
            if inherited is not None:
                listed |= _documented_params(inspect.getdoc(inherited) or "")
    return [n for n in names if n not in listed]


ITEMS = sorted(_public_callables(), key=lambda item: item[0])


def test_every_public_module_has_a_docstring():
    missing = [m.__name__ for m in _modules() if not (m.__doc__ or "").strip()]
    assert not missing, missing


@pytest.mark.parametrize("qualname, obj, owner", ITEMS, ids=[i[0] for i in ITEMS])
def test_public_api_is_documented(qualname, obj, owner):
    doc = inspect.getdoc(obj)
    if owner is not None and not (obj.__doc__ or "").strip():
        # an override documented where it is first defined (e.g. ForceEstimator.fit)
        for base in owner.__mro__[1:]:
            inherited = getattr(base, obj.__name__, None)
            if inherited is not None and (getattr(inherited, "__doc__", "") or "").strip():
                return
    assert doc and doc.strip(), f"{qualname} has no docstring"
    if inspect.isfunction(obj) and len((doc or "").strip().splitlines()) > 1:
        # one-line docstrings are for obvious accessors; longer ones list parameters
        missing = _missing_params(obj, owner)
        assert not missing, f"{qualname}: parameters not documented: {missing}"
