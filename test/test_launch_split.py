"""One run over several hosts: ``formation-launch --only`` (a subset of the processes)
and the joining launcher (no recorder: keeps its UAVs running until stopped)."""

import json
import os
import signal
import sys

import pytest
from nav_msgs.msg import Odometry
from rclpy.qos import qos_profile_sensor_data
from ros_probe import probe_node, run_until_message

from formation_follower.paths import config_dir
from formation_follower.runners.launch_plan import parse_only, process_groups
from formation_follower.sim.scenario.load import load_scenario
from formation_follower.sim.scenario.world import build_world
from formation_follower.tools.launch import main as launch_main

SCENARIO = config_dir() / "scenarios" / "default.yaml"
#: Seconds to wait for the member's UAV to start and publish, and for the launcher to
#: stop after SIGINT (a few seconds on an idle machine): bounds, not timings.
WAIT_S = 180.0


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


def test_joining_launcher_runs_its_uavs_until_stopped(tmp_path):
    """The joining launcher as a user runs it: its UAV comes up and publishes, a SIGINT
    stops it cleanly (not a fixed time: a process stopped while it still imports rclpy
    on a busy machine would not exit 0)."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(config_dir().parent), os.environ.get("PYTHONPATH", "")]))
    cmd = [sys.executable, "-m", "formation_follower.tools.launch", str(SCENARIO), "--out",
           str(tmp_path), "--only", "uav2", "--member-timeout", str(3 * WAIT_S)]
    with probe_node("member_probe") as (node, ex):
        got = []
        node.create_subscription(Odometry, "/uav2/odometry", got.append,
                                 qos_profile_sensor_data)
        proc, out = run_until_message(cmd, env, ex, got, WAIT_S)
    assert got, (f"expected /uav2/odometry from the member's uav_stack within {WAIT_S:g} s, "
                 f"none came; launcher exit {proc.returncode}:\n{out}")
    assert proc.returncode == 0, f"expected exit status 0, got {proc.returncode}:\n{out}"
    info = json.loads((tmp_path / "member.json").read_text())
    assert info["exit_codes"] == {"uav2": 0} and info["died_early"] == [], (info, out)
    assert info["signal"] == signal.SIGINT, info
    assert info["processes"]["uav2"]["cpu_s"] > 0.0, info


def test_joining_launcher_stops_at_its_member_timeout(tmp_path):
    """--member-timeout bounds a member run that nobody stops: the launcher stops its UAV
    and reports it (whose exit status is not checked: on a busy machine it may still be
    importing rclpy after 1 s; the clean stop is the test above)."""
    code = launch_main([str(SCENARIO), "--out", str(tmp_path), "--only", "uav2",
                        "--member-timeout", "1"])
    info = json.loads((tmp_path / "member.json").read_text())
    assert code == 0 and info["died_early"] == [], (code, info)
    assert info["signal"] is None and set(info["exit_codes"]) == {"uav2"}, info


def test_joining_launcher_refuses_the_target(tmp_path, capsys):
    assert launch_main([str(SCENARIO), "--out", str(tmp_path), "--only", "uav1,target"]) == 2
    assert "UAV processes only" in capsys.readouterr().err
