"""The peer states one UAV heard (``formation/peer_state``), checked on arrival; shared by the
node and the lockstep simulator. Seconds; metres and m/s in the world frame (ENU)."""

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

LATE = "peer_state_late"
_BY_UAV = attrgetter("uav")


def peer_range(p: Any) -> float:
    """R (m) of FollowerParams ``p``: a peer farther at a state's stamp cannot bind the
    cell, ``R = 2 (L + r_max) + 2 v_max peerTimeout`` (docs/avoidance.md)."""
    v, a_max = p.peerMaxSpeed, p.peerMaxAccel
    reach = stopping_reach(v, p.avoidanceHorizon, a_max) if a_max > 0.0 else math.inf
    r_max = 0.5 * p.collisionRadius + p.avoidanceMargin + p.peerMarginMax
    return float(2.0 * (reach + r_max) + 2.0 * v * p.peerTimeout)


@dataclass(frozen=True, slots=True)
class PeerRange:
    """Which peer states a UAV takes, by distance (m) at the state's stamp: kept within
    ``keep``, forgotten in the band up to ``hear``, not heard beyond."""

    keep: float = math.inf
    hear: float = math.inf  # keep + two messages of closing speed

    @classmethod
    def of(cls, p: Any) -> PeerRange:
        """The range of FollowerParams ``p`` (infinite when ``peerRangeLimit`` is off)."""
        if not p.peerRangeLimit:
            return cls()
        keep = peer_range(p)
        return cls(keep, keep + 4.0 * p.peerMaxSpeed / p.peerStateRate)


def distance(a: tuple[float, float], b: tuple[float, float]) -> float:
    """Horizontal distance of two points, metres."""
    return math.hypot(a[0] - b[0], a[1] - b[1])


class PeerBuffer:
    """The newest valid state of each peer (name -> UAV index) within range; ``hold`` (s) is
    a simulated latency, ``scope`` the peers kept at any distance.

    A peer heard only out of range is parked: its newest state set aside, unused. Silent
    for longer than ``silence`` (s), it is kept at any distance (a UAV lost far away must
    not be flown into when the formation comes round to where it was)."""

    def __init__(self, peers: dict[str, int], delay_threshold: float, hold: float = 0.0,
                 rejected: Counter[str] | None = None, limits: PeerRange | None = None,
                 scope: Iterable[str] = (), members: MemberCheck | None = None,
                 silence: float = math.inf) -> None:
        self.members = members
        self.silence = silence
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
        self.parked: dict[str, PeerState] = {}  # heard out of range only, newest
        self._states: tuple[PeerState, ...] | None = ()

    def hears(self, name: str, position: tuple[float, float],
              own: tuple[float, float] | None) -> bool:
        """Whether a state reaches the buffer: from within ``hear`` of ``own`` (the receiver
        at the stamp; None: heard; so is a NaN position, for the checks to count)."""
        return (own is None or name in self.scope
                or not distance(position, own) > self.limits.hear)

    def add(self, name: str, stamp: float, now: float, position: tuple[float, float],
            velocity: tuple[float, float], own: tuple[float, float] | None = None,
            ) -> str | None:
        """A peer state (s, m, m/s) arrived at ``now``; None when accepted, else why dropped."""
        uav = self.index.get(name)
        if uav is None:
            self.late = None
            self.rejected["peer_state"] += 1
            return f"{name!r} is not an avoided peer"
        state = PeerState(uav, stamp, (position[0], position[1]), (velocity[0], velocity[1]))
        return self.put(name, state, now, own, check_values((*position, *velocity)))

    def put(self, name: str, state: PeerState, now: float,
            own: tuple[float, float] | None = None, bad: str | None = None) -> str | None:
        """:meth:`add` of a state built and checked already (``bad``: from ``check_values``)."""
        self.late = None
        stamp = state.stamp
        # every check but the age: an obstacle must not be forgotten for being late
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
            self.parked[name] = state
        else:
            self.parked.pop(name, None)
        if self.hold > 0.0:
            self.pending.setdefault(name, deque()).append((now + self.hold, kept))
        else:
            self._store(name, kept)
        return None

    def park(self, name: str, stamp: float, position: tuple[float, float],
             velocity: tuple[float, float]) -> None:
        """Set aside a state of peer ``name`` (s, m, m/s) heard out of range (not within
        ``hear``): unused unless the peer falls silent (see the class). A peer not avoided,
        bad numbers and a state older than the one set aside are ignored."""
        uav = self.index.get(name)
        if uav is None or check_values((*position, *velocity)):
            return
        held = self.parked.get(name)
        if held is None or stamp > held.stamp:
            self.parked[name] = PeerState(uav, stamp, (position[0], position[1]),
                                          (velocity[0], velocity[1]))

    def _wake_silent(self, now: float) -> None:
        """Keep each parked peer silent for longer than ``silence`` (s) at ``now``."""
        for name, state in list(self.parked.items()):
            if now - state.stamp > self.silence:
                del self.parked[name]
                if state.stamp >= self.stamps.get(name, -math.inf):
                    self.stamps[name] = state.stamp
                    self._store(name, state)

    def _store(self, name: str, state: PeerState | None) -> None:
        if state is None:
            if self.latest.pop(name, None) is not None:
                self._states = None
        else:
            self.latest[name] = state
            self._states = None

    def states(self, now: float) -> tuple[PeerState, ...]:
        """The newest state of each peer visible at ``now`` (s), by peer index."""
        for name, queue in self.pending.items():
            while queue and queue[0][0] <= now + 1e-12:
                self._store(name, queue.popleft()[1])
        if self.parked:
            self._wake_silent(now)
        m = self.members
        if m is not None and m.evidence:
            return tuple(sorted((replace(s, suspect=True) if m.suspect(n, now) else s
                                 for n, s in self.latest.items()), key=_BY_UAV))
        if self._states is None:
            self._states = tuple(sorted(self.latest.values(), key=_BY_UAV))
        return self._states
