"""The pure helpers of scripts/bench_ros_floor.py (no DDS)."""

import importlib.util
import math
import struct
from pathlib import Path

import pytest
from nav_msgs.msg import Odometry
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message

from formation_follower.nodes.common import fill_odometry

_PATH = Path(__file__).resolve().parents[1] / "scripts" / "bench_ros_floor.py"
_spec = importlib.util.spec_from_file_location("bench_ros_floor", _PATH)
floor = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(floor)


def test_names_and_qos_labels():
    assert floor.typename(Odometry) == "nav_msgs/msg/Odometry"
    assert floor.short("nav_msgs/msg/Odometry") == "Odometry"
    assert floor.qos_label(QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT)) \
        == "BE5"
    assert floor.qos_label(QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                                      durability=DurabilityPolicy.TRANSIENT_LOCAL)) == "REL1+TL"


def test_median_us():
    assert floor.median_us([1000, 3000, 2000]) == 2.0
    assert floor.median_us([]) is None
    assert len(floor.samples(lambda: None, 7, 3)) == 7


@pytest.mark.parametrize("frame,child", [("world", "uav1/fcu"), ("map", "x"), ("", "target"),
                                         ("abc", "uav12/fcu"), ("world", "")])
def test_odometry_cdr_is_what_rclpy_serializes(frame, child):
    pos, quat, vel = (1.5, -2.25, 7.0), (0.01, -0.02, 0.1, 0.995), (0.5, 0.1, -0.3)
    t_ns = 12_340_000_001
    ref = serialize_message(fill_odometry(Odometry(), t_ns * 1e-9, frame, child, pos, quat,
                                          vel))
    got = floor.odometry_cdr(t_ns, frame.encode(), child.encode(), pos, quat, vel)
    assert len(got) == len(ref)
    back = deserialize_message(got, Odometry)
    assert (back.header.stamp.sec, back.header.stamp.nanosec) == (12, 340_000_001)
    assert (back.header.frame_id, back.child_frame_id) == (frame, child)
    p, q, v = back.pose.pose.position, back.pose.pose.orientation, back.twist.twist.linear
    assert (p.x, p.y, p.z) == pos and (q.x, q.y, q.z, q.w) == quat and (v.x, v.y, v.z) == vel
    # the same bytes but for the alignment padding (rclpy leaves it unset)
    n = len(frame) + 1
    pads = set(range(4 + 12 + n, 4 + 12 + n + (-(12 + n) % 4)))
    e2 = 12 + n + (-(12 + n) % 4) + 4 + len(child) + 1
    pads |= set(range(4 + e2, 4 + e2 + (-e2 % 8)))
    assert all(a == b for i, (a, b) in enumerate(zip(got, ref, strict=True)) if i not in pads)
    doubles = struct.unpack_from("<85d", got, len(got) - 85 * 8)
    assert math.fsum(abs(x) for x in doubles) == pytest.approx(
        sum(map(abs, pos + quat + vel)))


def test_transport_floor_sums_the_counts():
    counts = {"publications": {"A": 10, "B": 4}, "unmatched": {"B": 4},
              "takes": {("A", True): 30, ("C", False): 1}, "waits": 5, "timer_calls": 8}
    ops = {"A": {"pub0": 1.0, "pub1": 2.0, "take": 0.5},
           "B": {"pub0": 3.0, "pub1": 100.0, "take": 9.0}}
    got = floor.transport_floor(counts, ops, wait_us=10.0, timer_us=0.25)
    assert got["publish_s"] == pytest.approx((10 * 2.0 + 4 * 3.0) * 1e-6)
    assert got["take_s"] == pytest.approx(30 * 0.5 * 1e-6)
    assert got["wait_s"] == pytest.approx(50e-6)
    assert got["timer_s"] == pytest.approx(2e-6)
    assert got["total_s"] == pytest.approx(got["publish_s"] + got["take_s"] + got["wait_s"]
                                           + got["timer_s"])
    assert got["missing"] == ["C"]
