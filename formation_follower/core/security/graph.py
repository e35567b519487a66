"""Who may publish on the topics a node reads: the graph watch's decision, without rclpy.
Strangers are the untrusted publishers, duplicates of a trusted name (an impostor) and, after
:data:`UNIDENTIFIED_GRACE`, endpoints no ROS node owns (docs/security.md)."""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from fnmatch import fnmatchcase

UAV_NODES = ("mpc_tracker", "camera_simulator", "follower", "detector")
ROOT_NODES = ("target", "recorder")
LEVEL_OK, LEVEL_ERROR = 0, 2
UNTRUSTED, DUPLICATE, UNIDENTIFIED = "untrusted", "duplicate name", "no ROS node owns it"
UNKNOWN_NODE = "_NODE_NAME_UNKNOWN_"
UNIDENTIFIED_GRACE = 3.0  # s without a node (during discovery) before a stranger


def fully_qualified(namespace: str, node: str) -> str:
    """``/ns/node`` of a node name and its namespace (``/node`` in the root)."""
    return f"{namespace.rstrip('/')}/{node}"


def member_nodes(size: int | Sequence[str], detector: bool = True,
                 prefixes: Sequence[str] = ("",)) -> tuple[str, ...]:
    """The fully qualified names of the nodes a formation of ``size`` UAVs (or the UAVs
    named, ``b/uav2``) runs, the target per formation prefix and the recorder."""
    per_uav = UAV_NODES if detector else tuple(n for n in UAV_NODES if n != "detector")
    names = [f"uav{i}" for i in range(1, size + 1)] if isinstance(size, int) else size
    return tuple(f"/{u}/{n}" for u in names for n in per_uav) + tuple(
        fully_qualified(f"/{p}" if p else "", "target") for p in prefixes) + ("/recorder",)


def format_gid(gid: Sequence[int]) -> str:
    """A GID (bytes as integers) as hex, four bytes per group: ``010f78fd.a944423d...``."""
    text = "".join(f"{b:02x}" for b in gid)
    return ".".join(text[k:k + 8] for k in range(0, len(text), 8))


@dataclass(frozen=True, slots=True)
class Endpoint:
    """One publisher of a topic, as the ROS graph shows it (GID: :func:`format_gid`)."""

    topic: str
    node: str
    namespace: str
    gid: str
    qos: str = ""

    @property
    def fqn(self) -> str:
        """The node's fully qualified name."""
        return fully_qualified(self.namespace, self.node)

    @property
    def identified(self) -> bool:
        """Whether the graph knows the node of this endpoint."""
        return self.node != UNKNOWN_NODE

    def describe(self) -> str:
        """One line naming the node, its namespace, GID and QoS."""
        qos = f"; {self.qos}" if self.qos else ""
        return f"node {self.fqn} (namespace {self.namespace}, GID {self.gid}{qos})"


class TrustList:
    """The nodes trusted to publish (``trustedPublishers``): ``/uav1/follower``, a namespace
    ``/uav1/`` (every node directly in it) or a pattern of either (``/uav*/follower``)."""

    def __init__(self, entries: Iterable[str]) -> None:
        self.names: set[str] = set()
        self.namespaces: set[str] = set()
        self.patterns: list[str] = []
        for e in (str(e).strip() for e in entries):
            if not e:
                continue
            if not e.startswith("/"):
                raise ValueError(f"trustedPublishers entry {e!r}: expected a fully qualified "
                                 "node name or namespace starting with '/'")
            if any(c in e for c in "*?["):
                self.patterns.append(e + "*" if e.endswith("/") else e)
            elif e.endswith("/"):
                self.namespaces.add(e.rstrip("/") or "/")
            else:
                self.names.add(e)

    def __len__(self) -> int:
        return len(self.names) + len(self.namespaces) + len(self.patterns)

    def clean(self, nodes: Iterable[tuple[str, str]]) -> bool:
        """Whether every (namespace, name) of one topic's publishers is trusted, none twice."""
        seen: set[str] = set()
        for namespace, node in nodes:
            fqn = fully_qualified(namespace, node)
            if fqn in seen or not self.trusts(namespace, node):
                return False
            seen.add(fqn)
        return True

    def trusts(self, namespace: str, node: str) -> bool:
        """Whether node ``node`` of ``namespace`` may publish."""
        fqn = fully_qualified(namespace, node)
        if fqn in self.names or (namespace.rstrip("/") or "/") in self.namespaces:
            return True
        return any(fnmatchcase(fqn, p) for p in self.patterns)


