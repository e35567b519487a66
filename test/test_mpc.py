"""Tests of the point-mass MPC stand-in (formation_follower.sim.mpc, sim.uav_model).

The reference numbers are obtained independently: the prediction matrices by simulating
unit acceleration impulses, the unconstrained optimum by least squares on the stacked
residuals, constrained optima by KKT checks and by enumerating active sets.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from formation_follower.core.geometry import quat_to_matrix
from formation_follower.sim.mpc import PointMassMPC
from formation_follower.sim.mpc_settings import CONSTRAINT_SETS, Constraints, MPCWeights
from formation_follower.sim.qp import ActiveSetQP
from formation_follower.sim.uav_model import (
    PointMassUAV,
    RelativeReferenceTracker,
    UAVState,
    attitude,
    attitude_quaternion,
    speed_per_metre,
)

G = 9.81
FAR = Constraints(1e6, 1e6, 1e6, 1e6, 1.0)


# ---------------------------------------------------------------- independent QP model
def impulse_responses(w: MPCWeights) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Step lengths and (S_p, S_v) by simulating a unit acceleration in each step."""
    dts = np.array([w.dt_first] + [w.dt_step] * w.horizon)
    n = dts.size
    S_p, S_v = np.zeros((n, n)), np.zeros((n, n))
    for j in range(n):
        p = v = 0.0
        for k in range(n):
            a = 1.0 if k == j else 0.0
            p += v * dts[k] + 0.5 * a * dts[k] ** 2
            v += a * dts[k]
            S_p[k, j], S_v[k, j] = p, v
    return dts, S_p, S_v


def stacked_system(w: MPCWeights, e0: float, v0: float) -> tuple[np.ndarray, np.ndarray]:
    """One axis: residuals ``J a + r0`` whose squared norm is the MPC cost."""
    dts, S_p, S_v = impulse_responses(w)
    t = np.cumsum(dts)
    w_p = w.q_pos * dts
    w_p[-1] += w.q_terminal
    w_v = w.q_vel * dts
    w_v[-1] += w.q_terminal_vel
    J = np.vstack(
        (np.sqrt(w_p)[:, None] * S_p, np.sqrt(w_v)[:, None] * S_v, np.diag(np.sqrt(w.r_acc * dts)))
    )
    r0 = np.concatenate((np.sqrt(w_p) * (e0 + v0 * t), np.sqrt(w_v) * v0, np.zeros(dts.size)))
    return J, r0


def reference_qp(w: MPCWeights, c: Constraints, p, v, g):
    """Independent QP of the horizontal (4 a's per step pair) and vertical problems.

    Returns a list of (H, f, C, d) with variables [a_x; a_y] and a_z.
    """
    _, _, S_v = impulse_responses(w)
    n = S_v.shape[0]
    M = w.polygon_sides
    shrink = math.cos(math.pi / M)
    normals = [
        (math.cos((2 * j + 1) * math.pi / M), math.sin((2 * j + 1) * math.pi / M))
        for j in range(M)
    ]
    Js = [stacked_system(w, p[i] - g[i], v[i]) for i in range(3)]
    Hx, fx = Js[0][0].T @ Js[0][0], Js[0][0].T @ Js[0][1]
    Hy, fy = Js[1][0].T @ Js[1][0], Js[1][0].T @ Js[1][1]
    H_h = np.block([[Hx, np.zeros((n, n))], [np.zeros((n, n)), Hy]])
    f_h = np.concatenate((fx, fy))
    rows, d = [], []
    for k in range(n):
        for nx, ny in normals:
            row = np.zeros(2 * n)
            row[k], row[n + k] = nx, ny
            rows.append(row)
            d.append(c.a_h * shrink)
    for k in range(n):
        for nx, ny in normals:
            rows.append(np.concatenate((nx * S_v[k], ny * S_v[k])))
            d.append(c.v_h * shrink - nx * v[0] - ny * v[1])
    H_z, f_z = Js[2][0].T @ Js[2][0], Js[2][0].T @ Js[2][1]
    eye = np.eye(n)
    C_z = np.vstack((eye, -eye, S_v, -S_v))
    d_z = np.concatenate(
        (np.full(2 * n, c.a_z), np.full(n, c.v_z - v[2]), np.full(n, c.v_z + v[2]))
    )
    return [(H_h, f_h, np.array(rows), np.array(d)), (H_z, f_z, C_z, d_z)]


