"""The small CDR reader of nodes/cdr.py against rclpy.serialization round trips."""

from __future__ import annotations

import math
import random
import struct

import pytest
from geometry_msgs.msg import PointStamped, PoseStamped, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message

from formation_follower.nodes.cdr import CdrError, odometry_fields, read_stamped
from formation_follower.nodes.common import odometry_pose, stamp_seconds

FRAMES = ["", "w", "ab", "abc", "world", "uav12/fcu", "map", "x" * 17, "kamera/ß"]


def _odometry(rng: random.Random, frame: str, child: str) -> Odometry:
    m = Odometry()
    m.header.stamp.sec = rng.randrange(-2**31, 2**31)
    m.header.stamp.nanosec = rng.randrange(0, 10**9)
    m.header.frame_id, m.child_frame_id = frame, child
    p, q, v = m.pose.pose.position, m.pose.pose.orientation, m.twist.twist.linear
    p.x, p.y, p.z = (rng.uniform(-1e4, 1e4) for _ in range(3))
    q.x, q.y, q.z, q.w = (rng.uniform(-1, 1) for _ in range(4))
    v.x, v.y, v.z = (rng.uniform(-30, 30) for _ in range(3))
    m.twist.twist.angular.x = rng.uniform(-1, 1)
    m.pose.covariance = [rng.uniform(-1, 1) for _ in range(36)]
    m.twist.covariance = [rng.uniform(-1, 1) for _ in range(36)]
    return m


@pytest.mark.parametrize("frame", FRAMES)
@pytest.mark.parametrize("child", FRAMES[:6])
def test_odometry_matches_rclpy(frame, child):
    rng = random.Random(hash((frame, child)) & 0xFFFF)
    for _ in range(20):
        m = _odometry(rng, frame, child)
        raw = serialize_message(m)
        want = (stamp_seconds(m.header.stamp), m.header.frame_id, *odometry_pose(m))
        assert odometry_fields(raw) == want  # bit for bit
        assert odometry_fields(m) == want
        assert odometry_fields(memoryview(raw)) == want


def test_special_values_pass_through():
    m = _odometry(random.Random(1), "world", "uav1/fcu")
    m.pose.pose.position.x, m.pose.pose.position.y = math.nan, math.inf
    m.twist.twist.linear.z = -0.0
    _, _, pos, _, vel = odometry_fields(serialize_message(m))
    assert math.isnan(pos[0]) and pos[1] == math.inf
    assert math.copysign(1.0, vel[2]) == -1.0


def _point(m, r):
    m.point.x, m.point.y, m.point.z = r(), r(), r()
    return m.point.x, m.point.y, m.point.z


def _pose(m, r):
    p, q = m.pose.position, m.pose.orientation
    p.x, p.y, p.z, q.x, q.y, q.z, q.w = (r() for _ in range(7))
    return p.x, p.y, p.z, q.w


def _twist(m, r):
    m.twist.linear.x, m.twist.linear.y, m.twist.angular.z = r(), r(), r()
    return m.twist.linear.x, m.twist.linear.y


@pytest.mark.parametrize("cls, fill, runs", [
    (PointStamped, _point, ((0, 3),)),
    (PoseStamped, _pose, ((0, 3), (6, 1))),
    (TwistStamped, _twist, ((0, 2),)),
])
@pytest.mark.parametrize("frame", FRAMES)
def test_other_stamped_messages(cls, fill, runs, frame):
    rng = random.Random(7)
    m = cls()
    m.header.stamp.sec, m.header.stamp.nanosec = 1797066023, 2316166
    m.header.frame_id = frame
    want = fill(m, lambda: rng.uniform(-5, 5))
    stamp, fid, values = read_stamped(serialize_message(m), runs)
    assert (stamp, fid, values) == (stamp_seconds(m.header.stamp), frame, want)


