"""The ros mode (``runners/inprocess.py``): the real nodes on rclpy's executor, simulated
time, against the lockstep simulator bit for bit."""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np

from formation_follower.paths import config_dir
from formation_follower.runners.lockstep import LockstepSim
from formation_follower.sim.scenario.load import load_scenario
from formation_follower.sim.scenario.world import build_world

SCENARIO = config_dir() / "scenarios" / "default.yaml"


def _run(sets, prepare=None, finish=None):
    """The scenario in the ros mode; ``prepare(run)`` before it, ``finish(run)`` after it
    while the nodes still exist."""
    from formation_follower.runners.inprocess import InProcessRun

    sc = load_scenario(SCENARIO, sets)
    run = InProcessRun(build_world(sc), domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    try:
        if prepare is not None:
            prepare(run)
        log = run.run()
        if finish is not None:
            finish(run)
    finally:
        run.close()
    return run, log


def _assert_same(a, b) -> None:
    for name in ("positions", "setpoint", "pixel_error", "target_estimate", "alive",
                 "detected", "target"):
        # equal to the bit, NaN where the other has NaN (a dead UAV's samples)
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert a.rejected == b.rejected


def test_a_kill_matches_lockstep_and_no_message_is_lost():
    """A killed UAV: the same run as lockstep; every message published was taken (the
    best-effort queues never overflow). (With ``faults.latency`` or ``faults.drop_rate``
    the trajectories still match but the recorded detections / the drop draws do not,
    in the ros mode of before too.)"""
    sets = ["formation.size=4", "duration=2", "faults.kill=[{uav: 2, at: 1.0}]"]
    run, log = _run(sets)
    ref = LockstepSim(build_world(load_scenario(SCENARIO, sets))).run()
    _assert_same(log, ref)
    assert run.received == run.expected > 1000
    assert run.most_queued == 1  # of the sensor-data depth 5
    assert not log.alive[-1, 1] and log.alive[-1, 0]


def test_rendered_images_through_the_detector_match_the_rendered_lockstep():
    """camera.render: the camera publishes images, the detector node finds the target in
    them; the ros mode gives the rendered lockstep's run bit for bit, a blackout
    included. (The camera at 10 Hz, as in test_vision_loop.py: 45 images, a third of
    the scenario's 30 Hz.)"""
    from formation_follower.runners.rendered import RenderedLockstepSim

    sets = ["formation.size=3", "duration=1.5", "camera.render=true", "camera.rate=10.0",
            "faults.blackout=[[0.6, 0.3]]"]
    _, log = _run(sets)
    ref = RenderedLockstepSim(build_world(load_scenario(SCENARIO, sets))).run()
    seen = (log.t > 0.2) & (log.t < 0.56) | (log.t > 1.1)
    dark = (log.t > 0.72) & (log.t < 0.88)  # a detection counts for 0.1 s
    assert log.detected[seen].all() and not log.detected[dark].any()
    _assert_same(log, ref)


def test_a_subscriber_in_another_participant_does_not_change_the_run():
    """A bag recorder or a Foxglove bridge on the same domain subscribes to the run's
    topics (reliable, deep): it gets copies, in order; the run neither waits for it nor
    changes. (The publishers keep the last 10 samples, REP 2003's default: a watcher
    that does not keep up with a run faster than real time may miss older ones.)"""
    import rclpy
    from nav_msgs.msg import Odometry
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile

    sets = ["formation.size=3", "duration=1"]
    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    got = []
    watcher = rclpy.create_node("watcher", context=ctx)
    for topic in ("/uav1/odometry", "/target/odometry"):
        watcher.create_subscription(Odometry, topic, got.append, QoSProfile(depth=1000))
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(watcher)
    try:
        def matched(run):  # the run's publishers see the watcher (discovery is DDS's)
            pubs = [p for n in run.nodes for p in n.publishers
                    if p.topic_name in ("/uav1/odometry", "/target/odometry")]
            extra = []
            deadline = time.monotonic() + 120.0  # a bound for a busy machine, not a timing
            while time.monotonic() < deadline:
                extra = [p.get_subscription_count() - run.readers[p.topic_name]
                         for p in pubs]
                if min(extra) >= 1:
                    break
                ex.spin_once(timeout_sec=0.01)
            assert min(extra) == 1, (f"expected the watcher matched by each of {len(pubs)} "
                                     f"publishers within 120 s; extra matches: {extra}")

        def last_taken(run):  # the run's publishers still hold their last samples
            frames = ("uav1/fcu", "target")
            newest = dict.fromkeys(frames, -1.0)
            deadline = time.monotonic() + 120.0  # a bound for a busy machine, not a timing
            while min(newest.values()) < run.t_ns * 1e-9 - 1e-9:
                assert time.monotonic() < deadline, (
                    f"the watcher's newest stamps after 120 s: {newest}, the run's last "
                    f"instant {run.t_ns * 1e-9} s")
                seen = len(got)
                ex.spin_once(timeout_sec=0.05)
                for m in got[seen:]:
                    for frame in frames:
                        if frame in m.child_frame_id:
                            newest[frame] = max(newest[frame], m.header.stamp.sec
                                                + 1e-9 * m.header.stamp.nanosec)
        _, log = _run(sets, prepare=matched, finish=last_taken)
    finally:
        ex.shutdown()
        watcher.destroy_node()
        rclpy.shutdown(context=ctx)
    _assert_same(log, LockstepSim(build_world(load_scenario(SCENARIO, sets))).run())
    assert 10 <= len(got) <= 200, f"the watcher received {len(got)} of 200 odometry messages"
    for frame in ("uav1/fcu", "target"):
        stamps = [m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in got
                  if frame in m.child_frame_id]
        assert stamps and stamps == sorted(set(stamps)), (frame, stamps[:5])


def test_two_formations_match_lockstep_with_their_prefixed_names():
    """``formations:`` in the ros mode: each formation's target node and topic
    (``/b/target/odometry``), its UAVs under ``/a/uav<i>`` and ``/b/uav<i>``, rings within a
    formation and avoidance across them; the run is lockstep's bit for bit, per-formation
    targets included, and b/uav3's setpoint is moved by a UAV of formation a."""
    import copy

    import yaml

    from formation_follower.runners.inprocess import InProcessRun
    from formation_follower.sim.scenario.load import Scenario

    doc = yaml.safe_load((Path(__file__).parent / "data" / "formations_2x3.yaml").read_text())
    doc = copy.deepcopy(doc) | {"duration": 2.0}
    for f, y in zip(doc["formations"], (4.0, -4.0), strict=True):  # 8 m apart: they meet
        f["target"]["path"]["points"] = [[0.0, y], [40.0, y]]
    world = build_world(Scenario.from_dict(doc))
    run = InProcessRun(world, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    try:
        log = run.run()
        topics = {p.topic_name for n in run.nodes for p in n.publishers}
        b3 = next(n for n in run.followers if n.get_namespace() == "/b/uav3")
        heard = set(b3.peers.index)
    finally:
        run.close()
    ref = LockstepSim(build_world(Scenario.from_dict(doc))).run()
    _assert_same(log, ref)
    np.testing.assert_array_equal(log.targets, ref.targets)
    np.testing.assert_array_equal(log.avoided, ref.avoided)
    assert {"/a/target/odometry", "/b/target/odometry", "/b/uav3/reference"} <= topics
    assert heard == {"a/uav1", "a/uav2", "a/uav3", "b/uav1", "b/uav2"}
    assert log.avoided[:, 5].any() and not log.avoided[:, 3:5].any()
    assert run.received == run.expected
