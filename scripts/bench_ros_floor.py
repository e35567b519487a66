#!/usr/bin/env python3
"""The floor of the ``ros`` mode: what rclpy's transport alone costs for the scenario.

    python scripts/bench_ros_floor.py [--sizes 3,6,12] [--duration 10] [--reps 2000]
                                      [--domain-id D] [--json FILE]

For each formation size N, the thesis scenario (``config/scenarios/default.yaml``,
``--set formation.size=N duration=D``):

1. *Counts*: one instrumented run of the ros mode
   (:class:`~formation_follower.nodes.inprocess.InProcessRun`) counts, per message type
   and QoS, the publications (and their matched subscribers), the messages taken (raw or
   deserialized), the timer callbacks, the waits (calls of ``InProcessRun._wait_ready``,
   polls ``wait(0)`` and blocking ones) and the subscriptions / timers of its wait set.
   The same run times, in place, the waits, ``publish``, the timer and subscription
   callbacks and ``TrackerLoop.tick`` (the instrumentation slows it down: its wall time is
   not the ros mode's).
2. *Times*: the lockstep simulator (``LockstepSim.run``, median of 3) and the ros mode
   (``InProcessRun.run``, one uninstrumented run), as ``scripts/bench_ros.py`` times
   them (construction outside).

Then, once, in a private rclpy context with one node (the nodes' base class, no QoS
event handlers, as in the ros mode), the cheapest per-operation costs with the message
types and QoS profiles the nodes use, each the median of ``--reps`` repetitions after a
warm-up (``perf_counter_ns``): ``publish(msg)`` with a prebuilt message, with no and with
one matched subscription; ``publish(bytes)`` with bytes from ``serialize_message``;
the same through the C handle (``pub.handle.publish`` / ``publish_raw``, no Python
wrapper); a take through the subscription handle (``take_message(type, raw)``) with
exactly one message waiting, raw and deserialized; building and filling the message as
the nodes do (their own helpers); ``serialize_message``; a timer's ``is_timer_ready`` +
``call_timer``; one wait as ``InProcessRun._wait_ready`` does it (clear, add S
subscriptions and T timers, ``wait(0)``, the ready sets), with nothing and with one
message ready; and ``TrackerLoop.tick`` of one UAV, built as the lockstep builds it (the
lockstep ticks all trackers in one numpy pass; the nodes cannot).

The floor (seconds for the run of D simulated seconds):

    transport floor = sum over (type, QoS) of publications x cheapest publish
                      (with one subscriber when it had any, else with none)
                      + takes x cheapest take + waits x cheapest wait(S, T)
                      + timer callbacks x timer call

plus, as *node work*, the tracker ticks x ``TrackerLoop.tick``. floor / lockstep is the
best ratio any ros mode built on rclpy could reach on this machine: it leaves out every
line of node code (the follower and camera work the lockstep also does), the drain
loop, the extra deliveries of a publication with several subscribers and the time DDS
takes to hand a message to another thread. *rclpy as used now* is the same sum with the
calls the nodes make today (``publish(msg)`` or ``publish(bytes)``, as each publication
was made, the take each subscription asks for, the message construction or the CDR
packing of ``nodes/cdr.py``), against the ros mode's wall time.

The machine is shared (2 cores, other jobs): the load averages before and after are
printed with each row; the numbers are medians but still noisy.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections import Counter, defaultdict
from collections.abc import Callable, Iterable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import benchutil  # noqa: E402

from formation_follower.nodes.cdr import odometry_cdr  # noqa: E402
from formation_follower.nodes.inprocess import InProcessRun  # noqa: E402
from formation_follower.nodes.mpc_tracker_node import MpcTrackerNode  # noqa: E402
from formation_follower.sim.lockstep import REFERENCE_TIMEOUT, LockstepSim  # noqa: E402
from formation_follower.sim.scenario import load_scenario  # noqa: E402
from formation_follower.sim.world import build_world  # noqa: E402

SCENARIO = benchutil.ROOT / "config" / "scenarios" / "default.yaml"
NS = 1_000_000_000
US = 1e-3  # microseconds per nanosecond


# -- pure helpers ------------------------------------------------------------------------
def typename(cls) -> str:
    """``pkg/msg/Name`` of a message class."""
    return f"{cls.__module__.split('.')[0]}/msg/{cls.__name__}"


def short(name: str) -> str:
    """``Odometry`` of ``nav_msgs/msg/Odometry``."""
    return name.rsplit("/", 1)[-1]


def qos_label(qos) -> str:
    """``BE5``, ``REL10``, ``REL1+TL``: reliability, depth, transient local."""
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

    rel = "BE" if qos.reliability == ReliabilityPolicy.BEST_EFFORT else "REL"
    tl = "+TL" if qos.durability == DurabilityPolicy.TRANSIENT_LOCAL else ""
    return f"{rel}{qos.depth}{tl}"


def median_us(samples_ns: Iterable[int]) -> float | None:
    """Median of nanosecond samples, in microseconds (None when empty)."""
    s = list(samples_ns)
    return statistics.median(s) * US if s else None


def samples(fn: Callable[[], object], reps: int, warm: int) -> list[int]:
    """Nanoseconds of ``reps`` calls of ``fn`` after ``warm`` untimed ones."""
    clock = time.perf_counter_ns
    for _ in range(warm):
        fn()
    out = []
    for _ in range(reps):
        t0 = clock()
        fn()
        out.append(clock() - t0)
    return out


def transport_floor(counts: dict, ops: dict, wait_us: float, timer_us: float) -> dict:
    """Seconds of the floor's parts for the run's counts (see the module doc).

    ``counts``: ``publications`` {key: n}, ``unmatched`` {key: n published with no
    subscriber}, ``takes`` {(key, raw): n}, ``waits``, ``timer_calls``; ``ops``: per key
    (``type QoS``) the medians in us: ``pub0`` (no subscriber), ``pub1`` (one), ``take``
    (cheapest take). Keys without a measurement are left out (``missing``).
    """
    pub = take = 0.0
    missing = []
    for key, n in counts["publications"].items():
        op = ops.get(key)
        if op is None:
            missing.append(key)
            continue
        n0 = counts["unmatched"].get(key, 0)
        pub += (n - n0) * op["pub1"] + n0 * op["pub0"]
    for (key, _raw), n in counts["takes"].items():
        op = ops.get(key)
        if op is None:
            missing.append(key)
            continue
        take += n * op["take"]
    wait = counts["waits"] * wait_us
    timers = counts["timer_calls"] * timer_us
    return {"publish_s": pub * 1e-6, "take_s": take * 1e-6, "wait_s": wait * 1e-6,
            "timer_s": timers * 1e-6, "total_s": (pub + take + wait + timers) * 1e-6,
            "missing": sorted(set(missing))}


def timer_slack(ns: int | None = None) -> int:
    """This thread's timer slack in ns (Linux ``prctl``); with ``ns``, set it first (threads
    started later inherit it: the DDS threads of contexts made afterwards)."""
    import ctypes

    libc = ctypes.CDLL(None, use_errno=True)
    if ns is not None and libc.prctl(29, int(ns), 0, 0, 0) != 0:  # PR_SET_TIMERSLACK
        raise OSError(ctypes.get_errno(), "prctl(PR_SET_TIMERSLACK)")
    return int(libc.prctl(30, 0, 0, 0, 0))  # PR_GET_TIMERSLACK


# -- the counting run --------------------------------------------------------------------
class CountingRun(InProcessRun):
    """The ros mode with counters and in-place timers on its calls (see the module doc)."""

    def __init__(self, *args, **kwargs) -> None:
        self.kinds: dict[str, tuple] = {}  # "type QoS" -> (message class, QoSProfile)
        self.publications: Counter = Counter()
        self.unmatched: Counter = Counter()  # publications with no matched subscriber
        self.bytes_publications: Counter = Counter()  # of which publish(bytes): packed CDR
        self.bytes_unmatched: Counter = Counter()
        self.deliveries: Counter = Counter()  # publications x matched subscribers
        self.takes: Counter = Counter()  # ("type QoS", raw) -> messages taken
        self.timer_calls: Counter = Counter()  # node class -> timer callbacks
        self.waits: Counter = Counter()  # wait(0) "poll" (something ready) / "empty"; "block"
        self.wait_ns: dict[str, list[int]] = {"poll": [], "empty": [], "block": []}
        self.publish_ns: dict[str, list[int]] = defaultdict(list)
        self.tracker_ns: list[int] = []
        self.timer_cb_ns = 0
        self.sub_cb_ns = 0
        self.record_ns = 0  # publish wrappers (the ros mode's recording, ours), rclpy's excluded
        self.set_time_ns = 0
        super().__init__(*args, **kwargs)
        _, subs, timers, _ = self._entities()
        self.n_timers = len(timers)
        self.n_subscriptions = len(subs)

    def _key(self, cls, qos) -> str:
        key = f"{short(typename(cls))} {qos_label(qos)}"
        self.kinds.setdefault(key, (cls, qos))
        return key

    def _count(self, node) -> None:
        """Wrap publishers, subscriptions, timers and the tracker loop of ``node``; then the
        ros mode's own counting (which wraps these wrappers: publish here is rclpy's)."""
        clock = time.perf_counter_ns
        for pub in node.publishers:
            key = self._key(pub.msg_type, pub.qos_profile)

            def publish(msg, _pub=pub, _raw=pub.publish, _k=key):
                k = _pub.get_subscription_count()
                packed = isinstance(msg, bytes)
                self.publications[_k] += 1
                self.bytes_publications[_k] += packed
                self.deliveries[_k] += k
                if k == 0:
                    self.unmatched[_k] += 1
                    self.bytes_unmatched[_k] += packed
                t0 = clock()
                _raw(msg)
                dt = clock() - t0
                self.publish_ns[_k].append(dt)
                self.record_ns -= dt
            pub.publish = publish
        for sub in node.subscriptions:
            key = (self._key(sub.msg_type, sub.qos_profile), bool(sub.raw))

            def callback(msg, _cb=sub.callback, _k=key):
                self.takes[_k] += 1
                t0 = clock()
                _cb(msg)
                self.sub_cb_ns += clock() - t0
            sub.callback = callback
        kind = type(node).__name__
        for tmr in node.timers:
            def tick(_cb=tmr.callback, _k=kind):
                self.timer_calls[_k] += 1
                t0 = clock()
                _cb()
                self.timer_cb_ns += clock() - t0
            tmr.callback = tick
        if isinstance(node, MpcTrackerNode):
            def loop_tick(t, _tick=node.loop.tick):
                t0 = clock()
                out = _tick(t)
                self.tracker_ns.append(clock() - t0)
                return out
            node.loop.tick = loop_tick
        super()._count(node)
        for pub in node.publishers:  # around the ros mode's wrapper: its own cost
            def outer(msg, _wrapped=pub.publish):
                t0 = clock()
                _wrapped(msg)
                self.record_ns += clock() - t0
            pub.publish = outer

    def _set_time(self, t_ns: int) -> None:
        t0 = time.perf_counter_ns()
        super()._set_time(t_ns)
        self.set_time_ns += time.perf_counter_ns() - t0

    def _wait_ready(self, timeout_ns: int) -> list[tuple]:
        t0 = time.perf_counter_ns()
        out = super()._wait_ready(timeout_ns)
        dt = time.perf_counter_ns() - t0
        kind = "block" if timeout_ns else "poll" if out else "empty"
        self.wait_ns[kind].append(dt)
        self.waits[kind] += 1
        return out

    def counts(self) -> dict:
        """The counters, for :func:`transport_floor` and the JSON."""
        return {"publications": dict(self.publications), "unmatched": dict(self.unmatched),
                "bytes_publications": dict(self.bytes_publications),
                "bytes_unmatched": dict(self.bytes_unmatched),
                "deliveries": dict(self.deliveries),
                "takes": {k: v for k, v in self.takes.items()},
                "waits": sum(self.waits.values()), "waits_poll": self.waits["poll"],
                "waits_empty": self.waits["empty"], "waits_block": self.waits["block"],
                "timer_calls": sum(self.timer_calls.values()),
                "timer_calls_by_node": dict(self.timer_calls),
                "subscriptions": self.n_subscriptions, "timers": self.n_timers}


def scenario(n: int, duration: float):
    return load_scenario(SCENARIO, [f"formation.size={n}", f"duration={duration}"])


def count_ros(n: int, duration: float, domain_id: int) -> tuple[CountingRun, float]:
    """The instrumented run (closed) and its wall seconds."""
    run = CountingRun(build_world(scenario(n, duration)), None, domain_id=domain_id)
    try:
        t0 = time.perf_counter()
        run.run()
        wall = time.perf_counter() - t0
    finally:
        run.close()
    return run, wall


def time_ros(n: int, duration: float, domain_id: int) -> tuple[float, float, int]:
    """(wall s, CPU s, callbacks) of one plain ``InProcessRun.run``."""
    run = InProcessRun(build_world(scenario(n, duration)), None, domain_id=domain_id)
    try:
        w0, c0 = time.perf_counter(), time.process_time()
        run.run()
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    finally:
        run.close()
    return wall, cpu, run.callbacks


def time_lockstep(n: int, duration: float, repeat: int = 3) -> list[float]:
    """Wall seconds of ``repeat`` runs of ``LockstepSim.run`` (construction outside)."""
    out = []
    for _ in range(repeat):
        sim = LockstepSim(scenario(n, duration))
        t0 = time.perf_counter()
        sim.run()
        out.append(time.perf_counter() - t0)
    return out


# -- the per-operation costs -------------------------------------------------------------
def builders() -> dict[str, Callable[[float], object]]:
    """Per message type, ``t -> message`` built and filled with the nodes' helpers (what a
    ``publish(msg)`` needs)."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from geometry_msgs.msg import PointStamped
    from nav_msgs.msg import Odometry
    from rclpy.time import Time
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import Range

    from formation_follower.core.camera import CameraIntrinsics
    from formation_follower.nodes.camera_simulator_node import camera_info_msg
    from formation_follower.nodes.common import (
        fill_odometry,
        reference_msg,
        time_msg,
        velocity_msg,
    )

    odo = Odometry()  # the tracker and target nodes refill one message
    intr = CameraIntrinsics.thesis_default()

    def point(t):  # camera_simulator._publish (the follower's estimate likewise)
        msg = PointStamped()
        msg.header.stamp = time_msg(t)
        msg.header.frame_id = "uav1/camera"
        msg.point.x, msg.point.y = 412.5, 233.25
        return msg

    def rng(t):  # camera_simulator._tick
        msg = Range()
        msg.header.stamp = time_msg(t)
        msg.header.frame_id = "uav1/range"
        msg.radiation_type = Range.INFRARED
        msg.field_of_view, msg.min_range, msg.max_range = 0.05, 0.1, 100.0
        msg.range = 7.0
        return msg

    def diag(t):  # FFNode.start_diagnostics, nothing rejected
        st = DiagnosticStatus(name="uav1/follower/rejected", hardware_id="uav1",
                              message="0 inputs dropped", level=DiagnosticStatus.OK)
        st.values = [KeyValue(key=k, value=str(v)) for k, v in sorted({}.items())]
        arr = DiagnosticArray(status=[st])
        arr.header.stamp = time_msg(t)
        return arr

    def clock(t):  # InProcessRun.run
        msg = Clock()
        msg.clock = Time(nanoseconds=int(t * NS)).to_msg()
        return msg

    return {
        "Odometry": lambda t: fill_odometry(odo, t, "world", "uav1/fcu", (1.0, 2.0, 7.0),
                                            (0.01, -0.02, 0.1, 0.995), (0.5, 0.1, 0.0)),
        "PoseStamped": lambda t: reference_msg(t, "uav1/relative", (0.3, -0.2, 0.0), 0.01),
        "TwistStamped": lambda t: velocity_msg(t, "world", (0.8, 0.0)),
        "PointStamped": point,
        "Range": rng,
        "CameraInfo": lambda t: camera_info_msg(intr, "uav1/camera", t),
        "DiagnosticArray": diag,
        "Clock": clock,
    }