def test_big_endian_and_xcdr2_layouts():
    """Written by hand: BE plain CDR (align 8) and LE XCDR2 (doubles aligned to 4)."""
    frame = b"world\x00"
    vals = tuple(float(i) + 0.5 for i in range(10))
    # big-endian XCDR1: header 4 + stamp 8 + len 4 + 6 = offset 22, child "" (len 1 +
    # NUL) at 24 -> 29, doubles at 4 + align8(25) = 36
    be = (b"\x00\x00\x00\x00" + struct.pack(">iiI", 3, 500, len(frame)) + frame
          + b"\x00\x00" + struct.pack(">I", 1) + b"\x00" + b"\x00" * 7
          + struct.pack(">7d", *vals[:7]) + b"\x00" * (36 * 8) + struct.pack(">3d", *vals[7:]))
    t, fid, pos, quat, vel = odometry_fields(be)
    assert (t, fid, pos + quat + vel) == (3 + 500e-9, "world", vals)
    # XCDR2 LE: doubles aligned to 4 -> at 4 + align4(25) = 32
    x2 = (b"\x00\x07\x00\x00" + struct.pack("<iiI", 3, 500, len(frame)) + frame
          + b"\x00\x00" + struct.pack("<I", 1) + b"\x00" + b"\x00" * 3
          + struct.pack("<7d", *vals[:7]) + b"\x00" * (36 * 8) + struct.pack("<3d", *vals[7:]))
    assert odometry_fields(x2)[2:] == (vals[:3], vals[3:7], vals[7:])


def test_unhandled_buffers():
    raw = serialize_message(_odometry(random.Random(2), "world", "c"))
    with pytest.raises(CdrError, match="truncated"):
        read_stamped(raw[:100], ((0, 7), (43, 3)), 1)
    with pytest.raises(CdrError, match="representation"):
        read_stamped(b"\x00\x0b\x00\x00" + raw[4:], ((0, 3),))
    with pytest.raises(CdrError):
        read_stamped(b"", ((0, 3),))


def test_recorder_reads_streams_from_serialized_messages(tmp_path):
    """The recorder's raw subscriptions keep what stream_values would keep, and the bag
    gets the bytes as they came."""
    import os

    import rclpy
    from rclpy.context import Context
    from rosbags.highlevel import AnyReader

    from formation_follower.nodes.recorder_node import UAV_TOPICS, RecorderNode, stream_values

    rng = random.Random(3)
    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    node = RecorderNode(size=1, out_dir=str(tmp_path), context=ctx)
    try:
        sent = {}
        for suffix, (cls, typename, _, kind) in UAV_TOPICS.items():
            if kind is None:
                continue
            m = _odometry(rng, "world", "uav1/fcu") if cls is Odometry else cls()
            if cls is not Odometry:
                m.header.stamp.sec, m.header.stamp.nanosec = 17, 250
                m.header.frame_id = "w" * rng.randrange(0, 9)
                fill = {PointStamped: _point, PoseStamped: _pose, TwistStamped: _twist}[cls]
                fill(m, lambda: rng.uniform(-3, 3))
            raw = serialize_message(m)
            node._on(f"/uav1/{suffix}", cls, typename, kind, 1, raw)
            sent[kind] = (stamp_seconds(m.header.stamp), *stream_values(kind, m))
        target = _odometry(rng, "world", "target")
        node._on_target(serialize_message(target))
        for kind, row in sent.items():
            assert node.streams.streams[(kind, 1)] == [row], kind
        p = target.pose.pose.position
        assert node.streams.target == [(stamp_seconds(target.header.stamp), p.x, p.y, p.z)]
        bag = node.close()
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    assert bag.stat().st_size > 0
    with AnyReader([tmp_path / "run"]) as reader:
        topics = {c.topic for c in reader.connections}
        for conn, _, data in reader.messages():
            reader.deserialize(data, conn.msgtype)  # every stored message reads back
    assert "/target/odometry" in topics and "/uav1/odometry" in topics
