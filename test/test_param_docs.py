"""docs/parameters.md is generated from ``PARAM_SPECS`` and config/*.yaml, and is up to date.

The checked-in file must be what ``formation-params --markdown`` prints now; the parts of
the generator are checked against tables written out by hand.
"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

from formation_follower.core.params.follower_params import PARAM_SPECS, SPEC_BY_NAME
from formation_follower.core.params.specs import ParamSpec
from formation_follower.paths import config_dir
from formation_follower.tools.param_docs import COMMAND, files_table, fmt_range, render
from formation_follower.tools.params_cli import main as params_cli

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "parameters.md"
ROW = re.compile(r"^\| `([\w.]+)` \| (\w+) \| ", re.M)


def test_the_checked_in_reference_is_not_stale():
    assert DOC.read_text(encoding="utf-8") == render(ROOT / "config"), \
        f"docs/parameters.md is stale: run `{COMMAND}`"


def test_every_key_has_one_row_with_its_type():
    rows = ROW.findall(render(ROOT / "config").split("## The shipped parameter files")[0])
    assert [name for name, _ in rows] == [s.name for s in PARAM_SPECS]
    assert all(SPEC_BY_NAME[name].type.__name__ == t for name, t in rows)


def test_a_changed_spec_changes_the_reference():
    spec = SPEC_BY_NAME["alpha"]
    changed = tuple(dataclasses.replace(s, default=2.5) if s is spec else s for s in PARAM_SPECS)
    text = render(ROOT / "config", changed)
    assert text != render(ROOT / "config")
    assert "| `alpha` | float | 2.5 | m/s | [0.0, 100.0] | yes | alpha of (10)-(11) |" in text


def test_ranges_by_hand():
    def spec(**kw) -> ParamSpec:
        return ParamSpec("k", float, 1.0, "m", "d", **kw)

    assert fmt_range(spec()) == ""
    assert fmt_range(spec(min=0.0)) == ">= 0.0"
    assert fmt_range(spec(min=0.0, min_open=True)) == "> 0.0"
    assert fmt_range(spec(max=2.0)) == "<= 2.0"
    assert fmt_range(spec(min=0, max=math.pi)) == "[0.0, 3.14159]"
    assert fmt_range(spec(min=0.0, min_open=True, max=1e6)) == "(0.0, 1e+06]"
    assert fmt_range(ParamSpec("k", str, "", "", "d", choices=("", "a"))) == '`""`, `a`'


def test_files_table_lists_only_what_differs_from_the_default():
    specs = [SPEC_BY_NAME["alpha"], SPEC_BY_NAME["beta"], SPEC_BY_NAME["yawRule"]]
    files = {"a.yaml": {"alpha": 1.5, "beta": 2, "yawRule": "target"},
             "b.yaml": {"alpha": "3.0"}}
    assert files_table(specs, files).splitlines() == [
        "| key | `a.yaml` | `b.yaml` |", "| --- | --- | --- |",
        "| `alpha` |  | 3.0 |", "| `beta` | 2.0 |  |", "| `yawRule` | target |  |"]


def test_formation_params_markdown_prints_it(capsys):
    assert params_cli(["--markdown"]) == 0
    assert capsys.readouterr().out == render(config_dir())
