"""The tracker's goals from the follower's relative references (the thesis' option 3).

The goal is the UAV's position on arrival plus the offset, never the last goal plus it
(25 Hz offsets would integrate); stale: hover. A trajectory point (velocity ``v``,
acceleration ``a``, lead ``L``) moves the goal, ``r = p_arr + offset + v s + a s^2/2``,
``s = t - t_arr - L``. About 0.997 m/s per metre of offset (:func:`speed_per_metre`), no
dead zone unlike the thesis' remark after (26): a position-only tracker lags ``v`` x 1 s.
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
    """A reference as it arrived: stamp s, offset m (world axes), heading change rad; a
    trajectory point's velocity m/s (None: position only), lead s, acceleration m/s^2."""

    stamp: float
    offset: Sequence[float]
    dheading: float
    velocity: Sequence[float] | None = None
    lead: float = 0.0
    acceleration: Sequence[float] = (0.0, 0.0, 0.0)


def moved(goal: np.ndarray, motion: np.ndarray, s: np.ndarray | float) -> np.ndarray:
    """``goal + (2 v + a s) s / 2``: a moving reference ``s`` s later (rows too)."""
    v, a = motion[..., 0, :], motion[..., 1, :]
    return goal + (v + (v + a * s)) * (0.5 * s)


def newer(held: Reference | None, new: Reference) -> bool:
    """Whether ``new`` replaces ``held`` (a trajectory point's own pose never does)."""
    return held is None or new.stamp > held.stamp or (
        new.stamp == held.stamp and (new.velocity is not None or held.velocity is None))


class RelativeReferenceTracker:
    """Goals from relative setpoints; a reference older than ``timeout`` s: hover."""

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
        """Take a relative setpoint stamped ``t`` s (the timeout counts from it).

        ``offset`` (3,) m, world axes from the UAV; ``velocity``/``acceleration`` m/s,
        m/s^2 of a trajectory point (vertical parts dropped), meant ``lead`` s after
        arrival ``now`` (default ``t``).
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
        self._goal = state.position + offset  # never last goal + offset
        self._goal_heading = wrap_angle(state.heading + dheading)
        self._hover = None
        self._motion = motion
        if motion is not None:
            motion[:, 2] = 0.0  # the height is the altitude rule's
            self._t0 = (t if now is None else now) + finite("reference lead", lead)

    def is_fresh(self, t: float) -> bool:
        """Whether a reference younger than ``timeout`` exists at time ``t`` (s)."""
        return self._goal is not None and t - self._stamp <= self.timeout

    def goal(self, state: UAVState, t: float) -> tuple[np.ndarray, float]:
        """Goal position (3,) m and heading rad at ``t`` s (:meth:`target`)."""
        goal, heading, _ = self.target(state, t)
        return goal, heading

    def target(self, state: UAVState, t: float) -> tuple[np.ndarray, float, np.ndarray | None]:
        """Goal (3,) m, heading rad, motion (2, 3) or None at ``t`` s; stale: hover."""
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
    """Offset d (m, along +x, re-sent every ``period`` s) -> steady speed, m/s."""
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
