"""The ``ros`` mode: every real node of a scenario in one process, on one executor,
driven by a simulated clock.

The clock steps to each timer instant of the lockstep schedule (``set_ros_time_override``;
``/clock`` is published per control tick for listeners) and the executor runs rounds of
``wait_for_ready_callbacks(timeout_sec=0)`` until nothing is ready: every timer due at an
instant runs before any message it publishes is taken, as in lockstep. An empty round does
not prove nothing is in flight (DDS delivers on its own threads), so publishers and
callbacks are wrapped to count sent and taken messages; a drain ends when both agree, and a
lost message fails loudly instead of making the run depend on timing. The same wrappers
record the bag and the metric streams.
"""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path

import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor, TimeoutException
from rclpy.parameter import Parameter
from rclpy.time import Time
from rosgraph_msgs.msg import Clock

from ..nodes.camera_simulator_node import CameraSimulatorNode
from ..nodes.common import DEFAULT_QOS
from ..nodes.detector_node import DetectorNode
from ..nodes.follower_node import FollowerNode
from ..nodes.messages import shared_decode
from ..nodes.mpc_tracker_node import MpcTrackerNode
from ..nodes.recorder_node import UAV_TOPICS, BagWriter, stream_sample
from ..nodes.target_node import TargetNode
from ..sim.analysis.metrics import RunLog
from ..sim.analysis.metrics_airspace import with_groups
from ..sim.analysis.recording import StreamRecorder
from ..sim.scenario.world import MPC_RATE, TARGET_RATE, World, node_parameters, target_parameters
from .lockstep import DETECTION_TIMEOUT, NS, period_ns


def overrides(values: dict) -> list[Parameter]:
    """rclpy parameter overrides from a plain dict, with ``use_sim_time`` on (an override: a
    timer made before simulated time is active fires a step late)."""
    return [Parameter("use_sim_time", value=True)] + [
        Parameter(k, value=v) for k, v in values.items()]


def recorded_streams(world: World) -> dict[str, tuple[str, str | None, int]]:
    """(rosbags type name, stream kind, index) of every topic the run records: a target's
    odometry is ``"target"`` of its formation's index; kind None: bag only."""
    out = {g.target_topic: ("nav_msgs/msg/Odometry", "target", k)
           for k, g in enumerate(world.groups)}
    for u in world.uavs:
        for suffix, (_, typename, kind) in UAV_TOPICS.items():
            out[f"/{u.name}/{suffix}"] = (typename, kind, u.index)
    return out


