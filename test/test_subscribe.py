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

from formation_follower.core.camera.intrinsics import CameraIntrinsics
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


def test_one_sample_is_decoded_once_for_every_subscription_of_the_process(monkeypatch):
    """Two subscriptions handed the same bytes (DDS gives each its own copy) get one message
    object, decoded once; other bytes a new one; large messages (images) are not kept."""
    from formation_follower.nodes import messages
    from formation_follower.nodes.messages import encoder, shared_decode, typestore

    calls = []
    store = typestore()
    real = store.deserialize_cdr

    def counted(data, name):
        calls.append(name)
        return real(data, name)

    shared_decode.cache_clear()
    monkeypatch.setattr(store, "deserialize_cdr", counted)
    try:
        got: list = []

        def subscription():  # as FFNode.subscribe hands each decoded message on
            decode = shared_decode(type_name(Odometry))
            return lambda data: got.append(decode(data))

        follower, camera = subscription(), subscription()
        data = encoder(Odometry)(fill_odometry(new(Odometry), 1.5, "world", "uav1/fcu",
                                               (1.0, 2.0, 3.0), (0.0, 0.0, 0.0, 1.0),
                                               (0.5, 0.0, 0.0)))
        follower(data)
        camera(bytes(bytearray(data)))  # an equal copy, as DDS delivers it
        assert got[0] is got[1] and len(calls) == 1
        assert got[0].pose.pose.position.y == 2.0
        later = encoder(Odometry)(fill_odometry(new(Odometry), 1.51, "world", "uav1/fcu",
                                                (1.0, 2.0, 3.0), (0.0, 0.0, 0.0, 1.0),
                                                (0.5, 0.0, 0.0)))
        camera(later)
        assert got[2] is not got[0] and len(calls) == 2
        for k in range(messages.DECODED_KEPT):  # the oldest are let go
            camera(encoder(Odometry)(fill_odometry(new(Odometry), 2.0 + k, "world", "u",
                                                   (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0),
                                                   (0.0, 0.0, 0.0))))
        calls.clear()
        follower(data)
        assert calls == ["nav_msgs/msg/Odometry"] and got[-1] is not got[0]
        monkeypatch.setattr(messages, "DECODED_MAX_BYTES", 100)
        shared_decode.cache_clear()
        big, small = subscription(), subscription()
        calls.clear()
        big(data)
        small(data)
        assert len(calls) == 2 and got[-1] is not got[-2]  # larger than the limit: not kept
    finally:
        shared_decode.cache_clear()


def test_now_is_the_nodes_ros_time_with_and_without_use_sim_time():
    """``FFNode.now`` reads the system clock while ROS time is off (what rcl's ROS time then
    returns) and the simulated clock while ``use_sim_time`` is on, also after a change."""
    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    node = FFNode("now_test", context=ctx, start_parameter_services=False)
    try:
        clock = node.get_clock()
        before = clock.now().nanoseconds * 1e-9
        now = node.now()
        assert before <= now <= clock.now().nanoseconds * 1e-9
        assert abs(now - time.time()) < 1.0
        node.set_parameters([Parameter("use_sim_time", value=True)])
        clock.set_ros_time_override(Time(seconds=42, nanoseconds=500_000_000))
        assert node.now() == 42.5 and node.now_ns() == 42_500_000_000
        node.set_parameters([Parameter("use_sim_time", value=False)])
        assert abs(node.now() - time.time()) < 1.0
    finally:
        node.destroy_node()
        rclpy.shutdown(context=ctx)


def test_a_newest_subscription_decodes_only_the_last_message_when_taken(monkeypatch):
    """FFNode.subscribe_newest: of three messages come since the last take, the third is
    decoded (once) and handed out; a second take finds none."""
    from formation_follower.nodes.messages import shared_decode, typestore

    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    node = FFNode("newest_test", context=ctx, start_parameter_services=False)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    try:
        calls = []
        store = typestore()
        real = store.deserialize_cdr
        shared_decode.cache_clear()
        monkeypatch.setattr(store, "deserialize_cdr",
                            lambda data, name: calls.append(name) or real(data, name))
        feed = node.subscribe_newest(Odometry, "/newest/odometry", DEFAULT_QOS)
        pub = node.publisher(Odometry, "/newest/odometry", DEFAULT_QOS)
        _spin_until(ex, lambda: pub.get_subscription_count() == 1)
        for k in range(3):
            pub.publish(fill_odometry(new(Odometry), 1.0 + k, "world", "u", (k, 0.0, 0.0),
                                      (0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0)))
        _spin_until(ex, lambda: feed.data is not None and (
            real(feed.data, "nav_msgs/msg/Odometry").header.stamp.sec == 3))
        msg = feed.take()
        assert msg.header.stamp.sec == 3 and msg.pose.pose.position.x == 2.0
        assert calls == ["nav_msgs/msg/Odometry"]  # the first two never decoded
        assert feed.take() is None
    finally:
        shared_decode.cache_clear()
        ex.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=ctx)
