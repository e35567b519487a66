"""The velocity reference to the tracker (sim.vehicle.reference, sim.vehicle.mpc).

- the MPC's plan for a moving reference equals the least-squares optimum of the cost
  written with the reference trajectory itself, and the speed limit holds on the UAV's
  velocity, not on its difference to the reference;
- a UAV fed trajectory points flies at their velocity on the reference; without them it
  falls back to the position (a static goal, about 1 m/s per metre), then to hover.
"""

from __future__ import annotations

import numpy as np
import pytest
from mpc_fixtures import impulse_responses

from formation_follower.sim.vehicle.mpc import PointMassMPC
from formation_follower.sim.vehicle.mpc_settings import Constraints, MPCWeights
from formation_follower.sim.vehicle.tracker import TrackerLoop
from formation_follower.sim.vehicle.uav_model import PointMassUAV
from formation_follower.sim.world.terrain import FlatTerrain


def moving_reference_optimum(w: MPCWeights, p0: float, v0: float, g: float, v_r: float,
                             a_r: float):
    """One axis: argmin of the cost against r(t) = g + v_r t + a_r t^2 / 2 (and the
    acceleration's against a_r), by least squares."""
    dts, S_p, S_v = impulse_responses(w)
    t = np.cumsum(dts)
    w_p, w_v = w.q_pos * dts, w.q_vel * dts
    w_p[-1] += w.q_terminal
    w_v[-1] += w.q_terminal_vel
    J = np.vstack((np.sqrt(w_p)[:, None] * S_p, np.sqrt(w_v)[:, None] * S_v,
                   np.diag(np.sqrt(w.r_acc * dts))))
    r0 = np.concatenate((np.sqrt(w_p) * (p0 + v0 * t - (g + v_r * t + 0.5 * a_r * t * t)),
                         np.sqrt(w_v) * (v0 - (v_r + a_r * t)),
                         -np.sqrt(w.r_acc * dts) * a_r))
    return np.linalg.lstsq(J, -r0, rcond=None)[0]


@pytest.mark.parametrize("a_r", [(0.0, 0.0, 0.0), (0.3, -0.6, 0.0)])
def test_moving_reference_plan_is_the_least_squares_optimum(a_r):
    w = MPCWeights()
    mpc = PointMassMPC(Constraints.named("fast"), w)
    p, v = np.array([1.0, -0.5, 7.0]), np.array([2.0, 0.5, 0.0])
    g, v_r = np.array([1.5, -0.2, 7.0]), np.array([2.5, 0.3, 0.0])
    A = mpc.solve(p, v, g, np.array((v_r, a_r)))
    assert not mpc.constrained
    for axis in range(3):
        want = moving_reference_optimum(w, p[axis], v[axis], g[axis], v_r[axis], a_r[axis])
        np.testing.assert_allclose(A[:, axis], want, atol=1e-9)
    # a fixed goal is not the same plan: the velocity term counts
    assert abs(mpc.solve(p, v, g)[0, 0] - A[0, 0]) > 0.1


def test_speed_limit_holds_on_the_velocity_not_on_its_error():
    c = Constraints.named("fast")
    mpc = PointMassMPC(c)
    v0 = np.array([7.5, 0.0, 0.0])
    A = mpc.solve(np.zeros(3), v0, np.zeros(3), np.array(((10.0, 0.0, 0.0), (0.0, 0.0, 0.0))))
    assert mpc.constrained
    _, _, S_v = impulse_responses(MPCWeights())
    speeds = np.hypot(*(v0[:2, None] + (S_v @ A[:, :2]).T))
    assert speeds.max() <= c.v_h + 1e-6
    assert speeds.max() > 0.97 * c.v_h  # it does speed up to the limit


def _loop() -> TrackerLoop:
    return TrackerLoop(PointMassUAV(Constraints.named("fast")), (0.0, 0.0, 7.0, 0.0),
                       FlatTerrain(), 7.0, timeout=0.5)


def test_trajectory_points_then_poses_then_nothing():
    """Velocity and position, then the position alone, then hover (as the setpoint)."""
    loop, t, v_r, lead = _loop(), 0.0, 3.0, 0.4
    speeds, errors = [], []
    for k in range(1, 1001):  # 10 s of trajectory points at 25 Hz: on the moving reference
        t = k * 0.01
        p, _, v = loop.tick(t)
        if k % 4 == 0:
            loop.receive(t, (v_r * lead, 0.0, 0.0), 0.0, (v_r, 0.0, 0.0), lead)
            loop.receive(t, (v_r * lead, 0.0, 0.0), 0.0)  # its pose: not taken after it
        if k > 800:
            speeds.append(v[0])
            goal, _, motion = loop.reference.target(loop.state, t)
            errors.append(abs(goal[0] - p[0]))
            assert motion is not None and motion[0, 0] == v_r
    assert np.mean(speeds) == pytest.approx(v_r, abs=1e-3)
    assert max(errors) < 0.13  # within the 0.04 s between references at 3 m/s
    x_pose = float(loop.state.position[0])
    for k in range(1001, 1401):  # poses alone, 1 m ahead: a static goal, ~1 m/s
        t = k * 0.01
        p, _, v = loop.tick(t)
        if k % 4 == 0:
            loop.receive(t, (1.0, 0.0, 0.0), 0.0)
        goal, _, vel = loop.reference.target(loop.state, t)
        assert (vel is None) == (k > 1004)  # from the first pose on
    assert float(v[0]) == pytest.approx(0.997, abs=0.01)  # speed per metre of offset
    assert float(p[0]) > x_pose + 3.0
    for k in range(1401, 1901):  # nothing: hover where the reference went stale
        t = k * 0.01
        p, _, v = loop.tick(t)
    hover, _, vel = loop.reference.target(loop.state, t)
    assert vel is None
    assert abs(float(v[0])) < 1e-3
    assert float(p[0]) == pytest.approx(float(hover[0]), abs=1e-3)


def test_stale_trajectory_alone_is_hover():
    loop = _loop()
    for k in range(1, 201):
        t = k * 0.01
        loop.tick(t)
        if k % 4 == 0 and t <= 1.0:
            loop.receive(t, (2.0, 0.0, 0.0), 0.0, (2.0, 0.0, 0.0), 1.0)
    _, _, vel = loop.reference.target(loop.state, 2.0)
    assert vel is None and not loop.reference.is_fresh(2.0)
