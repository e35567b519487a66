"""Target-motion feed-forward (extension): the setpoint leads the target by the frame's motion
over the tracker's response, (FF1)-(FF2) (docs/laws.md). World axes: metres, m/s, m/s^2."""

from __future__ import annotations

Vec2 = tuple[float, float]


def lead(v_t: Vec2, a_t: Vec2, lead_time: float) -> Vec2:
    """The lead ``v_T T_L + a_T T_L^2 / 2`` of (FF1), metres (m/s, m/s^2, s)."""
    h = 0.5 * lead_time * lead_time
    return v_t[0] * lead_time + a_t[0] * h, v_t[1] * lead_time + a_t[1] * h


def with_lead(x_rel: Vec2, v_t: Vec2, a_t: Vec2, lead_time: float) -> Vec2:
    """(FF1) without the clamp: the relative setpoint ``x_rel`` plus the lead, metres."""
    lx, ly = lead(v_t, a_t, lead_time)
    return x_rel[0] + lx, x_rel[1] + ly


def velocity_at(v_t: Vec2, a_t: Vec2, lead_time: float) -> Vec2:
    """The target's velocity ``lead_time`` seconds on, ``v_T + a_T T_L``, m/s."""
    return v_t[0] + a_t[0] * lead_time, v_t[1] + a_t[1] * lead_time


def relative_velocity(v: Vec2, v_t: Vec2) -> Vec2:
    """(FF2): a velocity seen from the frame moving at ``v_t``, m/s."""
    return v[0] - v_t[0], v[1] - v_t[1]
