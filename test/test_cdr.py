"""nodes/cdr.py: the CDR readers and writers against rclpy.serialization round trips.

rclpy (Fast CDR) leaves the alignment padding of a serialized message unset (whatever
the buffer held), the writers here write zeros. So a writer's bytes are compared
bit for bit with rclpy's bytes made canonical (deserialized and serialized again by
``rosbags``, which zeroes the padding), and with rclpy's own bytes everywhere but there.
"""

from __future__ import annotations

import math
import random
import struct

import pytest
from geometry_msgs.msg import PointStamped, PoseStamped, TwistStamped
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.typesys import Stores, get_typestore
from sensor_msgs.msg import Range

from formation_follower.nodes.cdr import (
    ODOMETRY,
    ODOMETRY_RUNS,
    POINT_STAMPED,
    POSE_STAMPED,
    RANGE,
    TWIST_STAMPED,
    CdrError,
    StampedReader,
    StampedWriter,
    header_stamp,
    odometry_cdr,
    odometry_fields,
    point_fields,
    pose_fields,
    range_fields,
    read_stamped,
    stamp_parts,
    twist_fields,
)
from formation_follower.nodes.common import (
    fill_odometry,
    reference_msg,
    reference_pose,
    stamp_seconds,
    time_msg,
    velocity_msg,
)

FRAMES = ["", "w", "ab", "abc", "world", "uav12/fcu", "map", "x" * 17, "kamera/ß"]
LENGTHS = ["x" * n for n in range(13)]  # every alignment of what follows a string
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
SETTINGS = settings(max_examples=150, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow])

# the fields after the header (and strings), as attribute paths, in CDR order
_XYZ, _XYZW = ("x", "y", "z"), ("x", "y", "z", "w")
PATHS = {
    Odometry: ([f"pose.pose.position.{c}" for c in _XYZ]
               + [f"pose.pose.orientation.{c}" for c in _XYZW]
               + [("pose.covariance", i) for i in range(36)]
               + [f"twist.twist.linear.{c}" for c in _XYZ]
               + [f"twist.twist.angular.{c}" for c in _XYZ]
               + [("twist.covariance", i) for i in range(36)]),
    PointStamped: [f"point.{c}" for c in _XYZ],
    PoseStamped: [f"pose.position.{c}" for c in _XYZ] + [f"pose.orientation.{c}"
                                                         for c in _XYZW],
    TwistStamped: [f"twist.linear.{c}" for c in _XYZ] + [f"twist.angular.{c}" for c in _XYZ],
    Range: ["radiation_type", "field_of_view", "min_range", "max_range", "range", "variance"],
}
LAYOUTS = {Odometry: ODOMETRY, PointStamped: POINT_STAMPED, PoseStamped: POSE_STAMPED,
           TwistStamped: TWIST_STAMPED, Range: RANGE}
# the writers as the nodes use them, and with every field
WRITERS = [(Odometry, ODOMETRY_RUNS), (Odometry, ((0, 85),)), (PointStamped, ((0, 2),)),
           (PointStamped, ((0, 3),)), (PoseStamped, ((0, 7),)), (TwistStamped, ((0, 2),)),
           (TwistStamped, ((0, 6),)), (Range, ((0, 5),)), (Range, ((0, 6),))]
WRITER_IDS = [f"{c.__name__}{list(r)}" for c, r in WRITERS]
READERS = {PointStamped: point_fields, PoseStamped: pose_fields, TwistStamped: twist_fields,
           Range: range_fields}


def odometry_pose(msg: Odometry) -> tuple[tuple, tuple, tuple]:
    """(position, quaternion xyzw, linear velocity) of an Odometry object: the oracle."""
    p, q, v = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist.linear
    return (p.x, p.y, p.z), (q.x, q.y, q.z, q.w), (v.x, v.y, v.z)


def _get(obj, path):
    if isinstance(path, tuple):
        return float(_get(obj, path[0])[path[1]])
    for part in path.split("."):
        obj = getattr(obj, part)
    return obj


