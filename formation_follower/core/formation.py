"""Formation geometry: polygon, circle intersection, shape verification, yaw rules.

Thesis sections 2.1.1-2.1.6 and 2.2.2-2.2.7, equations (15)-(22), (24), (28)-(30)
and (34), with the decisions of DESIGN.md section 5.

Every 2-D point is an ``(x, y)`` tuple of floats in metres, all in one common
frame: either the world frame (ENU) or a UAV's relative frame ``r`` (origin at
the UAV, world axes). Headings are radians about z in the same frame.

Ring order (docs/architecture.md): UAVs 1..N sit counter-clockwise on the
regular N-gon, each facing the centre; uav i's left neighbour is i-1 and its
right neighbour i+1 (cyclic). Functions taking indices use 0-based indices.

These functions run on the 25 Hz control path: plain floats and tuples, no numpy.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from formation_follower.core.geometry import wrap_angle

Point = tuple[float, float]
Pose2 = tuple[float, float, float]

INTERSECTION = "intersection"
DISJOINT = "disjoint"
SINGLE = "single"
NONE = "none"

RULE_ORIGINAL = "original"
RULE_NAIVE = "naive"
SHAPE_RULES = (RULE_ORIGINAL, RULE_NAIVE)

# Tangency tolerance on h^2 (h: half the chord), in units of r_s (d + r_b + r_s), the
# size of its rounding error: below it the two points differ only by rounding noise.
_TANGENT_REL = 4.0 * 2.220446049250313e-16

__all__ = [
    "DISJOINT",
    "INTERSECTION",
    "NONE",
    "RULE_NAIVE",
    "RULE_ORIGINAL",
    "SHAPE_RULES",
    "SINGLE",
    "Point",
    "Pose2",
    "ShapeHysteresis",
    "circle_intersections",
    "circumradius",
    "closer_intersection",
    "heading_change",
    "polygon_side",
    "regular_polygon",
    "ring_neighbours",
    "shape_errors",
    "shape_is_bad",
    "single_neighbour_point",
    "yaw_formation_centre",
    "yaw_neighbours_midpoint",
    "yaw_to_point",
]


# ----------------------------------------------------------------------------- checks


def _point(name: str, p: Sequence[float]) -> Point:
    """Return ``p`` as an ``(x, y)`` float tuple; ``ValueError`` if not two finite numbers."""
    try:
        x, y = p
        x = float(x)
        y = float(y)
    except (TypeError, ValueError):
        raise ValueError(f"{name} {p!r}: not a 2-D point (x, y)") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ValueError(f"{name} {p!r}: not finite")
    return x, y


def _positive(name: str, value: float) -> float:
    """Return ``value`` as a float; ``ValueError`` unless finite and > 0."""
    v = float(value)
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError(f"{name} {value!r}: must be finite and > 0")
    return v


def _count(n: int, minimum: int) -> int:
    """Return ``n``; ``ValueError`` unless an integer >= ``minimum``."""
    if isinstance(n, bool) or not isinstance(n, int) or n < minimum:
        raise ValueError(f"formation size n {n!r}: must be an integer >= {minimum}")
    return n


# ----------------------------------------------------------------------------- polygon


def circumradius(n: int, side: float) -> float:
    """Circumradius of the regular n-gon of side ``side``.

    Parameters
    ----------
    n : int
        Number of vertices (UAVs), >= 2 (n = 2: the two ends of a segment).
    side : float
        Side length a, metres, > 0.

    Returns
    -------
    float
        R = a / (2 sin(pi / n)), metres.
    """
    _count(n, 2)
    a = _positive("polygon side", side)
    return a / (2.0 * math.sin(math.pi / n))


def polygon_side(n: int, radius: float) -> float:
    """Side of the regular n-gon of circumradius ``radius`` (inverse of `circumradius`).

    Parameters
    ----------
    n : int
        Number of vertices, >= 2.
    radius : float
        Circumradius R, metres, > 0.

    Returns
    -------
    float
        a = 2 R sin(pi / n), metres.
    """
    _count(n, 2)
    r = _positive("polygon radius", radius)
    return 2.0 * r * math.sin(math.pi / n)


def regular_polygon(
    n: int, side: float, centre: Sequence[float] = (0.0, 0.0), phase: float = 0.0
) -> list[Pose2]:
    """Initial formation of thesis 2.1.1: a regular n-gon, every UAV facing the centre.

    UAVs 1..n (list indices 0..n-1) sit counter-clockwise on the circumcircle.
    ``phase`` is the yaw of UAV 1, so UAV 1 sits at ``centre - R (cos phase, sin phase)``
    and faces the centre along ``phase``; UAV k+1 sits 2 pi k / n further
    counter-clockwise. With phase 0 UAV 1 is behind a target moving along +x.

    Small formations (not polygons; documented choices):

    - n = 1: the single follower at distance ``side`` behind the centre
      (``centre - side (cos phase, sin phase)``), yaw ``phase`` (facing it).
    - n = 2: two UAVs on opposite sides of the centre at distance ``side / 2``
      (so ``side`` apart), each facing the centre; this is also what
      `circumradius` (2, side) gives.

    Parameters
    ----------
    n : int
        Number of UAVs, >= 1.
    side : float
        Side a of the polygon (distance between ring neighbours), metres, > 0.
    centre : (float, float)
        Centre of the polygon (the target's start), metres, in the output frame.
    phase : float
        Yaw of UAV 1, radians.

    Returns
    -------
    list of (x, y, yaw)
        One pose per UAV: position in metres and yaw in radians in [-pi, pi),
        in the frame of ``centre``.
    """
    _count(n, 1)
    a = _positive("polygon side", side)
    cx, cy = _point("polygon centre", centre)
    phase = float(phase)
    if not math.isfinite(phase):
        raise ValueError(f"polygon phase {phase!r}: not finite")
    radius = a if n == 1 else circumradius(n, a)
    poses: list[Pose2] = []
    for k in range(n):
        yaw = phase + 2.0 * math.pi * k / n  # the UAV faces the centre along its yaw
        poses.append((cx - radius * math.cos(yaw), cy - radius * math.sin(yaw), wrap_angle(yaw)))
    return poses


def ring_neighbours(i: int, alive: Sequence[bool]) -> tuple[int | None, int | None]:
    """Nearest live ring neighbours of UAV ``i`` (closes the ring when a UAV is lost).

    The left neighbour is the first live UAV among i-1, i-2, ... and the right
    one the first among i+1, i+2, ... (cyclic, 0-based), as in 2.1.2. UAV ``i``
    itself is never its own neighbour; its own ``alive`` entry is not consulted.
    With exactly one other live UAV j the answer is ``(j, j)`` (it is both the
    left and the right neighbour on a ring of two); `closer_intersection`
    treats the coincident circle centres as the single-neighbour case.

    Parameters
    ----------
    i : int
        Index of the UAV, 0 <= i < len(alive).
    alive : sequence of bool
        ``alive[j]`` is True while UAV j takes part in the formation.

    Returns
    -------
    (left, right) : (int or None, int or None)
        Indices of the neighbours, ``None`` when no other UAV is alive.
    """
    n = len(alive)
    if isinstance(i, bool) or not isinstance(i, int) or not 0 <= i < n:
        raise ValueError(f"UAV index {i!r}: must be an integer in [0, {n})")
    left = right = None
    for step in range(1, n):
        j = (i - step) % n
        if alive[j]:
            left = j
            break
    for step in range(1, n):
        j = (i + step) % n
        if alive[j]:
            right = j
            break
    return left, right


# ----------------------------------------------------------------------------- circles


def circle_intersections(
    c1: Sequence[float], r1: float, c2: Sequence[float], r2: float
) -> tuple[Point, ...]:
    """Intersection points of two circles (exact geometry).

    Parameters
    ----------
    c1, c2 : (float, float)
        Centres, metres, in one common frame.
    r1, r2 : float
        Radii, metres, >= 0.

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
    x1, y1 = _point("circle centre c1", c1)
    x2, y2 = _point("circle centre c2", c2)
    r1 = float(r1)
    r2 = float(r2)
    if not (math.isfinite(r1) and r1 >= 0.0):
        raise ValueError(f"circle radius r1 {r1!r}: must be finite and >= 0")
    if not (math.isfinite(r2) and r2 >= 0.0):
        raise ValueError(f"circle radius r2 {r2!r}: must be finite and >= 0")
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
    tol = _TANGENT_REL * r_s * (d + r_b + r_s)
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
    cx, cy = _point("neighbour position", c)
    ox, oy = _point("own position", own)
    d = _positive("neighbour distance", d)
    ex = ox - cx
    ey = oy - cy
    norm = math.hypot(ex, ey)
    if norm == 0.0:
        return None
    return cx + d * ex / norm, cy + d * ey / norm


def closer_intersection(
    candidate: Sequence[float] | None,
    c_L: Sequence[float] | None,
    d_L: float | None,
    c_R: Sequence[float] | None,
    d_R: float | None,
    own: Sequence[float] | None = None,
) -> tuple[Point | None, str]:
    """Intersection rule (15)/(24) with the fall-backs of DESIGN.md section 5.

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
    d_L, d_R : float or None
        Initial distances d_L,init / d_R,init, metres, > 0 when the neighbour is known.
    own : (float, float), optional
        The UAV's position, for the single-neighbour direction. Defaults to
        ``candidate`` (with (28) the two coincide).

    Returns
    -------
    (point or None, str)
        The desired position (metres, same frame) or ``None``, and the case.
    """
    have_L = c_L is not None
    have_R = c_R is not None
    if have_L and have_R and tuple(c_L) == tuple(c_R):
        d_mean = 0.5 * (_positive("left distance d_L", d_L) + _positive("right distance d_R", d_R))
        c_R = None
        have_R = False
        d_L = d_mean
    if not have_L and not have_R:
        return None, NONE
    if not (have_L and have_R):
        c, d = (c_L, d_L) if have_L else (c_R, d_R)
        ref = own if own is not None else candidate
        if ref is None:
            raise ValueError("own position None: needed for the single-neighbour point")
        p = single_neighbour_point(c, d, ref)
        return (p, SINGLE) if p is not None else (None, NONE)
    d_L = _positive("left distance d_L", d_L)
    d_R = _positive("right distance d_R", d_R)
    if candidate is None:
        raise ValueError("candidate None: needed to choose between the intersections")
    qx, qy = _point("candidate point", candidate)
    points = circle_intersections(c_L, d_L, c_R, d_R)
    if len(points) == 2:
        p1, p2 = points
        # (15)/(24) p = argmin ||x - x_g^c|| over the intersections
        e1 = (p1[0] - qx) ** 2 + (p1[1] - qy) ** 2
        e2 = (p2[0] - qx) ** 2 + (p2[1] - qy) ** 2
        return (p2 if e2 < e1 else p1), INTERSECTION
    if len(points) == 1:
        return points[0], INTERSECTION
    lx, ly = _point("left neighbour c_L", c_L)
    rx, ry = _point("right neighbour c_R", c_R)
    s = d_L / (d_L + d_R)
    return (lx + (rx - lx) * s, ly + (ry - ly) * s), DISJOINT


# ----------------------------------------------------------------------------- shape


def shape_errors(
    x_i: Sequence[float],
    x_L: Sequence[float] | None,
    x_R: Sequence[float] | None,
    d_L: float | None,
    d_R: float | None,
) -> tuple[float | None, float | None]:
    """Distance errors zeta_L, zeta_R of the formation shape, (16)-(17) / (29)-(30).

    Parameters
    ----------
    x_i : (float, float)
        The UAV's (candidate or, with (28), current) position, metres.
    x_L, x_R : (float, float) or None
        The neighbours' positions, metres, same frame; ``None`` when unknown.
    d_L, d_R : float or None
        Initial distances to the neighbours, metres, > 0 when the neighbour is known.

    Returns
    -------
    (zeta_L, zeta_R) : (float or None, float or None)
        Signed errors, metres (positive: too far); ``None`` for a missing neighbour.
    """
    xi, yi = _point("own position x_i", x_i)
    zeta_L = zeta_R = None
    if x_L is not None:
        lx, ly = _point("left neighbour x_L", x_L)
        # (16)/(29) zeta_L = ||x_i - x_L|| - d_L,init
        zeta_L = math.hypot(xi - lx, yi - ly) - _positive("left distance d_L", d_L)
    if x_R is not None:
        rx, ry = _point("right neighbour x_R", x_R)
        # (17)/(30) zeta_R = ||x_i - x_R|| - d_R,init
        zeta_R = math.hypot(xi - rx, yi - ry) - _positive("right distance d_R", d_R)
    return zeta_L, zeta_R


def shape_is_bad(
    zeta_L: float | None, zeta_R: float | None, epsilon: float, rule: str = RULE_ORIGINAL
) -> bool:
    """Formation shape verification: True when the shape is bad (follow the intersection).

    Parameters
    ----------
    zeta_L, zeta_R : float or None
        Distance errors of `shape_errors`, metres; a ``None`` term (missing
        neighbour) is ignored; with both ``None`` the shape is never bad.
    epsilon : float
        Distance threshold epsilon (distanceThreshold), metres, >= 0.
    rule : {'original', 'naive'}
        ``'original'``: bad = not (zeta_L < eps and zeta_R < eps), (18)/(19);
        only too-far neighbours count. ``'naive'`` (2.2.6, small formations):
        bad = |zeta_L| > eps or |zeta_R| > eps, (34). Table 4 key intersectionRule.

    Returns
    -------
    bool
    """
    eps = float(epsilon)
    if not (math.isfinite(eps) and eps >= 0.0):
        raise ValueError(f"distance threshold epsilon {epsilon!r}: must be finite and >= 0")
    if rule == RULE_ORIGINAL:
        # (18) good = zeta_L < eps and zeta_R < eps
        good_L = zeta_L is None or zeta_L < eps
        good_R = zeta_R is None or zeta_R < eps
        return not (good_L and good_R)
    if rule == RULE_NAIVE:
        # (34) bad = |zeta_L| > eps or |zeta_R| > eps
        bad_L = zeta_L is not None and abs(zeta_L) > eps
        bad_R = zeta_R is not None and abs(zeta_R) > eps
        return bad_L or bad_R
    raise ValueError(f"intersectionRule {rule!r}: must be one of {', '.join(SHAPE_RULES)}")


class ShapeHysteresis:
    """Hysteresis of the follow-the-intersection decision (2.2.5).

    The UAV follows the intersection point while a bad shape is detected and for
    ``timeout`` seconds (distanceTimeout) after the last bad tick.

    Parameters
    ----------
    timeout : float
        distanceTimeout, seconds, >= 0 (0: only while bad).
    """

    __slots__ = ("timeout", "_t_bad", "_t_last")

    def __init__(self, timeout: float) -> None:
        t = float(timeout)
        if not (math.isfinite(t) and t >= 0.0):
            raise ValueError(f"distanceTimeout {timeout!r}: must be finite and >= 0")
        self.timeout = t
        self._t_bad: float | None = None
        self._t_last: float | None = None

    def update(self, bad: bool, t: float) -> bool:
        """Record one tick and return the follow-the-intersection flag.

        Parameters
        ----------
        bad : bool
            Result of `shape_is_bad` at this tick.
        t : float
            Time of the tick, seconds (any clock, non-decreasing; after a clock
            jump backwards call `reset`).

        Returns
        -------
        bool
            True while bad and while ``t - t_last_bad <= timeout``.
        """
        t = float(t)
        if not math.isfinite(t):
            raise ValueError(f"hysteresis time t {t!r}: not finite")
        if self._t_last is not None and t < self._t_last:
            raise ValueError(
                f"hysteresis time t {t!r}: earlier than the last tick {self._t_last!r}; reset()"
            )
        self._t_last = t
        if bad:
            self._t_bad = t
            return True
        return self._t_bad is not None and t - self._t_bad <= self.timeout

    def reset(self) -> None:
        """Forget the last bad tick and the last time."""
        self._t_bad = None
        self._t_last = None


# ----------------------------------------------------------------------------- yaw


def yaw_neighbours_midpoint(
    rel_L: Sequence[float] | None, rel_R: Sequence[float] | None
) -> float | None:
    """Printed yaw rule (20)-(22): face the midpoint of the neighbours.

    Poorly conditioned for N >= 5 (DESIGN.md section 5): the midpoint is only
    R (1 - cos(2 pi / N)) away, so a sideways slip swings the heading.

    Parameters
    ----------
    rel_L, rel_R : (float, float) or None
        Neighbours' positions relative to the UAV, metres (relative frame r, or
        the heading frame h as printed in the thesis).

    Returns
    -------
    float or None
        Heading psi, radians, in the frame of the inputs; ``None`` when a
        neighbour is missing or the midpoint is at the UAV.
    """
    if rel_L is None or rel_R is None:
        return None
    lx, ly = _point("left neighbour rel_L", rel_L)
    rx, ry = _point("right neighbour rel_R", rel_R)
    S_x = 0.5 * (lx + rx)  # (20)
    S_y = 0.5 * (ly + ry)  # (21)
    if S_x == 0.0 and S_y == 0.0:
        return None
    return math.atan2(S_y, S_x)  # (22) psi = atan2(S_y, S_x)


def yaw_formation_centre(
    rel_L: Sequence[float] | None, rel_R: Sequence[float] | None
) -> float | None:
    """Better-conditioned yaw rule: face the formation centre, perpendicular to the chord.

    Facing the centre of a counter-clockwise ring the left neighbour is on the
    left, so the centre direction is the chord ``L - R`` rotated by -90 deg. It
    depends only on the neighbours' difference: a slip of the UAV itself does
    not move it, and it keeps pointing into the ring even when the UAV has
    crossed the chord. On a regular polygon it points exactly at the centre.

    Parameters
    ----------
    rel_L, rel_R : (float, float) or None
        Neighbours' positions relative to the UAV, metres (any common frame).

    Returns
    -------
    float or None
        Heading psi, radians, in the frame of the inputs; ``None`` when a
        neighbour is missing or both coincide.
    """
    if rel_L is None or rel_R is None:
        return None
    lx, ly = _point("left neighbour rel_L", rel_L)
    rx, ry = _point("right neighbour rel_R", rel_R)
    cx = lx - rx
    cy = ly - ry
    if cx == 0.0 and cy == 0.0:
        return None
    # (L - R) rotated by -90 deg: (x, y) -> (y, -x)
    return math.atan2(-cx, cy)


def yaw_to_point(rel_p: Sequence[float] | None) -> float | None:
    """Heading towards a point (e.g. the target estimate or the formation centre).

    Parameters
    ----------
    rel_p : (float, float) or None
        The point relative to the UAV, metres.

    Returns
    -------
    float or None
        Heading, radians, in the frame of the input; ``None`` for a missing
        point or the point at the UAV.
    """
    if rel_p is None:
        return None
    px, py = _point("point rel_p", rel_p)
    if px == 0.0 and py == 0.0:
        return None
    return math.atan2(py, px)


def heading_change(psi_desired: float, omega: float, gamma: float) -> float:
    """Damped heading change for the MPC (2.2.5, yawDifferenceConstant).

    Parameters
    ----------
    psi_desired : float
        Desired heading, radians, world frame (or pass ``omega = 0`` with a
        heading-frame psi).
    omega : float
        Current yaw, radians, same frame.
    gamma : float
        yawDifferenceConstant gamma, in [0, 1] (the thesis: (0, 1)).

    Returns
    -------
    float
        gamma * wrap(psi - omega), radians, with the wrap to [-pi, pi).
    """
    if not (math.isfinite(gamma) and 0.0 <= gamma <= 1.0):
        raise ValueError(f"yawDifferenceConstant gamma {gamma!r}: must be in [0, 1]")
    return gamma * wrap_angle(psi_desired - omega)


def ring_names(index: int, size: int, reach: int = 2) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """Names of the ring members left (i-1, i-2, ...) and right (i+1, ...) of ``uav<index>``.

    Parameters
    ----------
    index : int
        i, 1-based.
    size : int
        N.
    reach : int
        How many members on each side (the next ones take over a lost neighbour).
    """
    if size < 2:
        return (), ()
    reach = min(reach, size - 1)
    left = tuple(f"uav{(index - 2 - k) % size + 1}" for k in range(reach))
    right = tuple(f"uav{(index + k) % size + 1}" for k in range(reach))
    return left, right
