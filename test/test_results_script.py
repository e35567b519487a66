"""The parts of ``research/make_results.py`` that need no study run: keeping the
hand-written block and the tail of an existing results.md (``results_notes``), and the
number formatting of its tables (``results_text``).

Expected values by hand; the repository's own docs/research/results.md is checked against its
known layout (sections 7-12 by hand after the script's sections 1-6).
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

SCRIPTS = Path(__file__).resolve().parents[1] / "research"
sys.path.insert(0, str(SCRIPTS))  # the script's parts are plain modules beside it

from results_notes import BEGIN_NOTES, DEFAULT_NOTES, END_NOTES, keep_notes, keep_tail  # noqa: E402
from results_text import fmt, table  # noqa: E402


def test_a_rerun_keeps_the_notes_and_the_tail(tmp_path):
    old = tmp_path / "results.md"
    old.write_text(f"# 1. generated\nold numbers\n{BEGIN_NOTES}\n- mine\n{END_NOTES}\n\n"
                   "## 7. by hand\nkept\n\n\n", encoding="utf-8")
    assert keep_notes(old) == f"{BEGIN_NOTES}\n- mine\n{END_NOTES}"
    assert keep_tail(old) == "\n## 7. by hand\nkept\n"


def test_no_file_or_no_markers_gives_the_default_notes_and_no_tail(tmp_path):
    missing = tmp_path / "none.md"
    default = f"{BEGIN_NOTES}\n{DEFAULT_NOTES}{END_NOTES}"
    assert keep_notes(missing) == default and keep_tail(missing) == ""
    plain = tmp_path / "plain.md"
    plain.write_text("# results\nno markers\n", encoding="utf-8")
    assert keep_notes(plain) == default and keep_tail(plain) == ""
    swapped = tmp_path / "swapped.md"  # end before begin: not a block
    swapped.write_text(f"{END_NOTES}\n{BEGIN_NOTES}\n", encoding="utf-8")
    assert keep_notes(swapped) == default


def test_the_repository_results_keep_sections_7_on():
    # docs/research/results.md: sections 1-6 are the script's, 7 on the benchmarks' and by hand
    path = Path(__file__).resolve().parents[1] / "docs" / "research" / "results.md"
    tail, notes = keep_tail(path), keep_notes(path)
    assert tail.lstrip("\n").startswith("## 7. Reliability")
    assert [int(line.split(".")[0][3:]) for line in tail.splitlines()
            if line.startswith("## ")] == list(range(7, 13))
    assert notes.startswith(BEGIN_NOTES) and notes.endswith(END_NOTES)
    assert "### Notes (hand-written" in notes and "## " not in notes.replace("### ", "")


@pytest.mark.parametrize(("value", "text"), [
    (None, "-"), (True, "yes"), (7, "7"), (0.0, "0"), (float("nan"), "-"),
    (0.012345, "0.0123"), (2.71828, "2.72"), (1234.5, "1230"), (98765.0, "98800"),
    ({"b": 2, "a": 1, "c": 0}, "a 1, b 2"), ({"a": 0}, "0"), ("x", "x")])
def test_fmt(value, text):
    assert fmt(value) == text


def test_table():
    assert table(["law", "N"], [["exact", 3], ["mixing", 0.5]]).splitlines() == [
        "| law | N |", "| --- | --- |", "| exact | 3 |", "| mixing | 0.5 |"]
