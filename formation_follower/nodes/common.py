"""Shared pieces of the rclpy adapters: the node base with the two message seams, QoS,
parameters, rejects, the spin loop. No algorithm lives here."""

from __future__ import annotations

import math
import os
import re
import signal
import sys
import time
from collections import Counter
from collections.abc import Callable, Collection, Sequence
from pathlib import Path

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, qos_profile_sensor_data
from rclpy.qos_overriding_options import QoSOverridingOptions
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future

from ..core.params.follower_params import PARAM_SPECS
from ..core.params.specs import ParamSpec
from .graph_watch import PARAMETERS as GRAPH_WATCH_KEYS
from .graph_watch import UNTRUSTED_TOPIC, GraphWatch, Status, TopicGate
from .messages import SerializedPublisher, new, ns_msg, shared_decode, type_name

#: Publishers, commands and shared state (REP 2003: reliable, volatile, keep last 10).
DEFAULT_QOS = QoSProfile(depth=10)
#: Sensor-like streams (REP 2003: best effort, keep last 5): the newest sample matters.
SENSOR_QOS = qos_profile_sensor_data


class FFNode(Node):
    """Base of the package's nodes; every publisher and subscription accepts QoS overrides.

    ``qos_events=False``: no QoS event handlers (the in-process simulation: each handler is
    a waitable every executor wait rebuilds).
    """

    def __init__(self, node_name: str, *, qos_events: bool = True, **kwargs) -> None:
        self._qos_events = qos_events
        self._qos_overrides = False  # not for the /clock subscription Node.__init__ makes
        super().__init__(node_name, **kwargs)
        self._qos_overrides = True
        self._simulated_time = self.get_clock().ros_time_is_active  # see now()
        self.add_post_set_parameters_callback(self._follow_use_sim_time)
        self.rejected: Counter[str] = Counter()  # inputs dropped, by kind
        self._diag_pub = None
        self._gates: dict[str, TopicGate] = {}  # by topic: closed while distrusted
        self.graph_watch: GraphWatch | None = None

    def now(self) -> float:
        """The node's clock (:meth:`now_ns`), seconds."""
        return self.now_ns() * 1e-9

    def now_ns(self) -> int:
        """The node's clock (ROS time: simulated when ``use_sim_time``), nanoseconds.

        Without simulated time the system clock, read directly: cheaper than building an
        rclpy ``Time`` once per message.
        """
        if self._simulated_time:
            return self.get_clock().now().nanoseconds
        return time.time_ns()

    def _follow_use_sim_time(self, params) -> None:
        """After a ``use_sim_time`` change (rclpy's TimeSource has switched the clock)."""
        if any(p.name == "use_sim_time" for p in params):
            self._simulated_time = self.get_clock().ros_time_is_active

    def start_diagnostics(self, hardware_id: str, period: float = 1.0) -> None:
        """Publish ``self.rejected`` (and the graph watch's status) on ``/diagnostics`` every
        ``period`` seconds, as ``<hardware_id>/<node name>/rejected``."""
        self.start_graph_watch(hardware_id)
        name = f"{hardware_id}/{self.get_name()}/rejected"

        def publish() -> None:
            counts = self.rejected
            level = DiagnosticStatus.WARN if counts else DiagnosticStatus.OK  # rclpy: bytes
            statuses = [(name, hardware_id, ord(level), f"{sum(counts.values())} inputs "
                         "dropped", [(k, str(v)) for k, v in sorted(counts.items())])]
            if self.graph_watch is not None:
                statuses.append(self.graph_watch.status())
            self.send_statuses(statuses + self.more_statuses())

        self._diag_timer = self.create_timer(period, publish)

    def more_statuses(self) -> list[Status]:
        """A node's own statuses to send with the periodic diagnostics (none here)."""
        return []

    def start_graph_watch(self, hardware_id: str) -> None:
        """Watch the publishers of the topics this node reads; a status change goes out at once."""
        if self._diag_pub is None:
            self._diag_pub = self.publisher(DiagnosticArray, "/diagnostics", DEFAULT_QOS)
        self.graph_watch = GraphWatch(self, hardware_id, self._gates,
                                      lambda st: self.send_statuses([st]))

    def send_statuses(self, statuses: list[Status]) -> None:
        """One DiagnosticArray on ``/diagnostics``: (name, hardware id, level, message, values)
        per status."""
        arr = new(DiagnosticArray, status=[
            new(DiagnosticStatus, name=n, hardware_id=hw, level=level, message=msg,
                values=[new(KeyValue, key=k, value=v) for k, v in values])
            for n, hw, level, msg, values in statuses])
        arr.header.stamp = ns_msg(self.now_ns())
        self._diag_pub.publish(arr)

    def _options(self, kwargs: dict, events) -> dict:
        """``kwargs`` with QoS overrides and, without ``qos_events``, no event handlers."""
        if self._qos_overrides:
            kwargs.setdefault("qos_overriding_options",
                              QoSOverridingOptions.with_default_policies())
        if not self._qos_events:
            kwargs.setdefault("event_callbacks", events(use_default_callbacks=False))
        return kwargs

    def create_publisher(self, *args, **kwargs):  # noqa: D102 - as Node.create_publisher
        return super().create_publisher(*args, **self._options(kwargs, PublisherEventCallbacks))

    def create_subscription(self, *args, **kwargs):  # noqa: D102 - as Node.create_subscription
        return super().create_subscription(
            *args, **self._options(kwargs, SubscriptionEventCallbacks))

    def subscribe(self, msg_type, topic: str, callback: Callable, qos: QoSProfile, **kwargs):
        """Subscribe ``callback`` to ``topic``; it takes each message decoded by rosbags.

        Serialized (``raw=True``) and decoded by :func:`shared_decode`, skipping rclpy's
        per-field conversion (docs/architecture.md, the transport seam). A sample that reaches
        several subscriptions is decoded once: the callbacks share it and must not modify it.
        Not an override of ``create_subscription``: rclpy's own ``/clock`` subscription needs
        rclpy's message classes.
        """
        decode = shared_decode(type_name(msg_type))
        return self._subscribe_gated(msg_type, topic, lambda data: callback(decode(data)), qos,
                                     **kwargs)

    def subscribe_newest(self, msg_type, topic: str, qos: QoSProfile,
                         lost: Callable[[], bool] | None = None, **kwargs) -> Newest:
        """Keep the newest serialized message of ``topic``, decoded only when taken
        (:meth:`Newest.take`): for a stream read at a slower timer than it arrives.
        ``lost``: a simulated loss, drawn for each message as it arrives (True: not kept)."""
        newest = Newest(shared_decode(type_name(msg_type)))

        def keep_unless_lost(data: bytes) -> None:
            if not lost():
                newest.keep(data)

        self._subscribe_gated(msg_type, topic, newest.keep if lost is None else
                              keep_unless_lost, qos, **kwargs)
        return newest

    def _subscribe_gated(self, msg_type, topic: str, on_data: Callable[[bytes], None],
                         qos: QoSProfile, **kwargs):
        """A serialized subscription whose bytes reach ``on_data`` while its topic's gate is
        open (a stranger publishing on it closes the gate: graph_watch.py)."""
        gate = TopicGate()

        def gated(data: bytes) -> None:
            if gate.blocked:
                self.rejected[UNTRUSTED_TOPIC] += 1
            else:
                on_data(data)

        sub = self.create_subscription(msg_type, topic, gated, qos, raw=True, **kwargs)
        self._gates[sub.topic_name] = gate
        return sub

    def publisher(self, msg_type, topic: str, qos: QoSProfile, shares: bool = False,
                  **kwargs) -> SerializedPublisher:
        """A publisher of ``msg_type`` on ``topic`` whose ``publish`` takes a rosbags message
        and sends it serialized to CDR by rosbags (rclpy's per-field conversion skipped);
        ``shares``: a new message each time, handed as it is to this process's
        subscriptions (:class:`SerializedPublisher`)."""
        return SerializedPublisher(self.create_publisher(msg_type, topic, qos, **kwargs),
                                   msg_type, shares)


