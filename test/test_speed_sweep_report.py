"""The speed sweep's summary table (research/speed_sweep.py) from a few hand-made runs."""

from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "research"))

import speed_sweep  # noqa: E402


def runs(rows: list[tuple]) -> pd.DataFrame:
    cols = ["law", "N", "set", "path", "speed", "killed", "ok", "v_lim_fraction"]
    return pd.DataFrame(rows, columns=cols)


def test_passes_up_to_stops_at_the_first_speed_with_a_miss():
    df = runs([("exact", 3, "fast", "circle", 1.0, False, True, 0.125),
               ("exact", 3, "fast", "square", 1.0, False, True, 0.3),
               ("exact", 3, "fast", "circle", 2.0, False, True, 0.25),
               ("exact", 3, "fast", "square", 2.0, False, False, 0.6),
               ("exact", 3, "fast", "circle", 3.0, False, True, 0.375)])
    # 3 m/s passes again, but 2 m/s missed on the square: the envelope ends at 1 m/s
    assert speed_sweep.passes_up_to(df) == "1 m/s (30%), first miss square 2 m/s"
    assert speed_sweep.passes_up_to(df[df["path"] == "circle"]) == "3 m/s (38%)"
    assert speed_sweep.passes_up_to(df[df["speed"] == 2.0]) == "none, first miss square 2 m/s"


def test_envelope_table_has_a_row_per_law_size_and_set_with_the_kill_apart():
    df = runs([("mixing", 6, "fast", "circle", 1.0, False, True, 0.1),
               ("mixing", 6, "fast", "circle", 1.0, True, False, 0.1)])
    lines = speed_sweep.envelope_table(df).splitlines()
    assert lines[2:] == ["| mixing | 6 | fast | 1 m/s (10%) | none, first miss circle 1 m/s |"]
