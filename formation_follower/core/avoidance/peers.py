"""The peer states one UAV heard (``formation/peer_state``), checked on arrival.

Shared by the follower node and the lockstep simulator, so both hand the core the
same peers: every state is validated on arrival (finite, plausible, a stamp not from
the future, in order per peer); a bad one is dropped and counted as ``peer_state``.
A state older than ``delayThreshold`` on arrival is *late*, not bad: for avoidance it
is still the best knowledge of that peer when it is newer than the one held (the
margin grows with its age, ``core.avoidance.voronoi.peer_margin``), so it is used, and counted
as ``peer_state_late`` (the other inputs drop such a sample: a control law must not
act on old data, an obstacle must not be forgotten for it). States are never aged
out here: a peer unheard for long stays an obstacle where it was last heard.

Range (docs/avoidance.md): a peer farther than :func:`peer_range` cannot bind the cell
before a newer state of it arrives, so only the near ones are kept. Distances are taken
at the state's stamp (the receiver's own position then, :class:`PeerRange`): a state
from within ``keep`` is kept; from the band between ``keep`` and ``hear`` it *forgets*
that peer (it is alive and away: no obstacle left where it was last near); from beyond
``hear`` it is not heard at all (a deployment drops it before it reaches the process).
The peers of ``scope`` (the own formation when its live size is counted) are kept at
any distance.

``hold`` simulates a late delivery (the scenario's ``faults.latency``): a state
becomes visible ``hold`` seconds after it arrived.

Units: seconds; positions in metres and velocities in m/s, world frame (ENU).
"""

from __future__ import annotations

import math
from collections import Counter, deque
from collections.abc import Iterable
from dataclasses import dataclass, replace
from operator import attrgetter
from typing import Any

from ..inputs import check_stamp, check_values
from ..security.members import MemberCheck
from .avoid import stopping_reach
from .voronoi import PeerState

#: The counter key of the late states used (older than delayThreshold on arrival).
LATE = "peer_state_late"
_BY_UAV = attrgetter("uav")


def peer_range(p: Any) -> float:
    """R, metres: a peer farther than this at a state's stamp cannot bind the cell.

    A live peer's half-plane binds only within ``b = d / 2 - r <= |x_h|`` (the projection
    onto a cell that holds the UAV is no longer than the horizon segment x_h), and
    ``|x_h| <= L``, the stopping reach at ``peerMaxSpeed`` (``voronoi.horizon_segment``);
    ``r <= collisionRadius / 2 + avoidanceMargin + peerMarginMax``. A state is used for
    at most ``peerTimeout`` (then held where it was, closer by no more than the UAV's
    own motion), during which both UAVs close at most ``2 peerMaxSpeed peerTimeout``::

        R = 2 (L + r_max) + 2 v_max peerTimeout

    (a held peer's plane ``d - 2 r`` needs less). ``p`` is a FollowerParams.
    """
    v, a_max = p.peerMaxSpeed, p.peerMaxAccel
    reach = stopping_reach(v, p.avoidanceHorizon, a_max) if a_max > 0.0 else math.inf
    r_max = 0.5 * p.collisionRadius + p.avoidanceMargin + p.peerMarginMax
    return float(2.0 * (reach + r_max) + 2.0 * v * p.peerTimeout)


@dataclass(frozen=True, slots=True)
class PeerRange:
    """Which peer states a UAV takes, by distance at the state's stamp (metres).

    Attributes
    ----------
    keep : float
        R of :func:`peer_range`: a state from within it is kept.
    hear : float
        ``keep`` plus a band two messages of closing speed wide (``4 peerMaxSpeed /
        peerStateRate``): a peer that leaves is heard once in the band (and forgotten)
        unless two states in a row are lost; from beyond, nothing is heard.
    """

    keep: float = math.inf
    hear: float = math.inf

    @classmethod
    def of(cls, p: Any) -> PeerRange:
        """The range of FollowerParams ``p`` (inf and inf when ``peerRangeLimit`` is off)."""
        if not p.peerRangeLimit:
            return cls()
        keep = peer_range(p)
        return cls(keep, keep + 4.0 * p.peerMaxSpeed / p.peerStateRate)


def distance(a: tuple[float, float], b: tuple[float, float]) -> float:
    """Horizontal distance of two points, metres."""
    return math.hypot(a[0] - b[0], a[1] - b[1])


