"""Ring spacing (an extension): the move that evens the ring's gaps, the pair guard.
Relative to the UAV, world axes, metres; bearings ccw from east, seen from the target."""

from __future__ import annotations

from dataclasses import dataclass
from math import atan2, cos, hypot, pi, sin

from ..geometry import TWO_PI

Vec2 = tuple[float, float]

__all__ = ["RingSpacing", "midway_bearing", "pair_spacing_offset", "ring_spacing_offset",
           "spacing_move"]


def midway_bearing(left: float, right: float) -> float:
    """The middle of the ccw arc from ``left`` to ``right`` (rad; equal: the whole circle)."""
    arc = (right - left) % TWO_PI
    if arc == 0.0:
        arc = TWO_PI
    return (left + 0.5 * arc + pi) % TWO_PI - pi


def ring_spacing_offset(target: Vec2, c_l: Vec2, c_r: Vec2, gain: float) -> Vec2:
    """``gain`` times the move to the point at the UAV's own distance from the target, at
    the bearing midway between the neighbours'; (0, 0) when one of them is at the target."""
    gx, gy = target
    ux, uy = -gx, -gy  # the UAV seen from the target
    rho = hypot(ux, uy)
    lx, ly = c_l[0] - gx, c_l[1] - gy
    rx, ry = c_r[0] - gx, c_r[1] - gy
    if rho == 0.0 or (lx == 0.0 and ly == 0.0) or (rx == 0.0 and ry == 0.0):
        return 0.0, 0.0
    return _move_to_bearing(ux, uy, rho, midway_bearing(atan2(ly, lx), atan2(ry, rx)), gain)


def _move_to_bearing(ux: float, uy: float, rho: float, theta: float, gain: float) -> Vec2:
    """``gain`` times the move to the point ``rho`` from the target at bearing ``theta``."""
    qx, qy = rho * cos(theta), rho * sin(theta)
    return gain * (qx - ux), gain * (qy - uy)


def pair_spacing_offset(target: Vec2, c: Vec2, gain: float, angle: float) -> Vec2:
    """The move of a ring of two: while the pair is less than ``angle`` (rad) apart, ``gain``
    times the move to ``angle`` from the neighbour on the UAV's side; else (0, 0)."""
    gx, gy = target
    ux, uy = -gx, -gy
    rho = hypot(ux, uy)
    nx, ny = c[0] - gx, c[1] - gy
    if rho == 0.0 or (nx == 0.0 and ny == 0.0):
        return 0.0, 0.0
    b_n = atan2(ny, nx)
    phi = (atan2(uy, ux) - b_n + pi) % TWO_PI - pi
    if abs(phi) >= angle:
        return 0.0, 0.0
    return _move_to_bearing(ux, uy, rho, b_n + (angle if phi >= 0.0 else -angle), gain)


@dataclass(frozen=True, slots=True)
class RingSpacing:
    """The follower parameters of the term (``FollowerParams.subset(RingSpacing)``)."""

    ringSpacingGain: float
    ringSpacingMinSize: int
    ringSpacingPairAngle: float
    formationSize: int


def spacing_move(target: Vec2, c_l: Vec2 | None, c_r: Vec2 | None, p: RingSpacing, size: int,
                 n_live: int) -> Vec2 | None:
    """The term of this tick, or None: both neighbours once ``size`` reaches
    ``ringSpacingMinSize``; one in a ring of two: the pair guard; one in a larger ring: None."""
    if c_l is not None and c_r is not None:
        if size < p.ringSpacingMinSize:
            return None
        return ring_spacing_offset(target, c_l, c_r, p.ringSpacingGain)
    one = c_l if c_l is not None else c_r
    if one is None or not (p.formationSize == 3 or n_live == 2):
        return None
    return pair_spacing_offset(target, one, p.ringSpacingGain, p.ringSpacingPairAngle)
