"""nodes/cdr_block.py: many buffers read as one array, against rclpy's deserializer.

The oracle is rclpy: each buffer is also deserialized into a message object and its
fields read by attribute. Offsets are checked against a second method, finding a marker
value's bytes in a serialized message.
"""

from __future__ import annotations

import math
import random
import struct

import numpy as np
import pytest
from geometry_msgs.msg import PointStamped, PoseStamped, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message

from formation_follower.nodes.cdr import (
    ODOMETRY,
    POINT_STAMPED,
    POSE_STAMPED,
    RANGE,
    TWIST_STAMPED,
    CdrError,
    odometry_position,
    point_fields,
)
from formation_follower.nodes.cdr_block import field_offsets, stamped_rows
from formation_follower.nodes.common import stamp_seconds
from formation_follower.nodes.recorder_node import DeferredStreams, stream_rows, stream_sample
from formation_follower.sim.recording import StreamRecorder

# the stream kinds the ros mode records, their message class and the oracle of one message
ORACLE = {
    "odometry": (Odometry, lambda m: (m.pose.pose.position.x, m.pose.pose.position.y,
                                      m.pose.pose.position.z)),
    "detection": (PointStamped, lambda m: (m.point.x, m.point.y, m.point.z)),
    "estimate": (PointStamped, lambda m: (m.point.x, m.point.y, m.point.z)),
    "reference": (PoseStamped, lambda m: (m.pose.position.x, m.pose.position.y,
                                          m.pose.position.z)),
    "velocity": (TwistStamped, lambda m: (m.twist.linear.x, m.twist.linear.y)),
}


def _random_message(cls, rng: random.Random, frame: str, special: bool = False):
    m = cls()
    m.header.stamp.sec = rng.randrange(-2**31, 2**31)
    m.header.stamp.nanosec = rng.randrange(0, 10**9)
    m.header.frame_id = frame
    values = [rng.uniform(-1e4, 1e4) for _ in range(10)]
    if special:
        values[rng.randrange(3)] = rng.choice([math.nan, math.inf, -math.inf, -0.0, 5e-324])
    if cls is Odometry:
        m.child_frame_id = "uav1/fcu"
        p, v = m.pose.pose.position, m.twist.twist.linear
        p.x, p.y, p.z, v.x, v.y, v.z = values[:6]
        m.pose.pose.orientation.w = 1.0
        m.pose.covariance = [rng.uniform(-1, 1) for _ in range(36)]
    elif cls is PointStamped:
        m.point.x, m.point.y, m.point.z = values[:3]
    elif cls is PoseStamped:
        p = m.pose.position
        p.x, p.y, p.z = values[:3]
        m.pose.orientation.z, m.pose.orientation.w = 0.6, 0.8
    else:
        m.twist.linear.x, m.twist.linear.y, m.twist.linear.z = values[:3]
        m.twist.angular.z = values[3]
    return m


def _oracle_rows(kind: str, bufs) -> np.ndarray:
    cls, values = ORACLE[kind]
    rows = []
    for b in bufs:
        m = deserialize_message(bytes(b), cls)
        rows.append((stamp_seconds(m.header.stamp), *values(m)))
    return np.array(rows, dtype=float)


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and a.tobytes() == b.tobytes()


@pytest.mark.parametrize("kind", sorted(ORACLE))
@pytest.mark.parametrize("frame", ["", "w", "abc", "world", "uav12/fcu", "x" * 11])
def test_block_is_the_deserialized_messages(kind, frame):
    rng = random.Random(hash((kind, frame)) & 0xFFFF)
    cls = ORACLE[kind][0]
    bufs = [serialize_message(_random_message(cls, rng, frame, special=k % 5 == 0))
            for k in range(40)]
    got = stream_rows(kind, bufs)
    assert _same_bits(got, _oracle_rows(kind, bufs))  # NaN, -0.0 and all: bit for bit
    # and the per-message reader the node used before gives the same rows
    one = np.array([(s, *v) for s, v in (stream_sample(kind, b) for b in bufs)])
    assert _same_bits(got, one)


