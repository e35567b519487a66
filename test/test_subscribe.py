"""FFNode.subscribe, the nodes' one subscription seam: raw bytes decoded by rosbags."""

import os
import time

import numpy as np
import rclpy
from nav_msgs.msg import Odometry
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.time import Time
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo

from formation_follower.core.camera_intrinsics import CameraIntrinsics
from formation_follower.nodes.camera_simulator_node import camera_info_msg
from formation_follower.nodes.common import DEFAULT_QOS, FFNode
from formation_follower.nodes.messages import fill_odometry, new, type_name


def test_type_name_of_an_rclpy_message_class():
    assert type_name(Odometry) == "nav_msgs/msg/Odometry"
    assert type_name(CameraInfo) == "sensor_msgs/msg/CameraInfo"


def _spin_until(ex, done, timeout=30.0):
    deadline = time.monotonic() + timeout
    while not done() and time.monotonic() < deadline:
        ex.spin_once(timeout_sec=0.05)


def test_callbacks_take_decoded_messages_and_use_sim_time_still_works():
    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    node = FFNode("seam_test", context=ctx, start_parameter_services=False,
                  parameter_overrides=[Parameter("use_sim_time", value=True)])
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    try:
        got: dict[str, object] = {}
        node.subscribe(Odometry, "/seam/odometry", lambda m: got.setdefault("odom", m),
                       DEFAULT_QOS)
        node.subscribe(CameraInfo, "/seam/camera_info", lambda m: got.setdefault("info", m),
                       DEFAULT_QOS)
        pub_odom = node.publisher(Odometry, "/seam/odometry", DEFAULT_QOS)
        pub_info = node.publisher(CameraInfo, "/seam/camera_info", DEFAULT_QOS)
        pub_clock = node.create_publisher(Clock, "/clock", DEFAULT_QOS)
        intr = CameraIntrinsics.thesis_default()
        sent_odom = fill_odometry(new(Odometry), 12.25, "world", "uav1/fcu", (1.0, -2.0, 3.5),
                                  (0.0, 0.0, 0.6, 0.8), (0.1, 0.2, -0.3))
        deadline = time.monotonic() + 30.0
        while len(got) < 2 and time.monotonic() < deadline:
            pub_odom.publish(sent_odom)
            pub_info.publish(camera_info_msg(intr, "uav1/camera", 3.5))
            pub_clock.publish(Clock(clock=Time(seconds=42).to_msg()))
            ex.spin_once(timeout_sec=0.05)
        odom, info = got["odom"], got["info"]
        assert not isinstance(odom, Odometry | bytes)  # rosbags', not rclpy's
        assert (odom.header.stamp.sec, odom.header.stamp.nanosec) == (12, 250_000_000)
        assert odom.header.frame_id == "world" and odom.child_frame_id == "uav1/fcu"
        p, q, v = odom.pose.pose.position, odom.pose.pose.orientation, odom.twist.twist.linear
        assert (p.x, p.y, p.z, q.z, q.w, v.x, v.y, v.z) == (1.0, -2.0, 3.5, 0.6, 0.8, 0.1, 0.2,
                                                            -0.3)
        assert isinstance(info.k, np.ndarray) and np.array_equal(info.k, intr.K.ravel())
        assert (info.width, info.height) == (intr.width, intr.height)
        # rclpy's own /clock subscription (use_sim_time) still gets rclpy messages
        _spin_until(ex, lambda: node.now() == 42.0)
        assert node.now() == 42.0
    finally:
        ex.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=ctx)
