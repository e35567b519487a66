"""Plane curves of lines and circular arcs by arc length: constant curvature per piece lets
the speed profile bound the total acceleration exactly. Metres, radians, ENU.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["ArcSpline", "Polyline", "biarc_spline", "rounded_polyline"]

#: A corner whose rounding radius would be smaller than this is a stop (metres).
MIN_CORNER_RADIUS = 1e-3
#: Turns below this are straight on (radians).
_COLLINEAR = 1e-12


def _sinc(x: float) -> float:
    return math.sin(x) / x if abs(x) > 1e-8 else 1.0 - x * x / 6.0


class ArcSpline:
    """A curve of pieces of constant curvature (lines and arcs), by arc length ``s``.

    ``starts`` (x, y m, heading rad from +x); ``pieces`` (signed curvature 1/m, > 0 left;
    length m); ``closed``: ``s`` modulo :attr:`length`; ``end``: an open curve's exact end
    point. A point ``u`` along a piece is ``p0 + c (cos(h0 + k u/2), sin(h0 + k u/2))``,
    chord ``c = 2 sin(k u/2) / k``. A heading jump between pieces is a corner passed at rest.
    """

    def __init__(self, starts: Sequence[Sequence[float]], pieces: Sequence[Sequence[float]],
                 closed: bool = False, end: Sequence[float] | None = None) -> None:
        if len(starts) != len(pieces) or not pieces:
            raise ValueError("ArcSpline: one start per piece, at least one piece")
        self.x0 = [float(p[0]) for p in starts]
        self.y0 = [float(p[1]) for p in starts]
        self.h0 = [float(p[2]) for p in starts]
        self.k = [float(p[0]) for p in pieces]
        self.lengths = [float(p[1]) for p in pieces]
        cum = [0.0]
        for length in self.lengths:
            cum.append(cum[-1] + length)
        self.s0 = cum
        self.length = cum[-1]
        self.closed = bool(closed)
        self.end_point = None if end is None or closed else (float(end[0]), float(end[1]))
        self._arrays = tuple(np.asarray(a, dtype=float) for a in
                             (cum[:-1], self.x0, self.y0, self.h0, self.k))

    def _local(self, s: float) -> tuple[int, float]:
        if self.closed:
            s = s % self.length
        s = min(max(s, 0.0), self.length)
        j = min(bisect.bisect_right(self.s0, s) - 1, len(self.k) - 1)
        return j, s - self.s0[j]

    def point(self, s: float) -> tuple[float, float]:
        """The point at arc length ``s`` (metres; clamped to the ends of an open curve)."""
        if self.end_point is not None and s >= self.length:
            return self.end_point
        j, u = self._local(s)
        k = self.k[j]
        c = u * _sinc(0.5 * k * u)
        h = self.h0[j] + 0.5 * k * u
        return (self.x0[j] + c * math.cos(h), self.y0[j] + c * math.sin(h))

    def tangent(self, s: float) -> tuple[float, float]:
        """The unit tangent at arc length ``s`` (the piece ahead at a junction)."""
        j, u = self._local(s)
        h = self.h0[j] + self.k[j] * u
        return (math.cos(h), math.sin(h))

    def _locals(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        s = np.asarray(s, dtype=float).reshape(-1)
        if self.closed:
            s = np.mod(s, self.length)
        s = np.clip(s, 0.0, self.length)
        j = np.clip(np.searchsorted(self._arrays[0], s, side="right") - 1, 0, len(self.k) - 1)
        return j, s - self._arrays[0][j]

    def points(self, s: np.ndarray) -> np.ndarray:
        """:meth:`point` at each arc length of ``s`` (n,): (n, 2), metres."""
        j, u = self._locals(s)
        _, x0, y0, h0, k = self._arrays
        c = u * np.sinc(k[j] * u / (2.0 * np.pi))
        h = h0[j] + 0.5 * k[j] * u
        out = np.stack([x0[j] + c * np.cos(h), y0[j] + c * np.sin(h)], axis=1)
        if self.end_point is not None:
            out[np.asarray(s, dtype=float).reshape(-1) >= self.length] = self.end_point
        return out

    def tangents(self, s: np.ndarray) -> np.ndarray:
        """:meth:`tangent` at each arc length of ``s`` (n,): (n, 2)."""
        j, u = self._locals(s)
        h = self._arrays[3][j] + self._arrays[4][j] * u
        return np.stack([np.cos(h), np.sin(h)], axis=1)

    def cut(self, s: float) -> ArcSpline:
        """The open curve's first ``s`` metres (0 < s <= :attr:`length`)."""
        j = min(bisect.bisect_left(self.s0, s) - 1, len(self.k) - 1)
        starts = list(zip(self.x0[:j + 1], self.y0[:j + 1], self.h0[:j + 1], strict=True))
        pieces = list(zip(self.k[:j], self.lengths[:j], strict=True))
        return ArcSpline(starts, [*pieces, (self.k[j], s - self.s0[j])])  # its end as computed

    def end(self) -> tuple[float, float, float]:
        """The last piece's end point and heading ``(x, y, heading)``."""
        return _advance(self.x0[-1], self.y0[-1], self.h0[-1], self.k[-1], self.lengths[-1])


