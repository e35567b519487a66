"""Is what a member says about itself plausible? The check of the positions a UAV hears.

Every position a member reports of itself (its odometry to the ring members that follow
it, its peer state to those that avoid it) is checked on arrival, per stream: it is
implausible when it moved farther since the stream's previous report than any member can
fly, ``|p_k - p_(k-1)| > memberMaxSpeed (t_k - t_(k-1)) + memberJumpTolerance``. An
independent observation of the member (:meth:`MemberCheck.observe`: its pattern seen by
a camera, a range to it) that disagrees with its report by more than the observation's
tolerance is implausible as well.

A member with implausible evidence is *suspect* for ``memberQuarantine`` seconds after
the last evidence (0: for the rest of the run): the input buffer never follows it as a
ring neighbour, the peer buffer marks its state ``suspect``, and collision avoidance
keeps clear of it as a worst case (``core.avoidance.avoid.predicted_peers``). Units:
seconds, metres, m/s, world frame (ENU).
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass

from .graph import LEVEL_ERROR, LEVEL_OK

#: The counter key of the implausible reports.
IMPLAUSIBLE = "member_implausible"


@dataclass(frozen=True, slots=True)
class MemberSettings:
    """The follower parameters of the check (meaning and units: ``FollowerParams``).

    Build it with ``FollowerParams.subset(MemberSettings)``.
    """

    rejectImplausibleMembers: bool
    memberMaxSpeed: float
    memberJumpTolerance: float
    memberQuarantine: float


class MemberCheck:
    """The evidence against each member, from its reports and independent observations.

    Parameters
    ----------
    keys : MemberSettings
        The limits.
    rejected : Counter, optional
        Where implausible reports are counted (:data:`IMPLAUSIBLE`).

    Attributes
    ----------
    news : list of str
        One line per member that became suspect, for the caller to log and clear.
    reasons : dict of str to str
        The last evidence against each suspect member.
    """

    def __init__(self, keys: MemberSettings, rejected: Counter[str] | None = None) -> None:
        self.keys = keys
        self.rejected: Counter[str] = Counter() if rejected is None else rejected
        self.news: list[str] = []
        self.reset()

    def reset(self) -> None:
        """Forget every report and all evidence (a backwards jump of the clock)."""
        self.last: dict[tuple[str, str], tuple[float, tuple[float, ...]]] = {}
        self.evidence: dict[str, float] = {}  # member -> stamp of the last evidence [s]
        self.reasons: dict[str, str] = {}

    def report(self, name: str, stream: str, stamp: float,
               position: tuple[float, ...]) -> None:
        """A position member ``name`` reported of itself on ``stream`` (stamp s, metres)."""
        key = (name, stream)
        prev = self.last.get(key)
        self.last[key] = (stamp, position)
        if prev is None:
            return
        dt = max(0.0, stamp - prev[0])
        moved = math.dist(position, prev[1])
        bound = self.keys.memberMaxSpeed * dt + self.keys.memberJumpTolerance
        if moved > bound:
            self._evidence(name, stamp, f"its {stream} jumped {moved:.2f} m in {dt:.3f} s "
                           f"(at most {bound:.2f} m at memberMaxSpeed "
                           f"{self.keys.memberMaxSpeed:g} m/s)")

    def observe(self, name: str, stamp: float, position: tuple[float, ...],
                tolerance: float) -> None:
        """An independent observation of member ``name`` at ``position`` (metres, world,
        stamp s, within ``tolerance`` m): evidence when its newest report, moved on by
        what memberMaxSpeed allows in the time between, is farther."""
        reports = [v for (n, _), v in self.last.items() if n == name]
        if not reports:
            return
        t, p = max(reports)
        k = min(len(p), len(position))
        gap = math.dist(position[:k], p[:k])
        bound = tolerance + self.keys.memberMaxSpeed * abs(stamp - t)
        if gap > bound:
            self._evidence(name, stamp, f"it reports itself {gap:.2f} m from where it was "
                           f"observed (tolerance {bound:.2f} m)")

    def _evidence(self, name: str, stamp: float, why: str) -> None:
        self.rejected[IMPLAUSIBLE] += 1
        if not self.keys.rejectImplausibleMembers:
            return
        if not self.suspect(name, stamp):
            self.news.append(f"{name} is implausible: {why}")
        self.evidence[name] = stamp
        self.reasons[name] = why

    def suspect(self, name: str, t: float) -> bool:
        """Whether member ``name`` is suspect at ``t`` (s)."""
        at = self.evidence.get(name)
        if at is None or not self.keys.rejectImplausibleMembers:
            return False
        q = self.keys.memberQuarantine
        return q <= 0.0 or t - at <= q

    def suspects(self, t: float) -> list[str]:
        """The members suspect at ``t`` (s), by name."""
        return sorted(n for n in self.evidence if self.suspect(n, t))

    def status(self, t: float) -> tuple[int, str, list[tuple[str, str]]]:
        """The diagnostic at ``t`` (s): (level, message, key/values ``suspect<k>.name``,
        ``.reason``, ``event: implausible``); ERROR while a member is suspect."""
        names = self.suspects(t)
        if not names:
            return LEVEL_OK, "every member plausible", []
        values = [("event", "implausible")] + [kv for k, n in enumerate(names) for kv in (
            (f"suspect{k}.name", n), (f"suspect{k}.reason", self.reasons[n]))]
        return LEVEL_ERROR, "; ".join(f"{n} implausible: {self.reasons[n]}"
                                      for n in names), values
