#!/usr/bin/env python3
"""Latency from a target detection to the follower reference it causes, p50 and p99.

    python benchmarks/bench_latency.py [--mode inprocess|multiprocess|both] [--duration 30]
                                    [--json FILE]

Method. A real ``follower`` node (uav1, the default scenario's mixing-law parameters,
wall-clock time) and a *probe* node that plays the rest of the world: the probe
publishes ``/uav1/odometry`` at 100 Hz (always fresh), ``/uav1/camera_info``, and
``/uav1/target_detection`` at 23.7 Hz, each detection stamped with its send time;
it subscribes ``/uav1/reference`` and notes when each reference arrives. The
detection rate is a little below the follower's 25 Hz, so the detections slide
through every phase of the tick period and no tick gets two new ones.

- ``inprocess``: probe and follower in this process on one SingleThreadedExecutor
  (how ``uav_stack`` runs a UAV's nodes);
- ``multiprocess``: the probe in a child process (its own DDS participant), the
  follower here; the reference arrival times come back in a file.

The follower is instrumented from the outside (no change to the node): the time each
detection reaches ``InputBuffer.add_detection``, the start of each tick (timer
callback) with the stamp of the newest detection the buffer holds then, and the time
the tick hands its reference to ``publish``. A tick whose newest detection is new since
the previous tick is *caused* by that detection; its reference (matched by header
stamp) gives one sample:

- raw latency = reference received by the probe - detection sent;
- wait = tick start - detection received by the follower (the wait for the next
  25 Hz tick: uniform over 0..40 ms for asynchronous detections);
- processing = raw - wait: detection transport + the tick's work + reference
  transport; also split into detection transport (received - sent), tick work
  (tick start to publish returned) and reference transport (publish called to
  received by the probe).

All times are the host's CLOCK_REALTIME (``time.time_ns``), the clock of the
messages' stamps, shared by both processes.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import benchutil  # noqa: E402
import numpy as np  # noqa: E402
import rclpy  # noqa: E402
from geometry_msgs.msg import PointStamped, PoseStamped  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from sensor_msgs.msg import CameraInfo  # noqa: E402

from formation_follower.core.camera.intrinsics import CameraIntrinsics  # noqa: E402
from formation_follower.nodes.camera_simulator_node import camera_info_msg  # noqa: E402
from formation_follower.nodes.common import DEFAULT_QOS, FFNode  # noqa: E402
from formation_follower.nodes.follower_node import FollowerNode  # noqa: E402
from formation_follower.nodes.messages import fill_odometry, new  # noqa: E402
from formation_follower.sim.scenario.load import load_scenario  # noqa: E402
from formation_follower.sim.scenario.world import build_world, node_parameters  # noqa: E402

SCENARIO = benchutil.ROOT / "config" / "scenarios" / "default.yaml"
DETECTION_RATE = 23.7
ODOM_RATE = 100.0


def _ns_msg(ns: int):
    from builtin_interfaces.msg import Time

    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


class ProbeNode(FFNode):
    """Feeds uav1's follower (odometry, camera_info, detections) and times its references."""

    def __init__(self, duration: float, **kwargs) -> None:
        super().__init__("latency_probe", start_parameter_services=False, **kwargs)
        self.duration = duration
        self.pub_odom = self.publisher(Odometry, "/uav1/odometry", DEFAULT_QOS)
        self.pub_det = self.create_publisher(PointStamped, "/uav1/target_detection",
                                             DEFAULT_QOS)
        self.pub_info = self.publisher(CameraInfo, "/uav1/camera_info", DEFAULT_QOS)
        self.refs: list[tuple[int, int]] = []  # (reference stamp ns, received ns)
        self.sent = 0
        self.create_subscription(PoseStamped, "/uav1/reference", self._on_ref, DEFAULT_QOS)
        self._odom = new(Odometry)
        self.started: float | None = None
        intr = CameraIntrinsics.thesis_default().undistorted()
        self.pub_info.publish(camera_info_msg(intr, "uav1/camera", time.time()))
        self.create_timer(1.0 / ODOM_RATE, self._odometry)
        self.create_timer(1.0 / DETECTION_RATE, self._detection)
        self.create_timer(1.0, lambda: self.pub_info.publish(
            camera_info_msg(intr, "uav1/camera", time.time())))

    def ready(self) -> bool:
        """The follower's subscriptions are matched."""
        return (self.pub_det.get_subscription_count() > 0
                and self.pub_odom.get_subscription_count() > 0)

    def done(self) -> bool:
        return self.started is not None and time.time() - self.started > self.duration

    def _odometry(self) -> None:
        self.pub_odom.publish(fill_odometry(self._odom, time.time(), "world", "uav1/fcu",
                                            (0.0, 0.0, 7.0), (0.0, 0.0, 0.0, 1.0),
                                            (0.0, 0.0, 0.0)))

    def _detection(self) -> None:
        if not self.ready():
            return
        if self.started is None:
            self.started = time.time()
        msg = PointStamped()
        msg.header.frame_id = "uav1/camera"
        msg.point.x, msg.point.y = 640.0 + (self.sent % 7), 300.0
        ns = time.time_ns()
        msg.header.stamp = _ns_msg(ns)  # the send time
        self.pub_det.publish(msg)
        self.sent += 1

    def _on_ref(self, msg: PoseStamped) -> None:
        now = time.time_ns()
        self.refs.append((msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec, now))


