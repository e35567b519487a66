"""Slope correction (52)-(56), thesis figure 8: the viewing line meets the target plane, parallel to
the formation plane, ``h`` below this UAV. Heading frame centred at this UAV (z up), metres."""

from __future__ import annotations

import math
from collections.abc import Sequence


def plane_normal(x_L: Sequence[float], x_R: Sequence[float]) -> tuple[float, float, float]:
    """The formation plane's normal (m^2, not normalised; up for the ring order) (52)."""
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
    """Intersect the line from ``origin`` through ``t`` (computed for ``z = -h``) with the
    tilted target plane (53)-(56); metres, ``h`` > 0. ``origin`` (0, 0, 0) is the thesis's;
    the optical centre gives the true ray. None when degenerate or behind ``origin``."""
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
    # (56) for o = 0 and t3 = -h; in general p = -(n . o + n4) / (n . (t - o))
    p = -(n1 * o1 + n2 * o2 + n3 * o3 + n4) / den
    if not p > 0.0:
        return None
    # (55) the point of the line at parameter p
    return o1 + p * d1, o2 + p * d2, o3 + p * d3