class PeerBuffer:
    """The newest valid state of each peer within range.

    Parameters
    ----------
    peers : mapping of str to int
        The peers to keep: name to UAV index (the avoidance's tie-break).
    delay_threshold : float
        delayThreshold, seconds: a state older than this on arrival is late (used when
        newer than the one held, counted as ``peer_state_late``, :attr:`late` says why).
    hold : float
        Seconds between a state's arrival and its use (a simulated latency; 0: none).
    rejected : Counter, optional
        Where drops (``peer_state``) and late states (``peer_state_late``) are counted
        (shared with the input buffer).
    limits : PeerRange, optional
        The range (none by default).
    scope : iterable of str
        Peers kept at any distance.
    members : MemberCheck, optional
        Told every accepted position; its suspects' states are marked ``suspect``.

    Attributes
    ----------
    late : str or None
        Set by each :meth:`add`: why the state just accepted is late, else None.
    """

    def __init__(self, peers: dict[str, int], delay_threshold: float, hold: float = 0.0,
                 rejected: Counter[str] | None = None, limits: PeerRange | None = None,
                 scope: Iterable[str] = (), members: MemberCheck | None = None) -> None:
        self.members = members
        self.index = dict(peers)
        self.delay_threshold = delay_threshold
        self.hold = hold
        self.rejected: Counter[str] = Counter() if rejected is None else rejected
        self.limits = limits or PeerRange()
        self.scope = frozenset(scope)
        self.late: str | None = None
        self.reset()

    def reset(self) -> None:
        """Forget every state (a backwards jump of the clock)."""
        self.pending: dict[str, deque[tuple[float, PeerState | None]]] = {}
        self.latest: dict[str, PeerState] = {}
        self.stamps: dict[str, float] = {}  # the newest stamp accepted of each peer
        self._states: tuple[PeerState, ...] | None = ()

    def hears(self, name: str, position: tuple[float, float],
              own: tuple[float, float] | None) -> bool:
        """Whether a state of ``name`` at ``position`` reaches the buffer: from within
        ``hear`` of ``own`` (the receiver at the state's stamp; None: unknown, heard; so is
        a NaN position, for the checks to count)."""
        return (own is None or name in self.scope
                or not distance(position, own) > self.limits.hear)

    def add(self, name: str, stamp: float, now: float, position: tuple[float, float],
            velocity: tuple[float, float], own: tuple[float, float] | None = None,
            ) -> str | None:
        """A peer state arrived at ``now``: its stamp (s), position (m), velocity (m/s);
        ``own``: the receiver's position at ``stamp`` (see :meth:`hears`).

        Returns None when accepted (on time, or late: then :attr:`late` says so), else
        the reason it was dropped (also when ``name`` is no peer of this UAV).
        """
        uav = self.index.get(name)
        if uav is None:
            self.late = None
            self.rejected["peer_state"] += 1
            return f"{name!r} is not an avoided peer"
        state = PeerState(uav, stamp, (position[0], position[1]), (velocity[0], velocity[1]))
        return self.put(name, state, now, own, check_values((*position, *velocity)))

    def put(self, name: str, state: PeerState, now: float,
            own: tuple[float, float] | None = None, bad: str | None = None) -> str | None:
        """:meth:`add` of a state built and checked already (``bad``: why its numbers are
        unusable, from ``check_values``): one state shared by all its receivers."""
        self.late = None
        stamp = state.stamp
        # every check but the age: a late state newer than the held one is kept
        why = bad or check_stamp(stamp, now, self.stamps.get(name), math.inf)
        if why:
            self.rejected["peer_state"] += 1
            return why
        self.stamps[name] = stamp
        if self.members is not None:
            self.members.report(name, "peer_state", stamp, state.position)
        if now - stamp > self.delay_threshold:
            self.rejected[LATE] += 1
            self.late = (f"stamp {stamp:.3f} s is {now - stamp:.3f} s old (delayThreshold "
                         f"{self.delay_threshold} s); newer than the state held")
        kept: PeerState | None = state
        if own is not None and name not in self.scope and (
                distance(state.position, own) > self.limits.keep):
            kept = None  # heard in the band: alive and away, forgotten
        if self.hold > 0.0:
            self.pending.setdefault(name, deque()).append((now + self.hold, kept))
        else:
            self._store(name, kept)
        return None

    def _store(self, name: str, state: PeerState | None) -> None:
        if state is None:
            if self.latest.pop(name, None) is not None:
                self._states = None
        else:
            self.latest[name] = state
            self._states = None

    def states(self, now: float) -> tuple[PeerState, ...]:
        """The newest state of each peer visible at ``now`` (seconds), by peer index; a
        suspect member's marked ``suspect``."""
        for name, queue in self.pending.items():
            while queue and queue[0][0] <= now + 1e-12:
                self._store(name, queue.popleft()[1])
        m = self.members
        if m is not None and m.evidence:
            return tuple(sorted((replace(s, suspect=True) if m.suspect(n, now) else s
                                 for n, s in self.latest.items()), key=_BY_UAV))
        if self._states is None:
            self._states = tuple(sorted(self.latest.values(), key=_BY_UAV))
        return self._states
