"""The ros mode with counters on its calls, for ``scripts/bench_ros_floor.py``: what a
run publishes, takes, waits for and ticks, and the time of each part in place."""

from __future__ import annotations

import sys
import time
from collections import Counter, defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import benchutil  # noqa: E402, F401 - puts the package to measure on sys.path
from ros_floor_ops import qos_label, scenario, short, typename  # noqa: E402

from formation_follower.nodes.inprocess import InProcessRun  # noqa: E402
from formation_follower.nodes.mpc_tracker_node import MpcTrackerNode  # noqa: E402
from formation_follower.sim.lockstep import LockstepSim  # noqa: E402
from formation_follower.sim.world import build_world  # noqa: E402

NS = 1_000_000_000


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
        # "Node class: own|other topic" -> callbacks, ns (``other``: another namespace's
        # topic, e.g. a ring member's odometry at a follower)
        self.role_calls: Counter = Counter()
        self.role_ns: Counter = Counter()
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
        space = node.get_namespace().rstrip("/")
        for sub in node.subscriptions:
            key = (self._key(sub.msg_type, sub.qos_profile), bool(sub.raw))
            whose = "own" if space and sub.topic_name.startswith(space + "/") else "other"
            role = f"{type(node).__name__}: {whose} {sub.topic_name.rsplit('/', 1)[-1]}"

            def callback(msg, _cb=sub.callback, _k=key, _role=role):
                self.takes[_k] += 1
                t0 = clock()
                _cb(msg)
                dt = clock() - t0
                self.sub_cb_ns += dt
                self.role_calls[_role] += 1
                self.role_ns[_role] += dt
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


