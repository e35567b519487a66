"""Is what a member says about itself plausible? Its reported positions, per stream, against
``memberMaxSpeed`` and independent observations; a suspect is avoided as a worst case and
never followed (docs/security.md). Seconds, metres, m/s, world frame (ENU)."""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass

from .graph import LEVEL_ERROR, LEVEL_OK

IMPLAUSIBLE = "member_implausible"


@dataclass(frozen=True, slots=True)
class MemberSettings:
    """The follower parameters of the check; ``FollowerParams.subset(MemberSettings)``."""

    rejectImplausibleMembers: bool
    memberMaxSpeed: float
    memberJumpTolerance: float
    memberQuarantine: float


class MemberCheck:
    """The evidence against each member, from its reports and independent observations."""

    def __init__(self, keys: MemberSettings, rejected: Counter[str] | None = None) -> None:
        self.keys = keys
        self.rejected: Counter[str] = Counter() if rejected is None else rejected
        self.news: list[str] = []  # a line per new suspect, for the caller to log and clear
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
        if prev is not None:
            why = self.implausible_step(prev, stamp, position)
            if why is not None:
                self._evidence(name, stamp, f"its {stream} {why}")

    def remember(self, name: str, stream: str, stamp: float,
                 position: tuple[float, ...]) -> None:
        """:meth:`report` of a report whose step from the newest one :meth:`implausible_step`
        found plausible already (a simulator handing on a run of them)."""
        self.last[(name, stream)] = (stamp, position)

    def implausible_step(self, prev: tuple[float, tuple[float, ...]], stamp: float,
                         position: tuple[float, ...]) -> str | None:
        """Why a move from the report ``prev`` (stamp, position) to this one is too far for
        memberMaxSpeed, or None."""
        dt = stamp - prev[0]
        if not dt > 0.0:  # back in time (or NaN): no move allowed but the tolerance
            dt = 0.0
        keys = self.keys
        moved = math.dist(position, prev[1])
        bound = keys.memberMaxSpeed * dt + keys.memberJumpTolerance
        if not moved > bound:
            return None
        return (f"jumped {moved:.2f} m in {dt:.3f} s (at most {bound:.2f} m at memberMaxSpeed "
                f"{keys.memberMaxSpeed:g} m/s)")

    def observe(self, name: str, stamp: float, position: tuple[float, ...],
                tolerance: float) -> None:
        """An independent observation (m, world; s; ``tolerance`` m): evidence when the newest
        report, moved on by memberMaxSpeed, is farther."""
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
        """The diagnostic (level, message, key/values) at ``t`` (s); ERROR while one is suspect."""
        names = self.suspects(t)
        if not names:
            return LEVEL_OK, "every member plausible", []
        values = [("event", "implausible")] + [kv for k, n in enumerate(names) for kv in (
            (f"suspect{k}.name", n), (f"suspect{k}.reason", self.reasons[n]))]
        return LEVEL_ERROR, "; ".join(f"{n} implausible: {self.reasons[n]}"
                                      for n in names), values
