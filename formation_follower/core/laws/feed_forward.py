"""Target-motion feed-forward (extension, not in the thesis): the setpoint leads the target.

The law runs in the frame moving with the target (velocity ``v_T``, acceleration ``a_T``
of the shared estimate, ``core.estimation.shared_target``); its output ``x_rel`` after
collision avoidance gains the frame's motion over the tracker's response time ``T_L``
(docs/laws.md)::

    x_sp = clamp(x_rel, maxSetpoint) + v_T T_L + a_T T_L^2 / 2          (FF1)
    v[k-1] = v_own - v_T  where (10)-(13) take the own velocity        (FF2)

(FF3, the avoidance's, is ``core.avoidance.avoid.lead_shifted``.) Horizontal (x, y)
tuples, world axes: metres, m/s, m/s^2.
"""

from __future__ import annotations

Vec2 = tuple[float, float]


def lead(v_t: Vec2, a_t: Vec2, lead_time: float) -> Vec2:
    """The lead ``v_T T_L + a_T T_L^2 / 2`` of (FF1), metres, world axes (``v_t`` m/s,
    ``a_t`` m/s^2, ``lead_time`` s)."""
    h = 0.5 * lead_time * lead_time
    return v_t[0] * lead_time + a_t[0] * h, v_t[1] * lead_time + a_t[1] * h


def with_lead(x_rel: Vec2, v_t: Vec2, a_t: Vec2, lead_time: float) -> Vec2:
    """(FF1) without the clamp: the relative setpoint ``x_rel`` (m) plus the lead, metres."""
    lx, ly = lead(v_t, a_t, lead_time)
    return x_rel[0] + lx, x_rel[1] + ly


def velocity_at(v_t: Vec2, a_t: Vec2, lead_time: float) -> Vec2:
    """The target's velocity ``lead_time`` seconds on, ``v_T + a_T T_L``, m/s."""
    return v_t[0] + a_t[0] * lead_time, v_t[1] + a_t[1] * lead_time


def relative_velocity(v: Vec2, v_t: Vec2) -> Vec2:
    """(FF2): a velocity seen from the frame moving at ``v_t``, m/s."""
    return v[0] - v_t[0], v[1] - v_t[1]
