"""The tracker's goals from the follower's relative references (thesis 2.2.3, option 3).

``RelativeReferenceTracker`` turns a relative setpoint into a goal: the UAV's position when
the reference arrives plus the offset, never the last goal plus the offset (docs/design.md
section 6), held until the next reference; a reference older than the timeout means hover
where the UAV was when it went stale.

A reference may carry a velocity ``v``, an acceleration ``a`` and a lead ``L`` (the
follower's ``reference_trajectory``: one MultiDOFJointTrajectory point, ``time_from_start =
L``): it is the state the UAV should have ``L`` seconds after arrival, so the goal moves,
``r(t) = p_arr + offset + v s + a s^2 / 2`` with ``s = t - t_arr - L``, at ``v + a s``, and
the MPC plans relative to that motion. The pose of the same stamp (``reference``, the
offset alone) is not taken after its trajectory point (:func:`newer`); a newer pose
without one falls back to the position only.

Speed per metre of offset (``speed_per_metre``: the reference re-sent every 0.04 s with
the same offset d along x, 100 Hz steps, default ``MPCWeights``; steady horizontal speed,
m/s, measured)::

    d (m)      0.1     0.5     1.0     2.0
    slow      0.100   0.498   0.997   1.000
    medium    0.100   0.498   0.997   1.993
    fast      0.100   0.498   0.997   1.993

So the UAV flies at 0.997 m/s per metre of offset (the thesis's beta of (27) scales
exactly this) until the speed limit bends it: medium gives 2.90 m/s at 3 m, 3.51 at 4 m
and 4.0 from 6 m on; fast 7.01 m/s at 8 m; slow reaches its 1 m/s at 1.1 m. The value
follows from the first row of the unconstrained gain, ``a_0 = k_e (p - g) + k_v v``:
``v / d = k_e / (k_v + 0.015 k_e)`` for four 0.01 s steps per reference (the test
derives it independently). The stand-in has no dead zone: unlike the thesis's remark
after (26), tiny setpoints do move it, proportionally. A position-only tracker thus lags
a point moving at ``v`` by about ``v`` times 1 s: the lead a follower adds for it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ...core.checks import finite, positive
from ...core.geometry import wrap_angle
from .mpc_settings import Constraints, MPCWeights
from .uav_model import PointMassUAV, UAVState, vector3

Vec3 = tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class Reference:
    """One reference as it arrived: stamp (s), relative offset (m, world axes), heading
    change (rad); a trajectory point's velocity (m/s, None: the position only), lead (s)
    and acceleration (m/s^2), world frame."""

    stamp: float
    offset: Sequence[float]
    dheading: float
    velocity: Sequence[float] | None = None
    lead: float = 0.0
    acceleration: Sequence[float] = (0.0, 0.0, 0.0)


def moved(goal: np.ndarray, motion: np.ndarray, s: np.ndarray | float) -> np.ndarray:
    """Where a reference at ``goal`` (m) with ``motion`` (velocity m/s, acceleration m/s^2)
    is ``s`` seconds later: ``goal + (2 v + a s) s / 2``, elementwise (rows of arrays too)."""
    v, a = motion[..., 0, :], motion[..., 1, :]
    return goal + (v + (v + a * s)) * (0.5 * s)


def newer(held: Reference | None, new: Reference) -> bool:
    """Whether ``new`` replaces ``held``: a later stamp, or the same stamp and a velocity
    (or neither has one). The pose of a trajectory point already taken is not."""
    return held is None or new.stamp > held.stamp or (
        new.stamp == held.stamp and (new.velocity is not None or held.velocity is None))


class RelativeReferenceTracker:
    """Goals from relative setpoints (thesis 2.2.3, option 3; docs/design.md section 6).

    Parameters
    ----------
    timeout : float
        A reference older than this (s) is stale: the UAV hovers.
    """

    def __init__(self, timeout: float = 0.5) -> None:
        self.timeout = positive("timeout", timeout)
        self._goal: np.ndarray | None = None
        self._goal_heading = 0.0
        self._stamp = -math.inf
        self._hover: tuple[np.ndarray, float] | None = None
        self._motion: np.ndarray | None = None  # velocity, acceleration: a moving reference
        self._t0 = 0.0  # s: when the moving reference is at _goal with that velocity

    def set_reference(
        self,
        offset: Sequence[float] | np.ndarray,
        dheading: float,
        t: float,
        state: UAVState,
        velocity: Sequence[float] | None = None,
        lead: float = 0.0,
        now: float | None = None,
        acceleration: Sequence[float] = (0.0, 0.0, 0.0),
    ) -> None:
        """Take a relative setpoint stamped ``t``.

        Parameters
        ----------
        offset : sequence of float, shape (3,)
            ``(dx, dy, dz)``, m, relative frame (origin at the UAV, world axes).
        dheading : float
            Heading change, rad.
        t : float
            Its stamp, s (the timeout counts from it).
        state : UAVState
            The UAV's state at arrival: the goal is its position plus ``offset``.
        velocity : sequence of float, shape (3,), optional
            The reference's velocity, m/s, world frame (a trajectory point; its vertical
            part is dropped: the tracker keeps the altitude); None: the position only (a
            pose stamped as the trajectory point taken is ignored).
        lead : float
            With ``velocity``: offset and velocity are meant ``lead`` seconds after
            arrival, s.
        now : float, optional
            Arrival time, s (the moving reference's clock); default ``t``.
        acceleration : sequence of float, shape (3,)
            With ``velocity``: the reference's acceleration, m/s^2, world frame (its
            vertical part dropped too).
        """
        offset = vector3("reference offset", offset)
        dheading = finite("reference dheading", dheading)
        t = finite("reference time", t)
        if velocity is None and t == self._stamp and self._motion is not None:
            return  # the pose of the trajectory point already taken
        motion = None if velocity is None else np.array(
            (vector3("reference velocity", velocity),
             vector3("reference acceleration", acceleration)))
        self._stamp = t
        self._goal = state.position + offset  # 2.2.3 option 3: never last goal + offset
        self._goal_heading = wrap_angle(state.heading + dheading)
        self._hover = None
        self._motion = motion
        if motion is not None:
            motion[:, 2] = 0.0  # the height is the altitude rule's (thesis 2.5)
            self._t0 = (t if now is None else now) + finite("reference lead", lead)

    def is_fresh(self, t: float) -> bool:
        """Whether a reference younger than ``timeout`` exists at time ``t`` (s)."""
        return self._goal is not None and t - self._stamp <= self.timeout

    def goal(self, state: UAVState, t: float) -> tuple[np.ndarray, float]:
        """Goal position (3,) (m, world) and heading (rad) at time ``t`` (s) (:meth:`target`)."""
        goal, heading, _ = self.target(state, t)
        return goal, heading

    def target(self, state: UAVState, t: float) -> tuple[np.ndarray, float, np.ndarray | None]:
        """Goal position (3,) (m, world), heading (rad) and motion at ``t`` (s): its velocity
        (m/s) and acceleration (m/s^2) as a (2, 3) array, None for a fixed goal.

        A moving reference is at ``goal + (v + v(t)) s / 2`` with ``v(t) = v + a s``, ``s = t
        - t0``. Without a fresh reference this is the position and heading of ``state`` at
        the first call that found it stale (hover there until the next reference), fixed.
        """
        if self.is_fresh(t):
            motion = self._motion
            if motion is None:
                return self._goal.copy(), self._goal_heading, None
            return moved(self._goal, motion, t - self._t0), self._goal_heading, np.array(
                (motion[0] + motion[1] * (t - self._t0), motion[1]))
        if self._hover is None:
            self._hover = (state.position.copy(), state.heading)
        return self._hover[0].copy(), self._hover[1], None


def speed_per_metre(
    constraints: Constraints,
    offsets: Sequence[float] = (0.1, 0.5, 1.0, 2.0),
    period: float = 0.04,
    dt: float = 0.01,
    duration: float = 12.0,
    average: float = 2.0,
    weights: MPCWeights | None = None,
) -> dict[float, float]:
    """Steady horizontal speed under a constant relative offset re-sent every ``period``.

    Parameters
    ----------
    constraints : Constraints
        Tracker limits.
    offsets : sequence of float
        Offsets d along +x, m.
    period : float
        Reference period, s (25 Hz follower: 0.04).
    dt : float
        Simulation step, s.
    duration : float
        Simulated time per offset, s.
    average : float
        The speed is averaged over the last ``average`` seconds.
    weights : MPCWeights, optional
        MPC weights.

    Returns
    -------
    dict of float to float
        Offset d (m) -> steady speed (m/s).
    """
    steps = round(duration / dt)
    every = max(1, round(period / dt))
    last = round(average / dt)
    result = {}
    for d in offsets:
        uav = PointMassUAV(constraints, weights)
        tracker = RelativeReferenceTracker(timeout=10 * period)
        state = UAVState.at_rest((0.0, 0.0, 5.0))
        speeds = []
        for i in range(steps):
            if i % every == 0:
                tracker.set_reference((d, 0.0, 0.0), 0.0, state.time, state)
            goal, heading = tracker.goal(state, state.time)
            state = uav.step(state, goal, heading, dt)
            if i >= steps - last:
                speeds.append(math.hypot(state.velocity[0], state.velocity[1]))
        result[float(d)] = float(np.mean(speeds))
    return result
