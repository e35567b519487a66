"""What rclpy costs per operation here, for ``scripts/bench_ros_floor.py``: each call
alone, in a private context with one node (see that script's doc), and the timing
helpers."""

from __future__ import annotations

import statistics
import sys
import time
from collections.abc import Callable, Iterable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import benchutil  # noqa: E402, F401 - puts the package to measure on sys.path

from formation_follower.nodes.cdr import odometry_cdr  # noqa: E402
from formation_follower.sim.lockstep import REFERENCE_TIMEOUT  # noqa: E402
from formation_follower.sim.scenario import load_scenario  # noqa: E402
from formation_follower.sim.world import build_world  # noqa: E402

SCENARIO = benchutil.ROOT / "config" / "scenarios" / "default.yaml"
NS = 1_000_000_000
US = 1e-3  # microseconds per nanosecond


def scenario(n: int, duration: float):
    """The thesis scenario with N = ``n`` and ``duration`` simulated seconds."""
    return load_scenario(SCENARIO, [f"formation.size={n}", f"duration={duration}"])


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



def builders() -> dict[str, Callable[[float], object]]:
    """Per message type, ``t -> message`` built and filled with the nodes' helpers (what a
    ``publish(msg)`` needs)."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from geometry_msgs.msg import PointStamped
    from nav_msgs.msg import Odometry
    from rclpy.time import Time
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import Range

    from formation_follower.core.camera_intrinsics import CameraIntrinsics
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


