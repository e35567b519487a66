"""Comments that age well: the package's docstrings and comments stay under a fifth of its
lines and carry no issue numbers, section tags or pointers to pages that no longer exist."""

from __future__ import annotations

import ast
import io
import re
import tokenize
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "formation_follower"
SOURCES = sorted(PACKAGE.rglob("*.py"))
TAG = re.compile(r"\bissues? #?\d+|\bsections? \d+(?![.\d])|\bdesign\.md\b|\bresults\.md\b"
                 r"|\bacceptance\.md\b", re.I)


def comment_lines(source: str) -> set[int]:
    """Line numbers (1-based) holding docstring text (module, class, function) or a comment."""
    lines: set[int] = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if (body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant)
                    and isinstance(body[0].value.value, str)):
                lines.update(range(body[0].lineno, body[0].end_lineno + 1))
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type == tokenize.COMMENT:
            lines.add(tok.start[0])
    return lines


def test_comment_lines_counted_by_hand():
    source = ('"""Module.\n\nMore."""\n\nx = 1  # why\n\n\ndef f():\n    """One."""\n'
              '    return "not a docstring"\n')
    assert comment_lines(source) == {1, 2, 3, 5, 9}


def test_docstrings_and_comments_under_a_fifth_of_the_lines():
    total = commented = 0
    for path in SOURCES:
        source = path.read_text(encoding="utf-8")
        total += len(source.splitlines())
        commented += len(comment_lines(source))
    assert commented / total < 0.20, f"{commented} of {total} lines ({commented / total:.1%})"


def test_no_issue_numbers_or_section_tags_in_the_package():
    found = [f"{p.relative_to(PACKAGE.parent)}:{n}: {m.group(0)}" for p in SOURCES
             for n, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1)
             for m in TAG.finditer(line)]
    assert not found, "\n".join(found[:20])
    assert [m.group(0) for m in TAG.finditer(
        "issue 16, section 12, section 4.4, docs/design.md, eq. (12)")] == [
        "issue 16", "section 12", "design.md"]
