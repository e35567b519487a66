"""The core's house rules a reader relies on: short functions, no private names shared
between modules. Each check is run on a made-up source first, so it can fail."""

from __future__ import annotations

import ast
from pathlib import Path

CORE = Path(__file__).resolve().parents[1] / "formation_follower" / "core"
MAX_FUNCTION_LINES = 60


def long_functions(source: str, limit: int = MAX_FUNCTION_LINES) -> list[tuple[str, int]]:
    """(name, lines) of each function longer than ``limit`` lines, docstring included."""
    out = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            n = node.end_lineno - node.lineno + 1
            if n > limit:
                out.append((node.name, n))
    return out


def private_imports(source: str) -> list[str]:
    """Underscore names a module imports from another module (``__future__`` aside)."""
    return [f"{node.module}.{a.name}" for node in ast.walk(ast.parse(source))
            if isinstance(node, ast.ImportFrom) and node.module != "__future__"
            for a in node.names if a.name.startswith("_")]


def core_sources() -> dict[str, str]:
    return {str(p.relative_to(CORE)): p.read_text(encoding="utf-8")
            for p in sorted(CORE.rglob("*.py"))}


def test_the_checks_find_what_they_name():
    body = "\n".join(f"    x{i} = {i}" for i in range(MAX_FUNCTION_LINES))
    assert long_functions(f"def f():\n{body}\n") == [("f", MAX_FUNCTION_LINES + 1)]
    assert long_functions("def g():\n    return 1\n") == []
    assert private_imports("from .intrinsics import _readonly, K\n") == [
        "intrinsics._readonly"]
    assert private_imports("from __future__ import annotations\nimport os\n") == []


def test_no_core_function_is_longer_than_the_limit():
    sources = core_sources()
    assert len(sources) > 30  # the package is where the test looks
    found = {name: long_functions(text) for name, text in sources.items()}
    assert {k: v for k, v in found.items() if v} == {}


def test_no_core_module_imports_a_private_name():
    found = {name: private_imports(text) for name, text in core_sources().items()}
    assert {k: v for k, v in found.items() if v} == {}
