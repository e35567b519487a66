"""No circular imports in the package: every module imports first, in a clean interpreter.

Two checks that can each fail on their own:

- statically, the graph of every ``import`` statement of the package (at module level,
  inside functions and under ``TYPE_CHECKING`` alike: a lazy import hides a cycle, it
  does not remove it) has no cycle;
- at run time, a fresh interpreter imports every module (one that fails to import,
  for example "partially initialized module", fails the test).
"""

from __future__ import annotations

import ast
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "formation_follower"


def _modules() -> dict[str, Path]:
    """Dotted name -> file of every module of the package."""
    out = {}
    for f in sorted(PACKAGE.rglob("*.py")):
        parts = f.relative_to(ROOT).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = f
    return out


def _imported(name: str, path: Path, node: ast.Import | ast.ImportFrom,
              modules: dict[str, Path]) -> set[str]:
    """The package's modules that the statement ``node`` of module ``name`` imports."""
    if isinstance(node, ast.Import):
        targets = [a.name for a in node.names]
    else:
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        base = node.module or ""
        if node.level:
            parts = package.split(".")[: len(package.split(".")) - node.level + 1]
            base = ".".join([*parts, base] if base else parts)
        targets = [base] + [f"{base}.{a.name}" for a in node.names]
    # importing a submodule runs its packages' __init__ first: not an edge back
    return {t for t in targets if t in modules and t != name and not name.startswith(t + ".")}


def import_graph() -> dict[str, set[str]]:
    """Module -> the package's modules it imports anywhere in its text."""
    modules = _modules()
    graph = {}
    for name, path in modules.items():
        deps: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                deps |= _imported(name, path, node, modules)
        graph[name] = deps
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_cycle_finder_finds_a_cycle():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert cycles(graph) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_statement_closes_a_cycle():
    graph = import_graph()
    assert "formation_follower.runners.lockstep" in graph
    mpc = "formation_follower.sim.vehicle.mpc"
    assert f"{mpc}_settings" in graph[mpc]
    assert cycles(graph) == []


# What each subpackage may import (docs/architecture.md): the layers point one way.
LAYERS = {
    "paths": set(),
    "core": set(),
    "sim": {"core", "paths"},
    "vision": {"core"},
    "viewer": {"core", "sim", "vision"},
    "nodes": {"core", "sim", "vision", "viewer", "paths"},
    "runners": {"core", "sim", "vision", "nodes", "paths"},
    "tools": {"core", "sim", "vision", "viewer", "nodes", "runners", "paths"},
}


def layer_violations(graph: dict[str, set[str]]) -> list[str]:
    """Every edge from one subpackage to another that ``LAYERS`` does not allow."""
    def layer(module: str) -> str:
        return module.split(".")[1] if module.count(".") else ""

    bad = []
    for module, deps in sorted(graph.items()):
        own = layer(module)
        if not own:
            continue
        bad += [f"{module} -> {d}" for d in sorted(deps)
                if layer(d) != own and layer(d) not in LAYERS[own]]
    return bad


def test_layer_check_finds_a_wrong_edge():
    graph = {"formation_follower.core.follower": {"formation_follower.sim.vehicle.mpc"},
             "formation_follower.sim.vehicle.mpc": {"formation_follower.core.geometry"}}
    assert layer_violations(graph) == [
        "formation_follower.core.follower -> formation_follower.sim.vehicle.mpc"]


def test_every_subpackage_imports_only_the_layers_below():
    graph = import_graph()
    assert set(LAYERS) >= {m.split(".")[1] for m in graph if m.count(".")}
    assert layer_violations(graph) == []


CHILD = """
import importlib, sys, traceback
failed = []
for name in sys.argv[1:]:
    try:
        importlib.import_module(name)
    except Exception:
        failed.append(name + ": " + traceback.format_exc().strip().splitlines()[-1])
print("\\n".join(failed))
sys.exit(1 if failed else 0)
"""


def test_every_module_imports_in_a_fresh_interpreter():
    names = sorted(_modules())
    proc = subprocess.run([sys.executable, "-c", CHILD, *names], cwd=ROOT, capture_output=True,
                          text=True, timeout=600, env={**os.environ,
                                                       "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0, proc.stdout + proc.stderr[-2000:]
