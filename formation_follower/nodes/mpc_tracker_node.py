"""``mpc_tracker``: the point-mass stand-in for the MRS MPC tracker, as a node.

Follows ``reference`` (relative setpoint) or ``reference_trajectory`` (its first point: the
setpoint with velocity and acceleration, planned as a moving reference; a newer pose means the
position alone); publishes ``odometry`` (world) at 100 Hz with the tilt its acceleration needs
(what the exact law compensates), ``formationAltitude`` above the terrain (as (52)-(56) assume).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import yaml
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rclpy.qos import QoSProfile
from trajectory_msgs.msg import MultiDOFJointTrajectory

from ..core.geometry import yaw_from_quat
from ..core.inputs import StreamGuard
from ..core.params.follower_params import make_params
from ..sim.vehicle.mpc_settings import Constraints, MPCWeights
from ..sim.vehicle.tracker import TrackerLoop
from ..sim.vehicle.uav_model import PointMassUAV
from ..sim.world.terrain import make_terrain
from .common import (
    DEFAULT_QOS,
    FFNode,
    Rejects,
    declare,
    declare_core_parameters,
    finite,
    spin_node,
    uav_index,
)
from .messages import fill_odometry, new, stamp_seconds, trajectory_point

if TYPE_CHECKING:  # the messages the nodes handle are rosbags'
    from rosbags.typesys.stores.ros2_jazzy import (
        geometry_msgs__msg__PoseStamped as PoseStampedMsg,
    )

# the follower parameters the tracker uses too (one FollowerParams, as in the follower)
TRACKER_KEYS = ("formationAltitude", "supposedInitialHeight", "delayThreshold")


class MpcTrackerNode(FFNode):
    """A point mass driven by a box-constrained MPC (``sim.vehicle.mpc``)."""

    def __init__(self, qos_odom: QoSProfile = DEFAULT_QOS, qos_ref: QoSProfile = DEFAULT_QOS,
                 **kwargs) -> None:
        super().__init__("mpc_tracker", **kwargs)
        i = uav_index(self.get_namespace())
        self.uav = declare(self, "uav_name", f"uav{i}", "this UAV's name")
        pose = declare(self, "initial_pose", [0.0, 0.0, 7.0, 0.0],
                       "start x, y, z [m, world] and yaw [rad]")
        cset = declare(self, "constraints", "medium", "MRS constraint set: slow | medium | fast")
        # the follower's keys it shares, declared and validated as the follower's are
        self.params = make_params(declare_core_parameters(self, TRACKER_KEYS),
                                  where=f"{self.get_fully_qualified_name()} parameters")
        self.altitude = self.params.formationAltitude
        rate = float(declare(self, "tracker_rate", 100.0, "loop and odometry rate [Hz]",
                             min=1.0, max=1000.0))
        timeout = float(declare(self, "reference_timeout", 0.5, "older references mean hover "
                                "[s]", min=0.01, max=60.0))
        self.terrain = make_terrain(yaml.safe_load(declare(
            self, "terrain", "{type: flat}", "terrain model (YAML of the scenario's terrain)")))
        self.frame = declare(self, "world_frame", "world", "frame of the odometry")
        if len(pose) != 4 or not finite(*pose):
            raise ValueError(f"initial_pose = {list(pose)}: expected 4 finite numbers")
        d = MPCWeights()
        weights = MPCWeights(
            q_pos=float(declare(self, "mpc_q_pos", d.q_pos, "MPC weight of the position error "
                                "[1/(m^2 s)]", min=0.0, max=1e6)),
            q_vel=float(declare(self, "mpc_q_vel", d.q_vel, "MPC weight of the velocity",
                                min=0.0, max=1e6)),
            r_acc=float(declare(self, "mpc_r_acc", d.r_acc, "MPC weight of the acceleration",
                                min=1e-6, max=1e6)),
            q_terminal=float(declare(self, "mpc_q_terminal", d.q_terminal, "MPC weight of "
                                     "the final position error", min=0.0, max=1e6)),
            horizon=int(declare(self, "mpc_horizon", d.horizon, "MPC horizon, steps of "
                                "0.2 s", min=1, max=100)))
        self.loop = TrackerLoop(PointMassUAV(Constraints.named(cset), weights), pose, self.terrain,
                                self.altitude, timeout, period=1.0 / rate)
        self.rejects = Rejects(self)
        self.guard = StreamGuard(self.params.delayThreshold, self.rejected)
        self.start_diagnostics(self.uav)
        self.child_frame = f"{self.uav}/fcu"
        # a new message each tick, which the follower and camera of this process read as
        # it is, not decoded
        self.pub = self.publisher(Odometry, "odometry", qos_odom, shares=True)
        self.subscribe(PoseStamped, "reference", self._on_reference, qos_ref)
        self.subscribe(MultiDOFJointTrajectory, "reference_trajectory", self._on_trajectory,
                       qos_ref)
        self.timer = self.create_timer(1.0 / rate, self._tick)
        self.state_time = None

    def _on_reference(self, msg: PoseStampedMsg) -> None:
        p, q = msg.pose.position, msg.pose.orientation  # position [m, relative]
        pose = (p.x, p.y, p.z, q.x, q.y, q.z, q.w)
        stamp = stamp_seconds(msg.header.stamp)
        if self._checked("reference", stamp, pose):
            self.loop.receive(stamp, pose[:3], yaw_from_quat(*pose[3:]))

    def _on_trajectory(self, msg: MultiDOFJointTrajectory) -> None:
        point = trajectory_point(msg)
        if point is None:
            self.rejects("reference_trajectory", "no point with a transform and a velocity")
            return
        pose, vel, acc, lead = point
        stamp = stamp_seconds(msg.header.stamp)
        if self._checked("reference_trajectory", stamp, pose + vel + acc + (lead,)):
            self.loop.receive(stamp, pose[:3], yaw_from_quat(*pose[3:7]), vel, lead, acc)

    def _checked(self, kind: str, stamp: float, values: tuple[float, ...]) -> bool:
        """Whether a reference (pose first: x, y, z, qx, qy, qz, qw) is usable; a drop is
        counted as ``kind`` and warned about."""
        why = self.guard(kind, stamp, self.now(), values)
        qx, qy, qz, qw = values[3:7]
        if why is None and qx * qx + qy * qy + qz * qz + qw * qw < 1e-6:
            self.rejects(kind, "zero quaternion")
            return False
        if why:
            self.rejects.warn(kind, why)
        return why is None

    def _tick(self) -> None:
        t = self.now()
        pos, quat, vel = self.loop.tick(t)
        self.pub.publish(fill_odometry(new(Odometry), t, self.frame, self.child_frame, pos,
                                       quat, vel))


def main(args: list[str] | None = None) -> int:
    """Console script ``mpc_tracker``."""
    return spin_node(MpcTrackerNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
