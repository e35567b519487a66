"""Intersection rule (15)/(24): where a UAV belongs between its two ring neighbours.

Thesis equations (15) and (24) and section 2.2.7, with the fall-backs (docs/design.md):
the exact intersections of two circles, the single-neighbour point (2.2.7),
and ``closer_intersection``, which picks the desired position and names the case
(``INTERSECTION``, ``DISJOINT``, ``SINGLE``, ``NONE``).

Every 2-D point is an ``(x, y)`` tuple of floats in metres, all in one common frame:
either the world frame (ENU) or a UAV's relative frame ``r`` (origin at the UAV, world
axes). Ring order as in ``core.laws.formation``: on the counter-clockwise ring the left
neighbour L of UAV i is i-1, the right one R is i+1.

These functions run on the 25 Hz control path: plain floats and tuples, no numpy, and
no argument checks: the caller passes finite numbers and positive distances (the
follower's inputs are checked by ``core.inputs``, its distances by ``core.params.follower_params``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from ..geometry import Point

INTERSECTION = "intersection"
DISJOINT = "disjoint"
SINGLE = "single"
NONE = "none"

# Tangency tolerance on h^2 (h: half the chord), in units of r_s (d + r_b + r_s), the
# size of its rounding error: below it the two points differ only by rounding noise.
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
    """Intersection points of two circles (exact geometry).

    Parameters
    ----------
    c1, c2 : (float, float)
        Centres, metres, in one common frame.
    r1, r2 : float
        Radii, metres, >= 0 (finite).

    Returns
    -------
    tuple of (x, y)
        Two points, ordered: first the one on the right of the direction
        c1 -> c2, then the one on its left (for the neighbours L -> R of a UAV
        on a counter-clockwise ring the first is on the UAV's, outer, side).
        One point when the circles are tangent (within rounding), none when they
        do not meet, one lies inside the other, or they are concentric
        (including identical circles).
    """
    x1, y1 = c1
    x2, y2 = c2
    dx = x2 - x1
    dy = y2 - y1
    d = math.hypot(dx, dy)
    if d == 0.0:
        return ()
    ux = dx / d
    uy = dy / d
    # Work from the centre of the smaller circle (s) towards the other (b): the half
    # chord h then has an absolute error of a few eps * (d + r_b), not eps * r_b^2 / h.
    if r1 <= r2:
        sx, sy, r_s, r_b, ex, ey = x1, y1, r1, r2, ux, uy
    else:
        sx, sy, r_s, r_b, ex, ey = x2, y2, r2, r1, -ux, -uy
    # distance from c_s to the chord along c_s -> c_b: a = (d^2 + r_s^2 - r_b^2) / (2 d)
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
    # right of c1 -> c2 is u rotated by -90 deg: (uy, -ux)
    return ((bx + h * uy, by - h * ux), (bx - h * uy, by + h * ux))


def single_neighbour_point(c: Sequence[float], d: float, own: Sequence[float]) -> Point | None:
    """Ideal position with one known neighbour (2.2.7).

    The point at the initial distance ``d`` from the neighbour ``c`` on the line
    from the neighbour to the UAV's own position ``own``.

    Parameters
    ----------
    c : (float, float)
        The neighbour's position, metres.
    d : float
        The initial distance to that neighbour, metres, > 0.
    own : (float, float)
        The UAV's own position, metres, same frame.

    Returns
    -------
    (x, y) or None
        The point, metres; ``None`` when ``own`` coincides with ``c`` (no direction).
    """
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
    """Intersection rule (15)/(24) with its fall-backs: the desired position and its case.

    Cases, named by the returned string:

    - ``'intersection'``: the circles Gamma(c_L, d_L) and Gamma(c_R, d_R) meet;
      of the two intersections the one closer to ``candidate`` (a tie goes to
      the one on the right of c_L -> c_R, the side of a UAV on a correct ring);
      a tangency gives its one point.
    - ``'disjoint'``: they do not meet (too far apart, or one inside the other):
      the point on the segment c_L -> c_R split in proportion to the radii,
      ``c_L + (c_R - c_L) d_L / (d_L + d_R)``.
    - ``'single'``: only one neighbour is known (the other passed as ``None``),
      or both centres coincide (a ring of two, see `ring_neighbours`): the point
      at that neighbour's initial distance on the line from it to the UAV
      (`single_neighbour_point`; for coincident centres the distance is the mean
      of ``d_L`` and ``d_R``).
    - ``'none'``: no neighbour known, or the single-neighbour direction is
      undefined (the UAV on the neighbour): ``(None, 'none')``, hold position.

    Parameters
    ----------
    candidate : (float, float) or None
        The UAV's candidate point x_g^c of (14)/(23), metres; with (28) its
        current position. Needed only when both neighbours are known.
    c_L, c_R : (float, float) or None
        Positions of the left / right neighbour (current ones, (28)), metres,
        same frame as ``candidate``; ``None`` when unknown.
    d_L, d_R : float
        Initial distances d_L,init / d_R,init, metres, > 0 (unused for a missing neighbour).
    own : (float, float), optional
        The UAV's position, for the single-neighbour direction. Defaults to
        ``candidate`` (with (28) the two coincide).

    Returns
    -------
    (point or None, str)
        The desired position (metres, same frame) or ``None``, and the case.
    """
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
