"""The point-mass UAV that the MPC stand-in drives (lockstep), and its attitude."""

from __future__ import annotations

import math
from collections import OrderedDict
from collections.abc import Iterator, Sequence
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
    """Point-mass state (ENU): m, m/s, last applied m/s^2; ``heading`` rad in [-pi, pi); s."""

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
    """Roll, pitch, yaw (rad, ZYX, FLU body) putting thrust along ``(a_x, a_y, a_z + g)``:
    forward pitches the nose down (pitch > 0), left gives roll < 0."""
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


class LazyQuaternion(Sequence[float]):
    """``attitude_quaternion_of(ax, ay, az, heading)`` (x, y, z, w), computed when first
    read: most of a simulated UAV's odometry samples are superseded before anybody reads
    their attitude. It reads as that 4-tuple (unpacking, indexing, ``==``, ``+`` a tuple)."""

    __slots__ = ("_ax", "_ay", "_az", "_heading", "_quat")

    def __init__(self, ax: float, ay: float, az: float, heading: float) -> None:
        # plain floats: no container for the garbage collector to track per sample
        self._ax, self._ay, self._az, self._heading = ax, ay, az, heading  # m/s^2, rad
        self._quat: tuple[float, float, float, float] | None = None

    def value(self) -> tuple[float, float, float, float]:
        """The quaternion as a tuple (``ValueError`` as ``attitude_of``)."""
        q = self._quat
        if q is None:
            q = self._quat = attitude_quaternion_of(self._ax, self._ay, self._az, self._heading)
        return q

    def __iter__(self) -> Iterator[float]:
        return iter(self.value())

    def __len__(self) -> int:
        return 4

    def __getitem__(self, i):  # type: ignore[override]  # an int or a slice, as a tuple's
        return self.value()[i]

    def __add__(self, other: tuple) -> tuple:
        return self.value() + other

    def __radd__(self, other: tuple) -> tuple:
        return other + self.value()

    def __eq__(self, other: object) -> bool:
        return self.value() == (other.value() if isinstance(other, LazyQuaternion) else other)

    __hash__ = None  # type: ignore[assignment]  # compares as a tuple, not hashed as one

    def __repr__(self) -> str:
        return f"LazyQuaternion{self.value()!r}"


class PointMassUAV:
    """A point mass flown by the MPC stand-in (the caller owns time).

    One MPC per ``dt`` rounded to ``dt_resolution`` s is cached, so a jittery ``dt`` reuses
    a few; integrating the exact ``dt`` passes ``v_h`` by at most ``a_h dt_resolution / 2``.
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
        self._last_key: int | None = None
        self._last_mpc: PointMassMPC | None = None

    def mpc_for(self, dt: float) -> PointMassMPC:
        """The MPC whose first step is ``dt`` (s), rounded to ``dt_resolution``."""
        key = max(1, round(dt / self.dt_resolution))
        if key == self._last_key:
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
        motion: np.ndarray | None = None,
    ) -> UAVState:
        """Advance ``state`` by ``dt`` (s) towards ``goal_xyz`` (m) and ``goal_heading`` (rad).

        ``altitude``: height above ``ground_height`` to keep (m, replaces the goal's z);
        ``plan_dt``: the MPC's first step (s; a real-time loop passes its nominal period);
        ``motion``: the goal's velocity and acceleration (2, 3), m/s, m/s^2; None: fixed.
        """
        dt = positive("dt", dt)
        goal = vector3("goal_xyz", goal_xyz)
        goal_heading = finite("goal_heading", goal_heading)
        if altitude is not None:
            goal[2] = finite("ground_height", ground_height) + finite("altitude", altitude)
        ax, ay, az = self.mpc_for(dt if plan_dt is None else plan_dt).solve(
            state.position, state.velocity, goal, motion)[0].tolist()
        # in floats, the operations and order of TrackerBatch's array form: the same numbers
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
