"""FFNode.publisher, the nodes' one publishing seam: rosbags messages sent as CDR bytes.

A plain rclpy subscriber (rclpy's message classes, no raw) must receive, field by field,
what the package's builders made, for every message type the nodes publish.
"""

import os
import time

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PointStamped, Pose, PoseArray, PoseStamped, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import CameraInfo, Image, Range
from std_msgs.msg import Header
from visualization_msgs.msg import Marker, MarkerArray

from formation_follower.core.camera.intrinsics import CameraIntrinsics
from formation_follower.nodes.camera_simulator_node import camera_info_msg
from formation_follower.nodes.common import DEFAULT_QOS, FFNode
from formation_follower.nodes.messages import (
    fill_odometry,
    new,
    point_msg,
    reference_msg,
    time_msg,
    velocity_msg,
)


def _built() -> dict:
    """type -> a message as the nodes build it, every field that they set not a default."""
    marker = new(Marker, ns="setpoint", id=2, type=Marker.ARROW, action=Marker.ADD,
                 header=new(Header, stamp=time_msg(3.0), frame_id="world"))
    marker.scale.x, marker.scale.y, marker.scale.z = 0.08, 0.15, 0.15
    marker.color.r, marker.color.g, marker.color.b, marker.color.a = 0.1, 0.8, 0.2, 1.0
    marker.points = [new(Point, x=1.0, y=2.0, z=3.0), new(Point, x=-1.0, y=0.5, z=7.0)]
    image = new(Image, height=2, width=3, encoding="mono8", step=3,
                data=np.arange(6, dtype=np.uint8))
    image.header.stamp = time_msg(4.5)
    status = new(DiagnosticStatus, name="uav1/follower/rejected", hardware_id="uav1",
                 level=ord(DiagnosticStatus.WARN), message="3 inputs dropped",
                 values=[new(KeyValue, key="odometry", value="3")])
    return {
        Odometry: fill_odometry(new(Odometry), 12.25, "world", "uav1/fcu", (1.0, -2.0, 3.5),
                                (0.0, 0.0, 0.6, 0.8), (0.1, 0.2, -0.3)),
        PoseStamped: reference_msg(1.04, "uav1/relative", (0.5, -0.25, 0.125), 0.3),
        TwistStamped: velocity_msg(1.08, "world", (0.7, -0.4)),
        PointStamped: point_msg(2.5, "uav1/camera", (640.5, 300.25, 0.0)),
        Header: new(Header, stamp=time_msg(7.0), frame_id="uav1/relative"),
        MarkerArray: new(MarkerArray, markers=[marker]),
        CameraInfo: camera_info_msg(CameraIntrinsics.thesis_default(), "uav1/camera", 3.5),
        Range: new(Range, radiation_type=Range.INFRARED, field_of_view=0.05, min_range=0.1,
                   max_range=100.0, range=6.75, header=new(Header, stamp=time_msg(0.5))),
        Image: image,
        PoseArray: new(PoseArray, poses=[new(Pose, position=new(Point, x=0.5, y=0.25, z=4.0))]),
        DiagnosticArray: new(DiagnosticArray, status=[status]),
    }


def _assert_same(got, built, path: str) -> None:
    """``got`` (rclpy's) equals ``built`` (rosbags') field by field."""
    for field, ftype in got.get_fields_and_field_types().items():
        a, b, where = getattr(got, field), getattr(built, field), f"{path}.{field}"
        if hasattr(a, "get_fields_and_field_types"):
            _assert_same(a, b, where)
        elif ftype.startswith("sequence<") and "/" in ftype:  # of messages
            assert len(a) == len(b), where
            for i, (x, y) in enumerate(zip(a, b, strict=True)):
                _assert_same(x, y, f"{where}[{i}]")
        elif ftype == "float":  # float32: what was built, rounded to float32
            assert a == np.float32(b), (where, a, b)
        elif ftype == "octet":  # a byte: rclpy bytes, rosbags int
            assert a == bytes([b]), (where, a, b)
        elif isinstance(a, str | bool | int | float):
            assert a == b, (where, a, b)
        else:  # numeric arrays and sequences
            assert np.array_equal(np.asarray(a), np.asarray(b)), (where, a, b)


def test_a_plain_rclpy_subscriber_receives_what_was_built():
    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    node = FFNode("publish_test", context=ctx, start_parameter_services=False)
    probe = rclpy.create_node("publish_probe", context=ctx, start_parameter_services=False)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    ex.add_node(probe)
    try:
        built = _built()
        got: dict[type, object] = {}
        pubs = {}
        for i, msg_type in enumerate(built):
            topic = f"/publish_seam/t{i}"
            probe.create_subscription(msg_type, topic,
                                      lambda m, k=msg_type: got.setdefault(k, m), DEFAULT_QOS)
            pubs[msg_type] = node.publisher(msg_type, topic, DEFAULT_QOS)
        deadline = time.monotonic() + 60.0
        while len(got) < len(built) and time.monotonic() < deadline:
            for msg_type, pub in pubs.items():
                if msg_type not in got and pub.get_subscription_count():
                    pub.publish(built[msg_type])
            ex.spin_once(timeout_sec=0.05)
        assert set(got) == set(built), f"not received: {set(built) - set(got)}"
        for msg_type, msg in got.items():
            assert isinstance(msg, msg_type)
            _assert_same(msg, built[msg_type], msg_type.__name__)
        # the builders' values, as a subscriber reads them
        odom = got[Odometry]
        assert (odom.header.stamp.sec, odom.header.stamp.nanosec) == (12, 250_000_000)
        assert odom.pose.pose.orientation.w == 0.8 and odom.twist.twist.linear.z == -0.3
        assert got[MarkerArray].markers[0].points[1].z == 7.0
        assert got[DiagnosticArray].status[0].level == DiagnosticStatus.WARN
    finally:
        ex.shutdown()
        node.destroy_node()
        probe.destroy_node()
        rclpy.shutdown(context=ctx)


def test_new_messages_take_rclpys_defaults():
    """``new(T)`` is ``T()`` of rclpy, serialized: zeros, empty, a Quaternion's w = 1."""
    from rclpy.serialization import deserialize_message

    from formation_follower.nodes.messages import encoder

    for msg_type in _built():
        assert deserialize_message(encoder(msg_type)(new(msg_type)), msg_type) == msg_type()
    assert new(Pose).orientation.w == 1.0


def test_rate_limit_lets_the_first_tick_of_each_slot_through():
    from formation_follower.nodes.common import RateLimit

    ticks = [k / 25.0 for k in range(1, 50)]  # 25 Hz ticks of 0.04 to 1.96 s
    limit = RateLimit(5.0)
    assert sum(limit(t) for t in ticks) == 10
    assert RateLimit(1.0)(0.04) and not any(RateLimit(0.0)(t) for t in ticks)
