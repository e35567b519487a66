"""The house rules outside the core (test_core_structure.py holds the core's): functions
of at most 60 lines of code (the docstring aside), no underscore name imported from
another module. Each check runs on a made-up source first, so it can fail."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "formation_follower"
MAX_CODE_LINES = 60


def long_functions(source: str, limit: int = MAX_CODE_LINES) -> list[tuple[str, int]]:
    """(name, lines) of each function with more than ``limit`` lines besides its docstring."""
    out = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            n = node.end_lineno - node.lineno + 1
            doc = node.body[0]
            if (isinstance(doc, ast.Expr) and isinstance(doc.value, ast.Constant)
                    and isinstance(doc.value.value, str)):
                n -= doc.end_lineno - doc.lineno + 1
            if n > limit:
                out.append((node.name, n))
    return out


def underscore_imports(source: str) -> list[str]:
    """``module.name`` of every underscore name imported from another module."""
    return [f"{node.module or ''}.{a.name}" for node in ast.walk(ast.parse(source))
            if isinstance(node, ast.ImportFrom) and node.module != "__future__"
            for a in node.names if a.name.startswith("_")]


def sources() -> dict[str, str]:
    """Every module of the package outside ``core``, by path."""
    return {str(p.relative_to(PACKAGE)): p.read_text(encoding="utf-8")
            for p in sorted(PACKAGE.rglob("*.py")) if "core" not in p.relative_to(PACKAGE).parts}


def test_the_checks_find_what_they_name():
    body = "\n".join(f"    x{i} = {i}" for i in range(MAX_CODE_LINES - 1))  # + the def
    doc = '    """A docstring\n    of three\n    lines."""\n'
    assert long_functions(f"def f():\n{doc}{body}\n") == []  # the docstring does not count
    assert long_functions(f"def f():\n{body}\n    return 0\n") == [("f", MAX_CODE_LINES + 1)]
    assert underscore_imports("from .plot_style import _DPI, no_data\n") == ["plot_style._DPI"]
    assert underscore_imports("from . import _helpers\n") == ["._helpers"]
    assert underscore_imports("from __future__ import annotations\nimport os\n") == []


def test_no_function_outside_the_core_is_longer_than_the_limit():
    found = sources()
    assert len(found) > 80 and "runners/multiprocess.py" in found
    too_long = {name: long_functions(text) for name, text in found.items()}
    assert {k: v for k, v in too_long.items() if v} == {}


def test_no_module_outside_the_core_imports_an_underscore_name():
    found = {name: underscore_imports(text) for name, text in sources().items()}
    assert {k: v for k, v in found.items() if v} == {}