def packers() -> dict[str, Callable[[float], bytes]]:
    """Per message type, ``t -> bytes`` packed as the nodes pack what they publish
    (``nodes/cdr.py``; what a ``publish(bytes)`` needs)."""
    from formation_follower.nodes.cdr import (
        ODOMETRY,
        ODOMETRY_RUNS,
        POINT_STAMPED,
        POSE_STAMPED,
        RANGE,
        TWIST_STAMPED,
        StampedWriter,
    )
    from formation_follower.nodes.common import reference_pose

    odo = StampedWriter(ODOMETRY, ODOMETRY_RUNS, "world", "uav1/fcu")
    ref = StampedWriter(POSE_STAMPED, ((0, 7),), "uav1/relative")
    vel = StampedWriter(TWIST_STAMPED, ((0, 2),), "world")
    det = StampedWriter(POINT_STAMPED, ((0, 2),), "uav1/camera")
    rng = StampedWriter(RANGE, ((0, 5),), "uav1/range")
    return {
        "Odometry": lambda t: odo(t, 1.0, 2.0, 7.0, 0.01, -0.02, 0.1, 0.995, 0.5, 0.1, 0.0),
        "PoseStamped": lambda t: ref(t, *reference_pose((0.3, -0.2, 0.0), 0.01)),
        "TwistStamped": lambda t: vel(t, 0.8, 0.0),
        "PointStamped": lambda t: det(t, 412.5, 233.25),
        "Range": lambda t: rng(t, 1, 0.05, 0.1, 100.0, 7.0),
    }