def _set(msg, path, value) -> None:
    if isinstance(path, tuple):
        _get(msg, path[0])[path[1]] = value
        return
    head, _, attr = path.rpartition(".")
    setattr(_get(msg, head) if head else msg, attr, value)


def _indices(runs) -> list[int]:
    return [j for first, count in runs for j in range(first, first + count)]


def _message(cls, runs, values, sec: int, nanosec: int, frame: str, child: str = ""):
    """An rclpy message with the ``runs`` fields set to ``values``, the others zero."""
    m = cls()
    m.header.stamp.sec, m.header.stamp.nanosec = sec, nanosec
    m.header.frame_id = frame
    if cls is Odometry:
        m.child_frame_id = child
    for j, v in zip(_indices(runs), values, strict=True):
        _set(m, PATHS[cls][j], v)
    return m


def _canonical(raw: bytes, cls) -> bytes:
    """rclpy's bytes with zero padding: through rosbags' deserializer and serializer."""
    name = f"{cls.__module__.split('.')[0]}/msg/{cls.__name__}"
    return bytes(TYPESTORE.serialize_cdr(TYPESTORE.deserialize_cdr(raw, name), name))


def _bits(values) -> tuple:
    """Values as comparable bits (NaN == NaN, -0.0 != 0.0)."""
    return tuple(struct.pack("<d", v) if isinstance(v, float) else v for v in values)


def _assert_rclpy_bytes(ours: bytes, msg) -> None:
    ref = serialize_message(msg)
    assert ours == _canonical(ref, type(msg))  # bit for bit, padding zero
    assert len(ours) == len(ref)
    assert all(a == b or a == 0 for a, b in zip(ours, ref, strict=True))  # padding only
    back = deserialize_message(ours, type(msg))  # valid CDR for rclpy too
    assert _bits(_get(back, p) for p in PATHS[type(msg)]) == _bits(
        _get(deserialize_message(ref, type(msg)), p) for p in PATHS[type(msg)])


_text = st.text(st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"),
                max_size=14)
_value = {"d": st.floats(), "f": st.floats(width=32), "B": st.integers(0, 255)}


@st.composite
def _written(draw, case):
    cls, runs = case
    chars = LAYOUTS[cls].fields
    return [draw(_value[chars[j]]) for j in _indices(runs)]


# -- writers -------------------------------------------------------------------------
@pytest.mark.parametrize("case", WRITERS, ids=WRITER_IDS)
@SETTINGS
@given(data=st.data(), sec=st.integers(-2**31, 2**31 - 1), nanosec=st.integers(0, 2**32 - 1),
       frame=st.one_of(st.sampled_from(LENGTHS + FRAMES), _text), child=_text)
def test_writer_is_what_rclpy_serializes(case, data, sec, nanosec, frame, child):
    cls, runs = case
    values = data.draw(_written(case))
    strings = (frame, child) if cls is Odometry else (frame,)
    ours = StampedWriter(LAYOUTS[cls], runs, *strings).at(sec, nanosec, *values)
    _assert_rclpy_bytes(ours, _message(cls, runs, values, sec, nanosec, frame, child))


@pytest.mark.parametrize("case", WRITERS, ids=WRITER_IDS)
@pytest.mark.parametrize("frame", LENGTHS)
@pytest.mark.parametrize("special", [math.nan, math.inf, -math.inf, -0.0, 5e-324])
def test_writer_alignment_and_special_values(case, frame, special):
    cls, runs = case
    chars = LAYOUTS[cls].fields
    values = [7 if chars[j] == "B" else special if k % 2 else 1.25 + k
              for k, j in enumerate(_indices(runs))]
    for child in ("", "uav1/fcu", "abc"):
        w = StampedWriter(LAYOUTS[cls], runs, frame, child) if cls is Odometry else \
            StampedWriter(LAYOUTS[cls], runs, frame)
        ours = w(1797066023.002316166, *values)
        _assert_rclpy_bytes(ours, _message(cls, runs, values, *stamp_parts(1797066023.002316166),
                                           frame, child))
        if cls is not Odometry:
            break


