"""The pure helpers of scripts/bench_ros_floor.py (no DDS)."""

import importlib.util
from pathlib import Path

import pytest
from geometry_msgs.msg import PointStamped, PoseStamped, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import Range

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


def test_odometry_cdr_is_the_nodes_packer():
    """The script times the packer of nodes/cdr.py (tested in test_cdr.py)."""
    from formation_follower.nodes import cdr

    assert floor.odometry_cdr is cdr.odometry_cdr


def test_packers_give_the_builders_messages():
    """Each packed message is the message object built the nodes' old way, field for
    field (what the per-operation costs compare)."""
    build, pack = floor.builders(), floor.packers()
    classes = {"Odometry": Odometry, "PoseStamped": PoseStamped,
               "TwistStamped": TwistStamped, "PointStamped": PointStamped, "Range": Range}
    assert set(pack) == set(classes)
    for name, cls in classes.items():
        want = build[name](12.34)
        got = deserialize_message(pack[name](12.34), cls)
        if cls is Range:  # float32 fields: as the wire has them
            want = deserialize_message(serialize_message(want), cls)
        assert got == want, name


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


def test_roles_table_takes_the_ring_odometry_off_the_plain_run():
    """By hand: 1.86 s plain run minus 0.188 s of ring-odometry callbacks, over 0.271 s."""
    from ros_floor_tables import RING_ODOMETRY, roles_table

    row = {"N": 12, "duration": 10.0, "ros_s": 1.86, "lockstep_s": 0.271, "take_us": 1.7,
           "in_place": {"sub_cb_by_role": {RING_ODOMETRY: [48000, 0.188],
                                           "FollowerNode: own odometry": [12000, 0.086]}}}
    lines = roles_table([row]).splitlines()
    ring = next(line for line in lines if RING_ODOMETRY in line)
    cells = [c.strip() for c in ring.strip("|").split("|")]
    # and without 48000 takes at 1.7 us: 1.672 - 0.0816 = 1.5904 s, 5.87x
    assert cells == ["12", RING_ODOMETRY, "4800", "0.188", "3.9", "1.86", "1.67", "6.2",
                     "1.59", "5.9"]
    own = next(line for line in lines if "own odometry" in line)
    assert [c.strip() for c in own.strip("|").split("|")][2:5] == ["1200", "0.086", "7.2"]
    assert lines.index(ring) < lines.index(own)  # the dearest role first