class Probe:
    """One node in a private context, for the per-operation costs."""

    def __init__(self, domain_id: int, reps: int, warm: int) -> None:
        import rclpy
        from rclpy.context import Context

        from formation_follower.nodes.common import FFNode

        self.reps, self.warm = reps, warm
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = FFNode("ff_floor_probe", qos_events=False, context=self.context,
                           start_parameter_services=False)
        self.topics = 0

    def close(self) -> None:
        import rclpy

        self.node.destroy_node()
        if self.context.ok():
            rclpy.shutdown(context=self.context)

    def _topic(self) -> str:
        self.topics += 1
        return f"/ff_floor/t{self.topics}"

    def _matched(self, pub, count: int, patience: float = 5.0) -> None:
        end = time.monotonic() + patience
        while pub.get_subscription_count() != count:
            if time.monotonic() > end:
                raise RuntimeError(f"{pub.topic_name}: no match after {patience} s")
            time.sleep(0.01)

    def message_ops(self, cls, qos, build: Callable[[float], object] | None,
                    pack: Callable[[float], bytes] | None = None) -> dict:
        """Medians (us) of the per-message operations of ``cls`` with ``qos`` (``build``:
        the message object as the nodes' helpers fill it; ``pack``: its CDR as the nodes
        pack it)."""
        from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
        from rclpy.serialization import serialize_message

        reps, warm = self.reps, self.warm
        topic = self._topic()
        msg = build(12.34) if build is not None else cls()
        data = serialize_message(msg)
        pub = self.node.create_publisher(cls, topic, qos)
        out = {"bytes": len(data),
               "pub0": median_us(samples(lambda: pub.publish(msg), reps, warm)),
               "pub0_bytes": median_us(samples(lambda: pub.publish(data), reps, warm))}
        sub = self.node.create_subscription(cls, topic, lambda _m: None, qos)
        self._matched(pub, 1)
        ws = _rclpy.WaitSet(1, 0, 0, 0, 0, 0, self.context.handle)
        handle = sub.handle
        clock = time.perf_counter_ns

        def drain() -> None:  # nothing left from the last loop
            while handle.take_message(cls, True) is not None:
                pass

        def paired(send: Callable[[], None], raw: bool) -> tuple[list[int], list[int]]:
            """publish, wait for the message (untimed), take it: the two times."""
            drain()
            p_ns, t_ns = [], []
            for i in range(warm + reps):
                t0 = clock()
                send()
                t1 = clock()
                ws.clear_entities()
                ws.add_subscription(handle)
                ws.wait(NS)
                t2 = clock()
                taken = handle.take_message(cls, raw)
                t3 = clock()
                if taken is None:
                    raise RuntimeError(f"{topic}: nothing to take")
                if i >= warm:
                    p_ns.append(t1 - t0)
                    t_ns.append(t3 - t2)
            return p_ns, t_ns

        c_pub = pub.handle
        pub_obj, take_raw = paired(lambda: pub.publish(msg), True)
        pub_bytes, take_de = paired(lambda: pub.publish(data), False)
        h_obj, take_raw2 = paired(lambda: c_pub.publish(msg), True)
        h_raw, take_de2 = paired(lambda: c_pub.publish_raw(data), False)
        out.update(pub1=median_us(pub_obj), pub1_bytes=median_us(pub_bytes),
                   handle_obj=median_us(h_obj), handle_raw=median_us(h_raw),
                   take_raw=median_us(take_raw + take_raw2),
                   take_deserialize=median_us(take_de + take_de2),
                   serialize=median_us(samples(lambda: serialize_message(msg), reps, warm)))
        if build is not None:
            out["construct"] = median_us(samples(lambda: build(12.34), reps, warm))
        if pack is not None:
            out["pack"] = median_us(samples(lambda: pack(12.34), reps, warm))
        self.node.destroy_subscription(sub)
        self.node.destroy_publisher(pub)
        return out

    def timer_call(self) -> float:
        """Median us of ``is_timer_ready`` + ``call_timer`` (as the drain does them)."""
        tmr = self.node.create_timer(1e-9, lambda: None)
        h = tmr.handle

        def call() -> None:
            if h.is_timer_ready():
                h.call_timer()
        us = median_us(samples(call, self.reps, self.warm))
        self.node.destroy_timer(tmr)
        return us

    def waits(self, sizes: list[tuple[int, int]]) -> dict[tuple[int, int], dict]:
        """Median us of one ``_wait_ready(0)`` with S subscriptions and T timers, for each
        (S, T): nothing ready, and one message ready."""
        from nav_msgs.msg import Odometry
        from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
        from rclpy.serialization import serialize_message

        from formation_follower.nodes.common import SENSOR_QOS

        s_max = max(s for s, _ in sizes)
        t_max = max(t for _, t in sizes)
        subs = [self.node.create_subscription(Odometry, f"/ff_floor/wait/s{i}", lambda _m: None,
                                              SENSOR_QOS, raw=True) for i in range(s_max)]
        timers = [self.node.create_timer(3600.0, lambda: None) for _ in range(t_max)]
        pub = self.node.create_publisher(Odometry, "/ff_floor/wait/s0", SENSOR_QOS)
        self._matched(pub, 1)
        data = serialize_message(Odometry())
        out = {}
        for s, t in sizes:
            ws = _rclpy.WaitSet(s, 0, t, 0, 0, 0, self.context.handle)
            shandles = [x.handle for x in subs[:s]]
            thandles = [x.handle for x in timers[:t]]

            def wait(ws=ws, shandles=shandles, thandles=thandles) -> tuple[set, set]:
                ws.clear_entities()
                for h in shandles:
                    ws.add_subscription(h)
                for h in thandles:
                    ws.add_timer(h)
                ws.wait(0)
                return (set(ws.get_ready_entities("timer")),
                        set(ws.get_ready_entities("subscription")))
            none = median_us(samples(wait, self.reps, self.warm))
            pub.publish(data)
            end = time.monotonic() + 5.0
            while not wait()[1] and time.monotonic() < end:
                time.sleep(0.001)
            one = median_us(samples(wait, self.reps, self.warm))
            while subs[0].handle.take_message(Odometry, True) is not None:
                pass
            out[(s, t)] = {"none": none, "one": one}
        self.node.destroy_publisher(pub)
        for x in subs:
            self.node.destroy_subscription(x)
        for x in timers:
            self.node.destroy_timer(x)
        return out


