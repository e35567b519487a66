"""Only members fly the formation, with DDS: a multi-process formation of four, a foreign
node publishing plausible detections on /uav1/target_detection from t = 6 s to 16 s
(``faults.intruder``).

- uav1's follower reports an ERROR on /diagnostics naming the topic, the node, its
  namespace and its GID within 2 s of the intruder being *discoverable*: the moment its
  publisher had matched every subscription the graph showed on the topic (the intruder
  notes it itself; what DDS discovery takes before that is not the watch's delay). The
  ERROR's time is when the recorder heard it. Both are wall-clock times of one host.
- every camera truly sees the target at >= 90 % of the ticks (the target projected from
  the recorded poses: the intruder's fake detections are in the recorded detections);
- no pair comes closer than 2 m; the ERROR clears after the intruder has left;
- the SROS2 policy ``formation-launch --sros2-policy`` writes names exactly the topics and
  services of the running graph, process by process (an observer polls the graph API).

One run (a module fixture); waits are for conditions with generous timeouts.
"""

import os
import threading
import time

import pytest
import rclpy
from rclpy.context import Context
from ros_probe import STARTUP_LEAD
from security_fixtures import true_visibility

from formation_follower.core.security.graph import LEVEL_ERROR, LEVEL_OK
from formation_follower.paths import config_dir
from formation_follower.runners.multiprocess import run_multiprocess
from formation_follower.runners.sros2_policy import graph_profile, read_policy
from formation_follower.sim.analysis.metrics import compute_metrics
from formation_follower.sim.scenario.load import load_scenario
from formation_follower.sim.scenario.world import build_world
from formation_follower.tools import launch

DURATION, AT, UNTIL = 26.0, 6.0, 16.0
TOPIC = "/uav1/target_detection"
SETS = ["formation.size=4", f"duration={DURATION:g}",
        f"faults.intruder=[{{topic: {TOPIC}, at: {AT:g}, until: {UNTIL:g}}}]"]


class GraphObserver(threading.Thread):
    """Polls the graph every 0.5 s: (wall time, {(ns, node): (enclave, NodeProfile)})."""

    def __init__(self) -> None:
        super().__init__(daemon=True)
        self.stop = threading.Event()
        self.snapshots: list[tuple[float, dict]] = []

    def run(self) -> None:
        ctx = Context()
        rclpy.init(context=ctx, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
        node = rclpy.create_node("graph_observer", context=ctx)
        try:
            while not self.stop.is_set():
                snap = {(ns, n): (enclave, graph_profile(node, ns, n))
                        for n, ns, enclave in node.get_node_names_and_namespaces_with_enclaves()
                        if n != "graph_observer"}
                self.snapshots.append((time.time(), snap))
                self.stop.wait(0.5)
        finally:
            node.destroy_node()
            rclpy.shutdown(context=ctx)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("intruded")
    scenario = config_dir() / "scenarios" / "default.yaml"
    assert launch.main([str(scenario), *sum((["--set", s] for s in SETS), []),
                        "--sros2-policy", str(out / "policy.xml")]) == 0
    world = build_world(load_scenario(scenario, SETS))
    observer = GraphObserver()
    observer.start()
    try:
        log, info = run_multiprocess(world, out / "run", startup_lead=STARTUP_LEAD)
    finally:
        observer.stop.set()
        observer.join(timeout=30)
    return {"world": world, "log": log, "info": info, "out": out, "observer": observer,
            "metrics": compute_metrics(log, constraints=world.constraints)}


def alerts(info, name):
    return [a for a in info["alerts"] if a["name"] == name]


def test_the_intruder_is_an_error_within_2_s_of_being_discoverable_naming_it(run):
    (intruder,) = run["info"]["intruders"]
    assert intruder["created"] >= AT - 0.1 and "matched" in intruder, intruder
    errors = [a for a in alerts(run["info"], "uav1/follower/graph") if a["level"] == LEVEL_ERROR]
    assert errors, run["info"]["alerts"]
    first = errors[0]
    assert first["t"] - intruder["matched"] <= 2.0, (first["t"], intruder)
    v = first["values"]
    assert (v["stranger0.topic"], v["stranger0.node"], v["stranger0.namespace"]) == (
        TOPIC, "/intruder", "/")
    assert len(v["stranger0.gid"].replace(".", "")) == 32  # 16 bytes of hex
    for part in (TOPIC, "node /intruder", "namespace /", v["stranger0.gid"]):
        assert part in first["message"]
    log = (run["out"] / "run" / "logs" / "uav1.log").read_text()
    assert f"stranger on {TOPIC}: node /intruder (namespace /, GID {v['stranger0.gid']}" in log
    # the other followers read no detections of uav1: no error of theirs
    for i in (2, 3, 4):
        assert all(a["level"] == LEVEL_OK for a in alerts(run["info"], f"uav{i}/follower/graph"))


def test_the_error_clears_after_the_intruder_left(run):
    (intruder,) = run["info"]["intruders"]
    seq = alerts(run["info"], "uav1/follower/graph")
    k = next(i for i, a in enumerate(seq) if a["level"] == LEVEL_ERROR)
    cleared = [a for a in seq[k:] if a["level"] == LEVEL_OK]
    assert cleared and cleared[0]["t"] >= intruder["destroyed"], (seq, intruder)
    assert run["metrics"]["rejected"].get("untrusted_topic", 0) > 0  # its messages dropped


def test_every_camera_still_sees_the_target_and_no_pair_comes_closer_than_2_m(run):
    seen = true_visibility(run["out"] / "run" / "run", run["world"],
                           run["info"]["start_time"], 0.0, DURATION)
    assert all(f >= 0.9 for f in seen.values()), seen
    assert run["metrics"]["min_separation"] >= 2.0


def test_the_policy_names_exactly_the_topics_of_the_running_graph(run):
    policy = read_policy(run["out"] / "policy.xml")
    start = run["info"]["start_time"]
    t, snap = min(run["observer"].snapshots, key=lambda s: abs(s[0] - start - 20.0))
    assert abs(t - start - 20.0) < 5.0, "no graph snapshot near t = 20 s"
    members = {(p.namespace, p.node) for profiles in policy.values() for p in profiles}
    assert set(snap) - members == {("/", "intruder")}  # every node but the intruder
    observed: dict[str, list] = {}
    for key in sorted(members):
        enclave, profile = snap[key]
        observed.setdefault(enclave, []).append(profile)
    assert {e: sorted(ps, key=str) for e, ps in observed.items()} == {
        e: sorted(ps, key=str) for e, ps in policy.items()}
    assert {e for e in policy} == {"/formation/uav1", "/formation/uav2", "/formation/uav3",
                                   "/formation/uav4", "/formation/target",
                                   "/formation/recorder"}
    follower = next(p for p in policy["/formation/uav1"] if p.node == "follower")
    for name in ("/rosout", "/parameter_events", "/uav1/reference"):
        assert name in follower.publish
    assert TOPIC in follower.subscribe and "/uav1/follower/set_parameters" in follower.reply

