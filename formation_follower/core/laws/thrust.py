"""The thrust of one UAV from its error: magnitude (1)/(46), direction (3)-(6), (47)-(48);
``a`` of length m in [0, 1), heading frame (x forward, y left)."""

from __future__ import annotations

import math


def magnitude(e1: float, e2: float, sigma_inv: tuple[float, float, float, float]) -> float:
    """m in [0, 1) of (1)/(46) for the error (px; the exact law: mm) and Sigma_m^-1 (i11..i22)."""
    i11, i12, i21, i22 = sigma_inv
    d2 = i11 * e1 * e1 + (i12 + i21) * e1 * e2 + i22 * e2 * e2
    # (1) m = 1 - exp(-1/2 x^T Sigma_m^-1 x)
    return 1.0 - math.exp(-0.5 * d2)


def _sgn(x: float) -> float:
    return (x > 0.0) - (x < 0.0)


def sign_rule(ex: float, ey: float, m: float, cyaw: float = 0.0) -> tuple[float, float]:
    """Thrust (forward, left) in {-m, 0, m} of (3)-(4) from the centred pixel error (px), or
    (5)-(6) for a camera yawed by ``cyaw`` (rad)."""
    # target above the principal point (v points down): forward; right of it: right
    f, lft = -ey, -ex
    if cyaw != 0.0:
        c, s = math.cos(cyaw), math.sin(cyaw)
        # (5)-(6) project on e_x = R_c [1,0], e_y = R_c [0,1]
        tol = 1e-12 * (abs(f) + abs(lft))  # cos(pi/2) = 6e-17: rounding is no sign
        f, lft = c * f - s * lft, s * f + c * lft
        f = 0.0 if abs(f) <= tol else f
        lft = 0.0 if abs(lft) <= tol else lft
    # (3) a_x = sgn(x~) m ; (4) a_y = sgn(y~) m
    return _sgn(f) * m, _sgn(lft) * m


def exact_rule(x_t: float, y_t: float, m: float) -> tuple[float, float]:
    """Thrust m (cos nu, sin nu) of the exact law, along the offset (x_t, y_t)."""
    r = math.hypot(x_t, y_t)
    if r == 0.0:
        return 0.0, 0.0
    # (47) nu = atan2(y_t, x_t); (48) a = m [cos nu, sin nu]
    return m * x_t / r, m * y_t / r
