"""Ring spacing: an extension of the printed laws that spreads the ring around the target.

The thesis's formation term (the closer intersection (15)/(24), verified by (16)-(18)/(34),
mixed by (49)) only keeps each UAV at the distance a from its two ring neighbours. A
polygon of equal sides is not rigid for N >= 4: with the target term pulling every UAV to
a radius that does not match a (the optical-axis ideal target), or a heading that is not
towards the target ((20)-(22) for N >= 5), the ring folds to one side of the target and
non-neighbours meet (docs/results.md sections 2-3).

The extension (parameter ``ringSpacingGain``, 0 = the thesis as printed) adds to the
law's relative setpoint x^r a move towards the point at the UAV's own distance from the
target estimate, at the bearing midway between its neighbours' bearings (all bearings
seen from the target). At the fixed point every UAV sits midway between its neighbours
in angle: the N gaps are equal, 360 / N degrees. The term is tangential only: the radius
stays the law's business. ``ringSpacingMinSize`` (default 3) leaves it out below that
formation size: a triangle of equal sides is rigid, so for N = 3 the formation term alone
fixes the angles and the shipped exact and original files (4) keep the term for the rings
that are not (docs/design.md section 7).

Frames: every input is relative to the UAV, world axes (frame ``r``: origin at the UAV,
ENU axes), metres; the output likewise. Bearings are radians, counter-clockwise from
east, seen from the target. The ring runs counter-clockwise: the left neighbour
(uav i-1, on the left when facing the centre) lies clockwise of the UAV, the right one
(uav i+1) counter-clockwise (``sim.scenario.initial_formation``).

Plain floats (the 25 Hz control path), no numpy, no rclpy.
"""

from __future__ import annotations

from math import atan2, cos, hypot, pi, sin

from .geometry import TWO_PI

Vec2 = tuple[float, float]

__all__ = ["midway_bearing", "ring_spacing_offset"]


def midway_bearing(left: float, right: float) -> float:
    """The bearing midway between the left and the right neighbour, radians.

    Parameters
    ----------
    left, right : float
        Bearings of the left and the right neighbour seen from the target, radians.

    Returns
    -------
    float
        The middle of the counter-clockwise arc from ``left`` to ``right`` (the arc on
        which the UAV belongs in a counter-clockwise ring), radians in [-pi, pi).
    """
    arc = (right - left) % TWO_PI  # ccw arc left -> right, [0, 2 pi)
    return (left + 0.5 * arc + pi) % TWO_PI - pi


def ring_spacing_offset(target: Vec2, c_l: Vec2, c_r: Vec2, gain: float) -> Vec2:
    """The ring-spacing move, relative to the UAV, world axes, metres.

    Parameters
    ----------
    target : (float, float)
        The target estimate relative to the UAV (x_t of 2.3 in frame ``r``), metres.
    c_l, c_r : (float, float)
        The left and the right neighbour relative to the UAV (c_L, c_R of (14)-(17)),
        metres.
    gain : float
        ringSpacingGain k in [0, 1]: the fraction of the way to the midway point
        asked for this tick (before beta (27) and the filter (31)).

    Returns
    -------
    (float, float)
        ``k (q - 0)`` with q the point at the UAV's distance rho from the target and at
        the bearing midway between the neighbours'; (0, 0) when the UAV is at the target
        or a neighbour coincides with it.
    """
    gx, gy = target
    ux, uy = -gx, -gy  # the UAV seen from the target
    rho = hypot(ux, uy)  # its distance from the target, kept
    lx, ly = c_l[0] - gx, c_l[1] - gy  # the neighbours seen from the target
    rx, ry = c_r[0] - gx, c_r[1] - gy
    if rho == 0.0 or (lx == 0.0 and ly == 0.0) or (rx == 0.0 and ry == 0.0):
        return 0.0, 0.0
    theta = midway_bearing(atan2(ly, lx), atan2(ry, rx))
    qx, qy = rho * cos(theta), rho * sin(theta)  # the midway point, seen from the target
    return gain * (qx - ux), gain * (qy - uy)  # relative to the UAV
