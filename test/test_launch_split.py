"""One run over several hosts: ``formation-launch --only`` (a subset of the processes)
and the joining launcher (no recorder: keeps its UAVs running until stopped)."""

import json

import pytest

from formation_follower.paths import config_dir
from formation_follower.sim.scenario import load_scenario
from formation_follower.sim.world import build_world
from formation_follower.tools.launch import main as launch_main
from formation_follower.tools.launch import parse_only, process_groups

SCENARIO = config_dir() / "scenarios" / "default.yaml"


def test_only_lists_and_process_groups_of_a_subset():
    world = build_world(load_scenario(SCENARIO, ["formation.size=6",
                                                 "faults.kill=[{uav: 5, at: 3.0}]"]))
    assert parse_only("uav1-uav3", world) == {"uav1", "uav2", "uav3"}
    assert parse_only("uav4-6,target,recorder", world) == {"uav4", "uav5", "uav6", "target",
                                                            "recorder"}
    for bad in ("uav7", "uavx", "camera", ","):
        with pytest.raises(ValueError, match="--only"):
            parse_only(bad, world)
    assert process_groups(world, 2, {4, 5, 6}) == [[4, 6], [5]]  # the killed UAV alone
    assert process_groups(world, 2) == [[1, 2], [3, 4], [5], [6]]


def test_joining_launcher_runs_its_uavs_until_its_timeout(tmp_path):
    code = launch_main([str(SCENARIO), "--out", str(tmp_path), "--only", "uav2",
                        "--member-timeout", "3"])
    assert code == 0
    info = json.loads((tmp_path / "member.json").read_text())
    assert info["exit_codes"] == {"uav2": 0} and info["died_early"] == []
    assert info["processes"]["uav2"]["cpu_s"] > 0.0


def test_joining_launcher_refuses_the_target(tmp_path, capsys):
    assert launch_main([str(SCENARIO), "--out", str(tmp_path), "--only", "uav1,target"]) == 2
    assert "UAV processes only" in capsys.readouterr().err
