"""The graph watch every node runs: who publishes on the topics it reads (docs/security.md).

Every ``graphWatchPeriod`` seconds (steady clock: the graph changes in real time, also under
simulated time) the node counts each read topic's publishers and lists those of a topic whose
count changed (every topic at each :data:`FULL_LOOK`-th look); ``core/security/graph.py``
picks the strangers; the ``<hardware_id>/<node>/graph`` status turns ERROR at once.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile

from ..core.security.graph import (
    LEVEL_OK,
    ROOT_NODES,
    UAV_NODES,
    Endpoint,
    GraphWatchState,
    Stranger,
    TrustList,
    format_gid,
    member_nodes,
)

#: The watch's parameters (the follower's runtime callback leaves them to the watch).
PARAMETERS = ("trustedPublishers", "graphWatchPeriod", "rejectForeignInputs")
#: Topics not watched: rclpy's own (the simulated clock, parameter events).
NOT_WATCHED = frozenset({"/clock", "/parameter_events"})
#: The counter key of messages dropped from a distrusted topic.
UNTRUSTED_TOPIC = "untrusted_topic"
DEFAULT_PERIOD = 0.5  # s
#: Every this many looks every topic's publishers are listed, not only where the count
#: changed: a stranger that took the place of a publisher gone between two looks.
FULL_LOOK = 10

Status = tuple[str, str, int, str, list[tuple[str, str]]]  # name, hardware id, level, msg, kv


class TopicGate:
    """Open or closed for the messages of one subscription (``FFNode.subscribe``)."""

    __slots__ = ("blocked",)

    def __init__(self) -> None:
        self.blocked = False


def default_trusted(node: Node) -> list[str]:
    """The members of a formation of the node's ``formationSize`` (under its namespace's
    prefix: ``/b/uav1`` -> ``/b/uav<i>/..``), else every ``/uav<digits>`` member and root node."""
    if node.has_parameter("formationSize"):
        prefix = node.get_namespace().strip("/").rpartition("/")[0]
        names = [f"{prefix}/uav{i}" if prefix else f"uav{i}"
                 for i in range(1, int(node.get_parameter("formationSize").value) + 1)]
        return list(member_nodes(names, prefixes=(prefix,)))
    return [f"/uav[0-9]*/{n}" for n in UAV_NODES] + [f"/{n}" for n in ROOT_NODES]


def qos_text(q: QoSProfile) -> str:
    """Reliability and durability of a QoS profile, for the diagnostic."""
    return f"{q.reliability.name.lower()}, {q.durability.name.lower()}"


def _descriptor(text: str, low: float | None = None, high: float | None = None
                ) -> ParameterDescriptor:
    d = ParameterDescriptor(description=text)
    if low is not None and high is not None:
        d.floating_point_range = [FloatingPointRange(from_value=low, to_value=high)]
    return d


class GraphWatch:
    """The graph watch of ``node``: closes the ``gates`` (by topic) of distrusted topics and
    sends each status change through ``publish`` at once."""

    def __init__(self, node: Node, hardware_id: str, gates: Mapping[str, TopicGate],
                 publish: Callable[[Status], None]) -> None:
        self.node, self.hardware_id, self.gates, self.publish = node, hardware_id, gates, publish
        self.name = f"{hardware_id}/{node.get_name()}/graph"
        trusted = node.declare_parameter("trustedPublishers", default_trusted(node), _descriptor(
            "nodes trusted to publish on the topics this node reads: /ns/name, /ns/ "
            "(a namespace) or patterns with * ? [..]")).value
        period = node.declare_parameter("graphWatchPeriod", DEFAULT_PERIOD, _descriptor(
            "seconds between two looks at the publishers of the topics read; 0 = off [s]",
            0.0, 3600.0)).value
        self.reject = bool(node.declare_parameter("rejectForeignInputs", True, _descriptor(
            "drop the messages of a topic while a stranger publishes on it")).value)
        self.trust = TrustList(trusted)
        self.state = GraphWatchState()
        self.counts: dict[str, int] = {}  # publishers per topic at its last listing
        self.looks = 0
        self.clock = Clock(clock_type=ClockType.STEADY_TIME)
        self.timer = None
        self._set_period(float(period))
        node.add_on_set_parameters_callback(self._validate)
        node.add_post_set_parameters_callback(self._apply)

    # -- parameters ------------------------------------------------------------------
    def _validate(self, params) -> SetParametersResult:
        for p in params:
            if p.name == "trustedPublishers":
                try:
                    TrustList(p.value)
                except (ValueError, TypeError) as e:
                    return SetParametersResult(successful=False, reason=str(e))
        return SetParametersResult(successful=True)

    def _apply(self, params) -> None:
        changed = False
        for p in params:
            if p.name == "trustedPublishers":
                self.trust, changed = TrustList(p.value), True
            elif p.name == "graphWatchPeriod":
                self._set_period(float(p.value))
            elif p.name == "rejectForeignInputs":
                self.reject, changed = bool(p.value), True
        if changed:
            self.node.get_logger().info(f"graph watch: trustedPublishers {len(self.trust)} "
                                        f"entries, rejectForeignInputs {self.reject}")
            self.check(changed=True)

    def _set_period(self, period: float) -> None:
        if self.timer is not None:
            self.node.destroy_timer(self.timer)
            self.timer = None
        if period > 0.0:
            self.timer = self.node.create_timer(period, self.check, clock=self.clock)
        else:  # off: nothing is distrusted
            self.state = GraphWatchState()
            self._gate()

    # -- the look ----------------------------------------------------------------------
    def topics(self) -> list[str]:
        """The topics the node subscribes, but those of :data:`NOT_WATCHED`."""
        return sorted({s.topic_name for s in self.node.subscriptions} - NOT_WATCHED)

    def check(self, changed: bool = False) -> None:
        """Look at every watched topic's publishers; log, gate and publish what changed
        (``changed``: the parameters did, so in any case, and every topic is listed)."""
        topics = self.topics()
        appeared: list[Stranger] = []
        left = self.state.forget(topics)
        full = changed or self.looks % FULL_LOOK == 0
        self.looks += 1
        state, counts = self.state, self.counts
        for topic in topics:
            if not full and topic not in state.found and not state.unknown.get(topic) and (
                    self.node.count_publishers(topic) == counts.get(topic)):
                continue  # as clean as at its last listing, and as many publishers
            infos = self.node.get_publishers_info_by_topic(topic)
            counts[topic] = len(infos)
            pairs = [(i.node_namespace, i.node_name) for i in infos]
            if topic not in self.state.found and self.trust.clean(pairs) and (
                    not self.state.unknown.get(topic)):
                continue
            new, gone = self.state.update(topic, [
                Endpoint(topic, i.node_name, i.node_namespace, format_gid(i.endpoint_gid),
                         qos_text(i.qos_profile)) for i in infos], self.trust,
                self.clock.now().nanoseconds * 1e-9)
            appeared += new
            left += gone
        if not (appeared or left or changed):
            return
        log = self.node.get_logger()
        for s in appeared:
            log.error(s.describe() + (": its topic's inputs are dropped (rejectForeignInputs)"
                                      if self.reject else ""))
        for s in left:
            log.info(f"stranger left {s.endpoint.topic}: {s.endpoint.describe()}")
        self._gate()
        self.publish(self.status())

    def _gate(self) -> None:
        closed = self.state.distrusted if self.reject else frozenset()
        for topic, gate in self.gates.items():
            gate.blocked = topic in closed

    def status(self) -> Status:
        """The node's graph status: (name, hardware id, level, message, key/values)."""
        level, message, values = self.state.status(len(self.topics()))
        if level != LEVEL_OK:
            values.append(("rejectForeignInputs", str(self.reject).lower()))
        return self.name, self.hardware_id, level, message, values