def odometry_pack_us(reps: int, warm: int) -> float:
    """Median us of :func:`~formation_follower.nodes.cdr.odometry_cdr` from the values
    ``fill_odometry`` gets."""
    pos, quat, vel = (1.0, 2.0, 7.0), (0.01, -0.02, 0.1, 0.995), (0.5, 0.1, 0.0)
    return median_us(samples(lambda: odometry_cdr(12.34, "world", "uav1/fcu", pos, quat, vel),
                             reps, warm))


def tracker_tick_us(reps: int, warm: int) -> float:
    """Median us of ``TrackerLoop.tick`` of uav1, built as the lockstep builds it, at
    100 Hz with a fresh relative reference every fourth tick (25 Hz)."""
    from formation_follower.sim.tracker import TrackerLoop
    from formation_follower.sim.uav_model import PointMassUAV

    sc = scenario(3, 10.0)
    w = build_world(sc)
    u = w.uavs[0]
    loop = TrackerLoop(PointMassUAV(w.constraints), u.start, w.terrain, sc.formation.altitude,
                       REFERENCE_TIMEOUT)
    clock = time.perf_counter_ns
    out = []
    for k in range(1, warm + reps + 1):
        t = k * 0.01
        if k % 4 == 0:
            loop.receive(t, (0.4, -0.2, 0.0), 0.01)
        t0 = clock()
        loop.tick(t)
        if k > warm:
            out.append(clock() - t0)
    return median_us(out)


