"""Events a person debugging a formation wants marked on the timeline: from the run
(:class:`EventWatch`) and from ``/diagnostics`` (:class:`DiagnosticWatch`, the hook of
the graph watch). docs/viewer.md lists them.
"""
from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from .track import ALIVE_TIMEOUT, ViewSetup, ViewTrack

#: Every kind of event, in the order of the legend.
EVENT_KINDS = ("kill", "dropout", "rejoin", "avoidance", "target_lost", "blackout",
               "intruder", "implausible", "error", "cleared")
#: The graph watch's statuses are named ``<hardware id>/<node>/graph``: an ERROR there is
#: a stranger on a topic the node reads.
GRAPH_SUFFIX = "/graph"
#: diagnostic_msgs/DiagnosticStatus levels.
OK, WARN, ERROR = 0, 1, 2


@dataclass(frozen=True)
class ViewEvent:
    """One event at ``t`` (s): a ``kind`` of :data:`EVENT_KINDS`, the ``uav`` index (None:
    the formation), a line of ``text`` and a Rerun text-log ``level``."""

    t: float
    kind: str
    uav: int | None
    text: str
    level: str = "WARN"


class EventWatch:
    """The events of a run, tick by tick (:meth:`update`): scenario kills and blackouts
    of ``setup``; a camera without the target for ``min_lost`` s; avoidance ticks closer
    than ``merge`` s are one manoeuvre."""

    def __init__(self, setup: ViewSetup, min_lost: float = 1.0, merge: float = 0.5) -> None:
        n = setup.size
        self.setup, self.min_lost, self.merge = setup, min_lost, merge
        self.was_alive = np.zeros(n, dtype=bool)
        self.ever_alive = np.zeros(n, dtype=bool)
        self.last_avoided = np.full(n, -np.inf)
        self.lost_since = np.full(n, np.nan)
        self.lost_told = np.zeros(n, dtype=bool)
        self.scheduled = sorted(
            [ViewEvent(t, "kill", j, f"{setup.names[j - 1]} killed (scenario)", "ERROR")
             for j, t in setup.kills.items() if 1 <= j <= n]
            + [ViewEvent(a, "blackout", None, f"blackout for {d:g} s: no camera sees the "
                         "target", "WARN") for a, d in setup.blackouts],
            key=lambda e: e.t)

    def update(self, track: ViewTrack) -> list[ViewEvent]:
        """The events of the ticks of ``track`` (the ticks after those seen before)."""
        out: list[ViewEvent] = []
        names = self.setup.names
        for k in range(track.ticks):
            t = float(track.t[k])
            while self.scheduled and self.scheduled[0].t <= t:
                out.append(self.scheduled.pop(0))
            alive, seen = track.alive[k], track.detected[k]
            for j in range(track.size):
                i, name = j + 1, names[j]
                if self.was_alive[j] and not alive[j]:
                    killed = self.setup.kills.get(i, np.inf) <= t
                    if not killed:
                        out.append(ViewEvent(t - ALIVE_TIMEOUT, "dropout", i,
                                             f"{name} silent for {ALIVE_TIMEOUT:g} s", "ERROR"))
                elif alive[j] and not self.was_alive[j] and self.ever_alive[j]:
                    out.append(ViewEvent(t, "rejoin", i, f"{name} heard again", "INFO"))
                if track.avoided[k, j]:
                    if t - self.last_avoided[j] > self.merge:
                        out.append(ViewEvent(t, "avoidance", i, f"{name} avoiding a peer",
                                             "WARN"))
                    self.last_avoided[j] = t
                self._lost(out, t, i, bool(alive[j] and not seen[j]))
            self.ever_alive |= alive
            self.was_alive = alive.copy()
        return out

    def _lost(self, out: list, t: float, i: int, lost: bool) -> None:
        j = i - 1
        if not lost:
            self.lost_since[j], self.lost_told[j] = np.nan, False
            return
        if np.isnan(self.lost_since[j]):
            self.lost_since[j] = t
        if not self.lost_told[j] and t - self.lost_since[j] >= self.min_lost:
            self.lost_told[j] = True
            out.append(ViewEvent(float(self.lost_since[j]), "target_lost", i,
                                 f"{self.setup.names[j]} lost the target", "WARN"))


def track_events(track: ViewTrack, setup: ViewSetup, **kw) -> list[ViewEvent]:
    """Every event of a whole track (see :class:`EventWatch`), by time."""
    return sorted(EventWatch(setup, **kw).update(track), key=lambda e: e.t)


class DiagnosticWatch:
    """``/diagnostics`` statuses as events: an ERROR once per status name (its kind the
    status's ``event`` value, else ``intruder`` for a graph watch's status, else
    ``error``), ``cleared`` when that name reports OK or WARN again."""

    def __init__(self) -> None:
        self.failing: set[str] = set()

    def update(self, t: float, level: int, name: str, message: str,
               values: dict[str, str]) -> ViewEvent | None:
        """The event of one status at time ``t`` (s), or None."""
        # the graph watch's own message names the strangers; its values repeat them
        graph = name.endswith(GRAPH_SUFFIX) and "event" not in values
        text = message if graph else message + "".join(
            f"; {k}: {v}" for k, v in values.items() if k != "event")
        uav = _uav_of(values.get("uav", "") or name)
        if level >= ERROR:
            first = name not in self.failing
            self.failing.add(name)
            if not first:
                return None
            kind = values.get("event", "intruder" if graph else "error")
            return ViewEvent(t, kind if kind in EVENT_KINDS else "error", uav,
                             f"{name}: {text}", "ERROR")
        if name in self.failing:
            self.failing.discard(name)
            return ViewEvent(t, "cleared", uav, f"{name}: cleared ({message})", "INFO")
        return None


def _uav_of(text: str) -> int | None:
    m = re.search(r"uav(\d+)", text)
    return int(m.group(1)) if m else None