class Newest:
    """The newest serialized message of a subscription (:meth:`FFNode.subscribe_newest`)."""

    __slots__ = ("data", "decode")

    def __init__(self, decode: Callable[[bytes], object]) -> None:
        self.data: bytes | None = None
        self.decode = decode

    def keep(self, data: bytes) -> None:
        """The subscription's callback: ``data`` is the newest."""
        self.data = data

    def take(self):
        """The message come since the last take, decoded (shared: not to be modified), or
        None."""
        data, self.data = self.data, None
        return None if data is None else self.decode(data)


class RateLimit:
    """Lets through the first call in each ``1 / rate`` slot of the clock (none at rate 0)."""

    def __init__(self, rate: float) -> None:
        self.rate = rate
        self.slot: int | None = None  # the last slot let through

    def __call__(self, now: float) -> bool:
        """True when ``now`` [s] is the first call of its slot."""
        if self.rate <= 0.0:
            return False
        slot = math.floor(now * self.rate + 1e-6)
        if slot == self.slot:
            return False
        self.slot = slot
        return True


def finite(*values: float) -> bool:
    """True when every value is a finite float."""
    return all(math.isfinite(v) for v in values)


def descriptor(spec: ParamSpec, read_only: bool = False) -> ParameterDescriptor:
    """A ParameterDescriptor with description, unit and range from a ParamSpec.

    Dynamic typing: a thesis file's integer ``c11: 80000`` is accepted for a double.
    """
    unit = f" [{spec.unit}]" if spec.unit else ""
    choices = f" ({' | '.join(c for c in spec.choices if c)})" if spec.choices else ""
    d = ParameterDescriptor(description=spec.description + unit + choices,
                            read_only=read_only, dynamic_typing=True)
    if spec.min is not None and spec.max is not None:
        if spec.type is int:
            d.integer_range = [IntegerRange(from_value=int(spec.min), to_value=int(spec.max))]
        elif spec.type is float:
            d.floating_point_range = [FloatingPointRange(from_value=float(spec.min),
                                                         to_value=float(spec.max))]
    return d


