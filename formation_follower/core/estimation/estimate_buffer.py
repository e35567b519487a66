"""The peers' target estimates one UAV heard (``formation/target_estimate``), checked on
arrival; shared by the node and the lockstep simulator. Seconds, metres, m/s, world frame."""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence

from ..inputs import check_stamp, check_values
from ..security.members import MemberCheck
from .fusion import BAD, TargetEstimate


def check_estimate_values(values: Sequence[float], variances: Sequence[float]) -> str | None:
    """Why an estimate's numbers are unusable (``check_values``, positive variances), or None."""
    why = check_values(tuple(values) + tuple(variances))
    if why is None and not min(variances) > 0.0:
        why = f"variance {min(variances)!r} is not positive"
    return why


class EstimateBuffer:
    """The newest valid estimate of each peer (name -> index); ``hold`` (s): a simulated latency."""

    def __init__(self, peers: dict[str, int], delay_threshold: float, hold: float = 0.0,
                 rejected: Counter[str] | None = None,
                 members: MemberCheck | None = None) -> None:
        self.members = members
        self.index = dict(peers)
        self.delay_threshold = delay_threshold
        self.hold = hold
        self.rejected: Counter[str] = Counter() if rejected is None else rejected
        self.reset()

    def reset(self) -> None:
        """Forget every estimate (a backwards jump of the clock)."""
        self.pending: list[tuple[float, str, TargetEstimate]] = []
        self.latest: dict[str, TargetEstimate] = {}  # in peer index order
        self.last_stamp: dict[str, float] = {}

    def add(self, name: str, stamp: float, now: float, position: Sequence[float],
            velocity: Sequence[float], position_var: float, velocity_var: float) -> str | None:
        """An estimate (s, m, m/s, m^2, (m/s)^2) arrived at ``now``; None, else why dropped."""
        bad = check_estimate_values((*position, *velocity), (position_var, velocity_var))
        e = TargetEstimate(self.index.get(name, -1), stamp,
                           (position[0], position[1], position[2]),
                           (velocity[0], velocity[1], velocity[2]), position_var, velocity_var)
        return self.put(name, e, now, bad)

    def put(self, name: str, e: TargetEstimate, now: float, bad: str | None) -> str | None:
        """:meth:`add` of an estimate whose numbers :func:`check_estimate_values` checked
        (``bad``), ``e.source`` the index of ``name``: one shared by every receiver."""
        uav = self.index.get(name)
        why = f"{name!r} is not a peer" if uav is None else bad or check_stamp(
            e.stamp, now, self.last_stamp.get(name), self.delay_threshold)
        if why:
            self.rejected[BAD] += 1
            return why
        self.take(name, e, now)
        return None

    def take(self, name: str, e: TargetEstimate, now: float) -> None:
        """:meth:`put` of an estimate of peer ``name`` that passed this buffer's checks already
        (a simulator checking it once for every receiver that took the same ones before)."""
        self.last_stamp[name] = e.stamp
        latest = self.latest
        if self.hold > 0.0:
            self.pending.append((now + self.hold, name, e))
        elif name in latest:  # a peer heard before keeps its place
            latest[name] = e
        else:
            self._keep(name, e)

    def _keep(self, name: str, e: TargetEstimate) -> None:
        latest = self.latest
        first = name not in latest
        latest[name] = e
        if first:  # a new peer: its place in index order (sorted is stable on equal ones)
            index = self.index
            self.latest = dict(sorted(latest.items(), key=lambda item: index[item[0]]))

    def estimates(self, now: float) -> tuple[TargetEstimate, ...]:
        """The newest estimate of each peer visible at ``now`` (s), by peer index."""
        while self.pending and self.pending[0][0] <= now + 1e-12:
            _, name, e = self.pending.pop(0)
            self._keep(name, e)
        m = self.members
        if m is None or not m.evidence:
            return tuple(self.latest.values())
        return tuple(e for n, e in self.latest.items() if not m.suspect(n, now))
