"""Safety limits on the relative setpoint: neighbour separation and a geofence box.
Horizontal, metres; setpoint and neighbours relative to the UAV with world axes."""

from __future__ import annotations

import math

Vec2 = tuple[float, float]


def keep_separation(x: Vec2, neighbours: list[Vec2], d_safe: float) -> Vec2:
    """``s x`` with the largest s in [0, 1] whose goal stays ``d_safe`` (m; 0: off) from every
    neighbour; a step away by the missing length when the UAV is already closer."""
    if d_safe <= 0.0:
        return x
    s = 1.0
    push = (0.0, 0.0)
    xx = x[0] * x[0] + x[1] * x[1]
    for cx, cy in neighbours:
        cc = cx * cx + cy * cy
        if cc < d_safe * d_safe:  # already too close: move away
            r = math.sqrt(cc)
            if r > 1e-9:
                k = (d_safe - r) / r
                push = (push[0] - cx * k, push[1] - cy * k)
            continue
        if xx == 0.0:
            continue
        xc = x[0] * cx + x[1] * cy
        disc = xc * xc - xx * (cc - d_safe * d_safe)
        if disc <= 0.0:
            continue  # the segment never comes within d_safe
        s_in = (xc - math.sqrt(disc)) / xx  # |s x - c| = d_safe, entering the disc
        if 0.0 <= s_in < s:
            s = s_in
    if push != (0.0, 0.0):
        return push
    return x[0] * s, x[1] * s


def geofence(x: Vec2, own: Vec2, box: tuple[float, float, float, float]) -> Vec2:
    """Clamp the goal ``own + x`` into the box (x_min, x_max, y_min, y_max), world frame."""
    gx = min(max(own[0] + x[0], box[0]), box[1])
    gy = min(max(own[1] + x[1], box[2]), box[3])
    return gx - own[0], gy - own[1]