@dataclass(frozen=True, slots=True)
class Stranger:
    """A publisher not trusted on its topic, and why (:data:`UNTRUSTED`, :data:`DUPLICATE`)."""

    endpoint: Endpoint
    reason: str

    def describe(self) -> str:
        """The log line: topic, node, namespace, GID, QoS and the reason."""
        return f"stranger on {self.endpoint.topic}: {self.endpoint.describe()}: {self.reason}"


def strangers(endpoints: Iterable[Endpoint], trust: TrustList) -> tuple[Stranger, ...]:
    """The identified publishers of one topic that ``trust`` does not name, and every one
    whose trusted name appears twice (which is the impostor cannot be told)."""
    eps = [e for e in endpoints if e.identified]
    count = Counter(e.fqn for e in eps)
    out = []
    for e in eps:
        if not trust.trusts(e.namespace, e.node):
            out.append(Stranger(e, UNTRUSTED))
        elif count[e.fqn] > 1:
            out.append(Stranger(e, DUPLICATE))
    return tuple(out)


class GraphWatchState:
    """The strangers found on each watched topic, and what changed since the last look."""

    def __init__(self) -> None:
        self.found: dict[str, tuple[Stranger, ...]] = {}
        self.unknown: dict[str, dict[str, float]] = {}  # topic -> GID -> first seen [s]

    def update(self, topic: str, endpoints: Sequence[Endpoint], trust: TrustList,
               now: float) -> tuple[list[Stranger], list[Stranger]]:
        """Record ``topic``'s strangers at ``now`` (s); return (appeared, left), by GID."""
        seen = self.unknown.setdefault(topic, {})
        for g in set(seen) - {e.gid for e in endpoints if not e.identified}:
            del seen[g]
        found = strangers(endpoints, trust) + tuple(
            Stranger(e, UNIDENTIFIED) for e in endpoints if not e.identified
            and now - seen.setdefault(e.gid, now) >= UNIDENTIFIED_GRACE)
        before = {s.endpoint.gid: s for s in self.found.get(topic, ())}
        after = {s.endpoint.gid: s for s in found}
        if found:
            self.found[topic] = found
        else:
            self.found.pop(topic, None)
        return ([s for g, s in after.items() if g not in before],
                [s for g, s in before.items() if g not in after])

    def forget(self, keep: Iterable[str]) -> list[Stranger]:
        """Drop the topics not in ``keep`` (no longer watched); return their strangers."""
        keep = set(keep)
        for t in [t for t in self.unknown if t not in keep]:
            del self.unknown[t]
        gone = [t for t in self.found if t not in keep]
        return [s for t in gone for s in self.found.pop(t)]

    @property
    def distrusted(self) -> frozenset[str]:
        """The topics with a stranger on them."""
        return frozenset(self.found)

    def status(self, watched: int) -> tuple[int, str, list[tuple[str, str]]]:
        """The diagnostic (level, message, key/values): ERROR while a topic has a stranger;
        the message names the first three, the values every one (docs/security.md)."""
        all_found = [s for t in sorted(self.found) for s in self.found[t]]
        values = [("watched_topics", str(watched)),
                  ("distrusted_topics", ",".join(sorted(self.found)))]
        if not all_found:
            return LEVEL_OK, f"no strangers on {watched} topics", values
        values.append(("event", "intruder"))
        for k, s in enumerate(all_found):
            e = s.endpoint
            values += [(f"stranger{k}.topic", e.topic), (f"stranger{k}.node", e.fqn),
                       (f"stranger{k}.namespace", e.namespace), (f"stranger{k}.gid", e.gid),
                       (f"stranger{k}.qos", e.qos), (f"stranger{k}.reason", s.reason)]
        shown = "; ".join(f"{s.endpoint.topic} <- {s.endpoint.describe()}"
                          for s in all_found[:3])
        more = f" (+{len(all_found) - 3} more)" if len(all_found) > 3 else ""
        n = len(all_found)
        return LEVEL_ERROR, f"{n} stranger{'s' if n > 1 else ''}: {shown}{more}", values
