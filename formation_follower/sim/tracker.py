"""One UAV's tracker loop (the ``mpc_tracker`` node's tick), ROS-free.

The node and the lockstep simulator both drive this object, so they integrate the
same way: at each tick the point mass is integrated from the previous tick to now
under the goal of the previous tick, then the newest relative reference (thesis
2.2.3, option 3) becomes the goal, "its position now plus the offset".
"""

from __future__ import annotations

import numpy as np

from .terrain import Terrain
from .uav_model import PointMassUAV, RelativeReferenceTracker, UAVState, attitude_quaternion


class TrackerLoop:
    """The point mass, its MPC and the relative reference of one UAV.

    Parameters
    ----------
    model : PointMassUAV
        The MPC-driven point mass (constraints).
    start : (float, float, float, float)
        x, y, z (metres, world) and yaw (radians) at the start.
    terrain : Terrain
        The ground under the UAV (it keeps ``altitude`` above it).
    altitude : float
        Height kept above the terrain, metres.
    timeout : float
        A reference older than this means hover, seconds.
    period : float
        The loop's nominal period, seconds: the MPC plans with it, whatever the jitter.
    """

    def __init__(self, model: PointMassUAV, start, terrain: Terrain, altitude: float,
                 timeout: float = 0.5, period: float = 0.01) -> None:
        self.model = model
        self.period = period
        self.state = UAVState.at_rest(start[:3], start[3])
        self.terrain = terrain
        self.altitude = altitude
        self.reference = RelativeReferenceTracker(timeout)
        self.pending: tuple | None = None
        self.state_time: float | None = None

    def receive(self, stamp: float, offset: tuple, dheading: float) -> None:
        """A relative reference arrived (it is taken at the next tick)."""
        self.pending = (stamp, offset, dheading)

    def tick(self, t: float) -> tuple[np.ndarray, tuple, np.ndarray]:
        """Advance to time ``t`` (seconds); return position, quaternion and velocity (world)."""
        if self.state_time is None or t < self.state_time:
            self.state_time = t  # first tick, or the clock jumped back: restart time here
        dt = t - self.state_time
        s = self.state
        if dt > 0.0:
            goal, heading = self.reference.goal(s, self.state_time)
            ground = self.terrain.height(float(s.position[0]), float(s.position[1]))
            self.state = self.model.step(s, goal, heading, dt, ground_height=ground,
                                         altitude=self.altitude, plan_dt=self.period)
        self.state_time = t
        if self.pending is not None:
            stamp, offset, dpsi = self.pending
            self.reference.set_reference(offset, dpsi, stamp, self.state)
            self.pending = None
        s = self.state
        return s.position, attitude_quaternion(s), s.velocity