# -- tables ------------------------------------------------------------------------------
def f(x, digits: int = 2) -> str:
    return benchutil.fmt(x, digits)


def floor_table(rows: list[dict]) -> str:
    head = ["N", "sim s", "lockstep s", "ros s", "ratio", "transport floor s",
            "floor / lockstep", "+ tracker ticks s", "(floor + ticks) / lockstep",
            "(floor + ticks + lockstep) / lockstep", "rclpy as used now s", "share of ros s",
            "load"]
    out = []
    for r in rows:
        fl, now = r["floor"], r["now"]
        out.append([r["N"], f(r["duration"], 0), f(r["lockstep_s"], 3), f(r["ros_s"]),
                    f(r["ratio"], 1), f(fl["total_s"]), f(r["floor_ratio"], 1),
                    f(r["tracker_s"]), f(r["floor_work_ratio"], 1),
                    f(r["floor_work_ratio"] + 1.0, 1), f(now["total_s"]),
                    f"{100 * now['total_s'] / r['ros_s']:.0f} %",
                    benchutil.load_text(r["load_before"], r["load_after"])])
    return benchutil.md_table(head, out)


def parts_table(rows: list[dict]) -> str:
    head = ["N", "publish s", "take s", "wait s", "timer calls s", "floor s",
            "now: publish s", "now: take s", "now: construct / pack s", "now: wait s",
            "now s"]
    out = []
    for r in rows:
        fl, now = r["floor"], r["now"]
        out.append([r["N"], f(fl["publish_s"], 3), f(fl["take_s"], 3), f(fl["wait_s"], 3),
                    f(fl["timer_s"], 3), f(fl["total_s"], 3), f(now["publish_s"], 3),
                    f(now["take_s"], 3), f(now["construct_s"], 3), f(now["wait_s"], 3),
                    f(now["total_s"], 3)])
    return benchutil.md_table(head, out)


