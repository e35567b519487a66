"""Feed each kind of bad input to the nodes and report what they did (for
``benchmarks/bench_bad_inputs.py`` and the tests).

Per kind, ``count`` times: good messages, a tick, one bad message, a tick; the row: how many
were dropped, whether the setpoints stayed finite, whether anything raised.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from typing import TYPE_CHECKING

import rclpy
from geometry_msgs.msg import PointStamped, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.context import Context
from rclpy.parameter import Parameter
from rclpy.time import Time
from rclpy.time_source import TimeSource

from ..core.camera.intrinsics import CameraIntrinsics
from ..nodes.camera_simulator_node import camera_info_msg
from ..nodes.messages import new

if TYPE_CHECKING:  # the messages the nodes get from their transport: rosbags'
    from rosbags.typesys.stores.ros2_jazzy import (
        geometry_msgs__msg__PointStamped as PointStampedMsg,
    )
    from rosbags.typesys.stores.ros2_jazzy import (
        geometry_msgs__msg__TwistStamped as TwistStampedMsg,
    )
    from rosbags.typesys.stores.ros2_jazzy import nav_msgs__msg__Odometry as OdometryMsg
    from rosbags.typesys.stores.ros2_jazzy import sensor_msgs__msg__CameraInfo as CameraInfoMsg

NOW = 100.0


def _stamp(msg, t: float) -> None:
    msg.header.stamp.sec = int(t)
    msg.header.stamp.nanosec = int(round((t - int(t)) * 1e9)) % 1_000_000_000


def odometry(t: float, x: float = 0.0, q=(0.0, 0.0, 0.0, 1.0),
             frame: str = "world") -> OdometryMsg:
    """An own/neighbour odometry at (x, 0, 7) with quaternion q."""
    m = new(Odometry)
    _stamp(m, t)
    m.header.frame_id = frame
    m.pose.pose.position.x, m.pose.pose.position.z = x, 7.0
    o = m.pose.pose.orientation
    o.x, o.y, o.z, o.w = q
    return m


def detection(t: float, u: float = 640.0, v: float = 450.0) -> PointStampedMsg:
    """A target detection at pixel (u, v)."""
    m = new(PointStamped)
    _stamp(m, t)
    m.header.frame_id = "uav1/camera"
    m.point.x, m.point.y = u, v
    return m


def velocity(t: float, vx: float = 0.5) -> TwistStampedMsg:
    """A shared predicted velocity."""
    m = new(TwistStamped)
    _stamp(m, t)
    m.twist.linear.x = vx
    return m


def bad_camera_info() -> CameraInfoMsg:
    """A camera_info with a zero focal length."""
    m = camera_info_msg(CameraIntrinsics.thesis_default(), "uav1/camera", NOW)
    k = list(m.k)
    k[0] = 0.0
    m.k = k
    return m


# kind -> (counter key, builder of the n-th bad message and the callback to call)
def _cases(node) -> dict[str, tuple[str, Callable[[int], None]]]:
    n = node

    return {
        "NaN in own odometry": ("odometry", lambda i: n._on_odometry(odometry(NOW, math.nan))),
        "Inf in a detection": ("detection", lambda i: n._on_detection(
            detection(NOW, math.inf))),
        "stamp from the future": ("odometry", lambda i: n._on_odometry(odometry(NOW + 5.0))),
        "stamp older than delayThreshold": ("detection", lambda i: n._on_detection(
            detection(NOW - 5.0))),
        "out of order": ("neighbour_odometry", lambda i: (
            n._on_neighbour_odometry("uav2", odometry(NOW - 0.01, 6.0)))),
        "unexpected frame_id": ("odometry", lambda i: n._on_odometry(
            odometry(NOW, frame="uav7/base_link"))),
        "pixel outside the image": ("detection", lambda i: n._on_detection(
            detection(NOW, 1500.0, -20.0))),
        "zero quaternion": ("odometry", lambda i: n._on_odometry(
            odometry(NOW, q=(0.0, 0.0, 0.0, 0.0)))),
        "camera_info with zero focal length": ("camera_info", lambda i: n._on_camera_info(
            bad_camera_info())),
        "implausible value (1e9 m)": ("odometry", lambda i: n._on_odometry(
            odometry(NOW, 1e9))),
        "NaN in a shared velocity": ("predicted_velocity", lambda i: n._on_neighbour_velocity(
            "uav3", velocity(NOW, math.nan))),
        "outlier detection (random pixel)": ("outlier", lambda i: n._on_detection(
            detection(NOW, 5.0 + 11 * (i % 100), 5.0))),
    }


def sim_time_follower(ctx: Context):
    """A mixing-law FollowerNode ``/uav1`` in ``ctx`` whose ROS clock stands at ``NOW``
    (simulated time, nothing published on /clock): its callbacks and ``_tick`` can be
    driven by hand."""
    from ..nodes.follower_node import FollowerNode

    node = FollowerNode(context=ctx, namespace="/uav1", parameter_overrides=[
        Parameter("use_sim_time", value=True), Parameter("algorithm", value="mixing")])
    ts = TimeSource()
    ts.attach_clock(node.get_clock())
    ts.ros_time_is_active = True
    node.get_clock().set_ros_time_override(
        Time(seconds=NOW, clock_type=node.get_clock().clock_type))
    return node


def run_bad_inputs(count: int = 100, domain_id: int | None = None) -> list[dict]:
    """Try every bad-input kind ``count`` times on a follower node; one row per kind."""
    ctx = Context()
    rclpy.init(context=ctx, domain_id=domain_id if domain_id is not None else int(
        os.environ.get("ROS_DOMAIN_ID", "0")))
    rows = []
    try:
        node = sim_time_follower(ctx)
        for kind, (key, feed) in _cases(node).items():
            before = node.inputs.rejected[key]
            raised = 0
            published = 0
            for i in range(count):
                # a good state around each bad message
                node._on_odometry(odometry(NOW))
                node._on_neighbour_odometry("uav2", odometry(NOW, 6.0))
                node._on_neighbour_odometry("uav3", odometry(NOW, -6.0))
                node._on_detection(detection(NOW))
                node._tick()  # a good tick first: the filters and the gate have a history
                try:
                    feed(i)
                except Exception:  # noqa: BLE001 - counting what must never happen
                    raised += 1
                node._tick()
                out = node.last_output
                if out is not None and all(math.isfinite(c) for c in out.setpoint):
                    published += 1
                node.core.reset()  # every case starts from the same state
                node.inputs.reset()
            rows.append({"kind": kind, "tried": count,
                         "dropped": node.inputs.rejected[key] - before, "counted_as": key,
                         "ticks_with_a_finite_setpoint": published, "exceptions": raised})
        node.destroy_node()
    finally:
        rclpy.shutdown(context=ctx)
    return rows


def markdown_table(rows: list[dict]) -> str:
    """The rows as a markdown table."""
    lines = ["| bad input | tried | dropped | counted as | ticks with a finite setpoint | "
             "exceptions |", "| --- | ---: | ---: | --- | ---: | ---: |"]
    for r in rows:
        lines.append(f"| {r['kind']} | {r['tried']} | {r['dropped']} | `{r['counted_as']}` | "
                     f"{r['ticks_with_a_finite_setpoint']} | {r['exceptions']} |")
    return "\n".join(lines)
