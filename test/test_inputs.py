"""InputBuffer (core/inputs.py): validation on arrival, ageing, ring closing."""

from __future__ import annotations

import math

import pytest

from formation_follower.core.follower_io import FollowerInputs
from formation_follower.core.inputs import InputBuffer

NAN, INF = float("nan"), float("inf")
Q0 = (0.0, 0.0, 0.0, 1.0)
# yaw of pi/2: q = (0, 0, sin(pi/4), cos(pi/4))
Q_YAW90 = (0.0, 0.0, math.sqrt(0.5), math.sqrt(0.5))


def buf(**kw) -> InputBuffer:
    kw.setdefault("delay_threshold", 0.8)
    return InputBuffer(**kw)


def with_own(b: InputBuffer, t: float, pos=(1.0, 2.0, 7.0), quat=Q0, vel=(0.1, -0.2, 0.0)):
    assert b.add_odometry(t, t, pos, quat, vel) is None
    return b


# --------------------------------------------------------------------------- drops
@pytest.mark.parametrize("call, kind", [
    (lambda b: b.add_odometry(1.0, 1.0, (NAN, 0.0, 7.0), Q0, (0.0, 0.0, 0.0)), "odometry"),
    (lambda b: b.add_odometry(1.0, 1.0, (0.0, 0.0, 7.0), (0.0, INF, 0.0, 1.0),
                              (0.0, 0.0, 0.0)), "odometry"),
    (lambda b: b.add_odometry(1.0, 1.0, (0.0, 0.0, 7.0), Q0, (0.0, -INF, 0.0)), "odometry"),
    (lambda b: b.add_odometry(NAN, 1.0, (0.0, 0.0, 7.0), Q0, (0.0, 0.0, 0.0)), "odometry"),
    (lambda b: b.add_detection(1.0, 1.0, NAN, 300.0), "detection"),
    (lambda b: b.add_detection(1.0, 1.0, 300.0, INF), "detection"),
    (lambda b: b.add_height(1.0, 1.0, NAN), "range"),
    (lambda b: b.add_neighbour_odometry("uav2", 1.0, 1.0, (INF, 0.0, 7.0)),
     "neighbour_odometry"),
    (lambda b: b.add_neighbour_velocity("uav2", 1.0, 1.0, (0.0, NAN)), "predicted_velocity"),
])
def test_nan_inf_dropped_and_counted(call, kind):
    b = buf()
    why = call(b)
    assert why is not None and "NaN or Inf" in why
    assert b.rejected == {kind: 1}
    assert b.last_reason == why


def test_future_stamp_dropped():
    b = buf()
    assert "future" in b.add_detection(10.2, 10.0, 300.0, 300.0)
    # within the 50 ms clock-skew tolerance it is accepted
    assert b.add_detection(10.04, 10.0, 300.0, 300.0) is None
    assert "future" in b.add_neighbour_odometry("uav2", 11.0, 10.0, (0.0, 0.0, 7.0))
    assert b.rejected == {"detection": 1, "neighbour_odometry": 1}


def test_old_stamp_dropped():
    b = buf(delay_threshold=0.5)
    assert "older than delayThreshold" in b.add_detection(9.4, 10.0, 300.0, 300.0)
    assert "older than delayThreshold" in b.add_height(9.0, 10.0, 7.0)
    assert b.add_height(9.6, 10.0, 7.0) is None
    assert b.rejected == {"detection": 1, "range": 1}


def test_out_of_order_dropped():
    b = buf()
    assert b.add_neighbour_velocity("uav2", 10.0, 10.0, (1.0, 0.0)) is None
    why = b.add_neighbour_velocity("uav2", 9.9, 10.05, (2.0, 0.0))
    assert "out of order" in why
    assert b.vel["uav2"].value == (1.0, 0.0)  # the newer sample is kept
    # another neighbour's stream is independent
    assert b.add_neighbour_velocity("uav3", 9.9, 10.05, (2.0, 0.0)) is None
    # own odometry too
    with_own(b, 10.0)
    assert "out of order" in b.add_odometry(9.95, 10.0, (0.0, 0.0, 7.0), Q0, (0.0, 0.0, 0.0))
    assert b.rejected == {"predicted_velocity": 1, "odometry": 1}


