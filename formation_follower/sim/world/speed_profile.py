"""The fastest speed profile along an :class:`~.path_geometry.ArcSpline` with
``sqrt(a_t^2 + (v^2 kappa)^2) <= max_accel``: cells (a straight, or <= :data:`CELL` m of
an arc, constant ``a_t``), a backward and a forward pass. Metres, seconds, ENU.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence

import numpy as np

from .path_geometry import ArcSpline
from .target_path import TargetPath

__all__ = ["CELL", "ProfiledPath", "SpeedProfile"]

#: Longest cell on an arc, metres.
CELL = 0.25


def _reach(u: float, h: float, k: float, a: float) -> float:
    """Largest far-end ``v^2`` from ``u``: root of ``((v^2 - u) / 2h)^2 + (v^2 k)^2 = a^2``."""
    q = a * a - k * k * u * u + 4.0 * h * h * k * k * a * a
    return (u + 2.0 * h * math.sqrt(max(q, 0.0))) / (1.0 + 4.0 * h * h * k * k)


class _Table:
    """Pieces of constant acceleration laid out in time."""

    def __init__(self) -> None:
        self.t0: list[float] = []
        self.s0: list[float] = []
        self.v0: list[float] = []
        self.acc: list[float] = []
        self.dur: list[float] = []
        self.t = 0.0
        self.s = 0.0

    def add(self, length: float, v0: float, v1: float, dwell: float = 0.0) -> bool:
        """Append a piece (``dwell`` seconds at rest if > 0); False if it cannot be run."""
        if dwell > 0.0:
            dur, acc, v0 = dwell, 0.0, 0.0
        elif length <= 0.0:
            return True
        elif v0 + v1 <= 0.0:
            return False
        else:
            dur = 2.0 * length / (v0 + v1)
            acc = (v1 - v0) / dur
        for lst, val in ((self.t0, self.t), (self.s0, self.s), (self.v0, v0),
                         (self.acc, acc), (self.dur, dur)):
            lst.append(val)
        self.t += dur
        self.s += length
        return True

    def freeze(self) -> None:
        self.arrays = tuple(np.asarray(a, dtype=float) for a in
                            (self.t0, self.s0, self.v0, self.acc, self.dur))
        self.v_end = self.v0[-1] + self.acc[-1] * self.dur[-1] if self.t0 else 0.0

    def at(self, t: float) -> tuple[float, float]:
        """(arc length, speed) at ``t`` s from the table's start, clamped."""
        if not self.t0 or t >= self.t:
            return (self.s, self.v_end)
        j = max(bisect.bisect_right(self.t0, t) - 1, 0)
        tau = min(max(t - self.t0[j], 0.0), self.dur[j])
        v0, acc = self.v0[j], self.acc[j]
        return (self.s0[j] + tau * (v0 + 0.5 * acc * tau), v0 + acc * tau)

    def at_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`at` at each time of ``t`` (n,)."""
        if not self.t0:
            return np.full(t.shape, self.s), np.full(t.shape, self.v_end)
        t0, s0, v0, acc, dur = self.arrays
        j = np.maximum(np.searchsorted(t0, t, side="right") - 1, 0)
        tau = np.clip(t - t0[j], 0.0, dur[j])
        done = t >= self.t
        return (np.where(done, self.s, s0[j] + tau * (v0[j] + 0.5 * acc[j] * tau)),
                np.where(done, self.v_end, v0[j] + acc[j] * tau))


class SpeedProfile:
    """The acceleration-limited speed along a curve over time.

    ``speeds`` top speed per piece, m/s; ``max_accel`` m/s^2; ``stops`` arc length m (a
    piece boundary) -> seconds at rest. A loop runs its periodic profile after the start.
    """

    def __init__(self, spline: ArcSpline, speeds: Sequence[float], max_accel: float,
                 stops: dict[float, float] | None = None) -> None:
        self.spline = spline
        self.max_accel = a = float(max_accel)
        s, cells, at_piece = [], [], {}
        for j, (k, length) in enumerate(zip(spline.k, spline.lengths, strict=True)):
            m = 1 if k == 0.0 else max(1, math.ceil(length / CELL))
            at_piece[spline.s0[j]] = len(s)
            for i in range(m):
                s.append(spline.s0[j] + i * length / m)
                cells.append((length / m, k, float(speeds[j])))
        s.append(spline.length)
        at_piece[spline.length] = len(cells)
        self.nodes, self.cells = s, cells
        dwell = {at_piece[p]: d for p, d in (stops or {}).items()}
        cap = [math.inf] * len(s)
        for i, (_, k, v) in enumerate(cells):
            c = min(v * v, a / abs(k)) if k else v * v
            cap[i], cap[i + 1] = min(cap[i], c), min(cap[i + 1], c)
        if spline.closed:
            cap[0] = cap[-1] = min(cap[0], cap[-1])
        for i in dwell:
            cap[i] = 0.0
        if spline.closed:
            self._loop(cap, dwell)
        else:
            cap[0] = cap[-1] = 0.0
            u = self._passes(cap, cyclic=False)
            self.start = self._table(u, dwell, 0)
            self.lap = None

    def _passes(self, u: list[float], cyclic: bool) -> list[float]:
        """Backward then forward pass over the cells (repeated until steady if cyclic)."""
        u, a, n = list(u), self.max_accel, len(self.cells)
        for _ in range(8 if cyclic else 1):
            before = list(u)
            for i in range(n - 1, -1, -1):
                h, k, _ = self.cells[i]
                u[i] = min(u[i], _reach(u[i + 1], h, k, a))
            if cyclic:
                u[-1] = u[0] = min(u[0], u[-1])
            for i in range(n):
                h, k, _ = self.cells[i]
                u[i + 1] = min(u[i + 1], _reach(u[i], h, k, a))
            if cyclic:
                u[0] = u[-1] = min(u[0], u[-1])
            if u == before:
                break
        return u

    def _loop(self, cap: list[float], dwell: dict[int, float]) -> None:
        """A loop: the periodic profile, and the laps from rest that lead into it."""
        per = self._passes(cap, cyclic=True)
        self.lap = self._table(per, dwell, 0)
        laps, u0 = [], 0.0
        while len(laps) < 1000:
            u = [u0] + per[1:]
            for i, (h, k, _) in enumerate(self.cells):
                u[i + 1] = min(per[i + 1], _reach(u[i], h, k, self.max_accel))
            laps.append(u)
            if u[-1] == per[-1]:
                break
            u0 = u[-1]
        self.start = _Table()
        for lap, u in enumerate(laps):
            self._table(u, dwell, lap, self.start)
        self.start.freeze()

    def _table(self, u: list[float], dwell: dict[int, float], lap: int,
               table: _Table | None = None) -> _Table:
        """The pieces of constant acceleration of the node values ``v^2 = u``."""
        out = table if table is not None else _Table()
        a = self.max_accel
        for i, (h, k, v) in enumerate(self.cells):
            out.s = lap * self.spline.length + self.nodes[i]
            if i in dwell:
                out.add(0.0, 0.0, 0.0, dwell[i])
            u0, u1 = u[i], u[i + 1]
            if k:
                ok = out.add(h, math.sqrt(u0), math.sqrt(u1))
            else:  # accelerate, cruise, brake
                top = min(v * v, 0.5 * (u0 + u1) + a * h)
                up, down = max(top - u0, 0.0) / (2 * a), max(top - u1, 0.0) / (2 * a)
                vt = math.sqrt(top)
                ok = (out.add(up, math.sqrt(u0), vt)
                      and out.add(max(h - up - down, 0.0), vt, vt)
                      and out.add(down, vt, math.sqrt(u1)))
            if not ok:  # a piece at speed 0: the target stays where it is
                break
        else:
            out.s = lap * self.spline.length + self.nodes[-1]
        if not self.spline.closed and len(self.cells) in dwell:
            out.add(0.0, 0.0, 0.0, dwell[len(self.cells)])
        if table is None:
            out.freeze()
        return out

    def at(self, t: float) -> tuple[float, float]:
        """Arc length (m) and speed (m/s) at ``t`` seconds (``t < 0`` counts as 0)."""
        t = max(t, 0.0)
        if self.lap is None or t < self.start.t:
            return self.start.at(t)
        n, tau = divmod(t - self.start.t, self.lap.t)
        s, v = self.lap.at(tau)
        return (self.start.s + n * self.spline.length + s, v)

    def at_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`at` at each time of ``t`` (n,), seconds."""
        t = np.maximum(np.asarray(t, dtype=float).reshape(-1), 0.0)
        s, v = self.start.at_many(t)
        if self.lap is not None:
            late = t >= self.start.t
            n, tau = np.divmod(t[late] - self.start.t, self.lap.t)
            sl, vl = self.lap.at_many(tau)
            s[late] = self.start.s + n * self.spline.length + sl
            v[late] = vl
        return s, v


class ProfiledPath(TargetPath):
    """A target path: an :class:`ArcSpline` run at its :class:`SpeedProfile`."""

    def __init__(self, profile: SpeedProfile, description: str) -> None:
        self.profile = profile
        self.spline = profile.spline
        self.max_accel = profile.max_accel
        self.description = description

    def position(self, t: float) -> tuple[float, float]:
        return self.spline.point(self.profile.at(t)[0])

    def velocity(self, t: float) -> tuple[float, float]:
        s, v = self.profile.at(t)
        if v == 0.0:
            return (0.0, 0.0)
        tx, ty = self.spline.tangent(s)
        return (v * tx, v * ty)

    def positions(self, t: np.ndarray) -> np.ndarray:
        return self.spline.points(self.profile.at_many(t)[0])

    def velocities(self, t: np.ndarray) -> np.ndarray:
        s, v = self.profile.at_many(t)
        return self.spline.tangents(s) * v[:, None]

    def __repr__(self) -> str:
        return f"ProfiledPath({self.description}, max_accel={self.max_accel})"
