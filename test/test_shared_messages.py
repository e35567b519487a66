"""The nodes' callbacks leave the messages they are handed as they were.

``messages.shared_decode`` decodes a sample once per process and hands the same object to
every subscription of the process that takes it (one UAV's odometry: its follower, its
camera simulator, the neighbours' followers, ...). A callback that wrote into its message
would change what the callbacks after it read. Here one UAV's nodes (tracker, camera
simulator with rendering, follower, detector) are built in one context, on simulated
time, and every raw subscription callback is called with the bytes of one message of its
type, as the executor calls it (no DDS traffic: the callbacks are rclpy's
``Subscription.callback``, each the ``messages.decoder`` of ``FFNode.subscribe``); then
every timer callback runs once. The shared message must then still equal, bit for bit,
an independent decoding of the same bytes.
"""

from __future__ import annotations

import dataclasses
import os
import struct
from collections import defaultdict

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import PointStamped, PoseStamped, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.context import Context
from rclpy.parameter import Parameter
from rclpy.time import Time
from sensor_msgs.msg import CameraInfo, Image, Range
from trajectory_msgs.msg import MultiDOFJointTrajectory

from formation_follower.core.camera.intrinsics import CameraIntrinsics
from formation_follower.nodes.camera_simulator_node import CameraSimulatorNode, camera_info_msg
from formation_follower.nodes.detector_node import DetectorNode
from formation_follower.nodes.follower_node import FollowerNode
from formation_follower.nodes.messages import (
    DECODED_MAX_BYTES,
    SerializedPublisher,
    decodes_exactly,
    encoder,
    fill_odometry,
    new,
    point_msg,
    reference_msg,
    shared_decode,
    time_msg,
    trajectory_msg,
    type_name,
    typestore,
    velocity_msg,
)
from formation_follower.nodes.mpc_tracker_node import MpcTrackerNode

T = 10.0  # the simulated time of the nodes' clocks and the messages' stamps [s]
W, H = 64, 48  # a small camera: its images are among the shared (kept) messages


def _image():
    img = new(Image, height=H, width=W, encoding="mono8", step=W)
    img.header.stamp, img.header.frame_id = time_msg(T), "uav1/camera"
    img.data = np.full(W * H, 200, dtype=np.uint8)
    img.data[W * 20 + 30] = 0
    return img


def _messages() -> dict:
    """One message of each type the nodes subscribe to, valid for every subscriber."""
    k = CameraIntrinsics.thesis_default().K.ravel() / 20.0
    k[8] = 1.0
    small = CameraIntrinsics.from_camera_info(W, H, list(k), [0.01, -0.02, 0.001, 0.0, 0.0])
    rng = new(Range, radiation_type=Range.INFRARED, field_of_view=0.05, min_range=0.1,
              max_range=100.0, range=6.93)
    rng.header.stamp, rng.header.frame_id = time_msg(T), "uav1/range"
    return {
        Odometry: fill_odometry(new(Odometry), T, "world", "uav2/fcu", (1.25, -0.5, 7.1),
                                (0.0, 0.0, 0.28, 0.96), (0.4, -0.1, 0.02)),
        TwistStamped: velocity_msg(T, "world", (0.3, -0.2)),
        PointStamped: point_msg(T, "uav1/camera", (30.5, 20.25, 0.0)),
        Range: rng,
        CameraInfo: camera_info_msg(small, "uav1/camera", T),
        PoseStamped: reference_msg(T, "uav1/relative", (0.2, -0.1, 0.05), 0.03),
        MultiDOFJointTrajectory: trajectory_msg(T, "uav1/relative", (0.2, -0.1, 0.05), 0.03,
                                                (5.0, 0.5), (0.1, 1.4), 1.0),
        Image: _image(),
    }


def _assert_same(got, want, where: str) -> None:
    """``got`` equals ``want`` field by field: the same types, floats bit for bit, numpy
    arrays byte for byte."""
    assert type(got) is type(want), f"{where}: {type(got).__name__} != {type(want).__name__}"
    if dataclasses.is_dataclass(want):
        for f in dataclasses.fields(want):
            _assert_same(getattr(got, f.name), getattr(want, f.name), f"{where}.{f.name}")
    elif isinstance(want, np.ndarray):
        assert (got.dtype, got.shape) == (want.dtype, want.shape), where
        assert got.tobytes() == want.tobytes(), f"{where}: {got} != {want}"
    elif isinstance(want, list):
        assert len(got) == len(want), where
        for i, (g, w) in enumerate(zip(got, want, strict=True)):
            _assert_same(g, w, f"{where}[{i}]")
    elif isinstance(want, float):
        assert struct.pack("<d", got) == struct.pack("<d", want), f"{where}: {got!r} != {want!r}"
    else:
        assert got == want, f"{where}: {got!r} != {want!r}"


@pytest.fixture()
def stack():
    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    kw = {"context": ctx, "namespace": "/uav1", "qos_events": False,
          "start_parameter_services": False}
    sim = [Parameter("use_sim_time", value=True)]
    nodes = []
    try:
        nodes.append(MpcTrackerNode(parameter_overrides=sim, **kw))
        nodes.append(CameraSimulatorNode(parameter_overrides=sim + [
            Parameter("render", value=True), Parameter("neighbour_names", value=["uav2"])], **kw))
        nodes.append(FollowerNode(parameter_overrides=sim, **kw))
        nodes.append(DetectorNode(parameter_overrides=sim, **kw))
        for n in nodes:
            n.get_clock().set_ros_time_override(Time(seconds=T))
        yield nodes
    finally:
        for n in nodes:
            n.destroy_node()
        rclpy.shutdown(context=ctx)