class FollowerProbe:
    """Instruments a FollowerNode from the outside: detection arrivals, tick starts, the
    detection each tick used and its reference's publish time."""

    def __init__(self, node: FollowerNode) -> None:
        self.node = node
        self.arrivals: dict[int, int] = {}  # detection stamp ns -> received ns
        self.ticks: list[dict] = []
        add = node.inputs.add_detection

        def add_detection(stamp, now, u, v):
            self.arrivals.setdefault(int(round(stamp * 1e9)), time.time_ns())
            return add(stamp, now, u, v)
        node.inputs.add_detection = add_detection
        tick = node.timer.callback
        self.current: dict | None = None

        def timed_tick():
            det = node.inputs.detection
            self.current = {"start": time.time_ns(),
                            "det": int(round(det.stamp * 1e9)) if det is not None else None}
            tick()
            self.current["end"] = time.time_ns()
            self.ticks.append(self.current)
            self.current = None
        node.timer.callback = timed_tick
        publish = node.pub_ref.publish

        def pub(msg):
            t0 = time.time_ns()
            publish(msg)
            if self.current is not None:
                sec, nanosec = msg.header.stamp.sec, msg.header.stamp.nanosec
                self.current.update(ref=sec * 1_000_000_000 + nanosec, pub=t0,
                                    pub_end=time.time_ns())
        node.pub_ref.publish = pub


def make_follower(context: Context) -> FollowerNode:
    world = build_world(load_scenario(SCENARIO, []))
    values = node_parameters(world, 1)["follower"]
    values["trustedPublishers"].append("/latency_probe")  # it feeds the follower
    return FollowerNode(namespace="/uav1", context=context, qos_events=False,
                        start_parameter_services=False,
                        parameter_overrides=[Parameter(k, value=v) for k, v in values.items()])


def samples(fp: FollowerProbe, refs: list[tuple[int, int]], warmup_ns: int) -> dict:
    """One sample per tick caused by a new detection (ms arrays)."""
    got = dict(refs)
    out = {k: [] for k in ("raw", "wait", "processing", "detection_transport", "tick_work",
                           "reference_transport")}
    prev = None
    t0 = None
    unmatched = 0
    for t in fp.ticks:
        det = t.get("det")
        new = det is not None and det != prev
        prev = det
        if not new or "ref" not in t:
            continue
        if t0 is None:
            t0 = t["start"]
        if t["start"] - t0 < warmup_ns:
            continue
        recv = got.get(t["ref"])
        arrival = fp.arrivals.get(det)
        if recv is None or arrival is None:
            unmatched += 1
            continue
        raw, wait = recv - det, t["start"] - arrival
        out["raw"].append(raw)
        out["wait"].append(wait)
        out["processing"].append(raw - wait)
        out["detection_transport"].append(arrival - det)
        out["tick_work"].append(t["pub_end"] - t["start"])
        out["reference_transport"].append(recv - t["pub"])
    res = {k: np.asarray(v, dtype=float) / 1e6 for k, v in out.items()}
    res["unmatched"] = unmatched
    return res


def stats(res: dict) -> dict:
    out = {"n": int(len(res["raw"])), "unmatched": res["unmatched"]}
    for k, v in res.items():
        if k == "unmatched" or len(v) == 0:
            continue
        out[k] = {"p50_ms": float(np.percentile(v, 50)), "p99_ms": float(np.percentile(v, 99)),
                  "mean_ms": float(v.mean()), "max_ms": float(v.max())}
    return out


def spin_until(executor, cond, timeout: float) -> None:
    end = time.time() + timeout
    while not cond() and time.time() < end:
        executor.spin_once(timeout_sec=0.05)