def counts_table(rows: list[dict]) -> str:
    head = ["N", "subscriptions S", "timers T", "waits (ready + empty + blocking)",
            "timer callbacks",
            "tracker ticks", "publications", "with no subscriber", "deliveries",
            "takes raw", "takes deserialized", "callbacks (ros mode)"]
    out = []
    for r in rows:
        c, d = r["counts"], r["duration"]
        takes = c["takes"]
        raw = sum(v for (_, rw), v in takes.items() if rw)
        de = sum(v for (_, rw), v in takes.items() if not rw)
        out.append([r["N"], c["subscriptions"], c["timers"],
                    f"{c['waits'] / d:.0f} ({c['waits_poll'] / d:.0f} + "
                    f"{c['waits_empty'] / d:.0f} + {c['waits_block'] / d:.1f})",
                    f(c["timer_calls"] / d, 0), f(r["tracker_ticks"] / d, 0),
                    f(sum(c["publications"].values()) / d, 0),
                    f(sum(c["unmatched"].values()) / d, 0),
                    f(sum(c["deliveries"].values()) / d, 0), f(raw / d, 0), f(de / d, 0),
                    f(r["callbacks"] / d, 0)])
    return benchutil.md_table(head, out)


def type_table(rows: list[dict]) -> str:
    head = ["N", "type QoS", "publications", "subscribers per publication", "takes raw",
            "takes deserialized"]
    out = []
    for r in rows:
        c, d = r["counts"], r["duration"]
        keys = sorted(set(c["publications"]) | {k for k, _ in c["takes"]})
        for k in keys:
            n = c["publications"].get(k, 0)
            out.append([r["N"], k, f(n / d, 0),
                        f(c["deliveries"].get(k, 0) / n, 1) if n else "-",
                        f(c["takes"].get((k, True), 0) / d, 0),
                        f(c["takes"].get((k, False), 0) / d, 0)])
    return benchutil.md_table(head, out)


def ops_table(ops: dict) -> str:
    head = ["type QoS", "bytes", "publish obj, 0 subs", "publish obj", "publish bytes",
            "handle.publish obj", "handle.publish_raw", "take raw", "take deserialize",
            "construct + fill", "pack CDR (nodes/cdr.py)", "serialize_message"]
    out = []
    for k, o in ops.items():
        out.append([k, o["bytes"], f(o["pub0"], 1), f(o["pub1"], 1), f(o["pub1_bytes"], 1),
                    f(o["handle_obj"], 1), f(o["handle_raw"], 1), f(o["take_raw"], 1),
                    f(o["take_deserialize"], 1), f(o.get("construct"), 1), f(o.get("pack"), 1),
                    f(o["serialize"], 1)])
    return benchutil.md_table(head, out)


def wait_table(rows: list[dict], timer_us: float) -> str:
    head = ["N", "S", "T", "wait, none ready us", "wait, one ready us",
            "ros mode: wait(0), some ready us", "ros mode: wait(0), none ready us",
            "ros mode: blocking waits, mean ms", "timer is_ready + call us"]
    out = []
    for r in rows:
        w, p = r["wait"], r["in_place"]
        out.append([r["N"], r["counts"]["subscriptions"], r["counts"]["timers"],
                    f(w["none"], 1), f(w["one"], 1), f(p["wait_poll_us"], 1),
                    f(p["wait_empty_us"], 1), f(p["wait_block_mean_ms"], 2), f(timer_us, 2)])
    return benchutil.md_table(head, out)