class InProcessRun:
    """All nodes of a scenario in one process, on a private context of ``domain_id``; the
    bag into ``out_dir`` (None: no bag)."""

    def __init__(self, world: World, out_dir: Path | None = None,
                 domain_id: int | None = None) -> None:
        self.world = world
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        kw = {"context": self.context, "qos_events": False, "start_parameter_services": False}
        self.nodes: list = [TargetNode(namespace=g.namespace, parameter_overrides=overrides(
            target_parameters(world, k)), **kw) for k, g in enumerate(world.groups)]
        self.recorded = recorded_streams(world)
        self.followers: list[FollowerNode] = []
        self.by_index: dict[int, list] = {}
        for u in world.uavs:
            p = node_parameters(world, u.index)
            ns = f"/{u.name}"
            stack = [MpcTrackerNode(namespace=ns, parameter_overrides=overrides(
                         p["mpc_tracker"]), **kw),
                     CameraSimulatorNode(namespace=ns, parameter_overrides=overrides(
                         p["camera_simulator"]), **kw),
                     FollowerNode(namespace=ns, parameter_overrides=overrides(p["follower"]),
                                  **kw)]
            if world.camera.render:  # images through the detector node
                stack.append(DetectorNode(namespace=ns, parameter_overrides=overrides(
                    p["detector"]), **kw))
            self.followers.append(stack[2])
            self.by_index[u.index] = stack
            self.nodes += stack
        self.all_nodes = list(self.nodes)
        self.streams = StreamRecorder(world.size)
        self.bag = BagWriter(Path(out_dir)) if out_dir else None
        self.clock_pub = self.nodes[0].create_publisher(Clock, "/clock", DEFAULT_QOS)
        for n in self.nodes:  # the time comes from _set_time; /clock would repeat it
            for sub in [s for s in n.subscriptions if s.topic_name == "/clock"]:
                n.destroy_subscription(sub)
        self.executor = SingleThreadedExecutor(context=self.context)
        for n in self.nodes:
            self.executor.add_node(n)
        self.expected = 0  # messages published x the run's subscriptions they reach
        self.received = 0  # messages taken by the run's subscriptions
        self.callbacks = 0
        self.most_queued = 0  # the most messages one topic got within one instant
        self._queued: Counter[str] = Counter()
        self.readers = self._subscriptions_by_topic()  # topic -> the run's subscriptions on it
        self.t_ns = 0
        for n in self.nodes:
            self._count(n)
        self._set_time(0)
        self._await_matching()

    # -- counting and recording --------------------------------------------------------
    def _subscriptions_by_topic(self) -> Counter[str]:
        return Counter(s.topic_name for n in self.nodes for s in n.subscriptions)

    def _count(self, node) -> None:
        """Wrap the node's publishers (count, record) and subscription callbacks (count)."""
        for sub in node.subscriptions:
            def taken(msg, _callback=sub.callback) -> None:
                self.received += 1
                _callback(msg)
            sub.callback = taken
        for pub in node.publishers:
            stream = self.recorded.get(pub.topic_name)

            def publish(msg, _publish=pub.publish, _pub=pub, _topic=pub.topic_name,
                        _stream=stream) -> None:
                readers = self.readers[_topic]
                if readers:
                    self.expected += min(readers, _pub.get_subscription_count())
                    self._queued[_topic] += 1
                if _stream is not None:
                    self._record(_topic, *_stream, msg)
                _publish(msg)
            pub.publish = publish

    def _record(self, topic: str, typename: str, kind: str | None, uav: int, data) -> None:
        """One publication (CDR bytes) into the bag and the metric streams."""
        if self.bag is not None:
            self.bag.write(topic, typename, data, self.t_ns)
        if kind is None:
            return
        msg = shared_decode(typename)(data)  # as the subscriptions of the run decode it
        if kind == "target":
            stamp, values = stream_sample("odometry", msg)
            self.streams.add_target(stamp, *values, group=uav)
        else:
            stamp, values = stream_sample(kind, msg)
            self.streams.add(kind, uav, stamp, *values)

    def _await_matching(self, timeout: float = 30.0) -> None:
        """Wait until every publisher matches the run's subscriptions on its topic (a message
        published before would be lost); RuntimeError after ``timeout`` seconds."""
        deadline = time.monotonic() + timeout
        while True:
            missing = [(p.topic_name, p.get_subscription_count(), self.readers[p.topic_name])
                       for n in self.nodes for p in n.publishers
                       if p.get_subscription_count() < self.readers[p.topic_name]]
            if not missing:
                return
            if time.monotonic() > deadline:
                topic, got, want = missing[0]
                raise RuntimeError(f"{len(missing)} publishers not matched after {timeout} s "
                                   f"({topic}: {got} of {want} subscriptions)")
            time.sleep(0.01)

    # -- the drain ---------------------------------------------------------------------
    def _round(self) -> int:
        """One wait, then every callback it found ready; how many ran."""
        ran = 0
        try:
            while True:
                handler, _, _ = self.executor.wait_for_ready_callbacks(timeout_sec=0.0)
                handler()
                handler.result()  # a callback's exception ends the run
                ran += 1
        except TimeoutException:  # the round is over (or nothing was ready)
            return ran

    def drain(self, patience: float = 5.0) -> int:
        """Run rounds until one finds nothing ready and every counted message was taken; how
        many callbacks ran. RuntimeError when messages stay missing ``patience`` seconds."""
        ran = 0
        deadline = None
        while True:
            n = self._round()
            ran += n
            if n:
                continue
            if self.received >= self.expected:
                break
            now = time.monotonic()  # in flight: DDS hands it over on its own threads
            if deadline is None:
                deadline = now + patience
            elif now > deadline:
                raise RuntimeError(f"{self.expected - self.received} messages not delivered "
                                   f"after {patience} s")
            time.sleep(0.0005)
        self.most_queued = max(self.most_queued, max(self._queued.values(), default=0))
        self._queued.clear()
        return ran

    # -- the run -----------------------------------------------------------------------
    def _set_time(self, t_ns: int) -> None:
        """Every node's clock to ``t_ns`` (``ROSClock.set_ros_time_override``)."""
        self.t_ns = t_ns
        stamp = Time(nanoseconds=t_ns, clock_type=self.nodes[0].get_clock().clock_type)
        for n in self.nodes:
            n.get_clock().set_ros_time_override(stamp)

    def kill(self, index: int) -> None:
        """uav<index> stops publishing: its nodes leave the executor."""
        for n in self.by_index.pop(index, []):
            self.executor.remove_node(n)
            n.destroy_node()
            self.nodes.remove(n)
        self.readers = self._subscriptions_by_topic()

    def run(self, progress: Callable[[float], None] | None = None) -> RunLog:
        """Simulate the scenario; return the log (the same sampling as lockstep)."""
        w = self.world
        wall0 = time.perf_counter()
        end = int(round(w.duration * NS))
        p_ctl = period_ns(w.uavs[0].params.rate)
        periods = [period_ns(MPC_RATE), period_ns(TARGET_RATE), period_ns(w.camera.rate),
                   p_ctl, period_ns(w.uavs[0].params.peerStateRate)]
        nxt = list(periods)
        kills = w.faults.kill_schedule()
        last_report = 0.0
        self.callbacks += self.drain()  # what the constructors published
        while True:
            t_ns = min(nxt)
            if t_ns > end:
                break
            nxt = [v + p if v == t_ns else v for v, p in zip(nxt, periods, strict=True)]
            t = t_ns / NS
            while kills and kills[0][0] <= t:
                self.kill(kills.pop(0)[1])
            self._set_time(t_ns)
            if t_ns % p_ctl == 0:
                self.clock_pub.publish(Clock(clock=Time(nanoseconds=t_ns).to_msg()))
            self.callbacks += self.drain()
            if progress is not None and t - last_report >= 1.0:
                last_report = t
                progress(t)
        ticks = np.arange(1, end // p_ctl + 1) * (p_ctl / NS)
        rejected: Counter[str] = Counter()
        for n in self.all_nodes:  # the killed ones' counts too
            rejected.update(getattr(n, "rejected", {}))
        return with_groups(self.streams.to_runlog(
            ticks, w.side, (w.intrinsics.cx, w.intrinsics.cy), DETECTION_TIMEOUT,
            rejected=dict(rejected), sim_time=w.duration,
            wall_time=time.perf_counter() - wall0), w)

    def close(self) -> Path | None:
        """Finish the bag, destroy the nodes, shut the context down."""
        bag = self.bag.close() if self.bag is not None else None
        self.executor.shutdown()
        for n in self.nodes:
            n.destroy_node()
        self.nodes.clear()
        if self.context.ok():
            rclpy.shutdown(context=self.context)
        return bag