def assert_kkt(H, f, C, d, x, tol=1e-6):
    """x satisfies the KKT conditions of min 0.5 x'Hx + f'x, C x <= d."""
    s = C @ x - d
    assert s.max() <= tol, f"primal violation {s.max()}"
    grad = H @ x + f
    act = np.flatnonzero(s > -tol)
    if act.size == 0:
        assert np.abs(grad).max() <= tol * (1 + np.abs(f).max())
        return
    lam, *_ = np.linalg.lstsq(C[act].T, -grad, rcond=None)
    resid = C[act].T @ lam + grad
    assert np.abs(resid).max() <= tol * (1 + np.abs(f).max()), f"stationarity {resid}"
    assert lam.min() >= -tol, f"negative multiplier {lam.min()}"


def brute_force_qp(H, f, C, d, max_active):
    """Minimum over all active sets of size <= max_active of the equality-constrained QP."""
    n = H.shape[0]
    best, best_x = math.inf, None
    for q in range(max_active + 1):
        for act in itertools.combinations(range(C.shape[0]), q):
            A = C[list(act)]
            K = np.block([[H, A.T], [A, np.zeros((q, q))]])
            rhs = np.concatenate((-f, d[list(act)]))
            try:
                sol = np.linalg.solve(K, rhs)
            except np.linalg.LinAlgError:
                continue
            x = sol[:n]
            if (C @ x - d).max() <= 1e-9:
                cost = 0.5 * x @ H @ x + f @ x
                if cost < best - 1e-12:
                    best, best_x = cost, x
    return best, best_x


# ---------------------------------------------------------------- parameters
def test_constraint_sets_and_named():
    assert CONSTRAINT_SETS["medium"] == (4.0, 2.0, 2.0, 1.0)
    c = Constraints.named("fast")
    assert (c.v_h, c.a_h, c.v_z, c.a_z) == (8.0, 4.0, 4.0, 2.0)
    assert c.heading_rate > 0
    with pytest.raises(ValueError, match="'warp'.*unknown"):
        Constraints.named("warp")
    with pytest.raises(ValueError, match="a_h"):
        Constraints(1.0, -1.0, 1.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="v_z"):
        Constraints(1.0, 1.0, float("nan"), 1.0, 1.0)


def test_weights_validation():
    with pytest.raises(ValueError, match="horizon"):
        MPCWeights(horizon=0)
    with pytest.raises(ValueError, match="r_acc"):
        MPCWeights(r_acc=0.0)
    with pytest.raises(ValueError, match="q_vel"):
        MPCWeights(q_vel=-1.0)


# ---------------------------------------------------------------- the QP
@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.floats(-30, 30), min_size=3, max_size=3),
    st.lists(st.floats(-5, 5), min_size=3, max_size=3),
    st.lists(st.floats(-30, 30), min_size=3, max_size=3),
)
def test_unconstrained_equals_least_squares(p, v, g):
    w = MPCWeights()
    A = PointMassMPC(FAR, w).solve(np.array(p), np.array(v), np.array(g))
    for i in range(3):
        J, r0 = stacked_system(w, p[i] - g[i], v[i])
        a_ls, *_ = np.linalg.lstsq(J, -r0, rcond=None)
        np.testing.assert_allclose(A[:, i], a_ls, atol=1e-6 * (1 + np.abs(a_ls).max()))