def in_place_table(rows: list[dict]) -> str:
    head = ["N", "instrumented run s", "waits s", "timer callbacks s",
            "of which rclpy publish s", "of which the ros mode's publish wrapper + counting s",
            "of which tracker ticks s", "subscription callbacks s", "setting the clocks s",
            "rest s", "publish us (median)", "tracker tick us (median)"]
    out = []
    for r in rows:
        p = r["in_place"]
        rest = p["wall_s"] - p["wait_s"] - p["timer_cb_s"] - p["sub_cb_s"] - p["set_time_s"]
        out.append([r["N"], f(p["wall_s"]), f(p["wait_s"]), f(p["timer_cb_s"]),
                    f(p["publish_s"]), f(p["record_s"]), f(p["tracker_s"]), f(p["sub_cb_s"]),
                    f(p["set_time_s"]), f(rest), f(p["publish_us"], 1),
                    f(p["tracker_us"], 1)])
    return benchutil.md_table(head, out)


# -- the benchmark -----------------------------------------------------------------------
def measure_size(n: int, duration: float, domain: int) -> tuple[dict, CountingRun]:
    before = benchutil.load()
    run, inst_wall = count_ros(n, duration, domain)
    ros_wall, ros_cpu, callbacks = time_ros(n, duration, domain)
    lock = time_lockstep(n, duration)
    after = benchutil.load()
    all_pub = [x for v in run.publish_ns.values() for x in v]
    in_place = {
        "wall_s": inst_wall,
        "wait_s": sum(sum(v) for v in run.wait_ns.values()) / NS,
        "wait_poll_us": median_us(run.wait_ns["poll"]),
        "wait_empty_us": median_us(run.wait_ns["empty"]),
        "wait_block_mean_ms": (statistics.mean(run.wait_ns["block"]) * 1e-6
                               if run.wait_ns["block"] else None),
        "timer_cb_s": run.timer_cb_ns / NS, "sub_cb_s": run.sub_cb_ns / NS,
        "record_s": run.record_ns / NS, "set_time_s": run.set_time_ns / NS,
        "tracker_s": sum(run.tracker_ns) / NS,
        "publish_s": sum(all_pub) / NS, "publish_us": median_us(all_pub),
        "publish_us_by_type": {k: median_us(v) for k, v in run.publish_ns.items()},
        "tracker_us": median_us(run.tracker_ns)}
    row = {"N": n, "duration": duration, "lockstep_s": statistics.median(lock),
           "lockstep_all_s": lock, "ros_s": ros_wall, "ros_cpu_s": ros_cpu,
           "callbacks": callbacks, "ratio": ros_wall / statistics.median(lock),
           "counts": run.counts(), "tracker_ticks": len(run.tracker_ns),
           "in_place": in_place, "load_before": before, "load_after": after}
    return row, run