def test_no_callback_changes_the_shared_message(stack):
    tracker, camera, follower, detector = stack
    msgs = _messages()
    subs = defaultdict(list)  # rclpy message class -> the raw subscriptions of the stack
    for n in stack:
        for s in n.subscriptions:
            if s.raw:  # every FFNode.subscribe; not rclpy's own /clock
                subs[s.msg_type].append(s)
    assert set(subs) == set(msgs)
    # the follower: own, 2 neighbours, 2 peers; the camera: own, the target, a drawn neighbour
    assert len(subs[Odometry]) == 8
    data = {t: encoder(t)(m) for t, m in msgs.items()}
    assert max(len(b) for b in data.values()) <= DECODED_MAX_BYTES  # all of them shared
    for t in (CameraInfo, *(t for t in msgs if t is not CameraInfo)):  # calibration first
        for s in subs[t]:
            s.callback(bytes(bytearray(data[t])))  # each its own copy of the bytes, as DDS
    # the callbacks took their messages (a dropped one may not have read them all) ...
    for n in stack:
        assert not any(n.rejected.values()), (n.get_name(), dict(n.rejected))
    assert follower.inputs.own is not None and follower.peers.states(T)
    # the camera keeps its own and the target's newest odometry, read at its frame
    assert camera.own_feed.data is not None and camera.target_feed.data is not None
    assert "uav2" in camera.others
    assert detector.pipeline is not None and tracker.loop.pending is not None
    for n in stack:  # ... then every timer ran once on what they kept ...
        for timer in n.timers:
            timer.callback()
    assert follower.last_output is not None
    assert camera.own is not None and camera.target is not None
    # ... and the messages are as decoded
    for t, raw in data.items():
        name = type_name(t)
        shared = shared_decode(name)(raw)
        assert shared is shared_decode(name)(bytes(bytearray(raw)))  # still the kept one
        _assert_same(shared, typestore().deserialize_cdr(raw, name), name)
        assert encoder(t)(shared) == raw, name


def test_what_a_sharing_publisher_keeps_is_what_its_bytes_decode_to(stack, monkeypatch):
    """The tracker's odometry and the follower's reference are kept for the subscriptions
    of their process as published (``shares``): handed out for an equal copy of the bytes
    sent without a decode, each equals, type for type and bit for bit, an independent
    decoding of them. So do a trajectory point and a detection built from numpy values
    (the follower's, whose publisher is off without the feed-forward, and the camera's)."""
    follower = stack[2]
    sent: dict[str, list[bytes]] = defaultdict(list)
    for n in stack:
        for pub in n.publishers:
            pub.publish = lambda data, _topic=pub.topic_name: sent[_topic].append(data)
    msgs = _messages()
    for s in (s for n in stack for s in n.subscriptions):
        if s.msg_type in (Odometry, CameraInfo):  # own and the target's pose, calibration
            s.callback(bytes(bytearray(encoder(s.msg_type)(msgs[s.msg_type]))))
    shared = {"/uav1/odometry": Odometry, "/uav1/reference": PoseStamped}
    decoded: list[str] = []
    for t in shared.values():
        decoder = shared_decode(type_name(t))
        monkeypatch.setattr(decoder, "deserialize",
                            lambda data, name, _real=decoder.deserialize: (
                                decoded.append(name) or _real(data, name)))
    for n in stack:
        for timer in n.timers:
            timer.callback()
    for topic, t in shared.items():
        assert sent[topic], f"{topic}: nothing published"
        name = type_name(t)
        for data in sent[topic]:
            kept = shared_decode(name)(bytes(bytearray(data)))
            _assert_same(kept, typestore().deserialize_cdr(data, name), topic)
    assert decoded == []  # every one of them kept as published
    assert follower.pub_traj is None
    built = {MultiDOFJointTrajectory: trajectory_msg(
        T, "uav1/relative", np.array([0.2, -0.1, 0.05]), np.float64(0.03),
        np.array([5.0, 0.5]), np.array([0.1, 1.4]), np.float64(1.0)),
        PointStamped: point_msg(T, "uav1/camera", (np.float64(30.5), np.float64(20.25), 0.0))}
    for t, msg in built.items():
        _assert_same(msg, typestore().deserialize_cdr(encoder(t)(msg), type_name(t)),
                     type_name(t))


def test_a_type_with_float32_fields_cannot_be_shared():
    """Range (float32 fields, stored rounded) decodes to other values than a message built
    with float fields holds: its publisher cannot share; Odometry, CameraInfo can."""

    class Sent:
        topic_name = "/t"

        def publish(self, data) -> None:
            pass

    assert not decodes_exactly("sensor_msgs/msg/Range")
    assert decodes_exactly("nav_msgs/msg/Odometry") and decodes_exactly(
        "sensor_msgs/msg/CameraInfo")
    with pytest.raises(ValueError, match="float32"):
        SerializedPublisher(Sent(), Range, shares=True)
    rng = _messages()[Range]
    data = encoder(Range)(rng)
    assert typestore().deserialize_cdr(data, "sensor_msgs/msg/Range").range != rng.range
    pub = SerializedPublisher(Sent(), Odometry, shares=True)
    odom = _messages()[Odometry]
    pub.publish(odom)
    assert shared_decode("nav_msgs/msg/Odometry")(encoder(Odometry)(odom)) is odom
