"""Late peer states (issue 16): older than delayThreshold on arrival, used when newer.

A state that is merely old is still the best knowledge of that peer for collision
avoidance; it is kept (counted as ``peer_state_late``) when it is newer than the one
held, while a bad one (NaN, implausible, from the future, out of order) is dropped as
before (``peer_state``). The expected setpoints are worked out by hand below.
"""

import math
import os

import pytest

from formation_follower.core.avoidance.avoid import AvoidanceSettings, avoid
from formation_follower.core.avoidance.peers import LATE, PeerBuffer
from formation_follower.core.params.follower_params import make_params

P = make_params({})  # the shipped avoidance defaults: radius 2 m, margin 0.25 m, ...
KEYS = P.subset(AvoidanceSettings)


def test_defaults_the_hand_numbers_below_assume():
    assert (P.collisionRadius, P.avoidanceMargin, P.peerTimeout, P.peerMarginMax,
            P.avoidanceRightShift, P.avoidanceHeldShift, P.delayThreshold) == (
                2.0, 0.25, 0.5, 0.5, 0.2, 1.0, 0.8)


def test_a_late_state_newer_than_the_held_one_reaches_avoid():
    buf = PeerBuffer({"uav2": 2}, delay_threshold=0.8)
    assert buf.add("uav2", 1.0, 1.0, (40.0, 0.0), (0.0, 0.0)) is None and buf.late is None
    # at t = 10 s a state stamped 8 s arrives (2 s old): the peer is 4 m east of the UAV
    assert buf.add("uav2", 8.0, 10.0, (4.0, 0.0), (1.0, 0.0)) is None
    assert "2.000 s old" in buf.late
    (peer,) = buf.states(10.0)
    assert (peer.stamp, peer.position) == (8.0, (4.0, 0.0))
    # held (2 s > peerTimeout): at (4, 0), not predicted; margin capped at 0.5 m; the UAV
    # keeps the whole distance: x . (1, 0) <= 4 - (2 x 1.25 + 0.5) = 1 m
    # the 2 m setpoint east at 4 m/s: its horizon segment is 1 + 16 / 4 = 5 m, the whole
    # setpoint; projected to (1, 0), then slid along the boundary by avoidanceHeldShift
    # (1) x the 1 m cut off, to the right (south: the goal is straight behind the peer)
    out, changed = avoid((2.0, 0.0), (0.0, 0.0), 1, buf.states(10.0), 10.0, KEYS, speed=4.0)
    assert changed and out == pytest.approx((1.0, -1.0), abs=1e-12)
    # with the state it held (at 40 m) the setpoint would have been left alone
    old = PeerBuffer({"uav2": 2}, delay_threshold=0.8)
    old.add("uav2", 1.0, 1.0, (40.0, 0.0), (0.0, 0.0))
    assert avoid((2.0, 0.0), (0.0, 0.0), 1, old.states(10.0), 10.0, KEYS, speed=4.0) == (
        (2.0, 0.0), False)
    assert buf.rejected == {LATE: 1}


def test_a_late_first_state_is_used_and_a_late_state_is_held_like_any():
    buf = PeerBuffer({"uav3": 3}, delay_threshold=0.8, hold=0.03)
    assert buf.add("uav3", 5.0, 7.0, (1.0, 1.0), (0.0, 0.0)) is None and buf.late
    assert buf.states(7.02) == ()  # the simulated latency applies to it as well
    assert buf.states(7.03)[0].position == (1.0, 1.0)
    assert buf.rejected[LATE] == 1 and buf.rejected["peer_state"] == 0


def test_bad_and_out_of_order_late_states_are_still_dropped():
    buf = PeerBuffer({"uav2": 2}, delay_threshold=0.8)
    buf.add("uav2", 8.0, 10.0, (4.0, 0.0), (0.0, 0.0))  # late, used
    # older than the one held (and late): out of order, dropped, the held one stays
    why = buf.add("uav2", 7.5, 10.1, (0.5, 0.0), (0.0, 0.0))
    assert "out of order" in why and buf.late is None
    assert buf.states(10.1)[0].stamp == 8.0
    assert "NaN" in buf.add("uav2", 9.0, 10.2, (math.nan, 0.0), (0.0, 0.0))
    assert "beyond" in buf.add("uav2", 9.0, 10.2, (2e6, 0.0), (0.0, 0.0))
    assert "future" in buf.add("uav2", 11.0, 10.2, (1.0, 0.0), (0.0, 0.0))
    assert "not an avoided peer" in buf.add("uav9", 9.0, 10.2, (1.0, 0.0), (0.0, 0.0))
    assert buf.states(10.2)[0].stamp == 8.0
    # on time again: used, not late
    assert buf.add("uav2", 10.2, 10.25, (3.0, 0.0), (0.0, 0.0)) is None and buf.late is None
    assert buf.rejected == {LATE: 1, "peer_state": 5}


def test_the_follower_node_uses_and_counts_a_late_peer_state():
    import rclpy
    from rclpy.context import Context

    from formation_follower.tools.bad_inputs import NOW, odometry, sim_time_follower

    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    try:
        node = sim_time_follower(ctx)
        node._on_peer_state("uav2", odometry(NOW - 2.0, 1.0))  # 2 s old, 1 m east
        node._on_peer_state("uav2", odometry(NOW - 2.5, 1.0))  # out of order
        assert node.rejected[LATE] == 1 and node.rejected["peer_state"] == 1
        (peer,) = node.peers.states(NOW)
        assert (peer.stamp, peer.position) == (NOW - 2.0, (1.0, 0.0))
        node._on_odometry(odometry(NOW))  # own, at the origin: the peer is inside the radius
        node._tick()
        assert node.last_output.avoided
        assert node.last_output.setpoint[0] < -1.0  # pushed west, away from it
        node.destroy_node()
    finally:
        rclpy.shutdown(context=ctx)