def now_model(counts: dict, ops: dict, wait: dict, timer_us: float) -> dict:
    """The rclpy calls the nodes make today, at the probe's medians (seconds); ``wait``:
    the probe's wait medians (``one``: something ready, ``none``: nothing ready).

    A publication of bytes (``bytes_publications``) costs ``publish(bytes)`` and the
    packing, one of a message object ``publish(msg)`` and the construction."""
    pub = take = construct = 0.0
    for key, n in counts["publications"].items():
        o = ops.get(key)
        if o is None:
            continue
        nb = counts.get("bytes_publications", {}).get(key, 0)
        nb0 = counts.get("bytes_unmatched", {}).get(key, 0)
        no, no0 = n - nb, counts["unmatched"].get(key, 0) - nb0
        pub += ((no - no0) * o["pub1"] + no0 * o["pub0"]
                + (nb - nb0) * o["pub1_bytes"] + nb0 * o["pub0_bytes"])
        construct += no * (o.get("construct") or 0.0) + nb * (o.get("pack") or 0.0)
    for (key, raw), n in counts["takes"].items():
        o = ops.get(key)
        if o is not None:
            take += n * (o["take_raw"] if raw else o["take_deserialize"])
    wait = ((counts["waits"] - counts["waits_empty"]) * wait["one"]
            + counts["waits_empty"] * wait["none"])
    timers = counts["timer_calls"] * timer_us
    return {"publish_s": pub * 1e-6, "take_s": take * 1e-6, "construct_s": construct * 1e-6,
            "wait_s": wait * 1e-6, "timer_s": timers * 1e-6,
            "total_s": (pub + take + construct + wait + timers) * 1e-6}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="3,6,12", help="formation sizes, comma-separated")
    ap.add_argument("--duration", type=float, default=10.0, help="simulated seconds")
    ap.add_argument("--reps", type=int, default=2000,
                    help="repetitions of each per-operation measurement (after reps/10 "
                         "warm-up)")
    ap.add_argument("--domain-id", type=int, default=None,
                    help="ROS_DOMAIN_ID (default: a free one, 101 first)")
    ap.add_argument("--timerslack", type=int, default=None,
                    help="set the process's timer slack to this many ns first (Linux; the "
                         "default is 50000: a wait(0) that finds nothing ready sleeps it)")
    ap.add_argument("--json", type=Path, default=None, help="write the results as JSON")
    args = ap.parse_args()
    t_start = time.perf_counter()
    slack = timer_slack(args.timerslack)
    domain = args.domain_id if args.domain_id is not None else benchutil.free_domain()
    sizes = [int(s) for s in args.sizes.split(",") if s]
    rows, kinds = [], {}
    for n in sizes:
        row, run = measure_size(n, args.duration, domain)
        kinds.update(run.kinds)
        rows.append(row)
        print(f"N={n}: lockstep {row['lockstep_s']:.3f} s, ros {row['ros_s']:.2f} s "
              f"({row['ratio']:.1f}x), {row['counts']['subscriptions']} subscriptions, "
              f"{row['counts']['timers']} timers, "
              f"{benchutil.load_text(row['load_before'], row['load_after'])}", flush=True)

    # the per-operation costs, once, for every (type, QoS) that was published or taken
    load_ops = benchutil.load()
    warm = max(20, args.reps // 10)
    used = set()
    for r in rows:
        used |= set(r["counts"]["publications"]) | {k for k, _ in r["counts"]["takes"]}
    build, pack = builders(), packers()
    probe = Probe(domain, args.reps, warm)
    try:
        ops = {}
        for key in sorted(used):
            cls, qos = kinds[key]
            name = short(typename(cls))
            ops[key] = probe.message_ops(cls, qos, build.get(name), pack.get(name))
        timer_us = probe.timer_call()
        st = sorted({(r["counts"]["subscriptions"], r["counts"]["timers"]) for r in rows})
        waits = probe.waits(st)
    finally:
        probe.close()
    pack_us = odometry_pack_us(args.reps, warm)
    tick_us = tracker_tick_us(args.reps, warm)
    load_ops_after = benchutil.load()

    floor_ops = {k: {"pub0": min(o["pub0"], o["pub0_bytes"]),
                     "pub1": min(o["pub1"], o["pub1_bytes"], o["handle_obj"], o["handle_raw"]),
                     "take": min(o["take_raw"], o["take_deserialize"])}
                 for k, o in ops.items()}
    for r in rows:
        c = r["counts"]
        w = waits[(c["subscriptions"], c["timers"])]
        r["wait"] = w
        r["floor"] = transport_floor(c, floor_ops, min(w["none"], w["one"]), timer_us)
        r["now"] = now_model(c, ops, w, timer_us)
        r["tracker_s"] = r["tracker_ticks"] * tick_us * 1e-6
        r["floor_ratio"] = r["floor"]["total_s"] / r["lockstep_s"]
        r["floor_work_ratio"] = (r["floor"]["total_s"] + r["tracker_s"]) / r["lockstep_s"]

    print()
    print(f"`python scripts/bench_ros_floor.py --sizes {args.sizes} --duration "
          f"{args.duration:g} --reps {args.reps}"
          f"{f' --timerslack {args.timerslack}' if args.timerslack is not None else ''}` "
          f"({benchutil.stamp()}, domain {domain}, timer slack {slack} ns, "
          f"{time.perf_counter() - t_start:.0f} s in all):\n")
    print("The floor against lockstep (seconds for the whole run; *ros s*: one plain "
          "`InProcessRun.run`; lockstep: median of 3; (floor + ticks + lockstep) / lockstep adds "
          "the lockstep's own time as a stand-in for the node code both modes run: an "
          "estimate, not a floor):\n")
    print(floor_table(rows))
    print("\nThe parts (s): floor = cheapest calls; now = the calls the nodes make today:\n")
    print(parts_table(rows))
    print("\nWhat the ros mode does per simulated second:\n")
    print(counts_table(rows))
    print("\nPer message type and QoS, per simulated second:\n")
    print(type_table(rows))
    print(f"\nPer-operation costs, us (median of {args.reps}, one node in a private "
          f"context, one subscriber unless marked; "
          f"{benchutil.load_text(load_ops, load_ops_after)}):\n")
    print(ops_table(ops))
    odo = ops.get("Odometry BE5")
    if odo is not None:
        print(f"\nOdometry as the tracker publishes it: packed (StampedWriter) "
              f"{odo['pack']:.1f} + publish(bytes) {odo['pub1_bytes']:.1f} = "
              f"{odo['pack'] + odo['pub1_bytes']:.1f} us (odometry_cdr, with the writer "
              f"looked up: {pack_us:.1f} us to pack); as a message object: fill_odometry "
              f"{odo['construct']:.1f} + publish(msg) {odo['pub1']:.1f} = "
              f"{odo['construct'] + odo['pub1']:.1f} us.")
    print(f"TrackerLoop.tick of one UAV: {tick_us:.1f} us (standalone, median of "
          f"{args.reps}).\n")
    print("One wait as `InProcessRun._wait_ready(0)` does it (S subscriptions, T timers):\n")
    print(wait_table(rows, timer_us))
    print("\nIn the instrumented run (in place; timer callbacks include their publishes; "
          "the rest: takes, the drain loop, /clock, the instrumentation):\n")
    print(in_place_table(rows))
    benchutil.write_json(args.json, {
        "command": " ".join(sys.argv), "domain": domain, "reps": args.reps,
        "timerslack_ns": slack,
        "rows": [dict(r, counts=dict(r["counts"], takes={f"{k} {'raw' if raw else 'de'}": v
                                                          for (k, raw), v in
                                                          r["counts"]["takes"].items()}),
                      wait=r["wait"]) for r in rows],
        "ops_us": ops, "timer_call_us": timer_us, "odometry_pack_us": pack_us,
        "tracker_tick_us": tick_us,
        "waits_us": {f"S={s} T={t}": v for (s, t), v in waits.items()},
        "load_ops": [load_ops, load_ops_after]})
    return 0


if __name__ == "__main__":
    sys.exit(main())
