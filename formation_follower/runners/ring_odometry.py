"""The ring members' ``odometry`` in the lockstep simulator: each UAV's position (world, m)
to the followers that watch it, lost with ``drop_rate`` (a draw per message and receiver
from the receiver's link generator).

Without loss every watcher hears every sample. One that each of them takes and whose step
from the one before its member check finds plausible changes nothing but which sample is
the newest: such a run is handed on when a watcher reads (:meth:`OdometryNetwork.sync`),
its newest sample alone. Any other sample is delivered at once, after the run before it.
"""

from __future__ import annotations

from typing import Any

from ..core.inputs import Sample, check_stamp
from ..core.security.members import MemberCheck


class OdometryNetwork:
    """Who watches whose odometry (``agents``: the lockstep ``Agent`` objects, their input
    buffers' rings and member checks fixed for the run)."""

    def __init__(self, agents: list[Any], lossy: bool) -> None:
        self.lossy = lossy
        self.watched = {b.name: b.inputs.left_ring + b.inputs.right_ring for b in agents}
        self.watchers = {a.name: [b for b in agents if a.name in self.watched[b.name]]
                         for a in agents}
        # a stamp fresh for the strictest watcher is fresh for all
        self.limit = {n: min((b.inputs.delay_threshold for b in ws), default=0.0)
                      for n, ws in self.watchers.items()}
        self.checks: dict[str, list[MemberCheck]] = {}  # one member check per distinct settings
        for n, ws in self.watchers.items():
            kinds = {b.inputs.members.keys: b.inputs.members for b in ws
                     if b.inputs.members is not None}
            self.checks[n] = list(kinds.values())
        # per sender: the newest sample of every watcher (None: they differ), and the one
        # not handed on yet
        self.agreed: dict[str, Sample | None] = dict.fromkeys(self.watchers)
        self.run: dict[str, Sample | None] = dict.fromkeys(self.watchers)

    def deliver(self, name: str, sample: Sample, t: float, bad: str | None) -> None:
        """UAV ``name``'s odometry ``sample`` at ``t`` (s); ``bad``: from ``check_values``."""
        watchers = self.watchers[name]
        if self.lossy:
            for b in watchers:
                if not b.link_loss.lost():
                    b.inputs.put_neighbour_odometry(name, sample, t, bad)
            return
        if bad is None and self._plain(name, sample, t):
            self.run[name] = self.agreed[name] = sample
            return
        self._hand_on(name)
        taken = [b.inputs.put_neighbour_odometry(name, sample, t, bad) is None
                 for b in watchers]
        self.agreed[name] = sample if all(taken) else None

    def _plain(self, name: str, sample: Sample, t: float) -> bool:
        """Whether every watcher takes ``sample`` and finds its step plausible (their newest
        sample the one they agree on)."""
        prev = self.agreed[name]
        if prev is None or check_stamp(sample.stamp, t, prev.stamp, self.limit[name]):
            return False
        last = (prev.stamp, prev.value)
        for m in self.checks[name]:
            if m.implausible_step(last, sample.stamp, sample.value) is not None:
                return False
        return True

    def _hand_on(self, name: str) -> None:
        """The run of UAV ``name``'s samples not handed on yet, to every watcher."""
        sample = self.run[name]
        if sample is not None:
            for b in self.watchers[name]:
                b.inputs.take_neighbour_odometry(name, sample)
            self.run[name] = None

    def sync(self, b: Any) -> None:
        """Hand follower ``b`` the runs of the UAVs it watches, before it reads."""
        run = self.run
        for name in self.watched[b.name]:
            sample = run.get(name)
            if sample is not None:
                b.inputs.take_neighbour_odometry(name, sample)
