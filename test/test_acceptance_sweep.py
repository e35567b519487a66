"""The acceptance sweep of issue 16 (research/sweeps/) and its report
(research/acceptance_report.py): the grid files expand to the runs they promise, and
the goal table counts what the goals say."""

from __future__ import annotations

import importlib.util
import json
import math
from pathlib import Path

import pandas as pd
import pytest
from follower_fixtures import SWEEPS

from formation_follower.sim.scenario.yaml_io import parse_yaml
from formation_follower.tools.sweep import _Parser
from formation_follower.tools.sweep_grid import expand, parse_grid, parse_seeds

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("acceptance_report",
                                               ROOT / "research" / "acceptance_report.py")
report = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(report)


def _args(name: str):
    ap = _Parser(fromfile_prefix_chars="@")
    ap.add_argument("--grid", action="append", default=[])
    ap.add_argument("--seeds")
    return ap.parse_args([f"@{SWEEPS / name}"])


def test_full_grid_is_the_issues_sweep():
    a = _args("acceptance_full.args")
    grids = dict(parse_grid(a.grid))
    sizes = [(d["size"], d["side"]) for d in map(parse_yaml, grids["formation"])]
    assert sizes == [(n, 6.0) for n in range(3, 13)] + [(16, 4.0), (24, 4.0)]
    assert grids["follower.file"] == ["original.yaml", "exact.yaml", "mixing.yaml"]
    paths = [report.path_name(parse_yaml(v)) for v in grids["target.path"]]
    assert paths == ["thesis", "circle", "figure8", "stop-and-go"]
    assert parse_seeds(a.seeds) == [0, 1, 2]
    runs = math.prod(len(v) for v in grids.values()) * 3
    assert runs == 3456 == len(report.FULL_SIZES) * report.RUNS_PER_SIZE


def test_subset_grid_expands_against_the_scenario():
    a = _args("acceptance_subset.args")
    specs = expand(SWEEPS / "acceptance.yaml", parse_grid(a.grid), parse_seeds(a.seeds))
    assert len(specs) == 144 and len({s.key for s in specs}) == 144
    assert sorted({s.size for s in specs}) == [3, 6, 12]
    killed = [s for s in specs if s.scenario["faults"]["kill"]]
    assert len(killed) == 72 and all(s.scenario["faults"]["kill"][0]["at"] == 30.0
                                     for s in killed)


def test_seeds_grid_is_the_full_grid_cut_to_three_sizes_with_avoidance():
    a = _args("acceptance_on_seeds.args")
    full = dict(parse_grid(_args("acceptance_full.args").grid))
    grids = dict(parse_grid(a.grid))
    sizes = [parse_yaml(v)["size"] for v in grids["formation"]]
    assert sizes == [3, 6, 12]
    assert grids["formation"] == [v for v in full["formation"]
                                  if parse_yaml(v)["size"] in (3, 6, 12)]
    for key in ("follower.file", "target.path", "terrain", "faults"):
        assert grids[key] == full[key]
    assert grids["follower.overrides.collisionAvoidance"] == ["true"]
    specs = expand(SWEEPS / "acceptance.yaml", parse_grid(a.grid), parse_seeds(a.seeds))
    assert len(specs) == 3 * 3 * 4 * 2 * 2 * 3 == 432
    assert {s.scenario["terrain"]["type"] for s in specs} == {"flat", "plane"}


def test_pair_probe_is_the_seeds_grid_cut_to_three_uavs_with_a_kill():
    grids = dict(parse_grid(_args("pair_spacing_probe.args").grid))
    seeds = dict(parse_grid(_args("acceptance_on_seeds.args").grid))
    assert [parse_yaml(v)["size"] for v in grids["formation"]] == [3]
    assert grids["formation"] == seeds["formation"][:1]
    for key in ("follower.file", "target.path", "terrain",
                "follower.overrides.collisionAvoidance"):
        assert grids[key] == seeds[key]
    assert grids["faults"] == seeds["faults"][1:]  # the faults-on value: uav2 killed
    specs = expand(SWEEPS / "acceptance.yaml", parse_grid(_args("pair_spacing_probe.args").grid),
                   [0, 1, 2])
    assert len(specs) == 72 and all(s.scenario["faults"]["kill"] for s in specs)


@pytest.mark.parametrize("name, sizes, runs", [
    ("acceptance_kill_seeds.args", list(range(3, 13)), 720),
    ("acceptance_kill_seeds16.args", [16], 72),
    ("acceptance_kill_seeds24.args", [24], 72)])
def test_kill_grids_are_the_full_grids_runs_with_a_kill(name, sizes, runs):
    full = dict(parse_grid(_args("acceptance_full.args").grid))
    a = _args(name)
    grids = dict(parse_grid(a.grid))
    assert [parse_yaml(v)["size"] for v in grids["formation"]] == sizes
    assert grids["formation"] == [v for v in full["formation"]
                                  if parse_yaml(v)["size"] in sizes]
    for key in ("follower.file", "target.path", "terrain"):
        assert grids[key] == full[key]
    assert grids["faults"] == full["faults"][1:]  # uav2 killed at 30 s
    assert grids["follower.overrides.collisionAvoidance"] == ["true"]
    specs = expand(SWEEPS / "acceptance.yaml", parse_grid(a.grid), parse_seeds(a.seeds))
    assert len(specs) == runs and all(s.scenario["faults"]["kill"] for s in specs)


def test_goal_table_counts_the_goals():
    faults_on = json.dumps({"drop_rate": 0.05, "latency": 0.03, "outlier_rate": 0.01,
                            "kill": [{"uav": 2, "at": 30.0}]})
    faults_off = json.dumps({"drop_rate": 0.0, "latency": 0.0, "outlier_rate": 0.0,
                             "kill": []})
    rows = []
    for avoid, sep in ((True, 2.5), (False, 1.0)):
        for faults, gap in ((faults_off, 100.0), (faults_on, 100.0)):
            rows.append({"status": "ok", "law": "mixing", "seed": 0,
                         "formation": json.dumps({"size": 6, "side": 6.0}),
                         "faults": faults, "target.path": json.dumps({"type": "circle"}),
                         "terrain": json.dumps({"type": "flat"}),
                         report.AVOID: avoid, "min_separation": sep,
                         "bearing_gap_max": gap, "target_visible_all": 0.95,
                         "target_visible_any": 1.0, "run_cpu": 5.0})
    df = report.load_frame(pd.DataFrame(rows))
    # N = 6: the goal is 90 deg; with a UAV killed (N_live = 5) it is 108 deg
    assert df["gap_goal"].tolist() == [90.0, 108.0, 90.0, 108.0]
    table = report.goal_table(df)
    line = [x for x in table.splitlines() if x.startswith("| mixing | 6 |")][0]
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[2:7] == ["2", "1.00", "**0.50**", "0.950", "1.000"]  # on
    assert cells[7:12] == ["2", "0.00", "0.50", "0.950", "1.000"]  # off: no bold
    assert "gap 100 > 90 deg" in report.misses(df)
