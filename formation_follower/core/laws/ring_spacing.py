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
that are not (docs/design.md section 7). A ring of two (the survivors of a lost UAV at
N = 3) is not rigid in angle: the formation term keeps the pair's distance only, and
nothing else keeps the target between them (the pairs of the acceptance sweep drifted to
45-90 degrees apart, seen from the target). For it the follower applies
:func:`pair_spacing_offset` whatever ``ringSpacingMinSize`` says: a guard that keeps the
two at least ``ringSpacingPairAngle`` apart (default 100 degrees) and leaves them alone
beyond. It sits below the 120 degrees at which the formation term holds the pair (a apart
at the triangle's circumradius), so it does not pull against the law's own spacing; a
guard at 120 degrees, or the even pair's 180, does, and puts one UAV in front of a moving
target, where the target runs under its camera (docs/design.md section 7). The input
buffer hands a pair's follower its one neighbour on one side only (``core.inputs``), so a
pair is one known neighbour in a formation of three, or with N_live = 2 counted
(``core.laws.live_size``); elsewhere one known neighbour is a hole in a larger ring, where the
term stays out (``spacing_move``).

Frames: every input is relative to the UAV, world axes (frame ``r``: origin at the UAV,
ENU axes), metres; the output likewise. Bearings are radians, counter-clockwise from
east, seen from the target. The ring runs counter-clockwise: the left neighbour
(uav i-1, on the left when facing the centre) lies clockwise of the UAV, the right one
(uav i+1) counter-clockwise (``sim.scenario.world.initial_formation``).

Plain floats (the 25 Hz control path), no numpy, no rclpy.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import atan2, cos, hypot, pi, sin

from ..geometry import TWO_PI

Vec2 = tuple[float, float]

__all__ = ["RingSpacing", "midway_bearing", "pair_spacing_offset", "ring_spacing_offset",
           "spacing_move"]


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
        which the UAV belongs in a counter-clockwise ring), radians in [-pi, pi). Equal
        bearings span the whole circle: the middle is the opposite bearing.
    """
    arc = (right - left) % TWO_PI  # ccw arc left -> right, [0, 2 pi)
    if arc == 0.0:
        arc = TWO_PI  # one bearing on both sides: the whole circle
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
    return _move_to_bearing(ux, uy, rho, midway_bearing(atan2(ly, lx), atan2(ry, rx)), gain)


def _move_to_bearing(ux: float, uy: float, rho: float, theta: float, gain: float) -> Vec2:
    """``gain`` times the move from the UAV (at (ux, uy) seen from the target, rho from it)
    to the point rho from the target at bearing ``theta``; relative to the UAV, metres."""
    qx, qy = rho * cos(theta), rho * sin(theta)  # the point asked for, seen from the target
    return gain * (qx - ux), gain * (qy - uy)  # relative to the UAV


def pair_spacing_offset(target: Vec2, c: Vec2, gain: float, angle: float) -> Vec2:
    """The ring-spacing move of a ring of two, relative to the UAV, world axes, metres.

    Parameters
    ----------
    target : (float, float)
        The target estimate relative to the UAV (frame ``r``), metres.
    c : (float, float)
        The one neighbour relative to the UAV, metres.
    gain : float
        ringSpacingGain k in [0, 1], as in :func:`ring_spacing_offset`.
    angle : float
        ringSpacingPairAngle: the least angle between the two seen from the target,
        radians, in (0, pi].

    Returns
    -------
    (float, float)
        ``k (q - 0)`` with q at the UAV's distance rho from the target and ``angle`` from
        the neighbour's bearing, on the UAV's side of it (counter-clockwise on a tie),
        when the two are less than ``angle`` apart; else (0, 0), as when the UAV or the
        neighbour is at the target.
    """
    gx, gy = target
    ux, uy = -gx, -gy  # the UAV seen from the target
    rho = hypot(ux, uy)
    nx, ny = c[0] - gx, c[1] - gy  # the neighbour seen from the target
    if rho == 0.0 or (nx == 0.0 and ny == 0.0):
        return 0.0, 0.0
    b_n = atan2(ny, nx)
    phi = (atan2(uy, ux) - b_n + pi) % TWO_PI - pi  # the UAV's angle from it, [-pi, pi)
    if abs(phi) >= angle:
        return 0.0, 0.0
    return _move_to_bearing(ux, uy, rho, b_n + (angle if phi >= 0.0 else -angle), gain)


@dataclass(frozen=True, slots=True)
class RingSpacing:
    """The follower parameters of the ring-spacing term (thesis-style names).

    ``ringSpacingPairAngle`` in radians; meaning: ``FollowerParams``. Build it with
    ``FollowerParams.subset(RingSpacing)``.
    """

    ringSpacingGain: float
    ringSpacingMinSize: int
    ringSpacingPairAngle: float
    formationSize: int


def spacing_move(target: Vec2, c_l: Vec2 | None, c_r: Vec2 | None, p: RingSpacing, size: int,
                 n_live: int) -> Vec2 | None:
    """The ring-spacing term of this tick, relative to the UAV, world axes, metres; None
    where it does not act.

    Parameters
    ----------
    target : (float, float)
        The target estimate relative to the UAV (frame ``r``), metres.
    c_l, c_r : (float, float) or None
        The left and the right neighbour relative to the UAV, metres; None when unknown.
    p : RingSpacing
        Gain, smallest size, pair angle, N.
    size : int
        The size the ``ringSpacingMinSize`` gate compares (N, or N_live with
        liveFormationSize).
    n_live : int
        N_live this tick (``core.laws.live_size.formation_size``; N when not counted).

    Returns
    -------
    (float, float) or None
        With both neighbours known: :func:`ring_spacing_offset`, from ``ringSpacingMinSize``
        on. With one known in a ring of two (N = 3, or N_live = 2 counted):
        :func:`pair_spacing_offset`, whatever the gate. Else (one known in a larger ring: a
        hole; none known) None.
    """
    if c_l is not None and c_r is not None:
        if size < p.ringSpacingMinSize:
            return None
        return ring_spacing_offset(target, c_l, c_r, p.ringSpacingGain)
    one = c_l if c_l is not None else c_r
    if one is None or not (p.formationSize == 3 or n_live == 2):
        return None
    return pair_spacing_offset(target, one, p.ringSpacingGain, p.ringSpacingPairAngle)