def test_mixed_layouts_are_read_one_by_one():
    """Frame ids of different lengths, message objects and bytearrays in one stream."""
    rng = random.Random(5)
    msgs = [_random_message(Odometry, rng, f) for f in ["world", "map", "world", "w" * 9]]
    bufs = [serialize_message(m) for m in msgs]
    mixed = [bufs[0], bytearray(bufs[1]), msgs[2], bufs[3]]
    want = _oracle_rows("odometry", bufs)
    assert _same_bits(stream_rows("odometry", mixed), want)
    # same length, different frame ids: "abc" and "xyz"
    a, b = (_random_message(PointStamped, rng, f) for f in ("abc", "xyz"))
    rows = stream_rows("detection", [serialize_message(a), serialize_message(b)])
    assert _same_bits(rows, _oracle_rows("detection", [serialize_message(a),
                                                        serialize_message(b)]))
    assert stamped_rows(POINT_STAMPED, 0, 3, [], point_fields).shape == (0, 4)


def test_big_endian_block_and_a_bad_buffer():
    """Big-endian buffers written by hand (the layout of test_cdr), as a block; a
    truncated buffer among them raises the reader's CdrError."""
    def be(sec, x):  # "ab" + NUL ends at 19: doubles at 4 + align8(16) = 20
        return (b"\x00\x00\x00\x00" + struct.pack(">iII", sec, 250, 3) + b"ab\x00"
                + b"\x00" + struct.pack(">3d", x, -x, 2 * x))
    bufs = [be(s, 0.5 * s) for s in range(6)]
    rows = stream_rows("detection", bufs)
    want = np.array([(s + 250 * 1e-9, 0.5 * s, -0.5 * s, 1.0 * s) for s in range(6)])
    assert _same_bits(rows, want)
    with pytest.raises(CdrError):
        stream_rows("detection", bufs + [bufs[0][:20]])
    with pytest.raises(ValueError, match="outside"):
        stamped_rows(ODOMETRY, 0, 86, bufs, point_fields)
    with pytest.raises(ValueError, match="float64"):
        stamped_rows(RANGE, 0, 2, bufs, point_fields)


@pytest.mark.parametrize("layout, cls, field, path", [
    (ODOMETRY, Odometry, 0, "pose.pose.position.x"),
    (ODOMETRY, Odometry, 43, "twist.twist.linear.x"),
    (POINT_STAMPED, PointStamped, 2, "point.z"),
    (POSE_STAMPED, PoseStamped, 6, "pose.orientation.w"),
    (TWIST_STAMPED, TwistStamped, 1, "twist.linear.y")])
@pytest.mark.parametrize("frame", ["", "a", "ab", "abc", "abcd", "world"])
def test_offsets_where_rclpy_puts_the_field(layout, cls, field, path, frame):
    marker = 1234.5678125
    m = cls()
    m.header.frame_id = frame
    if cls is Odometry:
        m.child_frame_id = "c" * len(frame)
    obj = m
    *head, last = path.split(".")
    for part in head:
        obj = getattr(obj, part)
    setattr(obj, last, marker)
    raw = serialize_message(m)
    lengths = (len(frame) + 1,) + ((len(frame) + 1,) if cls is Odometry else ())
    assert field_offsets(layout, lengths, [field]) == [raw.index(struct.pack("<d", marker))]


def test_deferred_streams_match_samples_added_one_by_one():
    rng = random.Random(11)
    direct, deferred = StreamRecorder(2), DeferredStreams()
    for k in range(30):
        for kind in sorted(ORACLE):
            cls = ORACLE[kind][0]
            m = _random_message(cls, rng, "world")
            buf = serialize_message(m) if k % 7 else m  # some objects, as tests publish
            uav = 1 + k % 2
            deferred.add(kind, uav, buf)
            stamp, values = stream_sample(kind, buf)
            direct.add(kind, uav, stamp, *values)
        t = _random_message(Odometry, rng, "world")
        deferred.add("target", 0, serialize_message(t))
        stamp, pos = stream_sample("odometry", t)
        direct.add_target(stamp, *pos)
    into = deferred.into(StreamRecorder(2))
    assert not deferred.pending
    assert into.target == direct.target
    for kind in ORACLE:
        for uav in (1, 2):
            width = len(ORACLE[kind][1](ORACLE[kind][0]()))
            assert _same_bits(into.rows(kind, uav, width), direct.rows(kind, uav, width))


def test_position_reader_is_the_odometry_reader():
    rng = random.Random(2)
    for frame in ["", "world", "x" * 7]:
        m = _random_message(Odometry, rng, frame, special=True)
        raw = serialize_message(m)
        stamp, fid, pos = odometry_position(raw)
        p = m.pose.pose.position
        assert struct.pack("<3d", *pos) == struct.pack("<3d", p.x, p.y, p.z)
        assert (stamp, fid) == (stamp_seconds(m.header.stamp), frame)
        assert odometry_position(m)[2] == (p.x, p.y, p.z) or math.isnan(p.x + p.y + p.z)
