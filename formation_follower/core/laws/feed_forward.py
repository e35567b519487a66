"""Target-motion feed-forward (extension, not in the thesis): the setpoint leads the target.

The laws of the thesis chase the target's position: a relative setpoint capped at
``maxSetpoint`` and a velocity-integrating term (10)-(13) that has to wind up to the
target's speed. With the formation's shared target velocity ``v_T``
(``core.estimation.fusion``) the law runs in the frame moving with the target, and the
motion of that frame is added to its output::

    x_sp = clamp(x_rel, maxSetpoint) + v_T T_L + a_T T_L^2 / 2                   (FF1)

``x_rel`` is the law's relative setpoint after collision avoidance and ``T_L`` the
tracker's response time (``feed_forward.lead_time``): a position-only tracker flies about
1 m/s per metre of offset (``sim.vehicle.reference``), so it needs ``v_T`` times 1 s of
lead to move at ``v_T``. ``v_T`` and ``a_T`` are the target's velocity and
acceleration from the formation's shared estimate (``core.estimation.shared_target``,
(FF4)); on a circle ``a_T`` is the centripetal acceleration that a velocity alone misses.
The velocity-integrating terms work on velocities relative to the target: where
(10)-(13) fall back on the UAV's own velocity, it is ::

    v[k-1] = v_own - v_T                                                          (FF2)

and collision avoidance predicts the peers and bounds the own speed relative to the
moving frame (``core.avoidance.voronoi.avoid``, (FF3)), so a lead never looks like a
conflict. The tracker gets the motion with the setpoint (``reference_trajectory``: the
state at ``T_L``, velocity ``v_T + a_T T_L`` and acceleration ``a_T``), which it plans
relative to; ``maxSetpoint`` bounds the relative part only.

Vectors are horizontal (x, y) tuples, world axes: metres and m/s.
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