def declare_core_parameters(node: Node, names: Collection[str] | None = None) -> dict:
    """Declare the follower parameters of PARAM_SPECS (all, or ``names``); return {name: value}."""
    values = {}
    for spec in PARAM_SPECS:
        if names is not None and spec.name not in names:
            continue
        p = node.declare_parameter(spec.name, spec.default, descriptor(spec))
        values[spec.name] = p.value
    return values


def declare(node: Node, name: str, default, description: str, **range_kw):
    """Declare one adapter parameter with a description (and optional range); return its value."""
    d = ParameterDescriptor(description=description, dynamic_typing=True)
    if "min" in range_kw and "max" in range_kw:
        if isinstance(default, int) and not isinstance(default, bool):
            d.integer_range = [IntegerRange(from_value=range_kw["min"], to_value=range_kw["max"])]
        else:
            d.floating_point_range = [FloatingPointRange(from_value=float(range_kw["min"]),
                                                         to_value=float(range_kw["max"]))]
    return node.declare_parameter(name, default, d).value


def uav_index(namespace: str, default: int = 1) -> int:
    """The i of a ``/uav<i>`` namespace (the default when there is none)."""
    m = re.search(r"uav(\d+)", namespace)
    return int(m.group(1)) if m else default


class Rejects:
    """Counts dropped inputs per kind (into ``counts``, else the node's ``rejected``) and
    warns at most once a second per kind."""

    def __init__(self, node: Node, counts: Counter | None = None) -> None:
        self.node = node
        self.counts: Counter[str] = (getattr(node, "rejected", Counter()) if counts is None
                                     else counts)
        self._last: dict[str, float] = {}

    def __call__(self, kind: str, why: str) -> None:
        """Count and warn about one dropped input of ``kind``."""
        self.counts[kind] += 1
        self.warn(kind, why)

    def warn(self, kind: str, why: str, verb: str = "dropped") -> None:
        """Warn about an event already counted; at most once a second (wall time) per kind."""
        now = time.monotonic()
        if now - self._last.get(kind, -1e9) >= 1.0:
            self._last[kind] = now
            self.node.get_logger().warning(
                f"{verb} {kind}: {why} ({self.counts[kind]} so far)")


