"""Individual error processing: magnitude and thrust direction (thesis 2.1.3, 2.3.4).

The thrust ``a`` is a 2-D vector of length ``m`` in [0, 1] in the heading frame
(x forward, y left; docs/architecture.md). Plain floats: these run every tick.
"""

from __future__ import annotations

import math


def magnitude(e1: float, e2: float, sigma_inv: tuple[float, float, float, float]) -> float:
    """The magnitude mapping M of (1) / (46).

    Parameters
    ----------
    e1, e2 : float
        The error vector. Original law: the centred pixel error (horizontal, vertical),
        pixels. Exact law: the target's offset (forward, left) in the heading frame,
        millimetres (docs/design.md section 6).
    sigma_inv : tuple of 4 floats
        Sigma_m^-1 as (i11, i12, i21, i22), in 1/px^2 or 1/mm^2.

    Returns
    -------
    float
        m in [0, 1).
    """
    i11, i12, i21, i22 = sigma_inv
    d2 = i11 * e1 * e1 + (i12 + i21) * e1 * e2 + i22 * e2 * e2
    # (1) m = 1 - exp(-1/2 x^T Sigma_m^-1 x)
    return 1.0 - math.exp(-0.5 * d2)


def _sgn(x: float) -> float:
    return (x > 0.0) - (x < 0.0)


def sign_rule(ex: float, ey: float, m: float, cyaw: float = 0.0) -> tuple[float, float]:
    """Thrust direction of the original law, (3)-(4), or (5)-(6) for a camera yawed by ``cyaw``.

    docs/design.md section 6: the UAV moves so that the target goes towards the principal
    point: target above it (ey < 0, image v points down) -> forward; right of it
    (ex > 0) -> to the right (body y points left).

    Parameters
    ----------
    ex, ey : float
        Centred pixel error ``(u - c_x, v - c_y)``, pixels.
    m : float
        Magnitude of (1).
    cyaw : float
        Camera yaw in the body frame, radians; 0 gives (3)-(4).

    Returns
    -------
    (a_x, a_y) : tuple of float
        Thrust in the heading frame (forward, left), each in {-m, 0, m}.
    """
    # the error as a (forward, left) vector in the camera's horizontal frame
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
    """Thrust direction of the exact law, (47)-(48): along the target's offset.

    Parameters
    ----------
    x_t, y_t : float
        Offset of the target from its ideal relative position, heading frame, metres
        (any unit; only the direction is used).
    m : float
        Magnitude of (46).

    Returns
    -------
    (a_x, a_y) : tuple of float
        ``m * (cos nu, sin nu)``, heading frame.
    """
    r = math.hypot(x_t, y_t)
    if r == 0.0:
        return 0.0, 0.0
    # (47) nu = atan2(y_t, x_t); (48) a = m [cos nu, sin nu]
    return m * x_t / r, m * y_t / r
