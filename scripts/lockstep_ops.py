"""Count the arithmetic a piece of Python executes: the operators and math calls of the
lines it runs (used by ``scripts/bench_lockstep_floor.py``).

Each simple statement counts its operators (``+ - * / ** %``, unary minus, ``not``, each
comparison, each ``and``/``or``, a conditional expression) and its calls of ``math``
functions and of ``abs``, ``min``, ``max``; a compound statement (``if``, ``elif``,
``while``, ``for``) counts only its test. A statement counts once each time it starts
(a line event on its first line that does not come from inside the same statement).
Calls of Python functions are not operations: the counter follows them into their own
lines. Indexing, attribute access, tuple building and returns are not counted either, so
the count is a lower bound on the elementwise operations a vectorised form of the same
code needs.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

#: Called names that are one elementwise operation (the rest are Python calls, followed)
MATH_CALLS = frozenset({
    "abs", "min", "max", "atan2", "atan", "acos", "asin", "cos", "sin", "tan", "sqrt",
    "hypot", "exp", "log", "copysign", "fabs", "floor", "ceil", "isfinite", "isnan",
})


def expression_ops(node: ast.AST) -> int:
    """The operations of one expression or simple statement (see the module docstring)."""
    ops = 0
    for sub in ast.walk(node):
        if isinstance(sub, (ast.BinOp, ast.IfExp)):
            ops += 1
        elif isinstance(sub, ast.UnaryOp) and not isinstance(sub.op, ast.UAdd):
            ops += 1
        elif isinstance(sub, ast.Compare):
            ops += len(sub.ops)
        elif isinstance(sub, ast.BoolOp):
            ops += len(sub.values) - 1
        elif isinstance(sub, ast.AugAssign):
            ops += 1
        elif isinstance(sub, ast.Call):
            f = sub.func
            name = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")
            if name in MATH_CALLS:
                ops += 1
    return ops


def statement_ops(source: str) -> dict[int, tuple[int, int]]:
    """First line of every statement -> (its operations, its last line).

    Parameters
    ----------
    source : str
        A module's source text.
    """
    table: dict[int, tuple[int, int]] = {}
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.If, ast.While)):
            table[node.lineno] = (expression_ops(node.test), node.test.end_lineno)
        elif isinstance(node, (ast.For, ast.AsyncFor)):
            table[node.lineno] = (expression_ops(node.iter), node.iter.end_lineno)
        elif isinstance(node, ast.stmt) and not isinstance(
                node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef, ast.With,
                       ast.Try, ast.Match)):
            table[node.lineno] = (expression_ops(node), node.end_lineno)
    return table


class OpCounter:
    """A context manager counting the operations executed in the files under ``root``.

    Parameters
    ----------
    root : Path
        Only frames whose code lies under this directory are counted.

    Attributes
    ----------
    ops : int
        Operations counted so far.
    statements : int
        Statements started so far.
    """

    def __init__(self, root: Path) -> None:
        self.root = str(Path(root).resolve())
        self.ops = 0
        self.statements = 0
        self._tables: dict[str, dict[int, tuple[int, int]] | None] = {}
        self._last: dict[int, tuple[int, int]] = {}  # frame id -> (first, last) line now

    def _table(self, filename: str) -> dict[int, tuple[int, int]] | None:
        table = self._tables.get(filename, False)
        if table is False:
            table = None
            if str(Path(filename).resolve()).startswith(self.root):
                table = statement_ops(Path(filename).read_text())
            self._tables[filename] = table
        return table

    def _global(self, frame, event, arg):
        if event != "call":
            return None
        if frame.f_code.co_name.startswith("<"):  # a comprehension: its statement counted
            return None
        table = self._table(frame.f_code.co_filename)
        if table is None:
            return None

        def local(frame, event, arg, _table=table):
            if event == "line":
                line, key = frame.f_lineno, id(frame)
                span = self._last.get(key)
                entry = _table.get(line)
                # inside the multi-line statement being run: a continuation, not a start
                inside = span is not None and span[0] <= line <= span[1] and span[0] != span[1]
                if entry is not None and not inside:
                    self.ops += entry[0]
                    self.statements += 1
                    self._last[key] = (line, entry[1])
                elif entry is None and span is not None and not span[0] <= line <= span[1]:
                    self._last.pop(key, None)
            elif event == "return":
                self._last.pop(id(frame), None)
            return local
        return local

    def __enter__(self) -> OpCounter:
        self._previous = sys.gettrace()
        sys.settrace(self._global)
        return self

    def __exit__(self, *exc) -> None:
        sys.settrace(self._previous)
