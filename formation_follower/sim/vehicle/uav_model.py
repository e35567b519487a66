"""The point-mass UAV that the MPC stand-in drives, its attitude, and the relative reference.

``PointMassUAV.step`` is the lockstep interface (the simulator owns time): it re-solves the
MPC of ``formation_follower.sim.vehicle.mpc`` for the current state and integrates the first
acceleration exactly (constant over ``dt``). With ``altitude`` given the vertical goal is
``ground_height + altitude``: the UAV keeps its height above the terrain under it, the MRS
behaviour of thesis 2.5. The heading follows its goal the shortest way at the heading rate
limit.

``RelativeReferenceTracker`` turns the follower's relative setpoints (thesis 2.2.3,
option 3) into goals: the UAV's position when the reference arrives plus the offset,
never the last goal plus the offset (docs/design.md section 6), held until the next reference;
a reference older than the timeout means hover where the UAV was when it went stale.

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
after (26), tiny setpoints do move it, proportionally.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from ...core.checks import finite, positive
from ...core.geometry import quat_from_euler, wrap_angle
from .mpc import PointMassMPC
from .mpc_settings import Constraints, MPCWeights


def vector3(name: str, value: Sequence[float] | np.ndarray) -> np.ndarray:
    """``value`` as a new finite float array (3,), else ``ValueError`` naming ``name``."""
    try:
        v = np.array(value, dtype=float)
        if v.shape != (3,):
            v = v.reshape(3)
    except (TypeError, ValueError):
        raise ValueError(f"{name}={value!r}: expected 3 numbers") from None
    if not math.isfinite(np.add.reduce(v)):  # a NaN or an infinity makes the sum so
        raise ValueError(f"{name}={tuple(v.tolist())}: not finite")
    return v


@dataclass(frozen=True, eq=False)
class UAVState:
    """State of the point mass.

    Attributes
    ----------
    position : numpy.ndarray, shape (3,)
        Position, m, ENU world frame.
    velocity : numpy.ndarray, shape (3,)
        Velocity, m/s, world frame.
    acceleration : numpy.ndarray, shape (3,)
        Acceleration applied during the last step, m/s^2, world frame.
    heading : float
        Yaw, rad, in [-pi, pi).
    time : float
        Time, s.
    """

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    heading: float = 0.0
    time: float = 0.0

    def __post_init__(self) -> None:
        for name in ("position", "velocity", "acceleration"):
            object.__setattr__(self, name, vector3(f"UAVState.{name}", getattr(self, name)))
        object.__setattr__(self, "heading", finite("UAVState.heading", self.heading))
        object.__setattr__(self, "time", finite("UAVState.time", self.time))

    @classmethod
    def _trusted(
        cls,
        position: np.ndarray,
        velocity: np.ndarray,
        acceleration: np.ndarray,
        heading: float,
        time: float,
    ) -> UAVState:
        """A state from values already checked (finite float arrays (3,)): no validation."""
        state = object.__new__(cls)
        for name, value in (
            ("position", position),
            ("velocity", velocity),
            ("acceleration", acceleration),
            ("heading", heading),
            ("time", time),
        ):
            object.__setattr__(state, name, value)
        return state

    @classmethod
    def at_rest(
        cls, position: Sequence[float], heading: float = 0.0, time: float = 0.0
    ) -> UAVState:
        """A hovering UAV at ``position`` (m) with ``heading`` (rad) at ``time`` (s)."""
        return cls(position, np.zeros(3), np.zeros(3), wrap_angle(heading), time)


def attitude(state: UAVState, g: float = 9.81) -> tuple[float, float, float]:
    """Roll, pitch, yaw (rad, ZYX, FLU body) a multirotor needs for its acceleration.

    The thrust axis (body z) points along ``(a_x, a_y, a_z + g)``; yaw is the heading.
    With ``R = Rz(yaw) Ry(pitch) Rx(roll)``, the thrust direction in the heading frame is
    ``[cos(roll) sin(pitch), -sin(roll), cos(roll) cos(pitch)]``, so accelerating forward
    tilts the nose down (pitch > 0, ``tan(pitch) = a_forward / (a_z + g)``) and
    accelerating to the left gives roll < 0.

    Parameters
    ----------
    state : UAVState
        Its ``acceleration`` (m/s^2, world) and ``heading`` (rad) are used.
    g : float
        Gravity, m/s^2.

    Returns
    -------
    tuple of float
        ``(roll, pitch, yaw)``, rad.
    """
    ax, ay, az = state.acceleration.tolist()
    return attitude_of(ax, ay, az, state.heading, g)


def attitude_of(ax: float, ay: float, az: float, heading: float,
                g: float = 9.81) -> tuple[float, float, float]:
    """``attitude`` from plain floats: acceleration (m/s^2, world) and heading (rad)."""
    f_z = az + g
    if not f_z > 0.0:
        raise ValueError(f"acceleration z={az!r}: at or below -g={-g}, thrust cannot point down")
    c, s = math.cos(heading), math.sin(heading)
    f_x = c * ax + s * ay  # thrust direction in the heading frame: Rz(-yaw) f
    f_y = -s * ax + c * ay
    pitch = math.atan2(f_x, f_z)
    roll = math.atan2(-f_y, math.hypot(f_x, f_z))
    return roll, pitch, heading


def attitude_quaternion(state: UAVState, g: float = 9.81) -> tuple[float, float, float, float]:
    """The attitude of ``attitude`` as a quaternion (x, y, z, w)."""
    return quat_from_euler(*attitude(state, g))


def attitude_quaternion_of(ax: float, ay: float, az: float, heading: float,
                           g: float = 9.81) -> tuple[float, float, float, float]:
    """``attitude_quaternion`` from plain floats (see ``attitude_of``)."""
    return quat_from_euler(*attitude_of(ax, ay, az, heading, g))


class PointMassUAV:
    """A point mass flown by the MPC stand-in (lockstep: the caller owns time).

    Parameters
    ----------
    constraints : Constraints
        Speed, acceleration and heading rate limits.
    weights : MPCWeights, optional
        MPC weights; ``dt_first`` is replaced by each step's ``dt`` (rounded to
        ``dt_resolution``), so the first predicted step is the integrated one.
    dt_resolution : float
        Step lengths are rounded to this (s) to pick a cached MPC (a jittery real-time
        ``dt`` then reuses a few instead of building one per step). The integration uses
        the exact ``dt``; the first predicted step differs from it by at most half of
        this, so the speed can pass ``v_h`` by at most ``a_h * dt_resolution / 2``.
    cache_size : int
        Number of MPCs (one per distinct rounded ``dt``) kept.
    """

    def __init__(
        self,
        constraints: Constraints,
        weights: MPCWeights | None = None,
        dt_resolution: float = 1e-3,
        cache_size: int = 32,
    ) -> None:
        self.constraints = constraints
        self.weights = MPCWeights() if weights is None else weights
        self.dt_resolution = positive("dt_resolution", dt_resolution)
        self.cache_size = max(1, int(cache_size))
        self._mpcs: OrderedDict[int, PointMassMPC] = OrderedDict()
        self._last_key: int | None = None  # the key of the last mpc_for, and its MPC
        self._last_mpc: PointMassMPC | None = None

    def mpc_for(self, dt: float) -> PointMassMPC:
        """The MPC whose first step is ``dt`` (s), rounded to ``dt_resolution``."""
        key = max(1, round(dt / self.dt_resolution))
        if key == self._last_key:  # a loop's steady period
            return self._last_mpc
        mpc = self._mpcs.get(key)
        if mpc is None:
            dt_first = key * self.dt_resolution
            if abs(dt_first - self.weights.dt_first) <= 0.5 * self.dt_resolution:
                dt_first = self.weights.dt_first
            weights = replace(self.weights, dt_first=dt_first)
            mpc = PointMassMPC(self.constraints, weights)
            self._mpcs[key] = mpc
            if len(self._mpcs) > self.cache_size:
                self._mpcs.popitem(last=False)
        else:
            self._mpcs.move_to_end(key)
        self._last_key, self._last_mpc = key, mpc
        return mpc

    def step(
        self,
        state: UAVState,
        goal_xyz: Sequence[float] | np.ndarray,
        goal_heading: float,
        dt: float,
        ground_height: float = 0.0,
        altitude: float | None = None,
        plan_dt: float | None = None,
    ) -> UAVState:
        """Advance ``state`` by ``dt`` towards the goal.

        Parameters
        ----------
        state : UAVState
            Current state.
        goal_xyz : sequence of float, shape (3,)
            Goal position, m, world frame (z ignored when ``altitude`` is given).
        goal_heading : float
            Goal yaw, rad.
        dt : float
            Step length, s (> 0).
        ground_height : float
            Terrain height under the UAV, m.
        altitude : float or None
            Height above the terrain to keep, m; the vertical goal is then
            ``ground_height + altitude`` (thesis 2.5).
        plan_dt : float or None
            The first step of the MPC's plan, s; ``dt`` when None. A real-time loop
            passes its nominal period: the plan stays the same MPC (no rebuild per
            jittered ``dt``) while the integration uses the true ``dt``.

        Returns
        -------
        UAVState
            The state at ``state.time + dt``; its ``acceleration`` is the one applied.
        """
        dt = positive("dt", dt)
        goal = vector3("goal_xyz", goal_xyz)
        goal_heading = finite("goal_heading", goal_heading)
        if altitude is not None:
            goal[2] = finite("ground_height", ground_height) + finite("altitude", altitude)
        ax, ay, az = self.mpc_for(dt if plan_dt is None else plan_dt).solve(
            state.position, state.velocity, goal)[0].tolist()
        # in floats, per component the operations (and their order) of the array form
        # p + v * dt + 0.5 * dt * dt * a, v + dt * a (TrackerBatch): the same numbers
        px, py, pz = state.position.tolist()
        vx, vy, vz = state.velocity.tolist()
        h = 0.5 * dt * dt
        position = np.array((px + vx * dt + h * ax, py + vy * dt + h * ay, pz + vz * dt + h * az))
        velocity = np.array((vx + dt * ax, vy + dt * ay, vz + dt * az))
        a = np.array((ax, ay, az))
        turn = wrap_angle(goal_heading - state.heading)
        limit = self.constraints.heading_rate * dt
        heading = wrap_angle(state.heading + min(limit, max(-limit, turn)))
        return UAVState._trusted(position, velocity, a, heading, state.time + dt)

    attitude = staticmethod(attitude)
    attitude_quaternion = staticmethod(attitude_quaternion)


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

    def set_reference(
        self,
        offset: Sequence[float] | np.ndarray,
        dheading: float,
        t: float,
        state: UAVState,
    ) -> None:
        """Take a relative setpoint received at time ``t``.

        Parameters
        ----------
        offset : sequence of float, shape (3,)
            ``(dx, dy, dz)``, m, relative frame (origin at the UAV, world axes).
        dheading : float
            Heading change, rad.
        t : float
            Arrival time, s.
        state : UAVState
            The UAV's state at arrival: the goal is its position plus ``offset``.
        """
        offset = vector3("reference offset", offset)
        dheading = finite("reference dheading", dheading)
        self._stamp = finite("reference time", t)
        self._goal = state.position + offset  # 2.2.3 option 3: never last goal + offset
        self._goal_heading = wrap_angle(state.heading + dheading)
        self._hover = None

    def is_fresh(self, t: float) -> bool:
        """Whether a reference younger than ``timeout`` exists at time ``t`` (s)."""
        return self._goal is not None and t - self._stamp <= self.timeout

    def goal(self, state: UAVState, t: float) -> tuple[np.ndarray, float]:
        """Goal position (3,) (m, world) and heading (rad) at time ``t`` (s).

        Without a fresh reference this is the position and heading of ``state`` at the
        first call that found it stale (hover there until the next reference).
        """
        if self.is_fresh(t):
            return self._goal.copy(), self._goal_heading
        if self._hover is None:
            self._hover = (state.position.copy(), state.heading)
        return self._hover[0].copy(), self._hover[1]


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
