"""The point-mass UAV driven by the MPC (formation_follower.sim.vehicle.uav_model,
sim.vehicle.reference): step responses
within the limits, exact integration, the altitude and heading rules; the attitude from the
acceleration; the relative reference tracker; speed_per_metre against the independent
least-squares gain of test/mpc_fixtures.py; bad inputs.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from mpc_fixtures import stacked_system

from formation_follower.core.geometry import quat_to_matrix
from formation_follower.sim.vehicle.mpc import PointMassMPC
from formation_follower.sim.vehicle.mpc_settings import Constraints, MPCWeights
from formation_follower.sim.vehicle.reference import RelativeReferenceTracker, speed_per_metre
from formation_follower.sim.vehicle.uav_model import (
    LazyQuaternion,
    PointMassUAV,
    UAVState,
    attitude,
    attitude_quaternion,
)

G = 9.81


# ---------------------------------------------------------------- the UAV model
def run_step(name, goal, duration, dt=0.01, start=(0.0, 0.0, 5.0)):
    c = Constraints.named(name)
    uav = PointMassUAV(c)
    s = UAVState.at_rest(start)
    goal = np.asarray(goal, float)
    states = []
    for _ in range(round(duration / dt)):
        s = uav.step(s, goal, 0.0, dt)
        states.append(s)
    return c, states


@pytest.mark.parametrize("name", ["slow", "medium", "fast"])
@pytest.mark.parametrize("direction", [(1, 0, 0), (0.6, 0.8, 0), (0.48, 0.64, 0.6)])
def test_step_goal_reached_and_limits_held(name, direction):
    start = np.array([0.0, 0.0, 5.0])
    u = np.array(direction, float) / np.linalg.norm(direction)
    goal = start + 10.0 * u
    duration = {"slow": 24.0, "medium": 12.0, "fast": 10.0}[name]
    c, states = run_step(name, goal, duration, start=tuple(start))
    err = np.array([np.linalg.norm(s.position - goal) for s in states])
    inside = err <= 0.1
    assert inside[-1]
    first = int(np.argmax(inside))
    assert inside[first:].all(), "left the 0.1 m ball after reaching it"
    along = np.array([(s.position - start) @ u for s in states])
    assert along.max() <= 10.0 * 1.02  # overshoot <= 2 %
    v_h = max(math.hypot(*s.velocity[:2]) for s in states)
    a_h = max(math.hypot(*s.acceleration[:2]) for s in states)
    v_z = max(abs(s.velocity[2]) for s in states)
    a_z = max(abs(s.acceleration[2]) for s in states)
    assert v_h <= 1.01 * c.v_h and a_h <= 1.01 * c.a_h
    assert v_z <= 1.01 * c.v_z and a_z <= 1.01 * c.a_z
    assert max(a_h / c.a_h, a_z / c.a_z) >= 0.97  # the limits were reached, not avoided


def test_small_step_is_linear_without_overshoot():
    c, states = run_step("medium", (0.2, 0.0, 5.0), 5.0)
    x = np.array([s.position[0] for s in states])
    assert x.max() <= 0.2 * 1.02
    assert abs(x[-1] - 0.2) < 1e-3


def test_exact_integration_and_first_predicted_step():
    c = Constraints.named("medium")
    uav = PointMassUAV(c)
    s0 = UAVState(np.array([1.0, 2.0, 3.0]), np.array([0.5, -0.2, 0.1]), np.zeros(3), 0.0, 4.0)
    goal = np.array([3.0, 0.0, 4.0])
    s1 = uav.step(s0, goal, 0.0, 0.01)
    a = s1.acceleration
    np.testing.assert_allclose(s1.velocity, s0.velocity + a * 0.01, atol=1e-15)
    np.testing.assert_allclose(
        s1.position, s0.position + s0.velocity * 0.01 + 0.5 * a * 1e-4, atol=1e-15
    )
    assert s1.time == pytest.approx(4.01)
    A = PointMassMPC(c).solve(s0.position, s0.velocity, goal)
    np.testing.assert_allclose(a, A[0], atol=1e-12)


@pytest.mark.parametrize("dt", [0.02, 0.0137, 0.05])
def test_other_steps_hold_limits(dt):
    c, states = run_step("fast", (10.0, 0.0, 9.0), 8.0, dt=dt)
    assert max(math.hypot(*s.velocity[:2]) for s in states) <= 1.01 * c.v_h
    assert max(math.hypot(*s.acceleration[:2]) for s in states) <= 1.01 * c.a_h
    assert np.linalg.norm(states[-1].position - (10.0, 0.0, 9.0)) < 0.1


def test_start_beyond_limits_slows_down_within_acceleration_limit():
    c = Constraints.named("medium")
    uav = PointMassUAV(c)
    s = UAVState(np.zeros(3), np.array([8.0, 6.0, -4.0]), np.zeros(3))
    speeds, vz = [], []
    for _ in range(900):
        s = uav.step(s, (80.0, 80.0, -20.0), 0.0, 0.01)
        speeds.append(math.hypot(*s.velocity[:2]))
        vz.append(abs(s.velocity[2]))
        assert math.hypot(*s.acceleration[:2]) <= 1.01 * c.a_h
        assert abs(s.acceleration[2]) <= 1.01 * c.a_z
    speeds, vz = np.array(speeds), np.array(vz)
    over = speeds > c.v_h
    assert np.all(np.diff(speeds[over]) <= 1e-9)  # only slows down while too fast
    assert speeds[-300:].max() <= 1.01 * c.v_h and vz[-300:].max() <= 1.01 * c.v_z


def test_altitude_keeps_height_above_ground():
    uav = PointMassUAV(Constraints.named("medium"))
    s = UAVState.at_rest((0.0, 0.0, 3.0))
    for _ in range(1000):
        s = uav.step(s, (0.0, 0.0, 100.0), 0.0, 0.01, ground_height=2.0, altitude=7.0)
    assert s.position[2] == pytest.approx(9.0, abs=0.01)
    for _ in range(1000):  # the ground drops by 1.5 m: the UAV follows it down
        s = uav.step(s, (0.0, 0.0, 100.0), 0.0, 0.01, ground_height=0.5, altitude=7.0)
    assert s.position[2] == pytest.approx(7.5, abs=0.01)


def test_heading_rate_limit_and_shortest_way():
    c = Constraints.named("medium")
    uav = PointMassUAV(c)
    s = UAVState.at_rest((0, 0, 5), heading=3.0)
    headings = [s.heading]
    for _ in range(100):
        s = uav.step(s, (0, 0, 5), -3.0, 0.01)
        headings.append(s.heading)
    steps = [(b - a + math.pi) % (2 * math.pi) - math.pi for a, b in itertools.pairwise(headings)]
    assert max(abs(x) for x in steps) <= c.heading_rate * 0.01 + 1e-12
    assert min(steps) >= 0 and steps[0] > 0  # through +pi, the short way (0.28 rad)
    assert abs(s.heading - (-3.0)) < 1e-9  # 2 pi - 6 = 0.283 rad reached in < 1 s


# ---------------------------------------------------------------- attitude
def test_attitude_signs():
    s = UAVState(np.zeros(3), np.zeros(3), np.array([1.0, 0.0, 0.0]), 0.0)
    roll, pitch, yaw = attitude(s)
    assert pitch > 0 and roll == pytest.approx(0.0) and yaw == 0.0
    s = UAVState(np.zeros(3), np.zeros(3), np.array([0.0, 1.0, 0.0]), 0.0)
    roll, pitch, _ = attitude(s)
    assert roll < 0 and pitch == pytest.approx(0.0)
    s = UAVState(np.zeros(3), np.zeros(3), np.array([0.0, 1.0, 0.0]), math.pi / 2)
    roll, pitch, yaw = attitude(s)  # facing +y, accelerating forward
    assert pitch > 0 and roll == pytest.approx(0.0, abs=1e-12) and yaw == pytest.approx(math.pi / 2)
    for a_x in (0.01, 0.05, 0.2):
        s = UAVState(np.zeros(3), np.zeros(3), np.array([a_x, 0.0, 0.0]), 0.0)
        assert math.tan(attitude(s)[1]) == pytest.approx(a_x / G, rel=1e-9)


@settings(max_examples=50, deadline=None)
@given(
    st.lists(st.floats(-5, 5), min_size=3, max_size=3),
    st.floats(-math.pi, math.pi),
)
def test_quaternion_body_z_along_thrust(acc, heading):
    s = UAVState(np.zeros(3), np.zeros(3), np.array(acc), heading)
    R = quat_to_matrix(*attitude_quaternion(s))
    thrust = np.array([acc[0], acc[1], acc[2] + G])
    np.testing.assert_allclose(R[:, 2], thrust / np.linalg.norm(thrust), atol=1e-9)
    fwd = R[:2, 0]  # body x projected on the ground points along the heading
    diff = math.atan2(fwd[1], fwd[0]) - heading
    assert abs((diff + math.pi) % (2 * math.pi) - math.pi) < 1e-9


def test_lazy_quaternion_reads_as_the_attitude_quaternion():
    """Unpacked, indexed, compared and converted, the lazy quaternion is the tuple of
    ``attitude_quaternion`` (the body z axis along the thrust: checked above), bit for bit;
    an impossible attitude raises when read, not when made."""
    s = UAVState(np.zeros(3), np.zeros(3), np.array([1.5, -0.5, 0.3]), 0.7)
    want = attitude_quaternion(s)
    q = LazyQuaternion(1.5, -0.5, 0.3, 0.7)
    x, y, z, w = q
    assert (x, y, z, w) == want and q == want and want == q and q == LazyQuaternion(
        1.5, -0.5, 0.3, 0.7)
    assert len(q) == 4 and q[3] == want[3] and q[1:3] == want[1:3] and tuple(q) == want
    assert (1.0,) + q + (2.0,) == (1.0, *want, 2.0) and q + () == want
    assert q != LazyQuaternion(1.5, -0.5, 0.3, 0.8)
    np.testing.assert_array_equal(np.asarray([q, q], dtype=float), [want, want])
    assert math.sqrt(sum(c * c for c in q)) == pytest.approx(1.0, abs=1e-12)
    down = LazyQuaternion(0.0, 0.0, -2 * G, 0.0)  # thrust cannot point down
    with pytest.raises(ValueError, match="thrust cannot point down"):
        down.value()


# ---------------------------------------------------------------- relative reference
def test_relative_reference_does_not_integrate():
    tracker = RelativeReferenceTracker(timeout=0.5)
    held = UAVState.at_rest((1.0, 2.0, 7.0), heading=0.3)
    for i in range(100):
        tracker.set_reference((0.5, -0.25, 0.1), 0.2, 0.04 * i, held)
    goal, heading = tracker.goal(held, 0.04 * 99)
    np.testing.assert_allclose(goal, (1.5, 1.75, 7.1))
    assert heading == pytest.approx(0.5)


def test_relative_reference_uses_position_at_arrival_and_times_out():
    tracker = RelativeReferenceTracker(timeout=0.5)
    s = UAVState.at_rest((0.0, 0.0, 5.0))
    goal, _ = tracker.goal(s, 0.0)  # nothing received yet: hover
    np.testing.assert_allclose(goal, (0.0, 0.0, 5.0))
    tracker.set_reference((1.0, 0.0, 0.0), 0.0, 1.0, s)
    moved = UAVState(np.array([0.4, 0.0, 5.0]), np.array([1.0, 0, 0]), np.zeros(3), 0.0, 1.3)
    goal, _ = tracker.goal(moved, 1.3)
    np.testing.assert_allclose(goal, (1.0, 0.0, 5.0))  # kept until the next reference
    tracker.set_reference((1.0, 0.0, 0.0), 0.0, 1.3, moved)
    np.testing.assert_allclose(tracker.goal(moved, 1.3)[0], (1.4, 0.0, 5.0))
    later = UAVState(np.array([0.9, 0.1, 5.0]), np.zeros(3), np.zeros(3), 0.1, 1.9)
    goal, heading = tracker.goal(later, 1.9)  # 0.6 s old: hover where it went stale
    np.testing.assert_allclose(goal, (0.9, 0.1, 5.0))
    assert heading == pytest.approx(0.1)
    even_later = UAVState(np.array([1.0, 0.1, 5.0]), np.zeros(3), np.zeros(3), 0.1, 2.0)
    np.testing.assert_allclose(tracker.goal(even_later, 2.0)[0], (0.9, 0.1, 5.0))


def test_speed_per_metre_matches_the_gain_and_the_limit():
    w = MPCWeights()
    # a_0 = k_e (p - g) + k_v v from the independent least-squares solution
    k_e = np.linalg.lstsq(*(lambda J, r: (J, -r))(*stacked_system(w, 1.0, 0.0)), rcond=None)[0][0]
    k_v = np.linalg.lstsq(*(lambda J, r: (J, -r))(*stacked_system(w, 0.0, 1.0)), rcond=None)[0][0]
    # reference every 4 steps: errors d, d - v dt, d - 2 v dt, d - 3 v dt average to zero a
    per_metre = k_e / (k_v + 0.015 * k_e)
    slow = speed_per_metre(Constraints.named("slow"), offsets=(0.1, 0.5, 2.0))
    assert slow[0.1] / 0.1 == pytest.approx(per_metre, rel=0.01)
    assert slow[0.5] / 0.5 == pytest.approx(per_metre, rel=0.01)
    assert 0.98 <= slow[2.0] <= 1.01  # capped by v_h = 1 m/s
    medium = speed_per_metre(Constraints.named("medium"), offsets=(1.0, 2.0))
    assert medium[1.0] == pytest.approx(per_metre, rel=0.01)
    assert medium[2.0] == pytest.approx(2 * per_metre, rel=0.01)


# ---------------------------------------------------------------- bad input
def test_bad_input_raises():
    uav = PointMassUAV(Constraints.named("medium"))
    s = UAVState.at_rest((0.0, 0.0, 5.0))
    with pytest.raises(ValueError, match="goal_xyz.*not finite"):
        uav.step(s, (float("nan"), 0.0, 5.0), 0.0, 0.01)
    with pytest.raises(ValueError, match="goal_heading"):
        uav.step(s, (0.0, 0.0, 5.0), float("inf"), 0.01)
    with pytest.raises(ValueError, match="dt"):
        uav.step(s, (0.0, 0.0, 5.0), 0.0, 0.0)
    with pytest.raises(ValueError, match="goal_xyz"):
        uav.step(s, (0.0, 5.0), 0.0, 0.01)
    with pytest.raises(ValueError, match="altitude"):
        uav.step(s, (0.0, 0.0, 5.0), 0.0, 0.01, altitude=float("nan"))
    with pytest.raises(ValueError, match="reference offset"):
        RelativeReferenceTracker().set_reference((0.0, float("nan"), 0.0), 0.0, 0.0, s)
    with pytest.raises(ValueError, match="timeout"):
        RelativeReferenceTracker(timeout=0.0)
    with pytest.raises(ValueError, match="UAVState.position"):
        UAVState.at_rest((0.0, float("nan"), 1.0))
    with pytest.raises(ValueError, match="MPC input.*not finite"):
        PointMassMPC(Constraints.named("slow")).solve(np.zeros(3), np.zeros(3), np.full(3, np.nan))