@SETTINGS
@given(t=st.floats(0.0, 2**31 - 1))
@example(t=12.34)
@example(t=0.0)
@example(t=1797066023.9999999996)
def test_stamps_round_as_time_msg(t):
    want = time_msg(t)
    assert stamp_parts(t) == (want.sec, want.nanosec)
    raw = StampedWriter(POINT_STAMPED, ((0, 3),), "w")(t, 1.0, 2.0, 3.0)
    assert header_stamp(raw) == (want.sec, want.nanosec)


def test_writers_refuse_what_does_not_fit():
    w = StampedWriter(RANGE, ((0, 5),), "uav1/range")
    with pytest.raises(CdrError, match="expected 5"):
        w(1.0, 1, 0.05, 0.1, 100.0)  # a value short
    with pytest.raises(CdrError):
        w(1.0, 256, 0.05, 0.1, 100.0, 7.0)  # uint8
    with pytest.raises(CdrError):
        w(1.0, 1, 1e39, 0.1, 100.0, 7.0)  # beyond float32
    with pytest.raises(CdrError):
        w.at(2**31, 0, 1, 0.05, 0.1, 100.0, 7.0)  # int32 seconds
    with pytest.raises(ValueError):
        w(-1.0, 1, 0.05, 0.1, 100.0, 7.0)  # as rclpy.time.Time
    with pytest.raises(ValueError):
        StampedWriter(POINT_STAMPED, ((2, 2),), "w")  # no field 3
    with pytest.raises(ValueError):
        StampedWriter(ODOMETRY, ODOMETRY_RUNS, "world")  # child_frame_id missing


def test_the_nodes_helpers_and_the_writers_agree():
    """What the nodes publish now is what their message helpers built before."""
    t, pos, quat, vel = 12.34, (1.5, -2.25, 7.0), (0.01, -0.02, 0.1, 0.995), (0.5, 0.1, -0.3)
    for frame, child in (("world", "uav1/fcu"), ("map", "x"), ("", "target"), ("abc", "")):
        _assert_rclpy_bytes(odometry_cdr(t, frame, child, pos, quat, vel),
                            fill_odometry(Odometry(), t, frame, child, pos, quat, vel))
    ref = StampedWriter(POSE_STAMPED, ((0, 7),), "uav1/relative")
    _assert_rclpy_bytes(ref(t, *reference_pose((0.3, -0.2, 0.0), 0.01)),
                        reference_msg(t, "uav1/relative", (0.3, -0.2, 0.0), 0.01))
    vel_w = StampedWriter(TWIST_STAMPED, ((0, 2),), "world")
    _assert_rclpy_bytes(vel_w(t, 0.8, -0.0), velocity_msg(t, "world", (0.8, -0.0)))


def test_range_layout_by_hand():
    """uint8 after the string, then the float32s aligned to 4 (little-endian XCDR1)."""
    raw = StampedWriter(RANGE, ((0, 5),), "uav1/range")(3.5, 1, 0.05, 0.1, 100.0, 7.0)
    frame = b"uav1/range\x00"  # 11 bytes: 16 + 11 = 27, radiation_type at 27, floats at 28
    assert raw == (b"\x00\x01\x00\x00" + struct.pack("<iII", 3, 500_000_000, 11) + frame
                   + b"\x01" + struct.pack("<5f", 0.05, 0.1, 100.0, 7.0, 0.0))


# -- readers -------------------------------------------------------------------------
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


@pytest.mark.parametrize("frame", FRAMES + LENGTHS)
@pytest.mark.parametrize("child", FRAMES[:6])
def test_odometry_matches_rclpy(frame, child):
    rng = random.Random(hash((frame, child)) & 0xFFFF)
    for _ in range(10):
        m = _odometry(rng, frame, child)
        raw = serialize_message(m)
        want = (stamp_seconds(m.header.stamp), m.header.frame_id, *odometry_pose(m))
        assert odometry_fields(raw) == want  # bit for bit
        assert odometry_fields(m) == want
        assert odometry_fields(memoryview(raw)) == want
        assert odometry_fields(bytearray(raw)) == want


