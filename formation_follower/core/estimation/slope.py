"""Slope correction of the target position for a ground target (thesis 2.5, (52)-(56)).

The UAVs keep a constant height above the ground under them, so over a slope the
formation plane (this UAV and its two neighbours) is tilted, and the target plane is
parallel to it, ``h`` below this UAV. The target position ``t`` reprojected for a
horizontal plane ``z = -h`` (``CameraModel.reproject``) gives the direction of a line;
its intersection with the tilted target plane is the corrected estimate.

All vectors are in one frame centred at this UAV (the heading frame, z up, metres).
Plain floats: this runs on the 25 Hz control path.
"""

from __future__ import annotations

import math
from collections.abc import Sequence


def plane_normal(x_L: Sequence[float], x_R: Sequence[float]) -> tuple[float, float, float]:
    """Normal of the formation plane through this UAV and its neighbours (thesis (52)).

    Parameters
    ----------
    x_L, x_R : sequence of 3 float
        Left and right neighbours' positions relative to this UAV, metres.

    Returns
    -------
    tuple of 3 float
        ``n = x_R x x_L``, metres^2 (not normalised; points up for the ring order of
        docs/architecture.md, left neighbour at +y, right at -y).
    """
    l1, l2, l3 = x_L
    r1, r2, r3 = x_R
    # (52) n = x_R x x_L
    return (
        float(r2 * l3 - r3 * l2),
        float(r3 * l1 - r1 * l3),
        float(r1 * l2 - r2 * l1),
    )


def slope_corrected_target(
    t: Sequence[float],
    x_L: Sequence[float],
    x_R: Sequence[float],
    h: float,
    origin: Sequence[float] = (0.0, 0.0, 0.0),
    eps: float = 1e-9,
) -> tuple[float, float, float] | None:
    """Intersect the line through ``t`` with the tilted target plane (thesis (53)-(56)).

    Parameters
    ----------
    t : sequence of 3 float
        Target position computed for the horizontal plane ``z = -h`` (``t3 = -h``),
        relative to this UAV, metres.
    x_L, x_R : sequence of 3 float
        Left and right neighbours' positions relative to this UAV, same frame, metres.
    h : float
        Height of this UAV above the target plane, metres, > 0 (the thesis's h_init).
    origin : sequence of 3 float
        Point the line starts from, same frame, metres. The thesis uses the UAV itself,
        ``(0, 0, 0)``, and then the result is (55)-(56) exactly. Pass the camera's
        optical centre (``CameraModel.optical_centre_heading``) to intersect the true
        viewing ray, which is exact for a camera mounted off the body origin.
    eps : float
        Relative tolerance of the degeneracy tests (dimensionless).

    Returns
    -------
    tuple of 3 float or None
        The corrected target position, metres; None when the neighbours are (nearly)
        collinear with this UAV, the formation plane is (nearly) vertical, the line is
        (nearly) parallel to the plane, or the intersection lies behind ``origin``.
    """
    if not h > 0.0:
        raise ValueError(f"slope correction: height h={h} must be > 0 (metres above target)")
    t1, t2, t3 = float(t[0]), float(t[1]), float(t[2])
    o1, o2, o3 = float(origin[0]), float(origin[1]), float(origin[2])
    l1, l2, l3 = float(x_L[0]), float(x_L[1]), float(x_L[2])
    r1, r2, r3 = float(x_R[0]), float(x_R[1]), float(x_R[2])
    n1, n2, n3 = plane_normal((l1, l2, l3), (r1, r2, r3))  # (52)
    n_norm = math.sqrt(n1 * n1 + n2 * n2 + n3 * n3)
    scale = math.sqrt((l1 * l1 + l2 * l2 + l3 * l3) * (r1 * r1 + r2 * r2 + r3 * r3))
    if not n_norm > eps * scale:  # neighbours collinear with this UAV (or coincident)
        return None
    if not abs(n3) > eps * n_norm:  # vertical plane: no point under the UAV defines it
        return None
    n4 = h * n3  # (54) the plane (53) through [0, 0, -h]
    # line x = o + p (t - o); for o = 0 this is (55) x = t1 p, y = t2 p, z = t3 p
    d1, d2, d3 = t1 - o1, t2 - o2, t3 - o3
    den = n1 * d1 + n2 * d2 + n3 * d3
    if not abs(den) > eps * n_norm * math.sqrt(d1 * d1 + d2 * d2 + d3 * d3):
        return None
    # (56) p = n3 h / (-n1 t1 - n2 t2 + n3 h) for o = 0 and t3 = -h; in general
    # p = -(n . o + n4) / (n . (t - o))
    p = -(n1 * o1 + n2 * o2 + n3 * o3 + n4) / den
    if not p > 0.0:
        return None
    # (55) the point of the line at parameter p
    return o1 + p * d1, o2 + p * d2, o3 + p * d3
