"""Yaw rules: the printed rule (20)-(22), its alternatives, the damped heading change.
Points (x, y) metres relative to the UAV; headings radians in the frame of the inputs."""

from __future__ import annotations

import math
from collections.abc import Sequence

from formation_follower.core.geometry import wrap_angle

__all__ = [
    "heading_change",
    "target_yaw_weight",
    "yaw_formation_centre",
    "yaw_neighbours_midpoint",
    "yaw_to_point",
    "yaw_towards",
    "yaw_within_band",
]


def yaw_neighbours_midpoint(
    rel_L: Sequence[float] | None, rel_R: Sequence[float] | None
) -> float | None:
    """The printed rule (20)-(22): the heading towards the neighbours' midpoint, or None."""
    if rel_L is None or rel_R is None:
        return None
    lx, ly = rel_L
    rx, ry = rel_R
    S_x = 0.5 * (lx + rx)  # (20)
    S_y = 0.5 * (ly + ry)  # (21)
    if S_x == 0.0 and S_y == 0.0:
        return None
    return math.atan2(S_y, S_x)  # (22) psi = atan2(S_y, S_x)


def yaw_formation_centre(
    rel_L: Sequence[float] | None, rel_R: Sequence[float] | None
) -> float | None:
    """The heading towards the formation centre: the chord ``L - R`` turned by -90 deg (a slip
    of the UAV does not move it); None when a neighbour is missing or both coincide."""
    if rel_L is None or rel_R is None:
        return None
    lx, ly = rel_L
    rx, ry = rel_R
    cx = lx - rx
    cy = ly - ry
    if cx == 0.0 and cy == 0.0:
        return None
    return math.atan2(-cx, cy)


def yaw_to_point(rel_p: Sequence[float] | None) -> float | None:
    """The heading towards a point; None for a missing point or one at the UAV."""
    if rel_p is None:
        return None
    px, py = rel_p
    if px == 0.0 and py == 0.0:
        return None
    return math.atan2(py, px)


def yaw_within_band(psi: float, bearing: float, band: float) -> float:
    """The heading kept within ``band`` (rad) of the bearing to the target (``yawTargetBand``)."""
    d = wrap_angle(psi - bearing)
    return bearing + max(-band, min(band, d))


def target_yaw_weight(speed: float, full_speed: float) -> float:
    """The weight of the bearing to the target in a small formation's heading: ``speed /
    full_speed`` (m/s) up to 1; 1 whatever the speed for ``full_speed`` 0."""
    if full_speed <= 0.0:
        return 1.0
    return min(1.0, speed / full_speed)


def yaw_towards(psi: float, bearing: float, w: float) -> float:
    """The heading ``psi`` turned the fraction ``w`` of the way to ``bearing`` (rad)."""
    return psi + w * wrap_angle(bearing - psi)


def heading_change(psi_desired: float, omega: float, gamma: float) -> float:
    """gamma wrap(psi - omega), rad: the damped heading change (omega: current yaw)."""
    return gamma * wrap_angle(psi_desired - omega)