def test_special_values_pass_through():
    m = _odometry(random.Random(1), "world", "uav1/fcu")
    m.pose.pose.position.x, m.pose.pose.position.y = math.nan, math.inf
    m.twist.twist.linear.z = -0.0
    _, _, pos, _, vel = odometry_fields(serialize_message(m))
    assert math.isnan(pos[0]) and pos[1] == math.inf
    assert math.copysign(1.0, vel[2]) == -1.0


@pytest.mark.parametrize("cls", sorted(READERS, key=lambda c: c.__name__))
@SETTINGS
@given(data=st.data(), sec=st.integers(-2**31, 2**31 - 1), nanosec=st.integers(0, 10**9 - 1),
       frame=st.one_of(st.sampled_from(LENGTHS + FRAMES), _text))
def test_readers_match_the_deserialized_message(cls, data, sec, nanosec, frame):
    runs = ((0, len(PATHS[cls])),)
    values = data.draw(_written((cls, runs)))
    m = _message(cls, runs, values, sec, nanosec, frame)
    raw = serialize_message(m)
    back = deserialize_message(raw, cls)  # float32 fields as rclpy rounds them
    want = (stamp_seconds(back.header.stamp), frame, _bits(_get(back, p) for p in PATHS[cls]))
    for buf in (raw, memoryview(raw), bytearray(raw), _canonical(raw, cls)):
        stamp, fid, got = READERS[cls](buf)
        assert (stamp, fid, _bits(got)) == want
    stamp, fid, got = READERS[cls](m)  # an object: its own values
    assert (stamp, fid, _bits(got)) == (want[0], frame, _bits(_get(m, p) for p in PATHS[cls]))
    assert header_stamp(raw) == header_stamp(m) == (sec, nanosec)


@pytest.mark.parametrize("cls, runs", [
    (PointStamped, ((0, 3),)), (PoseStamped, ((0, 3), (6, 1))), (TwistStamped, ((0, 2),))])
@pytest.mark.parametrize("frame", FRAMES)
def test_read_stamped_of_other_messages(cls, runs, frame):
    rng = random.Random(7)
    values = [rng.uniform(-5, 5) for _ in _indices(runs)]
    m = _message(cls, runs, values, 1797066023, 2316166, frame)
    stamp, fid, got = read_stamped(serialize_message(m), runs)
    assert (stamp, fid, got) == (stamp_seconds(m.header.stamp), frame, tuple(values))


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
    # Range BE: "abcd" + NUL ends at 21, radiation_type at 21, floats at 24
    rng = (b"\x00\x00\x00\x00" + struct.pack(">iII", 3, 500, 5) + b"abcd\x00" + b"\x02"
           + b"\x00\x00" + struct.pack(">5f", 0.5, 1.5, 2.5, 3.5, 4.5))
    assert range_fields(rng) == (3 + 500e-9, "abcd", (2, 0.5, 1.5, 2.5, 3.5, 4.5))
    # PointStamped XCDR2 BE: "ab" + NUL ends at 19, doubles at 20 (8-aligned would be 24)
    pt = (b"\x00\x06\x00\x00" + struct.pack(">iII", 3, 500, 3) + b"ab\x00" + b"\x00"
          + struct.pack(">3d", 1.0, -2.0, 3.0))
    assert point_fields(pt) == (3 + 500e-9, "ab", (1.0, -2.0, 3.0))


def test_unhandled_representation_falls_back_to_rclpy():
    """D_CDR2 (0x0009): not read here, deserialized by rclpy (a final type: as XCDR2)."""
    body = struct.pack("<iII", 7, 25, 4) + b"abc\x00" + struct.pack("<3d", 1.5, 0.0, -1.0)
    buf = b"\x00\x09\x00\x00" + body
    with pytest.raises(CdrError, match="representation"):
        StampedReader(POINT_STAMPED, ((0, 3),))(buf)
    assert point_fields(buf) == (7 + 25e-9, "abc", (1.5, 0.0, -1.0))


