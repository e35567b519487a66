"""Several formations in the multi-process mode: ``formation-launch`` of two formations of
three (``test/data/formations_2x3.yaml``), their UAVs under ``/a/uav<i>`` and ``/b/uav<i>``,
each formation's target process and topic, the recorder and the metrics per formation,
and the SROS2 policy and trust lists of the prefixed names.

Real time on a shared machine: the bounds are loose (see test_launch.py); how well the
formations fly is asserted in lockstep and the ros mode (test_formations.py,
test_inprocess.py).
"""

from __future__ import annotations

import json
from pathlib import Path

from ros_probe import STARTUP_LEAD
from rosbags.highlevel import AnyReader

from formation_follower.runners.sros2_policy import read_policy
from formation_follower.sim.scenario.load import load_scenario
from formation_follower.sim.scenario.world import build_world, node_parameters
from formation_follower.tools.launch import main as launch_main

SCENARIO = Path(__file__).parent / "data" / "formations_2x3.yaml"


def test_two_formations_fly_in_processes_of_their_own(tmp_path, capsys):
    out = tmp_path / "run"
    code = launch_main([str(SCENARIO), "--out", str(out), "--uavs-per-process", "2",
                        "--startup-lead", str(STARTUP_LEAD), "--no-plots"])
    assert code == 0, f"expected exit status 0, got {code}: {capsys.readouterr().err}"
    doc = json.loads((out / "metrics.json").read_text())
    run = doc["run"]
    # two UAVs a process: a/uav3 and b/uav1 (UAVs 3 and 4 of the airspace) share one
    assert run["exit_codes"] == {"recorder": 0, "uav1-2": 0, "uav3-4": 0, "uav5-6": 0,
                                 "a.target": 0, "b.target": 0}, run["exit_codes"]
    with AnyReader([out / "run"]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    for topic in ("/a/target/odometry", "/b/target/odometry", "/a/uav1/odometry",
                  "/b/uav3/reference", "/b/uav2/target_detection"):
        assert counts.get(topic, 0) >= 10, (topic, counts)
    # every graph watch knew the prefixed members: no stranger, no ERROR at any time
    assert [a for a in run["alerts"] if a["level"] != 0] == [], run["alerts"]
    assert set(doc["formations"]) == {"a", "b"}
    for name, m in doc["formations"].items():  # each films its own target (loose: real time)
        assert m["target_visible_any"] >= 0.5, (name, m["target_visible_any"])
    assert doc["min_separation_across"] > 2.0, doc["min_separation_across"]


def test_the_policy_and_the_trust_lists_name_the_prefixed_nodes(tmp_path):
    path = tmp_path / "policy.xml"
    assert launch_main([str(SCENARIO), "--sros2-policy", str(path)]) == 0
    policy = read_policy(path)
    assert set(policy) == {*(f"/formation/uav{i}" for i in range(1, 7)),
                           "/formation/a/target", "/formation/b/target", "/formation/recorder"}
    (target,) = policy["/formation/b/target"]
    assert (target.namespace, target.node) == ("/b", "target")
    assert "/b/target/odometry" in target.publish
    follower = next(p for p in policy["/formation/uav4"] if p.node == "follower")
    assert follower.namespace == "/b/uav1"
    assert {"/b/uav1/reference", "/b/uav1/formation/peer_state"} <= set(follower.publish)
    assert {"/b/uav3/odometry", "/b/uav2/formation/predicted_velocity"} <= set(
        follower.subscribe)
    camera = next(p for p in policy["/formation/uav4"] if p.node == "camera_simulator")
    assert "/b/target/odometry" in camera.subscribe
    assert "/a/target/odometry" not in camera.subscribe
    trusted = node_parameters(build_world(load_scenario(SCENARIO)), 4)["follower"][
        "trustedPublishers"]
    assert {"/a/uav1/follower", "/b/uav3/mpc_tracker", "/a/target", "/b/target",
            "/recorder"} <= set(trusted)
    assert "/uav1/follower" not in trusted
