"""Structure of the plant package: no import cycle, and the solver interface
names exactly what the coupled time loop calls (the layering between packages is
import-linter's, tests/test_layout.py)."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

from pantobench import plant
from pantobench.plant.coupled import _time_loop
from pantobench.plant.fe import FESolver
from pantobench.plant.modal import ModalSolver
from pantobench.plant.solver import CatenarySolver

PLANT = Path(plant.__file__).parent
MODULES = sorted(p.stem for p in PLANT.glob("*.py"))


def _imports(path: Path) -> set[str]:
    """Plant modules imported anywhere in ``path`` (top level or inside functions)."""
    pkg = "pantobench.plant"
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = (f"{pkg}.{node.module}" if node.module else pkg) if node.level \
                else (node.module or "")
            # "from <base> import x": x is a module if plant/x.py exists, else a name of base;
            # "from pantobench import plant" is an edge to the package's __init__
            targets = [f"{base}.{a.name}" if base in (pkg, "pantobench") else base
                       for a in node.names]
        else:
            continue
        for target in targets:
            if target == pkg or target.startswith(pkg + "."):
                rest = target[len(pkg) + 1:].split(".")[0]
                out.add(rest if rest in MODULES else "__init__")
    out.discard(path.stem)
    return out


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """A cycle of ``graph`` (as a list of nodes) or None (depth-first search)."""
    state, stack = {}, []

    def visit(n):
        state[n] = "open"
        stack.append(n)
        for m in sorted(graph.get(n, ())):
            if state.get(m) == "open":
                return stack[stack.index(m):] + [m]
            if m not in state and (found := visit(m)):
                return found
        state[n] = "done"
        stack.pop()
        return None

    for n in sorted(graph):
        if n not in state and (found := visit(n)):
            return found
    return None


def test_cycle_finder_finds_cycles():
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set(), "c": {"a", "b"}}) is None


def test_plant_import_graph_is_acyclic():
    graph = {m: _imports(PLANT / f"{m}.py") for m in MODULES}
    # the package's __init__ is a node too: "from plant import X" is an edge to it
    assert graph["coupled"] >= {"fe", "modal", "newmark", "solver"}  # the parser sees imports
    cycle = _cycle(graph)
    assert cycle is None, f"import cycle in plant/: {' -> '.join(cycle)}"
    # the layering the split is for: solvers never import the run driver
    for solver in ("newmark", "solver", "fe", "modal", "_modal_kernel"):
        assert "coupled" not in graph[solver], f"plant/{solver}.py imports plant/coupled.py"


@pytest.mark.slow  # ~1 s per module; the graph test above is the fast check
@pytest.mark.parametrize("module", [m for m in MODULES if m != "__init__"])
def test_each_module_imports_alone_in_a_fresh_interpreter(module):
    res = subprocess.run([sys.executable, "-c", f"import pantobench.plant.{module}"],
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stderr.strip().splitlines()[-1]


def _calls_on(func_source: str, var: str) -> set[str]:
    return {n.attr for n in ast.walk(ast.parse(func_source))
            if isinstance(n, ast.Attribute) and isinstance(n.value, ast.Name)
            and n.value.id == var}


def test_solver_interface_names_what_the_time_loop_calls():
    import inspect
    import textwrap

    called = _calls_on(textwrap.dedent(inspect.getsource(_time_loop)), "cat")
    declared = set(CatenarySolver.__abstractmethods__) | {"combine", "mesh", "fb_drop"}
    assert called <= declared, f"the loop calls undeclared {sorted(called - declared)}"
    # and the interface lists nothing the loop and the run driver do not use
    run_src = (PLANT / "coupled.py").read_text()
    used = _calls_on(run_src, "cat")
    assert set(CatenarySolver.__abstractmethods__) <= used
    for cls in (FESolver, ModalSolver):
        assert issubclass(cls, CatenarySolver) and not cls.__abstractmethods__


def test_modal_solver_refuses_calls_out_of_order():
    from pantobench.plant import Catenary
    from pantobench.plant.newmark import Newmark
    from pantobench.plant.solver import locate

    cat = Catenary.preset("en50318-2002")
    sol = ModalSolver(cat, Newmark(1e-3))
    loc, other = locate(cat.mesh, 100.0), locate(cat.mesh, 101.0)
    resp = sol.contact_response(loc)
    sol.contact_s(loc, resp)  # the documented order works
    with pytest.raises(RuntimeError, match="contact_response"):
        sol.contact_s(other, resp)
    with pytest.raises(RuntimeError, match="contact_response"):
        sol.contact_cw_of_dropper(other)


def test_bad_plant_input_raises_input_error(tmp_path):
    """The CLI turns InputError (a ValueError) into a one-line error and exit 2:
    bad input anywhere in the plant must raise it, not a bare ValueError."""
    import numpy as np

    from pantobench.plant import Accelerometer, Catenary, Pantograph
    from pantobench.plant.coupled import run
    from pantobench.plant.drive import measure
    from pantobench.plant.validate import InputError

    cat, pan = Catenary.preset("en50318-2002"), Pantograph.preset("en50318-2mass")
    rec = run(cat, pan, 250, x_start=120.0, x_end=200.0, window=(150.0, 190.0))
    cases = [
        lambda: cat.check_speed(450.0),  # above the wave speed
        lambda: run(cat, pan, 250, x_start=64.5),  # slackens a dropper
        lambda: run(cat, pan, 250, dt=5e-3),
        lambda: measure(rec, pan, Accelerometer(), 0, start=5.0),
        lambda: measure(rec, pan, Accelerometer(), 0, start="x"),
        lambda: Catenary.preset("en50318-2002", droppers=(4.5, 61.0)),
        lambda: Accelerometer(aa_order=20),
        lambda: Accelerometer().measure(np.arange(3.0), np.zeros((3, 2)), None),
        lambda: pan.replay(1e-3, np.zeros((3, 2))),
        lambda: rec.save(tmp_path / "r.txt"),
    ]
    for case in cases:
        with pytest.raises(InputError) as err:
            case()
        assert "\n" not in str(err.value)
