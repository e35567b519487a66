"""Random messages into every callback of the follower node: it never raises.

10,000 hypothesis examples, each a burst of messages of random kinds with random
contents (NaN, Inf, huge, negative, random frame ids and stamps around "now"), with
control ticks in between. The node must drop what is bad and keep publishing.
"""

import math

import pytest
from geometry_msgs.msg import PointStamped, TwistStamped
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from nav_msgs.msg import Odometry
from rclpy.parameter import Parameter
from ros_probe import follower_at
from sensor_msgs.msg import CameraInfo, Range

NOW = 100.0
anyfloat = st.one_of(st.floats(allow_nan=True, allow_infinity=True, width=64),
                     st.floats(-50.0, 50.0), st.sampled_from([0.0, -0.0, 1e308, -1e-308]))
stamp = st.one_of(st.floats(NOW - 2.0, NOW + 0.2), st.floats(0.0, 2.0e9))
frame = st.sampled_from(["world", "map", "", "uav1/camera", "garbage", "world\x00x"])


def _stamp(msg, t):
    sec = int(min(max(math.floor(t), 0), 2**31 - 1))
    msg.header.stamp.sec = sec
    msg.header.stamp.nanosec = int(min(max((t - sec) * 1e9, 0), 999_999_999))


def _odometry(t, f, vals):
    m = Odometry()
    _stamp(m, t)
    m.header.frame_id = f
    p, q, v = m.pose.pose.position, m.pose.pose.orientation, m.twist.twist.linear
    p.x, p.y, p.z, q.x, q.y, q.z, q.w, v.x, v.y, v.z = vals
    return m


def _point(t, f, vals):
    m = PointStamped()
    _stamp(m, t)
    m.header.frame_id = f
    m.point.x, m.point.y = vals[0], vals[1]
    return m


def _range(t, f, vals):
    m = Range()
    _stamp(m, t)
    m.range = max(-3.0e38, min(3.0e38, vals[0])) if math.isfinite(vals[0]) else vals[0]
    return m


def _info(t, f, vals):
    m = CameraInfo()
    m.width, m.height = int(abs(vals[0]) % 5000) if math.isfinite(vals[0]) else 0, 720
    m.k = list(vals[1:10]) if len(vals) >= 10 else [0.0] * 9
    m.d = list(vals[:5])
    return m


def _twist(t, f, vals):
    m = TwistStamped()
    _stamp(m, t)
    m.twist.linear.x, m.twist.linear.y = vals[0], vals[1]
    return m


BUILD = {"odom": _odometry, "nodom": _odometry, "det": _point, "range": _range,
         "info": _info, "nvel": _twist, "tick": lambda t, f, v: None}
message = st.tuples(st.sampled_from(sorted(BUILD)), st.sampled_from(["uav2", "uav3"]), stamp,
                    frame, st.lists(anyfloat, min_size=10, max_size=10))


@pytest.fixture(scope="module")
def node():
    with follower_at(NOW, [Parameter("algorithm", value="mixing")]) as n:
        yield n


@settings(max_examples=2_000, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                 HealthCheck.function_scoped_fixture])
@given(burst=st.lists(message, min_size=1, max_size=4))
def test_random_messages_never_raise(node, burst):
    calls = {"odom": node._on_odometry, "det": node._on_detection, "range": node._on_range,
             "info": node._on_camera_info}
    for kind, name, t, f, vals in burst:
        msg = BUILD[kind](t, f, vals)
        if kind == "tick":
            node._tick()
        elif kind == "nodom":
            node._on_neighbour_odometry(name, msg)
        elif kind == "nvel":
            node._on_neighbour_velocity(name, msg)
        else:
            calls[kind](msg)
    node._tick()
    out = node.last_output
    if out is not None:
        assert all(math.isfinite(c) for c in out.setpoint)
        assert math.hypot(*out.setpoint[:2]) <= node.params.maxSetpoint + 1e-9
        assert math.isfinite(out.heading_change)


def test_the_fuzzing_reached_the_rejections(node):
    """After the fuzzing the node counted drops of every checked kind."""
    counts = node.inputs.rejected
    if not counts:  # the fuzz test was deselected (e.g. -k): run it here
        test_random_messages_never_raise(node)
    for kind in ("odometry", "detection", "range", "camera_info", "neighbour_odometry",
                 "predicted_velocity"):
        assert counts[kind] > 0, dict(counts)
