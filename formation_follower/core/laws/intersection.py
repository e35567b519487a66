"""The intersection rule (15)/(24) and its fall-backs: where a UAV belongs between its two
ring neighbours. Points (x, y) metres in one common frame."""

from __future__ import annotations

import math
from collections.abc import Sequence

from ..geometry import Point

INTERSECTION = "intersection"
DISJOINT = "disjoint"
SINGLE = "single"
NONE = "none"

# Tangency tolerance on h^2 in units of its rounding error r_s (d + r_b + r_s).
TANGENT_REL = 4.0 * 2.220446049250313e-16

__all__ = [
    "DISJOINT",
    "INTERSECTION",
    "NONE",
    "SINGLE",
    "circle_intersections",
    "closer_intersection",
    "single_neighbour_point",
]


def circle_intersections(
    c1: Sequence[float], r1: float, c2: Sequence[float], r2: float
) -> tuple[Point, ...]:
    """The points where two circles meet: two (first the one right of c1 -> c2, the outer
    side of a ccw ring), one when tangent within rounding, none (also when concentric)."""
    x1, y1 = c1
    x2, y2 = c2
    dx = x2 - x1
    dy = y2 - y1
    d = math.hypot(dx, dy)
    if d == 0.0:
        return ()
    ux = dx / d
    uy = dy / d
    # from the smaller circle (s): h's error is then a few eps (d + r_b), not eps r_b^2 / h
    if r1 <= r2:
        sx, sy, r_s, r_b, ex, ey = x1, y1, r1, r2, ux, uy
    else:
        sx, sy, r_s, r_b, ex, ey = x2, y2, r2, r1, -ux, -uy
    # a = (d^2 + r_s^2 - r_b^2) / (2 d), from c_s to the chord
    a = (d * d + (r_s - r_b) * (r_s + r_b)) / (2.0 * d)
    h2 = (r_s - a) * (r_s + a)  # half chord squared, r_s^2 - a^2
    tol = TANGENT_REL * r_s * (d + r_b + r_s)
    if h2 < -tol:
        return ()
    bx = sx + a * ex
    by = sy + a * ey
    if h2 <= tol:
        return ((bx, by),)
    h = math.sqrt(h2)
    return ((bx + h * uy, by - h * ux), (bx - h * uy, by + h * ux))


def single_neighbour_point(c: Sequence[float], d: float, own: Sequence[float]) -> Point | None:
    """The place with one known neighbour, as in the thesis: ``d`` from ``c`` on the line from
    it to ``own``; None when the two coincide."""
    cx, cy = c
    ox, oy = own
    ex = ox - cx
    ey = oy - cy
    norm = math.hypot(ex, ey)
    if norm == 0.0:
        return None
    return cx + d * ex / norm, cy + d * ey / norm


def closer_intersection(
    candidate: Sequence[float] | None,
    c_L: Sequence[float] | None,
    d_L: float,
    c_R: Sequence[float] | None,
    d_R: float,
    own: Sequence[float] | None = None,
) -> tuple[Point | None, str]:
    """The intersection rule (15)/(24) with its fall-backs (docs/laws.md): (place or None,
    case); ``'single'`` measures from ``own`` (default: the candidate)."""
    if c_L is not None and c_R is not None:
        if tuple(c_L) == tuple(c_R):
            return _one_neighbour(c_L, 0.5 * (d_L + d_R), own, candidate)
        if candidate is None:
            raise ValueError("candidate None: needed to choose between the intersections")
        return _between(candidate, c_L, d_L, c_R, d_R)
    if c_L is not None:
        return _one_neighbour(c_L, d_L, own, candidate)
    if c_R is not None:
        return _one_neighbour(c_R, d_R, own, candidate)
    return None, NONE


def _one_neighbour(c: Sequence[float], d: float, own: Sequence[float] | None,
                   candidate: Sequence[float] | None) -> tuple[Point | None, str]:
    """The ``'single'`` case of :func:`closer_intersection` (or ``'none'``)."""
    ref = own if own is not None else candidate
    if ref is None:
        raise ValueError("own position None: needed for the single-neighbour point")
    p = single_neighbour_point(c, d, ref)
    return (p, SINGLE) if p is not None else (None, NONE)


def _between(candidate: Sequence[float], c_L: Sequence[float], d_L: float,
             c_R: Sequence[float], d_R: float) -> tuple[Point, str]:
    """The ``'intersection'`` and ``'disjoint'`` cases of :func:`closer_intersection`."""
    qx, qy = candidate
    points = circle_intersections(c_L, d_L, c_R, d_R)
    if len(points) == 2:
        p1, p2 = points
        # (15)/(24) p = argmin ||x - x_g^c|| over the intersections
        e1 = (p1[0] - qx) ** 2 + (p1[1] - qy) ** 2
        e2 = (p2[0] - qx) ** 2 + (p2[1] - qy) ** 2
        return (p2 if e2 < e1 else p1), INTERSECTION
    if len(points) == 1:
        return points[0], INTERSECTION
    lx, ly = c_L
    rx, ry = c_R
    s = d_L / (d_L + d_R)
    return (lx + (rx - lx) * s, ly + (ry - ly) * s), DISJOINT