def _advance(x: float, y: float, h: float, k: float, u: float) -> tuple[float, float, float]:
    """Point and heading ``u`` metres along a piece of curvature ``k`` from (x, y, h)."""
    c = u * _sinc(0.5 * k * u)
    m = h + 0.5 * k * u
    return (x + c * math.cos(m), y + c * math.sin(m), h + k * u)


def _chain(start: tuple[float, float, float], pieces: list[tuple[float, float]],
           corners: dict[int, float]) -> list[tuple[float, float, float]]:
    """Start poses of pieces laid end to end; ``corners[j]``: piece j turns to that heading."""
    starts = []
    x, y, h = start
    for j, (k, length) in enumerate(pieces):
        if j in corners:
            h = corners[j]
        starts.append((x, y, h))
        x, y, h = _advance(x, y, h, k, length)
    return starts


@dataclass
class Polyline:
    """A rounded polyline and what the speed profile needs along it.

    ``speeds`` m/s per piece (an arc: the slower segment); ``stops`` arc length m -> wait
    s (0: a sharp corner); ``breaks`` arc length and polyline distance at the straights'
    ends, m (``numpy.interp`` maps one to the other).
    """

    spline: ArcSpline
    speeds: list[float]
    stops: dict[float, float]
    breaks: tuple[np.ndarray, np.ndarray]


def _corners(lens: list[float], heads: list[float], radius: Sequence[float],
             dwell: dict[int, float]) -> tuple[list[float], dict, set[int]]:
    """Per vertex: the arc's tangent length, the arc (curvature, length), the sharp ones."""
    n = len(lens) + 1
    keep = {0, n - 1, *dwell}
    room = [lens[j] if {j, j + 1} & keep else 0.5 * lens[j] for j in range(n - 1)]
    tan_len = [0.0] * n
    arcs: dict[int, tuple[float, float]] = {}
    sharp: set[int] = set()
    for j in range(1, n - 1):
        turn = math.remainder(heads[j] - heads[j - 1], 2.0 * math.pi)
        if abs(turn) < _COLLINEAR:
            continue
        half = math.tan(0.5 * abs(turn)) if abs(turn) < math.pi - _COLLINEAR else math.inf
        r = 0.0 if j in dwell else min(radius[j], min(room[j - 1], room[j]) / half)
        if r < MIN_CORNER_RADIUS:
            sharp.add(j)
            continue
        tan_len[j] = r * half
        arcs[j] = (math.copysign(1.0 / r, turn), r * abs(turn))
    return tan_len, arcs, sharp


