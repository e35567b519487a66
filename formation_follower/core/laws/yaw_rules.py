"""Yaw rules: the printed rule (20)-(22), its alternatives, and the damped heading change.

Thesis (20)-(22) and 2.2.5, with docs/design.md section 6: the heading of a UAV towards
the midpoint of its neighbours ((20)-(22), poorly conditioned for N >= 5), towards the
formation centre (perpendicular to the neighbours' chord) or towards a point, and the
heading change gamma * wrap(psi - omega) handed to the MPC (yawDifferenceConstant).

Inputs are ``(x, y)`` tuples of floats in metres relative to the UAV (relative frame
``r``: origin at the UAV, world axes; or the heading frame ``h`` as printed in the
thesis). Headings are radians about z in the frame of the inputs.

These functions run on the 25 Hz control path: plain floats and tuples, no numpy, and
no argument checks: the caller passes finite numbers and a validated gamma
(``core.params.follower_params``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from formation_follower.core.geometry import wrap_angle

__all__ = [
    "heading_change",
    "yaw_formation_centre",
    "yaw_neighbours_midpoint",
    "yaw_to_point",
    "yaw_within_band",
]


def yaw_neighbours_midpoint(
    rel_L: Sequence[float] | None, rel_R: Sequence[float] | None
) -> float | None:
    """Printed yaw rule (20)-(22): face the midpoint of the neighbours.

    Poorly conditioned for N >= 5 (docs/design.md section 6): the midpoint is only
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
    lx, ly = rel_L
    rx, ry = rel_R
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
    px, py = rel_p
    if px == 0.0 and py == 0.0:
        return None
    return math.atan2(py, px)


def yaw_within_band(psi: float, bearing: float, band: float) -> float:
    """A heading kept within ``band`` of the bearing to the target (an extension).

    Not in the thesis (docs/design.md section 7): a ring rule faces the formation centre,
    which a lopsided ring (a UAV lost, another across the target) turns away from the
    target until it leaves the side of every image. Clamped, the heading is the rule's
    while the two agree to within ``band``, and the nearer edge of the band otherwise.

    Parameters
    ----------
    psi : float
        The rule's heading, radians (any frame).
    bearing : float
        The heading towards the target estimate, radians, same frame.
    band : float
        The largest angle allowed between the two, radians, in [0, pi].

    Returns
    -------
    float
        ``bearing + clip(wrap(psi - bearing), -band, band)``, radians.
    """
    d = wrap_angle(psi - bearing)
    return bearing + max(-band, min(band, d))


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
    return gamma * wrap_angle(psi_desired - omega)
