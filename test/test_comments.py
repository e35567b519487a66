"""Comments that age well: the package's docstrings and comments stay under a fifth of its
lines and carry no issue numbers, section tags or pointers to pages that no longer exist; the
thesis is cited by equation, figure or table number, never by its section numbers."""

from __future__ import annotations

import ast
import io
import re
import tokenize
from pathlib import Path

from formation_follower.core.params.follower_params import PARAM_SPECS

PACKAGE = Path(__file__).resolve().parents[1] / "formation_follower"
SOURCES = sorted(PACKAGE.rglob("*.py"))
TAG = re.compile(r"\bissues? #?\d+|\bsections? \d+(?![.\d])|\bdesign\.md\b|\bresults\.md\b"
                 r"|\bacceptance\.md\b", re.I)
# A thesis section number: after "thesis" or "section", any x.y.z, or "(x.y" closed by , or ).
SECTION = re.compile(r"\bthesis'?s?,? (?:section )?[1-6]\.\d|\bsection [1-6]\.\d"
                     r"|(?<![\w.=])[1-6]\.[1-9]\.[1-9](?![\w.])|\([1-6]\.[1-9](?=[,)])", re.I)
ROOT = PACKAGE.parent
REFERENCE = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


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


def section_numbers(source: str) -> list[tuple[int, str]]:
    """(line, match) of every thesis section number in the docstrings and comments of ``source``."""
    lines = source.splitlines()
    return [(n, m.group(0)) for n in sorted(comment_lines(source))
            for m in SECTION.finditer(lines[n - 1])]


def test_the_section_pattern_by_hand():
    text = ("(thesis 2.6, 4.4) (2.2.5) as 2.3.1 says, section 4.4, (4.4) | eq. (12), (0.5 s), "
            "figure 16, (2.5 m), Table 4, (52)-(56), v1.2.3, x=1.2.3")
    assert [m.group(0) for m in SECTION.finditer(text)] == [
        "thesis 2.6", "2.2.5", "2.3.1", "section 4.4", "(4.4"]
    source = ('"""Roles (thesis 2.6)."""\n\nf(height_ratios=(2.2, 1.0))\n'
              '# hysteresis (2.2.5)\ns = "(4.4)"\n')
    assert section_numbers(source) == [(1, "thesis 2.6"), (4, "2.2.5")]


def test_the_thesis_is_cited_by_equation_figure_or_table_not_section():
    found = [f"{p.relative_to(ROOT)}:{n}: {m}" for p in SOURCES
             for n, m in section_numbers(p.read_text(encoding="utf-8"))]
    found += [f"param {s.name}: {m.group(0)}" for s in PARAM_SPECS
              for m in SECTION.finditer(s.description)]
    assert not found, "\n".join(found[:20])


def test_the_reference_pages_cite_no_thesis_section():
    found = [f"{d.relative_to(ROOT)}:{n}: {m.group(0)}" for d in REFERENCE
             for n, line in enumerate(d.read_text(encoding="utf-8").splitlines(), 1)
             for m in SECTION.finditer(line)]
    assert not found, "\n".join(found[:20])