@pytest.mark.parametrize("name", ["medium", "fast"])
def test_active_limits_satisfy_kkt(name):
    c, w = Constraints.named(name), MPCWeights()
    rng = np.random.default_rng(1)
    cases = [
        ((0, 0, 5), (0, 0, 0), (10, 0, 5)),  # acceleration limit from rest
        ((0, 0, 5), (c.v_h * 0.97, 0, 0), (30, 0, 5)),  # cruising at the speed limit
        ((0, 0, 5), (0, 0.9 * c.v_h, 0), (10, 10, 8)),  # turning, climbing
        ((0, 0, 5), (c.v_h * 0.9, 0, 0), (2, 0, 5)),  # braking hard
        ((0, 0, 5), (0, 0, 0.9 * c.v_z), (0, 0, 25)),  # vertical speed limit
    ]
    for _ in range(20):
        speed = rng.uniform(0, 0.95) * c.v_h
        ang = rng.uniform(-math.pi, math.pi)
        v = (speed * math.cos(ang), speed * math.sin(ang), rng.uniform(-0.9, 0.9) * c.v_z)
        cases.append(((0, 0, 5), v, tuple(rng.uniform(-20, 20, 3))))
    mpc = PointMassMPC(c, w)
    n_active = 0
    for p, v, g in cases:
        A = mpc.solve(np.array(p, float), np.array(v, float), np.array(g, float))
        n_active += mpc.constrained
        (H_h, f_h, C_h, d_h), (H_z, f_z, C_z, d_z) = reference_qp(w, c, p, v, g)
        assert_kkt(H_h, f_h, C_h, d_h, A[:, :2].T.ravel())
        assert_kkt(H_z, f_z, C_z, d_z, A[:, 2])
    assert n_active >= 15  # the cases do exercise the constrained solver


def test_small_horizon_matches_brute_force():
    w = MPCWeights(horizon=1, dt_first=0.1, polygon_sides=4)
    c = Constraints(1.0, 1.0, 0.5, 0.5, 1.0)
    rng = np.random.default_rng(7)
    mpc = PointMassMPC(c, w)
    n_active = 0
    for _ in range(16):
        p = rng.uniform(-1, 1, 3)
        v = rng.uniform(-0.6, 0.6, 3) * np.array([1.0, 1.0, 0.8])
        g = rng.uniform(-6, 6, 3)
        A = mpc.solve(p, v, g)
        n_active += mpc.constrained
        solutions = (A[:, :2].T.ravel(), A[:, 2])
        for (H, f, C, d), x in zip(reference_qp(w, c, p, v, g), solutions, strict=True):
            best, x_bf = brute_force_qp(H, f, C, d, H.shape[0])
            np.testing.assert_allclose(x, x_bf, atol=1e-7)
            assert 0.5 * x @ H @ x + f @ x == pytest.approx(best, abs=1e-9)
    assert n_active >= 10


def test_active_set_qp_random_against_brute_force():
    rng = np.random.default_rng(3)
    for trial in range(40):
        n, m = 3, 7
        R = rng.normal(size=(n, n))
        H = R @ R.T + 0.1 * np.eye(n)
        f = rng.normal(size=n) * 3
        C = rng.normal(size=(m, n))
        d = rng.uniform(0.1, 1.0, m)  # x = 0 is feasible
        qp = ActiveSetQP(H, C)
        warm = tuple(rng.choice(m, size=rng.integers(0, 3), replace=False).tolist())
        x, active, lam, _ = qp.solve(-np.linalg.solve(H, f), d, warm)
        best, x_bf = brute_force_qp(H, f, C, d, n)
        np.testing.assert_allclose(x, x_bf, atol=1e-7, err_msg=f"trial {trial}")
        if active:  # returned multipliers satisfy stationarity and sign
            np.testing.assert_allclose(H @ x + f + C[active].T @ lam, 0.0, atol=1e-8)
            assert lam.min() >= -1e-10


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
