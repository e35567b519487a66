"""The nodes' messages: rosbags' typestore and the decoder of the subscription seam
(``FFNode.subscribe``: callbacks take rosbags message objects), and the builders of the
rclpy messages the nodes publish.

No algorithm lives here: floats and tuples become messages, and back (camera_info becomes
CameraIntrinsics in :class:`CameraInfoReader`).
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PointStamped, PoseStamped, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.time import Time as RosTime

from ..core.camera_intrinsics import CameraIntrinsics
from ..core.geometry import quat_from_euler


@functools.cache
def typestore():
    """The process's rosbags typestore of the ROS 2 Jazzy messages, made on first use
    (importing it takes about half a second of CPU)."""
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


def type_name(msg_type) -> str:
    """The ROS name of an rclpy message class: ``nav_msgs/msg/Odometry`` of
    ``nav_msgs.msg.Odometry``."""
    return f"{msg_type.__module__.partition('.')[0]}/msg/{msg_type.__name__}"


def decoder(msg_type, callback: Callable) -> Callable[[bytes], None]:
    """A callback of serialized ``msg_type`` messages: each is decoded with rosbags'
    :func:`typestore`, then passed to ``callback`` (see ``FFNode.subscribe``)."""
    store, name = typestore(), type_name(msg_type)
    store.get_msgdef(name)  # generates the type's decoder now, not at the first message
    decode = store.deserialize_cdr

    def on_raw(data: bytes) -> None:
        callback(decode(data, name))

    return on_raw


def stamp_seconds(stamp) -> float:
    """builtin_interfaces/Time to seconds."""
    return stamp.sec + stamp.nanosec * 1e-9


def time_msg(t: float) -> Time:
    """Seconds to builtin_interfaces/Time."""
    return RosTime(nanoseconds=int(round(t * 1e9))).to_msg()


def fill_odometry(msg: Odometry, t: float, frame: str, child: str, pos: Sequence[float],
                  quat: Sequence[float], vel: Sequence[float]) -> Odometry:
    """Write pose and twist (world frame velocity) into an Odometry message."""
    msg.header.stamp = time_msg(t)
    msg.header.frame_id = frame
    msg.child_frame_id = child
    pp, qq, vv = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist.linear
    pp.x, pp.y, pp.z = (float(c) for c in pos)
    qq.x, qq.y, qq.z, qq.w = (float(c) for c in quat)
    vv.x, vv.y, vv.z = (float(c) for c in vel)
    return msg


def reference_pose(setpoint: Sequence[float], dheading: float) -> tuple[float, ...]:
    """The pose of a reference: (x, y, z, qx, qy, qz, qw), the relative setpoint [m] and
    the heading change [rad] as a quaternion about z."""
    x, y, z = (float(c) for c in setpoint)
    return (x, y, z, *quat_from_euler(0.0, 0.0, dheading))


def reference_msg(t: float, frame: str, setpoint: Sequence[float], dheading: float) -> PoseStamped:
    """The relative setpoint as a PoseStamped (position = offset, yaw = heading change)."""
    msg = PoseStamped()
    msg.header.stamp = time_msg(t)
    msg.header.frame_id = frame
    p, o = msg.pose.position, msg.pose.orientation
    p.x, p.y, p.z, o.x, o.y, o.z, o.w = reference_pose(setpoint, dheading)
    return msg


def point_msg(t: float, frame: str, p: Sequence[float]) -> PointStamped:
    """A PointStamped of ``p`` (x, y, z; the unit is the topic's: pixels or metres)."""
    msg = PointStamped()
    msg.header.stamp = time_msg(t)
    msg.header.frame_id = frame
    msg.point.x, msg.point.y, msg.point.z = (float(c) for c in p)
    return msg


def velocity_msg(t: float, frame: str, v: Sequence[float]) -> TwistStamped:
    """A shared predicted velocity (world frame) as a TwistStamped."""
    msg = TwistStamped()
    msg.header.stamp = time_msg(t)
    msg.header.frame_id = frame
    msg.twist.linear.x, msg.twist.linear.y = float(v[0]), float(v[1])
    return msg


class CameraInfoReader:
    """Turns camera_info messages into CameraIntrinsics, once per distinct calibration.

    Parameters
    ----------
    rejects : common.Rejects
        Counts and warns about an unusable camera_info (e.g. a zero focal length):
        ``rejects(kind, why)``.
    """

    def __init__(self, rejects: Callable[[str, str], None]) -> None:
        self.rejects = rejects
        self.key = None

    def __call__(self, msg) -> CameraIntrinsics | None:
        """The intrinsics of ``msg`` when they are new and valid, else None."""
        key = (msg.width, msg.height, tuple(msg.k), tuple(msg.d))
        if key == self.key:
            return None
        try:
            intr = CameraIntrinsics.from_camera_info(msg.width, msg.height, list(msg.k),
                                                     list(msg.d))
        except ValueError as e:
            self.rejects("camera_info", str(e))
            return None
        self.key = key
        return intr