def runtime_parameter_callback(apply: Callable[[dict], str | None],
                               allowed: Sequence[str]):
    """A set-parameters callback: ``allowed`` keys go to ``apply`` (None on success, else the
    reason), the rest are refused; ``use_sim_time``, ``qos_overrides.*`` and the graph
    watch's keys are left to their owners."""

    def callback(params) -> SetParametersResult:
        changes = {p.name: p.value for p in params if p.name != "use_sim_time"
                   and p.name not in GRAPH_WATCH_KEYS and not p.name.startswith("qos_overrides.")}
        if not changes:
            return SetParametersResult(successful=True)
        refused = [k for k in changes if k not in allowed]
        if refused:
            return SetParametersResult(
                successful=False,
                reason=f"{', '.join(refused)}: cannot change while running (runtime keys: "
                       f"{', '.join(allowed)})")
        reason = apply(changes)
        return SetParametersResult(successful=reason is None, reason=reason or "")

    return callback


#: The executor of :func:`run_nodes`: ``single`` (default) or ``events`` (rclpy's C++
#: EventsExecutor: no wait set rebuilt per wake-up; the multi-process children use it).
EXECUTOR_ENV = "FF_EXECUTOR"


def make_executor(kind: str | None = None):
    """The executor of :func:`run_nodes`: ``kind`` or ``$FF_EXECUTOR``."""
    kind = (kind or os.environ.get(EXECUTOR_ENV) or "single").lower()
    if kind == "single":
        return SingleThreadedExecutor()
    if kind == "events":
        from rclpy.experimental import EventsExecutor

        return EventsExecutor()
    raise ValueError(f"{EXECUTOR_ENV}={kind!r}: expected single or events")


def align_timers(nodes: Sequence[Node]) -> None:
    """Restart the nodes' timers at one instant, so that their ticks coincide (periods that
    divide one another: 100, 25 and 10 Hz).

    Why: a wake-up of the executor costs more than the callbacks it runs; timers that fire
    together share one. Other processes keep their own phases, so the machine's processes
    do not all wake at once. Not under simulated time (the clock steps the timers).
    """
    if any(n.get_clock().ros_time_is_active for n in nodes):
        return
    for n in nodes:
        for timer in n.timers:
            timer.reset()


def run_nodes(make: Callable[[], list[Node]], args: list[str], prog: str,
              on_exit: Callable[[list[Node]], None] | None = None) -> int:
    """Create nodes with ``make()`` and spin them on one executor until SIGINT or SIGTERM;
    then ``on_exit(nodes)``, destroy them, shut rclpy down. Returns 0, or 2 after a bad
    parameter (one line on stderr). The timers are aligned first (:func:`align_timers`).

    Not rclpy's signal handlers: they shut the context down from another thread, under a
    publishing timer. The signal sets a flag, checked between 0.2 s spins of a future
    never done (not ``spin_once``, which returns to Python after every callback).
    """
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop: list[int] = []
    old = {sig: signal.signal(sig, lambda signum, frame: stop.append(signum))
           for sig in (signal.SIGINT, signal.SIGTERM)}
    nodes: list[Node] = []
    executor = None
    code = 0
    try:
        executor = make_executor()
        nodes = make()
        align_timers(nodes)
        for n in nodes:
            executor.add_node(n)
        while not stop:  # spins 0.2 s (a future never done), then looks at the flag
            executor.spin_until_future_complete(Future(), timeout_sec=0.2)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ValueError, ParameterException) as e:  # a bad parameter: one line, no traceback
        print(f"{prog}: {' '.join(str(e).split())}", file=sys.stderr)
        code = 2
    finally:
        try:
            if on_exit is not None:
                on_exit(nodes)
        finally:
            if executor is not None:
                executor.shutdown()
            for n in nodes:
                n.destroy_node()
            rclpy.try_shutdown()
            for sig, handler in old.items():
                signal.signal(sig, handler)
    return code


def spin_node(factory: Callable[[], Node], args: list[str] | None = None) -> int:
    """Create one node and spin it until Ctrl-C / SIGTERM (see :func:`run_nodes`)."""
    argv = list(sys.argv if args is None else args)
    return run_nodes(lambda: [factory()], argv, Path(argv[0]).name if argv else "node")
