"""A seeded random target path roaming the box ``center +- area / 2`` (``type: random``).

Rounded corners lie in the waypoints' convex hull, so inside the box. Metres, m/s, ENU.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .path_geometry import rounded_polyline
from .speed_profile import ProfiledPath, SpeedProfile
from .terrain import SpecError, as_vec2

__all__ = ["MAX_TURN", "random_path"]

#: Sharpest corner of a random path, radians (120 degrees).
MAX_TURN = 2.0 * math.pi / 3.0
_TRIES = 200


def _accept(prev: Sequence[float] | None, p: Sequence[float], q: Sequence[float],
            room_before: float, min_radius: float) -> bool:
    """Whether the corner at ``p`` between the legs ``prev -> p`` and ``p -> q`` turns
    at most :data:`MAX_TURN` and leaves room for a radius of ``min_radius``."""
    leg = math.dist(p, q)
    if leg < 2.0 * min_radius:
        return False
    if prev is None:
        return True
    a = math.atan2(p[1] - prev[1], p[0] - prev[0])
    b = math.atan2(q[1] - p[1], q[0] - p[0])
    turn = abs(math.remainder(b - a, 2.0 * math.pi))
    return turn <= MAX_TURN and min(room_before, 0.5 * leg) >= min_radius * math.tan(0.5 * turn)


def _waypoints(rng: np.random.Generator, center: tuple[float, float], area: tuple[float, float],
               length: float, min_radius: float) -> list[tuple[float, float]]:
    lo = (center[0] - 0.5 * area[0], center[1] - 0.5 * area[1])
    pts: list[tuple[float, float]] = [center]
    total, dead_ends = 0.0, 0
    while total < length:
        for _ in range(_TRIES):
            q = (lo[0] + area[0] * rng.random(), lo[1] + area[1] * rng.random())
            prev = pts[-2] if len(pts) > 1 else None
            # the first leg's start is an end: its corner may use all of the leg
            room = math.dist(prev, pts[-1]) * (1.0 if len(pts) == 2 else 0.5) if prev else 0.0
            if _accept(prev, pts[-1], q, room, min_radius):
                total += math.dist(pts[-1], q)
                pts.append(q)
                break
        else:  # no way on from here: back up one waypoint
            dead_ends += 1
            if dead_ends > 100 or len(pts) < 2:
                raise SpecError("area", list(area), f"too small for min_radius {min_radius:g}")
            total -= math.dist(pts[-2], pts[-1])
            pts.pop()
    return pts


def random_path(speed: float, max_accel: float, seed: int, center: Sequence[float] = (0, 0),
                area: Sequence[float] = (100.0, 100.0), min_radius: float = 10.0,
                min_speed: float | None = None, length: float = 3000.0) -> ProfiledPath:
    """A random path from ``center``, ``length`` metres, legs at speeds in [min_speed, speed].

    ``max_accel`` m/s^2 (finite); ``area`` (width, height) m, each >= 4 ``min_radius``;
    ``min_speed`` defaults to ``speed``. Raises SpecError naming the parameter.
    """
    cx, cy = as_vec2("center", center)
    box = as_vec2("area", area)
    if min(box) < 4.0 * min_radius:
        raise SpecError("area", list(area), f"each side must be >= 4 min_radius "
                                            f"= {4.0 * min_radius:g} m")
    low = speed if min_speed is None else min_speed
    if not 0.0 < low <= speed:
        raise SpecError("min_speed", min_speed, f"must be in (0, speed = {speed:g}]")
    if math.isinf(max_accel):
        raise SpecError("max_accel", max_accel, "must be finite for a random path")
    rng = np.random.default_rng(seed)
    pts = _waypoints(rng, (cx, cy), box, 2.0 * length, min_radius)
    speeds = (low + (speed - low) * rng.random(len(pts) - 1)).tolist()
    radius = (min_radius * (1.0 + 2.0 * rng.random(len(pts)))).tolist()
    poly = rounded_polyline(pts, speeds, radius, {})  # corners cut under 40 % of the legs
    spline = poly.spline.cut(min(length, poly.spline.length))
    return ProfiledPath(SpeedProfile(spline, poly.speeds[:len(spline.k)], max_accel),
                        f"random path, seed {seed}, {len(pts)} waypoints")
