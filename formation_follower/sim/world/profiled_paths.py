"""The acceleration-limited target paths (finite ``max_accel``): the curve run at its
:class:`~.speed_profile.SpeedProfile`. A pause stops the target where the instant-start
path is when it begins. Metres, seconds, ENU.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence

import numpy as np

from .path_geometry import ArcSpline, biarc_spline, rounded_polyline
from .speed_profile import ProfiledPath, SpeedProfile
from .target_path import CirclePath, Figure8Path, TargetPath, WaypointPath

__all__ = ["FIGURE8_SAMPLES", "profiled_circle", "profiled_figure8", "profiled_waypoints"]

#: Points of the lemniscate the profiled figure eight is fitted through.
FIGURE8_SAMPLES = 512
#: Places closer than this along the polyline are one place (metres).
_SAME_PLACE = 1e-9


def _with_stops(path: WaypointPath) -> tuple[list[tuple[float, float]], dict[int, float]]:
    """The polyline's vertices with a vertex at each pause's place, and the dwell there."""
    verts = path.vertices
    cum = [0.0]
    for a, b in zip(verts[:-1], verts[1:], strict=True):
        cum.append(cum[-1] + math.dist(a, b))
    places: dict[float, float] = {}
    for start, end in path.pause_intervals:
        d = path.distance(start)
        if d < path.length - _SAME_PLACE:
            j = min(bisect.bisect_left(cum, d - _SAME_PLACE), len(cum) - 1)
            d = cum[j] if abs(cum[j] - d) <= _SAME_PLACE else d
            places[d] = places.get(d, 0.0) + end - start
    out, dwell = [verts[0]], {}
    for j in range(len(verts) - 1):
        if cum[j] in places:
            dwell[len(out) - 1] = places[cum[j]]
        for d in sorted(p for p in places if cum[j] < p < cum[j + 1]):
            f = (d - cum[j]) / (cum[j + 1] - cum[j])
            (x0, y0), (x1, y1) = verts[j], verts[j + 1]
            dwell[len(out)] = places[d]
            out.append((x0 + f * (x1 - x0), y0 + f * (y1 - y0)))
        out.append(verts[j + 1])
    return out, dwell


def profiled_waypoints(points: Sequence[Sequence[float]], speed: float,
                       pauses: Sequence[Sequence[float]] = (), max_accel: float = 2.0,
                       corner_radius: float | None = None) -> TargetPath:
    """Waypoints, corners rounded (default radius ``speed^2 / max_accel``), limited speed."""
    instant = WaypointPath(points, speed, pauses)
    if len(instant.vertices) < 2 or instant.speed == 0.0:
        return instant  # it never moves
    verts, dwell = _with_stops(instant)
    radius = instant.speed ** 2 / max_accel if corner_radius is None else corner_radius
    poly = rounded_polyline(verts, [instant.speed] * (len(verts) - 1),
                            [radius] * len(verts), dwell)
    return ProfiledPath(SpeedProfile(poly.spline, poly.speeds, max_accel, poly.stops),
                        repr(instant))


def profiled_circle(center: Sequence[float], radius: float, speed: float,
                    max_accel: float) -> TargetPath:
    """The counter-clockwise circle of :class:`CirclePath`, acceleration-limited."""
    instant = CirclePath(center, radius, speed)
    if instant.speed == 0.0:
        return instant
    (cx, cy), r = instant.center, instant.radius
    spline = ArcSpline([(cx + r, cy, 0.5 * math.pi)], [(1.0 / r, 2.0 * math.pi * r)],
                       closed=True)
    return ProfiledPath(SpeedProfile(spline, [instant.speed], max_accel), repr(instant))


def profiled_figure8(center: Sequence[float], size: float, speed: float,
                     max_accel: float) -> TargetPath:
    """:class:`Figure8Path` by biarcs through :data:`FIGURE8_SAMPLES` points, limited."""
    instant = Figure8Path(center, size, speed)
    if instant.speed == 0.0:
        return instant
    phi = np.linspace(0.0, 2.0 * math.pi, FIGURE8_SAMPLES, endpoint=False)
    a = instant.size
    pts = np.stack([instant.center[0] + a * np.sin(phi),
                    instant.center[1] + a * np.sin(phi) * np.cos(phi)], axis=1)
    tan = np.stack([np.cos(phi), np.cos(2.0 * phi)], axis=1)
    tan /= np.linalg.norm(tan, axis=1)[:, None]
    spline = biarc_spline(pts, tan, closed=True)
    return ProfiledPath(SpeedProfile(spline, [instant.speed] * len(spline.k), max_accel),
                        repr(instant))
