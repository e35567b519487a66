"""The target's horizontal paths at constant speed: ``(x, y)`` m and ``(vx, vy)`` m/s, ENU,
of simulated time ``t`` s. The thesis' test trajectory (about 0.8 m/s, 40 s out, a 10 s
pause, 60 s in all) is ``WaypointPath([(0, 0), (32, 0), (0, 0)], 0.8, [(40.0, 10.0)])``.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from formation_follower.core.checks import nonneg, positive
from formation_follower.sim.world.terrain import SpecError, as_float, as_vec2

__all__ = [
    "TargetPath",
    "WaypointPath",
    "CirclePath",
    "Figure8Path",
    "spec_number",
]


class TargetPath:
    """Base class of the target paths: horizontal position and velocity over time."""

    def position(self, t: float) -> tuple[float, float]:
        """``(x, y)`` m, ENU, at time ``t`` s."""
        raise NotImplementedError

    def velocity(self, t: float) -> tuple[float, float]:
        """``(vx, vy)`` m/s, ENU, at time ``t`` s."""
        raise NotImplementedError

    def lift(self, t: float) -> tuple[float, float]:
        """``(dz, vz)`` m, m/s above ``target.height``: zero but for a track with ``z``."""
        return (0.0, 0.0)

    def positions(self, t: np.ndarray) -> np.ndarray:
        """:meth:`position` at each time of ``t`` (n,): (n, 2) m."""
        return _each_time(self.position, t)

    def velocities(self, t: np.ndarray) -> np.ndarray:
        """:meth:`velocity` at each time of ``t`` (n,): (n, 2) m/s."""
        return _each_time(self.velocity, t)


def _each_time(of_time: Callable[[float], tuple[float, float]], t: np.ndarray) -> np.ndarray:
    ts = np.asarray(t, dtype=float).reshape(-1)
    return np.array([of_time(float(v)) for v in ts], dtype=float).reshape(-1, 2)


_RULES = {positive: "must be > 0", nonneg: "must be >= 0"}


def spec_number(rule: Callable[[str, object], float], key: str, value: Any) -> float:
    """``value`` as a float passing ``rule`` (``core.checks``), else ``SpecError`` on ``key``."""
    out = as_float(key, value)
    try:
        return rule(key, out)
    except ValueError:
        raise SpecError(key, value, _RULES[rule]) from None


class WaypointPath(TargetPath):
    """Constant ``speed`` (m/s) along waypoints (m), with pauses ``(start, duration)`` s.

    Distance ``speed (t - paused(t))``, capped at the end; overlapping pauses merge. The
    velocity is right-continuous (the segment ahead at a waypoint).
    """

    def __init__(
        self,
        points: Sequence[Sequence[float]],
        speed: float,
        pauses: Sequence[Sequence[float]] = (),
    ) -> None:
        if isinstance(points, (str, bytes)) or not isinstance(points, (Sequence, np.ndarray)):
            raise SpecError("points", points, "must be a list of [x, y] waypoints")
        if len(points) < 1:
            raise SpecError("points", points, "must hold at least one [x, y] waypoint")
        pts = [as_vec2(f"points[{i}]", p) for i, p in enumerate(points)]
        self.points: tuple[tuple[float, float], ...] = tuple(pts)
        self.speed = spec_number(nonneg, "speed", speed)
        if pauses is None:
            pauses = ()
        if isinstance(pauses, (str, bytes)) or not isinstance(pauses, (Sequence, np.ndarray)):
            raise SpecError("pauses", pauses, "must be a list of [start s, duration s]")
        raw_pauses = []
        for i, p in enumerate(pauses):
            start, duration = as_vec2(f"pauses[{i}]", p)
            if start < 0.0 or duration < 0.0:
                raise SpecError(f"pauses[{i}]", p, "start and duration must be >= 0")
            raw_pauses.append((start, duration))
        self.pauses: tuple[tuple[float, float], ...] = tuple(raw_pauses)
        merged: list[list[float]] = []
        for start, duration in sorted(raw_pauses):
            end = start + duration
            if merged and start <= merged[-1][1]:
                merged[-1][1] = max(merged[-1][1], end)
            elif duration > 0.0:
                merged.append([start, end])
        self._pauses = [(s, e) for s, e in merged]
        verts = [pts[0]]
        for p in pts[1:]:
            if p != verts[-1]:
                verts.append(p)
        self._verts = verts
        cum = [0.0]
        dirs = []
        for (x0, y0), (x1, y1) in zip(verts[:-1], verts[1:], strict=True):
            length = math.hypot(x1 - x0, y1 - y0)
            cum.append(cum[-1] + length)
            dirs.append(((x1 - x0) / length, (y1 - y0) / length))
        self._cum = cum
        self._dirs = dirs
        self.length = cum[-1]
        self._xs = np.array([v[0] for v in verts])
        self._ys = np.array([v[1] for v in verts])

    @property
    def vertices(self) -> list[tuple[float, float]]:
        """The polyline without repeated consecutive points, metres."""
        return list(self._verts)

    @property
    def pause_intervals(self) -> list[tuple[float, float]]:
        """The merged pauses, ``(start, end)`` in seconds."""
        return list(self._pauses)

    def _moving_time(self, t: float) -> float:
        t = max(t, 0.0)
        m = t
        for s, e in self._pauses:
            if t > s:
                m -= min(t, e) - s
        return m

    def distance(self, t: float) -> float:
        """Distance travelled along the polyline at time ``t``, metres (capped at its length)."""
        return min(self.speed * self._moving_time(t), self.length)

    def position(self, t: float) -> tuple[float, float]:
        d = self.distance(t)
        if d >= self.length:
            return self._verts[-1]
        j = bisect.bisect_right(self._cum, d) - 1
        ux, uy = self._dirs[j]
        x0, y0 = self._verts[j]
        s = d - self._cum[j]
        return (x0 + ux * s, y0 + uy * s)

    def velocity(self, t: float) -> tuple[float, float]:
        t = max(t, 0.0)
        for s, e in self._pauses:
            if s <= t < e:
                return (0.0, 0.0)
        d = self.distance(t)
        if d >= self.length or self.speed == 0.0:
            return (0.0, 0.0)
        j = bisect.bisect_right(self._cum, d) - 1
        ux, uy = self._dirs[j]
        return (self.speed * ux, self.speed * uy)

    def _moving_times(self, t: np.ndarray) -> np.ndarray:
        ts = np.maximum(np.asarray(t, dtype=float).reshape(-1), 0.0)
        m = ts.copy()
        for s, e in self._pauses:
            m -= np.clip(ts - s, 0.0, e - s)
        return m

    def positions(self, t: np.ndarray) -> np.ndarray:
        d = np.minimum(self.speed * self._moving_times(t), self.length)
        if len(self._verts) == 1:
            return np.tile(np.asarray(self._verts[0]), (d.size, 1))
        cum = np.asarray(self._cum)
        return np.stack([np.interp(d, cum, self._xs), np.interp(d, cum, self._ys)], axis=1)

    def __repr__(self) -> str:
        return (
            f"WaypointPath(points={list(self.points)}, speed={self.speed}, "
            f"pauses={list(self.pauses)})"
        )


class CirclePath(TargetPath):
    """``center + radius (cos wt, sin wt)`` m, ``w = speed / radius``: counter-clockwise."""

    def __init__(self, center: Sequence[float], radius: float, speed: float) -> None:
        self.center = as_vec2("center", center)
        self.radius = spec_number(positive, "radius", radius)
        self.speed = spec_number(nonneg, "speed", speed)
        self.omega = self.speed / self.radius

    def position(self, t: float) -> tuple[float, float]:
        a = self.omega * t
        cx, cy = self.center
        return (cx + self.radius * math.cos(a), cy + self.radius * math.sin(a))

    def velocity(self, t: float) -> tuple[float, float]:
        a = self.omega * t
        return (-self.speed * math.sin(a), self.speed * math.cos(a))

    def positions(self, t: np.ndarray) -> np.ndarray:
        a = self.omega * np.asarray(t, dtype=float).reshape(-1)
        return np.stack(
            [self.center[0] + self.radius * np.cos(a), self.center[1] + self.radius * np.sin(a)],
            axis=1,
        )

    def velocities(self, t: np.ndarray) -> np.ndarray:
        a = self.omega * np.asarray(t, dtype=float).reshape(-1)
        return np.stack([-self.speed * np.sin(a), self.speed * np.cos(a)], axis=1)

    def __repr__(self) -> str:
        return f"CirclePath(center={self.center}, radius={self.radius}, speed={self.speed})"


class Figure8Path(TargetPath):
    """A lemniscate of Gerono ``center + a (sin phi, sin phi cos phi)`` at constant speed.

    Starts at the crossing ``center``; ``size`` a (m) is the half-length. ``phi`` follows
    the arc length through a 4096-sample table (speed exact to about 1e-5 relative).
    """

    _SAMPLES = 4096

    def __init__(self, center: Sequence[float], size: float, speed: float) -> None:
        self.center = as_vec2("center", center)
        self.size = spec_number(positive, "size", size)
        self.speed = spec_number(nonneg, "speed", speed)
        phi = np.linspace(0.0, 2.0 * math.pi, self._SAMPLES + 1)
        rate = self.size * np.hypot(np.cos(phi), np.cos(2.0 * phi))  # |dp/dphi|, m/rad
        # arc length by Simpson's rule per interval
        mid = 0.5 * (phi[:-1] + phi[1:])
        rate_mid = self.size * np.hypot(np.cos(mid), np.cos(2.0 * mid))
        ds = (phi[1:] - phi[:-1]) * (rate[:-1] + 4.0 * rate_mid + rate[1:]) / 6.0
        arc = np.concatenate([[0.0], np.cumsum(ds)])
        self.length = float(arc[-1])
        self._phi = phi
        self._arc = arc
        self._arc_list = arc.tolist()
        self._phi_list = phi.tolist()

    def _phase(self, t: float) -> float:
        s = (self.speed * t) % self.length
        j = min(bisect.bisect_right(self._arc_list, s) - 1, self._SAMPLES - 1)
        a0, a1 = self._arc_list[j], self._arc_list[j + 1]
        p0, p1 = self._phi_list[j], self._phi_list[j + 1]
        return p0 + (p1 - p0) * (s - a0) / (a1 - a0)

    def position(self, t: float) -> tuple[float, float]:
        ph = self._phase(t)
        sp = math.sin(ph)
        return (self.center[0] + self.size * sp, self.center[1] + self.size * sp * math.cos(ph))

    def velocity(self, t: float) -> tuple[float, float]:
        if self.speed == 0.0:
            return (0.0, 0.0)
        ph = self._phase(t)
        dx, dy = math.cos(ph), math.cos(2.0 * ph)
        n = math.hypot(dx, dy)
        return (self.speed * dx / n, self.speed * dy / n)

    def positions(self, t: np.ndarray) -> np.ndarray:
        s = np.mod(self.speed * np.asarray(t, dtype=float).reshape(-1), self.length)
        ph = np.interp(s, self._arc, self._phi)
        sp = np.sin(ph)
        return np.stack(
            [self.center[0] + self.size * sp, self.center[1] + self.size * sp * np.cos(ph)],
            axis=1,
        )

    def __repr__(self) -> str:
        return f"Figure8Path(center={self.center}, size={self.size}, speed={self.speed})"