def test_zero_quaternion_dropped():
    b = buf()
    why = b.add_odometry(1.0, 1.0, (0.0, 0.0, 7.0), (0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    assert why == "zero quaternion"
    assert b.rejected == {"odometry": 1} and b.own is None


@pytest.mark.parametrize("u, v", [(-0.5, 300.0), (1280.0, 300.0), (300.0, -1.0),
                                  (300.0, 720.0), (5000.0, 5000.0)])
def test_pixel_outside_the_image_dropped(u, v):
    b = buf()
    assert "outside" in b.add_detection(1.0, 1.0, u, v)
    assert b.rejected == {"detection": 1} and b.detection is None


def test_pixel_outside_a_smaller_image_dropped():
    b = buf(image_size=(640, 480))
    assert b.add_detection(1.0, 1.0, 639.5, 479.5) is None
    assert "outside" in b.add_detection(1.1, 1.1, 700.0, 100.0)


@pytest.mark.parametrize("h", [0.0, -1.0])
def test_non_positive_range_dropped(h):
    b = buf()
    assert "not positive" in b.add_height(1.0, 1.0, h)
    assert b.rejected == {"range": 1} and b.height is None


def test_counts_accumulate_by_kind():
    b = buf()
    b.add_detection(1.0, 1.0, NAN, 0.0)
    b.add_detection(1.0, 1.0, -5.0, 0.0)
    b.add_height(1.0, 1.0, -2.0)
    b.add_odometry(1.0, 1.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    assert b.rejected == {"detection": 2, "range": 1, "odometry": 1}


def test_implausible_values_dropped():
    b = buf()
    assert "plausible" in b.add_neighbour_odometry("uav2", 1.0, 1.0, (2e6, 0.0, 7.0))
    assert "plausible" in b.add_neighbour_velocity("uav2", 1.0, 1.0, (0.0, -5e6))
    assert b.rejected == {"neighbour_odometry": 1, "predicted_velocity": 1}


# --------------------------------------------------------------------------- assemble
def test_assemble_needs_own_odometry():
    b = buf()
    b.add_detection(1.0, 1.0, 300.0, 200.0)
    b.add_neighbour_odometry("uav2", 1.0, 1.0, (5.0, 0.0, 7.0))
    assert b.assemble(1.0) is None
    with_own(b, 1.0)
    assert isinstance(b.assemble(1.0), FollowerInputs)
    assert b.assemble(1.0 + 0.81) is None  # own odometry stale after delayThreshold


def test_assemble_fields():
    b = buf(left_ring=("uav3",), right_ring=("uav2",))
    with_own(b, 2.0, pos=(1.0, 2.0, 7.0), quat=Q_YAW90, vel=(0.3, -0.1, 0.05))
    b.add_detection(2.0, 2.0, 700.0, 100.0)
    b.add_height(2.0, 2.0, 6.5)
    b.add_neighbour_odometry("uav3", 2.0, 2.0, (4.0, 7.0, 7.5))
    b.add_neighbour_odometry("uav2", 2.0, 2.0, (6.0, -1.0, 7.0))
    b.add_neighbour_velocity("uav3", 2.0, 2.0, (0.5, 0.25))
    inp = b.assemble(2.02)
    assert inp.t == 2.02
    assert inp.position == (1.0, 2.0, 7.0)
    assert inp.yaw == pytest.approx(math.pi / 2) and inp.roll == pytest.approx(0.0)
    assert inp.pixel == (700.0, 100.0) and inp.height == 6.5
    assert inp.velocity == (0.3, -0.1)
    assert inp.left.rel == pytest.approx((3.0, 5.0, 0.5))  # relative, world axes
    assert inp.left.predicted_velocity == (0.5, 0.25)
    assert inp.right.rel == pytest.approx((5.0, -3.0, 0.0))
    assert inp.right.predicted_velocity is None  # never received


def test_detection_timeout():
    b = buf(detection_timeout=0.1)
    with_own(b, 1.0)
    b.add_detection(1.0, 1.0, 300.0, 200.0)
    with_own(b, 1.08)
    assert b.assemble(1.08).pixel == (300.0, 200.0)
    with_own(b, 1.15)
    assert b.assemble(1.15).pixel is None  # 0.15 s old: not seen any more
    b.add_detection(1.15, 1.15, 310.0, 210.0)
    assert b.assemble(1.15).pixel == (310.0, 210.0)


def test_stale_height_is_none():
    b = buf(delay_threshold=0.5)
    with_own(b, 1.0)
    b.add_height(1.0, 1.0, 7.0)
    with_own(b, 1.4)
    assert b.assemble(1.4).height == 7.0
    with_own(b, 1.6)
    assert b.assemble(1.6).height is None


def test_stale_predicted_velocity_is_none():
    b = buf(left_ring=("uav3",), right_ring=("uav2",))
    with_own(b, 1.0)
    b.add_neighbour_velocity("uav3", 1.0, 1.0, (0.5, 0.0))
    for t in (1.0, 1.5, 1.85):
        b.add_neighbour_odometry("uav3", t, t, (5.0, 3.0, 7.0))
        with_own(b, t)
    inp = b.assemble(1.85)
    assert inp.left is not None and inp.left.predicted_velocity is None  # 0.85 s > 0.8 s
    b.add_neighbour_velocity("uav3", 1.85, 1.85, (0.6, 0.1))
    assert b.assemble(1.85).left.predicted_velocity == (0.6, 0.1)


# --------------------------------------------------------------------------- ring
def _feed(b: InputBuffer, t: float, names=("uav2", "uav3")):
    with_own(b, t, pos=(0.0, 0.0, 7.0))
    for n in names:
        x = {"uav2": (5.0, -3.0, 7.0), "uav3": (5.0, 3.0, 7.0)}[n]
        assert b.add_neighbour_odometry(n, t, t, x) is None


def test_ring_closes_when_a_neighbour_goes_stale():
    # uav1 of three: left ring uav3 then uav2, right ring uav2 then uav3
    b = buf(left_ring=("uav3", "uav2"), right_ring=("uav2", "uav3"))
    _feed(b, 1.0)
    assert b.neighbours(1.0) == ("uav3", "uav2")
    inp = b.assemble(1.0)
    assert inp.left.rel == (5.0, 3.0, 0.0) and inp.right.rel == (5.0, -3.0, 0.0)
    # uav3 stops publishing; after delayThreshold (0.8 s) uav2 is the left neighbour
    _feed(b, 1.5, names=("uav2",))
    assert b.neighbours(1.5) == ("uav3", "uav2")  # 0.5 s: still fresh
    _feed(b, 1.9, names=("uav2",))
    assert b.neighbours(1.9) == ("uav2", None)  # left == right -> one neighbour
    inp = b.assemble(1.9)
    assert inp.left.rel == (5.0, -3.0, 0.0) and inp.right is None
    # uav3 returns
    _feed(b, 2.0)
    assert b.neighbours(2.0) == ("uav3", "uav2")


def test_ring_of_five_skips_a_lost_neighbour():
    # uav1 of five: left uav5, uav4; right uav2, uav3
    b = buf(left_ring=("uav5", "uav4"), right_ring=("uav2", "uav3"))
    with_own(b, 1.0)
    for n in ("uav2", "uav3", "uav4", "uav5"):
        b.add_neighbour_odometry(n, 1.0, 1.0, (1.0, 1.0, 7.0))
    for n in ("uav3", "uav4", "uav5"):
        b.add_neighbour_odometry(n, 1.9, 1.9, (1.0, 1.0, 7.0))
    with_own(b, 1.9)
    assert b.neighbours(1.9) == ("uav5", "uav3")  # uav2 lost: uav3 takes over


def test_no_neighbours_alive():
    b = buf(left_ring=("uav3",), right_ring=("uav2",))
    with_own(b, 1.0)
    inp = b.assemble(1.0)
    assert inp.left is None and inp.right is None


def test_reset_forgets_samples():
    b = buf()
    with_own(b, 5.0)
    b.reset()
    assert b.assemble(5.0) is None
    # after a reset (clock jumped back) older stamps are in order again
    assert b.add_odometry(1.0, 1.0, (0.0, 0.0, 7.0), Q0, (0.0, 0.0, 0.0)) is None


def test_pixel_pose_is_the_pose_at_the_detection_stamp():
    b = buf()
    with_own(b, 1.00, pos=(0.0, 0.0, 7.0))
    with_own(b, 1.01, pos=(0.1, 0.0, 7.0), quat=Q_YAW90)
    with_own(b, 1.02, pos=(0.2, 0.0, 7.0))
    b.add_detection(1.015, 1.03, 300.0, 200.0)  # taken between the 2nd and 3rd odometry
    with_own(b, 1.03, pos=(0.3, 0.0, 7.0))
    inp = b.assemble(1.03)
    pos, rpy = inp.pixel_pose
    assert pos == (0.1, 0.0, 7.0) and rpy[2] == pytest.approx(math.pi / 2)
    assert inp.position == (0.3, 0.0, 7.0)