def rounded_polyline(verts: Sequence[tuple[float, float]], speeds: Sequence[float],
                     radius: Sequence[float], dwell: dict[int, float]) -> Polyline:
    """Round a polyline's corners (metres) with tangent arcs; ``dwell``: vertex -> wait s.

    A turn by ``theta`` gets ``r = min(radius, T / tan(theta/2))``, ``T`` half a segment
    (all of it next to an end or stop); under :data:`MIN_CORNER_RADIUS` it stays sharp.
    """
    n = len(verts)
    seg = [(verts[j + 1][0] - verts[j][0], verts[j + 1][1] - verts[j][1]) for j in range(n - 1)]
    lens = [math.hypot(dx, dy) for dx, dy in seg]
    heads = [math.atan2(dy, dx) for dx, dy in seg]
    tan_len, arcs, sharp = _corners(lens, heads, radius, dwell)
    pieces: list[tuple[float, float]] = []
    piece_speed: list[float] = []
    corners: dict[int, float] = {}
    stops: dict[float, float] = {}
    s_breaks, d_breaks = [], []
    s = d = 0.0
    for j in range(n - 1):
        if j in sharp or j in dwell:
            stops[s] = stops.get(s, 0.0) + dwell.get(j, 0.0)
        straight = lens[j] - tan_len[j] - tan_len[j + 1]
        s_breaks += [s, s + straight]
        d_breaks += [d + tan_len[j], d + lens[j] - tan_len[j + 1]]
        corners[len(pieces)] = heads[j]
        if straight > 0.0:
            pieces.append((0.0, straight))
            piece_speed.append(float(speeds[j]))
        s += max(straight, 0.0)
        if j + 1 in arcs:
            pieces.append(arcs[j + 1])
            piece_speed.append(float(min(speeds[j], speeds[j + 1])))
            s += arcs[j + 1][1]
        d += lens[j]
    if n - 1 in dwell:
        stops[s] = stops.get(s, 0.0) + dwell[n - 1]
    starts = _chain((verts[0][0], verts[0][1], heads[0]), pieces, corners)
    return Polyline(ArcSpline(starts, pieces, end=verts[-1]), piece_speed, stops,
                    (np.asarray(s_breaks), np.asarray(d_breaks)))


def _arc_to(x: float, y: float, h: float, bx: float, by: float) -> tuple[float, float]:
    """Curvature and length of the arc from (x, y) with heading h to (bx, by)."""
    cx, cy = bx - x, by - y
    chord2 = cx * cx + cy * cy
    cross = math.cos(h) * cy - math.sin(h) * cx
    k = 2.0 * cross / chord2
    ang = math.atan2(cross, math.cos(h) * cx + math.sin(h) * cy)  # chord vs heading
    return k, math.sqrt(chord2) / _sinc(ang)  # the arc sweeps 2 ang


def biarc_spline(points: np.ndarray, tangents: np.ndarray, closed: bool) -> ArcSpline:
    """A G1 curve through ``points`` (n, 2) m with unit ``tangents`` (n, 2): two arcs each.

    Equal-leg biarc: legs ``d`` solve ``|v - d (t0 + t1)| = 2 d`` (``v`` the chord); the
    arcs meet halfway between the legs' ends. Closed: the first point is not repeated.
    """
    pts = np.asarray(points, dtype=float)
    tan = np.asarray(tangents, dtype=float)
    if closed:
        pts, tan = np.vstack([pts, pts[:1]]), np.vstack([tan, tan[:1]])
    pieces: list[tuple[float, float]] = []
    x, y = float(pts[0, 0]), float(pts[0, 1])
    h = math.atan2(tan[0, 1], tan[0, 0])
    start = (x, y, h)
    for i in range(len(pts) - 1):
        p0, p1, t0, t1 = pts[i], pts[i + 1], tan[i], tan[i + 1]
        v, t = p1 - p0, t0 + t1
        vt, vv, c = float(v @ t), float(v @ v), 1.0 - float(t0 @ t1)
        d = vv / (2.0 * vt) if c < 1e-12 else (-vt + math.sqrt(vt * vt + 2.0 * c * vv)) / (2.0 * c)
        mid = 0.5 * (p0 + d * t0 + p1 - d * t1)
        for bx, by in ((mid[0], mid[1]), (p1[0], p1[1])):
            k, length = _arc_to(x, y, h, float(bx), float(by))
            pieces.append((k, length))
            x, y, h = _advance(x, y, h, k, length)
    return ArcSpline(_chain(start, pieces, {}), pieces, closed=closed)