def run_inprocess(duration: float, domain_id: int, warmup: float) -> dict:
    ctx = Context()
    rclpy.init(context=ctx, domain_id=domain_id)
    try:
        follower = make_follower(ctx)
        fp = FollowerProbe(follower)
        probe = ProbeNode(duration + warmup, context=ctx)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(follower)
        ex.add_node(probe)
        spin_until(ex, probe.ready, 20.0)
        spin_until(ex, probe.done, duration + warmup + 30.0)
        spin_until(ex, lambda: False, 0.3)  # the last references
        res = samples(fp, probe.refs, int(warmup * 1e9))
        ex.shutdown()
        follower.destroy_node()
        probe.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
    return stats(res)


def probe_child(args) -> int:
    """The probe alone in this process (the multiprocess mode's child)."""
    ctx = Context()
    rclpy.init(context=ctx, domain_id=args.domain_id)
    probe = ProbeNode(args.duration, context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(probe)
    spin_until(ex, probe.ready, 30.0)
    spin_until(ex, probe.done, args.duration + 30.0)
    spin_until(ex, lambda: False, 0.5)
    Path(args.probe_child).write_text(json.dumps({"refs": probe.refs, "sent": probe.sent}))
    ex.shutdown()
    probe.destroy_node()
    rclpy.try_shutdown(context=ctx)
    return 0


def run_multiprocess(duration: float, domain_id: int, warmup: float) -> dict:
    with tempfile.TemporaryDirectory(prefix="ff_latency_") as tmp:
        result = Path(tmp) / "probe.json"
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id))
        child = subprocess.Popen([sys.executable, __file__, "--probe-child", str(result),
                                  "--duration", str(duration + warmup),
                                  "--domain-id", str(domain_id)], env=env)
        ctx = Context()
        rclpy.init(context=ctx, domain_id=domain_id)
        try:
            follower = make_follower(ctx)
            fp = FollowerProbe(follower)
            ex = SingleThreadedExecutor(context=ctx)
            ex.add_node(follower)
            spin_until(ex, lambda: child.poll() is not None, duration + warmup + 90.0)
            ex.shutdown()
            follower.destroy_node()
        finally:
            rclpy.try_shutdown(context=ctx)
            if child.poll() is None:
                child.terminate()
            child.wait(timeout=10)
        if not result.exists():
            raise RuntimeError(f"the probe process left no result (exit {child.returncode})")
        refs = [tuple(r) for r in json.loads(result.read_text())["refs"]]
    return stats(samples(fp, refs, int(warmup * 1e9)))


def table(rows: list[dict]) -> str:
    f = benchutil.fmt
    head = ["mode", "samples", "raw p50 ms", "raw p99 ms", "wait p50 ms", "processing p50 ms",
            "processing p99 ms", "det. transport p50/p99 ms", "tick work p50/p99 ms",
            "ref. transport p50/p99 ms", "load 1 min"]
    out = []
    for r in rows:
        s = r["stats"]

        def pair(k, s=s):
            return f"{f(s[k]['p50_ms'])} / {f(s[k]['p99_ms'])}" if k in s else "-"
        out.append([r["mode"], s["n"], f(s["raw"]["p50_ms"]), f(s["raw"]["p99_ms"]),
                    f(s["wait"]["p50_ms"]), f(s["processing"]["p50_ms"]),
                    f(s["processing"]["p99_ms"]), pair("detection_transport"),
                    pair("tick_work"), pair("reference_transport"),
                    benchutil.load_text(r["load_before"], r["load_after"])])
    return benchutil.md_table(head, out)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mode", default="both", choices=("inprocess", "multiprocess", "both"))
    ap.add_argument("--duration", type=float, default=30.0, help="measured seconds per mode")
    ap.add_argument("--warmup", type=float, default=2.0)
    ap.add_argument("--domain-id", type=int, default=None)
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--probe-child", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.probe_child:
        return probe_child(args)
    domain = args.domain_id if args.domain_id is not None else benchutil.free_domain()
    modes = ("inprocess", "multiprocess") if args.mode == "both" else (args.mode,)
    rows = []
    for mode in modes:
        before = benchutil.load()
        fn = run_inprocess if mode == "inprocess" else run_multiprocess
        st = fn(args.duration, domain, args.warmup)
        rows.append({"mode": mode, "stats": st, "load_before": before,
                     "load_after": benchutil.load(), "duration": args.duration})
        print(f"{mode}: {st['n']} samples, raw p50 {st['raw']['p50_ms']:.2f} ms p99 "
              f"{st['raw']['p99_ms']:.2f} ms; processing p50 {st['processing']['p50_ms']:.2f} "
              f"ms p99 {st['processing']['p99_ms']:.2f} ms", flush=True)
    print()
    print(f"`python benchmarks/bench_latency.py --mode {args.mode} --duration {args.duration:g}` "
          f"({benchutil.stamp()}, domain {domain}):\n")
    print(table(rows))
    benchutil.write_json(args.json, rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
