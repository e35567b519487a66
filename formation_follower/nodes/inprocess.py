"""The ``ros`` mode: every real node of a scenario in one process, on one executor,
driven by a simulated clock.

The clock is advanced to each timer instant of the schedule (the lockstep
simulator's, see ``sim.lockstep``) and the nodes drained until a pass runs
nothing. All timers due at an instant run before the messages they publish are
taken, so the run follows the lockstep simulator's semantics. The clocks are set
with ``set_ros_time_override`` (no DDS traffic for time); ``/clock`` is also
published each control tick for tools that listen to it (the nodes' own ``/clock``
subscriptions, which would only set the same time again, are removed).

The drain does what ``SingleThreadedExecutor.spin_once`` does, in the same order
(per node: its ready timers, then its ready subscriptions, from one wait), without
the executor's per-wait bookkeeping: one ``rcl`` wait set for the run (rebuilt when
a node leaves), and each ready timer called and each ready message taken and
handed to its callback directly (no task, no callback-group check: one thread,
plain functions). That halves the time per callback; the run stays bit-identical
to lockstep (``scripts/bench_ros.py`` checks it).

The run is recorded at the publishers: the nodes publish their stamped streams as CDR
bytes (``nodes/cdr.py``), which go into the bag as they are and whose stream values are
read with the recorder's readers (``recorder_node.stream_sample``).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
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


class InProcessRun:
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
        self._wait = None  # (wait set, [(timers, subscriptions) per node]), see _entities
        self._clocks: list | None = None  # the nodes' clock handles (reset by kill)
        self._due: dict[int, int] = {}  # subscription rank -> messages published to it, untaken
        # a publication the counts cannot follow: drain with waits (the nodes' constructors
        # published before the counting began)
        self._blind = True
        self.time_source = TimeSource()
        for n in self.nodes:
            self.time_source.attach_clock(n.get_clock())
        self.time_source.ros_time_is_active = True
        self._set_time(0)
        self.callbacks = 0
        self.expected = 0  # messages published x matched subscriptions
        self.received = 0
        for n in self.nodes:
            self._count(n)
        self._await_matching()

    def _await_matching(self, timeout: float = 30.0) -> None:
        """Wait until every publisher is matched with each subscription of the run on its
        topic (DDS matches endpoints on its own threads; a message published before that
        would not reach a subscription). RuntimeError after ``timeout`` seconds."""
        self._entities()
        pubs = [(p, len(self._topic_ranks.get(p.topic_name, ())))
                for n in self.nodes for p in n.publishers]
        deadline = time.monotonic() + timeout
        while True:
            missing = [(p.topic_name, p.get_subscription_count(), k) for p, k in pubs
                       if p.get_subscription_count() < k]
            if not missing:
                return
            if time.monotonic() > deadline:
                topic, got, want = missing[0]
                raise RuntimeError(f"{len(missing)} publishers not matched after {timeout} s "
                                   f"({topic}: {got} of {want} subscriptions)")
            time.sleep(0.01)

    def _count(self, node) -> None:
        """Count every publication (x its matched subscribers); the drain counts every
        message it takes (``received``).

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
                self.expected += matched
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

    def _entities(self):
        """The wait set, the handles to put into it, and every entity by its pointer.

        ``rank`` orders the entities as one ``spin_once`` round visits them: node by node,
        its timers, then its subscriptions. Also sets ``_timers`` (``(handle, timer)`` in
        rank order), ``_by_rank`` and ``_topic_ranks`` (topic -> the ranks of the
        subscriptions on it). Built once; again after a node left.
        """
        if self._wait is None:
            subs, timers, by_pointer = [], [], {}
            self._timers, self._by_rank, self._topic_ranks = [], [], {}
            for n in self.nodes:
                for kind, entities, handles in (("timer", n.timers, timers),
                                                ("subscription", n.subscriptions, subs)):
                    for e in entities:
                        rank = len(by_pointer)
                        entry = (rank, kind == "timer", e.handle, e)
                        handles.append(e.handle)
                        by_pointer[e.handle.pointer] = entry
                        self._by_rank.append(entry)
                        if kind == "timer":
                            self._timers.append((e.handle, e))
                        else:
                            self._topic_ranks.setdefault(e.topic_name, []).append(rank)
            ws = _rclpy.WaitSet(len(subs), 0, len(timers), 0, 0, 0, self.context.handle)
            self._wait = (ws, subs, timers, by_pointer)
        return self._wait

    def _deliveries(self, topic: str, matched: int) -> None:
        """A publication on ``topic`` reached ``matched`` subscriptions: count one message
        due at each of ours (all of them must be ours, else the drain waits)."""
        if self._wait is None:
            self._entities()
        ranks = self._topic_ranks.get(topic, ())
        if len(ranks) != matched:
            self._blind = True  # a subscriber outside the run, or matching in progress
            return
        due = self._due
        for r in ranks:
            due[r] = due.get(r, 0) + 1

    def _wait_ready(self, timeout_ns: int) -> list[tuple]:
        """Wait up to ``timeout_ns`` for the nodes' timers and subscriptions; the ready
        ones as ``(rank, is_timer, handle, entity)``, in the order they are to run."""
        ws, subs, timers, by_pointer = self._entities()
        ws.clear_entities()
        for handle in subs:
            ws.add_subscription(handle)
        for handle in timers:
            ws.add_timer(handle)
        ws.wait(timeout_ns)
        ready = [by_pointer[p] for p in ws.get_ready_entities("timer")]
        ready += [by_pointer[p] for p in ws.get_ready_entities("subscription")]
        ready.sort()
        return ready

    def drain(self, patience: float = 5.0) -> int:
        """Run callbacks until none is ready and every published message was delivered.

        The order is that of rounds of ``SingleThreadedExecutor.spin_once``: per round,
        node by node, the ready timers, then one message of each ready subscription. The
        drain knows what is ready without asking DDS: the clock was just moved and the
        last drain took every message, so the first round is the timers whose time has
        come (``is_timer_ready``); every later round is the subscriptions that
        publications since have reached (counted by the publishers' wrappers), one
        message each. That saves the ``rcl`` wait of each round (100-250 us with the
        ~200 entities of N = 12: ``scripts/bench_ros_floor.py``). When the count cannot be
        trusted (a subscriber outside the run, a message DDS has not handed over yet:
        a take that finds nothing), the rest is drained with waits
        (:meth:`_drain_waiting`). Returns how many callbacks ran.
        """
        self._entities()
        if self._blind or self._due:
            return self._drain_waiting(patience)
        ran = 0
        for handle, e in self._timers:
            if handle.is_timer_ready():
                handle.call_timer()
                e.callback()
                ran += 1
        due, by_rank = self._due, self._by_rank
        while due and not self._blind:
            for rank in sorted(due):
                _, _, handle, e = by_rank[rank]
                taken = handle.take_message(e.msg_type, e.raw)
                if taken is None:  # not handed over yet: wait for it
                    return ran + self._drain_waiting(patience)
                left = due[rank] - 1
                if left:
                    due[rank] = left
                else:
                    del due[rank]
                self.received += 1
                e.callback(taken[0])
                ran += 1
        if self._blind or self.received < self.expected:
            return ran + self._drain_waiting(patience)
        return ran

    def _drain_waiting(self, patience: float) -> int:
        """``drain`` with an ``rcl`` wait before every round: what is ready comes from DDS.

        A round after which every published message has been taken is the last.
        Raises RuntimeError when messages stay missing for ``patience`` seconds (a
        subscriber that cannot keep up, or a lost message).
        """
        ran = 0
        waited = 0.0
        while True:
            ready = self._wait_ready(0)
            if not ready:
                if self.received >= self.expected:
                    break
                # in flight (DDS delivers on its own threads): block until it arrives
                ready = self._wait_ready(50_000_000)
                if not ready:
                    waited += 0.05
                    if waited > patience:
                        raise RuntimeError(
                            f"{self.expected - self.received} messages not delivered after "
                            f"{patience} s")
                    continue
            for _, is_timer, handle, e in ready:
                if is_timer:
                    if handle.is_timer_ready():
                        handle.call_timer()
                        e.callback()
                        ran += 1
                else:
                    taken = handle.take_message(e.msg_type, e.raw)
                    if taken is not None:
                        self.received += 1
                        e.callback(taken[0])
                        ran += 1
            if self.received >= self.expected:
                # every message published so far was taken, and the clock stands still:
                # no timer can have become ready, so a last (empty) wait would find nothing
                break
        self._due.clear()  # everything published was taken
        self._blind = False
        return ran

    def kill(self, index: int) -> None:
        """uav<index> stops publishing: its nodes leave the executor."""
        self._wait = None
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
