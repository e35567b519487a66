"""The ``ros`` mode: every real node of a scenario in one process, on one executor,
driven by a simulated clock.

The clock is advanced to each timer instant of the schedule (the lockstep
simulator's, see ``sim.lockstep``) and the nodes drained until a pass runs
nothing. All timers due at an instant run before the messages they publish are
taken, so the run follows the lockstep simulator's semantics. The clocks are set
with ``set_ros_time_override`` (no DDS traffic for time); ``/clock`` is also
published each control tick for tools that listen to it (the nodes' own ``/clock``
subscriptions, which would only set the same time again, are removed).

The drain does what rounds of ``SingleThreadedExecutor.spin_once`` do, in the same
order (per node: its ready timers, then its ready subscriptions, one message each),
without the executor's bookkeeping, and without asking DDS what is ready: the timers due
are those whose time has come, and the subscriptions with messages are counted from the
publications (every publisher is wrapped). Only when that count cannot be trusted (a
subscriber outside the run, a message not handed over yet) does a round wait on one
``rcl`` wait set for the run. Each ready timer is called and each message taken and
handed to its callback directly (no task, no callback-group check: one thread, plain
functions). The run stays bit-identical to lockstep (``scripts/bench_ros.py`` checks it;
``test/test_inprocess_drain.py`` checks the counted drain against the waiting one).

The run is recorded at the publishers: the nodes publish their stamped streams as CDR
bytes (``nodes/cdr.py``), which go into the bag as they are; their stream values are read
when the run ends, each stream as one block (``recorder_node.DeferredStreams``).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.publisher import Publisher
from rclpy.time import Time
from rclpy.time_source import TimeSource
from rosgraph_msgs.msg import Clock

from ..sim.lockstep import DETECTION_TIMEOUT, NS, period_ns
from ..sim.metrics import RunLog
from ..sim.recording import StreamRecorder
from ..sim.world import MPC_RATE, TARGET_RATE, World, node_parameters, target_parameters
from .camera_simulator_node import CameraSimulatorNode
from .common import uav_index
from .detector_node import DetectorNode
from .drain import CountedDrain
from .follower_node import FollowerNode
from .mpc_tracker_node import MpcTrackerNode
from .recorder_node import UAV_TOPICS, BagWriter, DeferredStreams
from .target_node import TargetNode


def overrides(values: dict) -> list[Parameter]:
    """rclpy parameter overrides from a plain dict, with ``use_sim_time`` on.

    Simulated time must be active before a node creates its timers (timers created on
    the system clock fire one clock step late after the switch), so it is a parameter
    override, applied in the node's constructor.
    """
    return [Parameter("use_sim_time", value=True)] + [
        Parameter(k, value=v) for k, v in values.items()]


class InProcessRun(CountedDrain):
    """All nodes of a scenario in one process.

    Parameters
    ----------
    world : World
        The built scenario.
    out_dir : Path, optional
        Where the recorder writes ``run.mcap``; None: no bag.
    domain_id : int, optional
        ROS_DOMAIN_ID of the private context.
    """

    def __init__(self, world: World, out_dir: Path | None = None,
                 domain_id: int | None = None) -> None:
        self.world = world
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        kw = {"context": self.context, "qos_events": False, "start_parameter_services": False}
        self.nodes: list = []
        self.followers: list[FollowerNode] = []
        self.trackers: list[MpcTrackerNode] = []
        self.by_index: dict[int, list] = {}
        self.nodes.append(TargetNode(parameter_overrides=overrides(target_parameters(world)),
                                     **kw))
        for u in world.uavs:
            p = node_parameters(world, u.index)
            ns = f"/{u.name}"
            trk = MpcTrackerNode(namespace=ns, parameter_overrides=overrides(p["mpc_tracker"]),
                                 **kw)
            cam = CameraSimulatorNode(namespace=ns, parameter_overrides=overrides(
                p["camera_simulator"]), **kw)
            fol = FollowerNode(namespace=ns, parameter_overrides=overrides(p["follower"]), **kw)
            self.trackers.append(trk)
            self.followers.append(fol)
            self.by_index[u.index] = [trk, cam, fol]
            if world.scenario.camera.render:  # images through the detector node
                self.by_index[u.index].append(DetectorNode(
                    namespace=ns, parameter_overrides=overrides(p["detector"]), **kw))
            self.nodes += self.by_index[u.index]
        # the run is recorded at the publishers (no recorder node: no extra callbacks)
        self.streams = StreamRecorder(world.size)
        self.deferred = DeferredStreams()
        self.bag = BagWriter(Path(out_dir)) if out_dir else None
        self.clock_pub = self.nodes[0].create_publisher(Clock, "/clock", 10)
        for n in self.nodes:  # the time comes from _set_time; /clock would repeat it
            for sub in [s for s in n.subscriptions if s.topic_name == "/clock"]:
                n.destroy_subscription(sub)
        self.all_nodes = list(self.nodes)
        self.executor = SingleThreadedExecutor(context=self.context)  # for shutdown only
        for n in self.nodes:
            self.executor.add_node(n)
        self._clocks: list | None = None  # the nodes' clock handles (reset by kill)
        CountedDrain.__init__(self, self.context)
        self.time_source = TimeSource()
        for n in self.nodes:
            self.time_source.attach_clock(n.get_clock())
        self.time_source.ros_time_is_active = True
        self._set_time(0)
        self.callbacks = 0
        for n in self.nodes:
            self._count(n)
        self._await_matching()

    def _count(self, node) -> None:
        """Count every publication (x the run's subscriptions it reaches: ``expected``);
        the drain counts every message it takes (``received``).

        DDS hands messages over on its own threads: a pass that finds nothing ready
        does not prove that nothing is in flight. The drain waits until every
        published message has reached each of its subscribers.
        """
        for pub in node.publishers:
            topic = pub.topic_name
            parts = topic.strip("/").split("/", 1)
            kind = typename = None
            if topic == "/target/odometry":
                kind, typename = "target", "nav_msgs/msg/Odometry"
            elif len(parts) == 2 and parts[0].startswith("uav") and parts[1] in UAV_TOPICS:
                typename, kind = UAV_TOPICS[parts[1]][1], UAV_TOPICS[parts[1]][3]
            uav = uav_index(parts[0]) if kind not in (None, "target") else 0

            # bytes go to the rcl publisher's own call (Publisher.publish and
            # get_subscription_count wrap them in a type check and the handle's context,
            # 0.5 us each), unless someone else wraps Publisher.publish (a benchmark)
            direct = getattr(pub.publish, "__func__", None) is Publisher.publish

            def publish(msg, _h=pub.handle, _raw=pub.publish, _k=kind, _u=uav, _t=topic,
                        _n=typename, _direct=direct):
                matched = _h.get_subscription_count()
                if matched:
                    self._deliveries(_t, matched)
                if _n is not None:
                    self._record(_t, _n, _k, _u, msg)
                if _direct and type(msg) is bytes:
                    _h.publish_raw(msg)
                else:
                    _raw(msg)
            pub.publish = publish

    def _record(self, topic: str, typename: str, kind: str | None, uav: int, msg) -> None:
        """Record one publication: a message object or the CDR bytes the nodes pack."""
        if self.bag is not None:
            self.bag.write(topic, typename, msg, self.t_ns)
        if kind is not None:
            self.deferred.add(kind, uav, msg)  # read as blocks when the run ends

    def _set_time(self, t_ns: int) -> None:
        """Every node's clock to ``t_ns`` (``ROSClock.set_ros_time_override``, through the
        clocks' handles: one ``Time`` for all, no wrapper per clock)."""
        self.t_ns = t_ns
        clock_type = self.nodes[0].get_clock().clock_type
        stamp = Time(nanoseconds=t_ns, clock_type=clock_type)._time_handle
        for handle in self._clock_handles():
            with handle:
                handle.set_ros_time_override(stamp)

    def _clock_handles(self) -> list:
        if self._clocks is None:
            self._clocks = [n.get_clock().handle for n in self.nodes]
        return self._clocks

    def kill(self, index: int) -> None:
        """uav<index> stops publishing: its nodes leave the executor."""
        self._forget_entities()
        self._clocks = None
        for n in self.by_index.pop(index, []):
            self.executor.remove_node(n)
            n.destroy_node()
            self.nodes.remove(n)

    def run(self, progress: Callable[[float], None] | None = None) -> RunLog:
        """Simulate the scenario; return the log (the same sampling as lockstep)."""
        sc, w = self.world.scenario, self.world
        wall0 = time.perf_counter()
        end = int(round(sc.duration * NS))
        rate = w.uavs[0].params.rate
        periods = [period_ns(MPC_RATE), period_ns(TARGET_RATE), period_ns(sc.camera.rate),
                   period_ns(rate)]
        nxt = list(periods)
        kills = sorted((at, u) for u, at in sc.faults.kill)
        p_ctl = period_ns(rate)
        last_report = 0.0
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
                msg = Clock()
                msg.clock = Time(nanoseconds=t_ns).to_msg()
                self.clock_pub.publish(msg)
            self.callbacks += self.drain()
            if progress is not None and t - last_report >= 1.0:
                last_report = t
                progress(t)
        ticks = np.arange(1, end // p_ctl + 1) * (p_ctl / NS)
        rejected: dict[str, int] = {}
        for f in self.all_nodes:  # the killed ones' counts too
            for k, v in getattr(f, "rejected", {}).items():
                rejected[k] = rejected.get(k, 0) + v
        self.deferred.into(self.streams)
        for f in self.followers:  # issue 16: the ticks whose setpoint avoidance changed
            for stamp in f.avoided_stamps:  # (a killed node's handle is gone: its index)
                self.streams.add("avoided", f.core.uav, stamp, 1.0)
        return self.streams.to_runlog(
            ticks, sc.formation.side, (w.intrinsics.cx, w.intrinsics.cy), DETECTION_TIMEOUT,
            rejected=rejected, sim_time=sc.duration, wall_time=time.perf_counter() - wall0)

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