@pytest.mark.parametrize("cls", [Odometry, PointStamped, PoseStamped, TwistStamped, Range])
def test_truncated_buffers(cls):
    runs = ((0, len(PATHS[cls])),)
    read = StampedReader(LAYOUTS[cls], runs)
    public = READERS.get(cls, odometry_fields)
    values = [1 if c == "B" else 1.0 for c in LAYOUTS[cls].fields]
    m = _message(cls, runs, values, 5, 6, "uav3/camera", "uav3/fcu")
    raw = serialize_message(m)
    assert read(raw)[2] == tuple(_get(m, p) for p in PATHS[cls])
    # Odometry's reader stops after twist.linear: 3 + 36 doubles before the end
    fast_end = len(raw) - (8 * (3 + 36) if cls is Odometry else 0)
    for n in range(len(raw)):
        with pytest.raises(CdrError):
            read(raw[:n])
        try:  # the fast reader needs the bytes up to its last field only
            got = public(raw[:n])
        except CdrError as e:  # rclpy's error after the fallback, as a CdrError
            assert "not readable" in str(e) or "truncated" in str(e) or "representation" \
                in str(e), e
        else:
            assert got == public(raw) and n >= fast_end


def test_unhandled_buffers():
    raw = serialize_message(_odometry(random.Random(2), "world", "c"))
    with pytest.raises(CdrError, match="truncated"):
        read_stamped(raw[:100], ((0, 7), (43, 3)), 1)
    with pytest.raises(CdrError, match="representation"):
        read_stamped(b"\x00\x0b\x00\x00" + raw[4:], ((0, 3),))
    with pytest.raises(CdrError):
        read_stamped(b"", ((0, 3),))
    with pytest.raises(CdrError, match="truncated"):  # a length beyond the buffer
        read_stamped(raw[:12] + struct.pack("<I", 2**31) + raw[16:], ((0, 3),), 1)
    bad = bytearray(serialize_message(_message(PointStamped, ((0, 1),), [1.0], 1, 2, "ab")))
    bad[16] = 0xFF  # not UTF-8
    with pytest.raises(CdrError, match="UTF-8"):
        StampedReader(POINT_STAMPED, ((0, 3),))(bytes(bad))


# -- the recorder --------------------------------------------------------------------
def _fill_stream(m, rng) -> None:
    m.header.stamp.sec, m.header.stamp.nanosec = 17, 250
    m.header.frame_id = "w" * rng.randrange(0, 9)
    for p in PATHS[type(m)]:
        _set(m, p, rng.uniform(-3, 3))


def test_recorder_reads_streams_from_serialized_messages(tmp_path):
    """The recorder's raw subscriptions keep what stream_sample keeps of the objects,
    and the bag gets the bytes as they came."""
    import os

    import rclpy
    from rclpy.context import Context
    from rosbags.highlevel import AnyReader

    from formation_follower.nodes.recorder_node import (
        UAV_TOPICS,
        RecorderNode,
        stream_sample,
    )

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
                _fill_stream(m, rng)
            raw = serialize_message(m)
            node._on(f"/uav1/{suffix}", typename, kind, 1, raw)
            sent[kind] = (stamp_seconds(m.header.stamp), *stream_sample(kind, m)[1])
            assert stream_sample(kind, raw) == (sent[kind][0], sent[kind][1:])
        target = _odometry(rng, "world", "target")
        node._on_target(serialize_message(target))
        for kind, row in sent.items():
            assert node.streams.streams[(kind, 1)] == [row], kind
        p = target.pose.pose.position
        assert node.streams.target == [(stamp_seconds(target.header.stamp), p.x, p.y, p.z)]
        with pytest.raises(KeyError):
            stream_sample("range", Range())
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
