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

``hold`` simulates a late delivery (the scenario's ``faults.latency``): a state
becomes visible ``hold`` seconds after it arrived.

Units: seconds; positions in metres and velocities in m/s, world frame (ENU).
"""

from __future__ import annotations

import math
from collections import Counter, deque
from dataclasses import replace

from ..inputs import check_sample
from ..security.members import MemberCheck
from .voronoi import PeerState

#: The counter key of the late states used (older than delayThreshold on arrival).
LATE = "peer_state_late"


class PeerBuffer:
    """The newest valid state of each peer.

    Parameters
    ----------
    peers : mapping of str to int
        The peers to keep: name (``uav<i>``) to index i.
    delay_threshold : float
        delayThreshold, seconds: a state older than this on arrival is late (used when
        newer than the one held, counted as ``peer_state_late``, :attr:`late` says why).
    hold : float
        Seconds between a state's arrival and its use (a simulated latency; 0: none).
    rejected : Counter, optional
        Where drops (``peer_state``) and late states (``peer_state_late``) are counted
        (shared with the input buffer).
    members : MemberCheck, optional
        Told every accepted position; its suspects' states are marked ``suspect``.

    Attributes
    ----------
    late : str or None
        Set by each :meth:`add`: why the state just accepted is late, else None.
    """

    def __init__(self, peers: dict[str, int], delay_threshold: float, hold: float = 0.0,
                 rejected: Counter[str] | None = None,
                 members: MemberCheck | None = None) -> None:
        self.index = dict(peers)
        self.members = members
        self.delay_threshold = delay_threshold
        self.hold = hold
        self.rejected: Counter[str] = Counter() if rejected is None else rejected
        self.late: str | None = None
        self.reset()

    def reset(self) -> None:
        """Forget every state (a backwards jump of the clock)."""
        self.pending: dict[str, deque[tuple[float, PeerState]]] = {}
        self.latest: dict[str, PeerState] = {}

    def add(self, name: str, stamp: float, now: float, position: tuple[float, float],
            velocity: tuple[float, float]) -> str | None:
        """A peer state arrived at ``now``: its stamp (s), position (m), velocity (m/s).

        Returns None when accepted (on time, or late: then :attr:`late` says so), else
        the reason it was dropped (also when ``name`` is no peer of this UAV).
        """
        self.late = None
        uav = self.index.get(name)
        if uav is None:
            self.rejected["peer_state"] += 1
            return f"{name!r} is not an avoided peer"
        last = self.pending.get(name)
        last_stamp = last[-1][1].stamp if last else (
            self.latest[name].stamp if name in self.latest else None)
        # every check but the age: a late state newer than the held one is kept
        why = check_sample(stamp, now, (*position, *velocity), last_stamp, math.inf)
        if why:
            self.rejected["peer_state"] += 1
            return why
        if self.members is not None:
            self.members.report(name, "peer_state", stamp, position)
        if now - stamp > self.delay_threshold:
            self.rejected[LATE] += 1
            self.late = (f"stamp {stamp:.3f} s is {now - stamp:.3f} s old (delayThreshold "
                         f"{self.delay_threshold} s); newer than the state held")
        state = PeerState(uav, stamp, (position[0], position[1]), (velocity[0], velocity[1]))
        if self.hold > 0.0:
            self.pending.setdefault(name, deque()).append((now + self.hold, state))
        else:
            self.latest[name] = state
        return None

    def states(self, now: float) -> tuple[PeerState, ...]:
        """The newest state of each peer visible at ``now`` (seconds), by peer index; a
        suspect member's marked ``suspect``."""
        for name, queue in self.pending.items():
            while queue and queue[0][0] <= now + 1e-12:
                self.latest[name] = queue.popleft()[1]
        m = self.members
        if m is None or not m.evidence:
            return tuple(sorted(self.latest.values(), key=lambda s: s.uav))
        return tuple(sorted((replace(s, suspect=True) if m.suspect(n, now) else s
                             for n, s in self.latest.items()), key=lambda s: s.uav))
