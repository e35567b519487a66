"""The ros mode's drain: readiness counted from the publications, against rcl waits.

``InProcessRun.drain`` knows what is ready without an ``rcl`` wait (the due timers, then
the subscriptions that publications reached). The second method is the drain that asks
DDS before every round (``_drain_waiting``, what ``spin_once`` does): both must give the
same callbacks and bit for bit the same run, also when a take finds nothing (the
message not handed over yet) and the drain falls back to waiting.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from formation_follower.paths import config_dir
from formation_follower.sim.scenario import load_scenario
from formation_follower.sim.world import build_world

SCENARIO = config_dir() / "scenarios" / "default.yaml"
SETS = ["formation.size=3", "duration=3", "faults.drop_rate=0.1", "faults.latency=0.02"]


def _run(cls, sets=SETS, prepare=None):
    sc = load_scenario(SCENARIO, sets)
    run = cls(build_world(sc), domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    try:
        if prepare is not None:
            prepare(run)
        log = run.run()
    finally:
        run.close()
    return run, log


def _assert_same(a, b) -> None:
    for name in ("positions", "setpoint", "pixel_error", "target_estimate", "alive",
                 "detected", "target"):
        x, y = getattr(a, name), getattr(b, name)
        assert x.tobytes() == y.tobytes(), name
    assert a.rejected == b.rejected


@pytest.fixture(scope="module")
def classes():
    from formation_follower.nodes.inprocess import InProcessRun

    class Waiting(InProcessRun):
        """Every drain asks DDS what is ready (the rounds of spin_once)."""

        def drain(self, patience: float = 5.0) -> int:
            return self._drain_waiting(patience)

    class Counted(InProcessRun):
        """Counts the rcl waits."""

        waits = 0

        def _wait_ready(self, timeout_ns: int):
            type(self).waits += 1
            return super()._wait_ready(timeout_ns)

    return InProcessRun, Waiting, Counted


def test_counted_drain_is_the_waiting_drain(classes):
    _, Waiting, Counted = classes
    slow, ref = _run(Waiting)
    fast, log = _run(Counted)
    # the only difference allowed: the latched camera_info a follower gets when it joins
    # (TRANSIENT_LOCAL, handed over by DDS on its own thread, once per follower)
    assert abs(fast.callbacks - slow.callbacks) <= 3 and slow.callbacks > 7000
    _assert_same(log, ref)
    # one waiting drain at t = 0 (what the constructors published), none after it
    assert Counted.waits <= 3


class _LateHandle:
    """A subscription handle whose every ``every``-th take finds nothing (the message
    stays in DDS, as one not handed over yet)."""

    def __init__(self, handle, every: int, counter: list) -> None:
        self.handle, self.every, self.counter = handle, every, counter

    def take_message(self, msg_type, raw):
        self.counter[0] += 1
        if self.counter[0] % self.every == 0:
            self.counter[1] += 1
            return None
        return self.handle.take_message(msg_type, raw)


def test_a_take_that_finds_nothing_falls_back_to_waiting(classes):
    InProcessRun, Waiting, _ = classes
    counter = [0, 0]

    def late(run):
        run._entities()
        run._by_rank = [e if e[1] else (e[0], False, _LateHandle(e[2], 31, counter), e[3])
                        for e in run._by_rank]

    _, ref = _run(Waiting)
    run, log = _run(InProcessRun, prepare=late)
    assert counter[1] >= 100  # the fallback ran many times
    _assert_same(log, ref)


def test_kills_rebuild_the_counts(classes):
    InProcessRun, Waiting, _ = classes
    sets = ["formation.size=4", "duration=3", "faults.kill=[{uav: 2, at: 1.0}]"]
    slow, ref = _run(Waiting, sets)
    fast, log = _run(InProcessRun, sets)
    assert abs(fast.callbacks - slow.callbacks) <= 4  # the latched camera_info, as above
    _assert_same(log, ref)
    assert not log.alive[-1, 1] and log.alive[-1, 0]
    assert np.isfinite(log.positions[-1, 0]).all()


def test_rendered_images_through_the_detector_match_the_rendered_lockstep(classes):
    """camera.render: the camera publishes images (message objects), the detector node
    finds the target in them; the ros mode gives the rendered lockstep's run bit for bit
    (the drain before the counted one did not: 0.025 m apart after 3 s)."""
    from formation_follower.vision.loop import RenderedLockstepSim

    InProcessRun, _, _ = classes
    sets = ["formation.size=3", "duration=2", "camera.render=true"]
    _, log = _run(InProcessRun, sets)
    ref = RenderedLockstepSim(load_scenario(SCENARIO, sets)).run()
    assert log.detected[5:].all()  # the detector sees the target
    _assert_same(log, ref)


def test_a_subscriber_in_another_participant_does_not_hold_the_run(classes):
    """A bag recorder or a Foxglove bridge on the same domain subscribes to the run's
    topics: it gets its copies from DDS; the run neither waits for it nor changes."""
    import rclpy
    from nav_msgs.msg import Odometry
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor

    from formation_follower.nodes.common import SENSOR_QOS, FFNode

    InProcessRun, Waiting, _ = classes
    _, ref = _run(Waiting)
    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    got = []
    watcher = FFNode("watcher", context=ctx)
    for topic in ("/uav1/odometry", "/target/odometry"):
        watcher.create_subscription(Odometry, topic, got.append, SENSOR_QOS, raw=True)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(watcher)
    try:
        def matched(run):  # the run's publishers see the watcher (discovery is DDS's)
            run._entities()
            pubs = [p for n in run.nodes for p in n.publishers
                    if p.topic_name in ("/uav1/odometry", "/target/odometry")]
            for _ in range(1000):
                extra = [p.get_subscription_count() - len(run._topic_ranks[p.topic_name])
                         for p in pubs]
                if min(extra) >= 1:
                    break
                ex.spin_once(timeout_sec=0.01)
            assert min(extra) == 1, extra  # the watcher, beside the run's subscriptions
        run, log = _run(InProcessRun, prepare=matched)
        for _ in range(50):
            ex.spin_once(timeout_sec=0.01)
    finally:
        ex.shutdown()
        watcher.destroy_node()
        rclpy.shutdown(context=ctx)
    _assert_same(log, ref)
    assert got  # the watcher received the run's odometry
