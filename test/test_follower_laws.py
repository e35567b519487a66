"""FollowerCore.step of the three laws by hand (core/follower.py): the ideal point, the
original law (a), the exact law (b: reprojection, thrust, outlier gate, separation guard)
and the mixing law (c).

Geometry and parameters of the hand calculations: test/follower_fixtures.py (the UAV 4 m
above the target plane, the ideal triangle of side a = 6 m with this UAV facing the centre).
Expected values come from the equations written out here (and, for pixels, from
CameraModel.project, the forward model, independent of the reprojection under test).
"""

from __future__ import annotations

import math

import pytest
from follower_fixtures import (
    ALPHA,
    DT,
    H_TGT,
    H_UAV,
    PP,
    A,
    Q,
    ideal_neighbours,
    inputs,
    params,
    pixel_of,
    rot,
)

from formation_follower.core.follower import FollowerCore


def ideal_point_by_hand(h=H_UAV - H_TGT, cx=0.211, cz=-0.05, cpitch=0.7):
    """Optical axis (cos p, 0, -sin p) from (cx, 0, cz) meets z = -h."""
    s = (h + cz) / math.sin(cpitch)
    return cx + s * math.cos(cpitch), 0.0


def test_ideal_point_by_hand():
    core = FollowerCore(params("exact"))
    x, y, z = core.camera.ideal_point(4.0)
    hx, hy = ideal_point_by_hand()
    assert math.isclose(x, hx, abs_tol=1e-12) and abs(y) < 1e-12 and z == -4.0
    assert math.isclose(x, 0.211 + 3.95 / math.tan(0.7), abs_tol=1e-12)  # about 4.93 m


# --------------------------------------------------------------------------- (a) original
def test_original_first_steps_by_hand():
    core = FollowerCore(params("original"))
    px = (PP[0], PP[1] - 100.0)  # 100 px above the principal point
    m = 1.0 - math.exp(-0.5 * 100.0 ** 2 / 24000.0)  # (1) with c22
    nb = ideal_neighbours()
    out = core.step(inputs(t=0.0, pixel=px, nb=nb))
    assert out.mode == "target" and not out.shape_bad
    assert math.isclose(out.magnitude, m, rel_tol=1e-12)
    # (3)-(4): a = (m, 0); (7) yaw 0; (8) history from zero: a_dot = m > 0;
    # (10) v' = alpha m; (13) self only; (23) x = v dt; (27) beta 1; (31) q x
    vx = ALPHA * m
    assert out.predicted_velocity == pytest.approx((vx, 0.0), abs=1e-15)
    assert out.setpoint == pytest.approx((Q * vx * DT, 0.0, 0.0), abs=1e-15)
    assert out.setpoint[0] > 0.0  # forward = +x world
    assert out.zeta[0] == pytest.approx(0.0, abs=1e-9)

    # the following ticks: a_dot > 0 while k < tau_a = 5, so v grows by alpha m each
    # tick; from k = 5 on a_dot = m - m = 0 and v' = v[k-1]
    y = Q * vx * DT
    for k in range(1, 9):
        out = core.step(inputs(t=k * DT, pixel=px, nb=nb))
        v_k = ALPHA * m * min(k + 1, 5)
        y = Q * v_k * DT + (1 - Q) * y
        assert out.predicted_velocity == pytest.approx((v_k, 0.0), rel=1e-12)
        assert out.setpoint == pytest.approx((y, 0.0, 0.0), rel=1e-12)


def test_original_yawed_and_right_of_centre():
    core = FollowerCore(params("original"))
    yaw = math.pi / 2  # facing +y: forward is +y world, right is +x world
    px = (PP[0] + 283.0, PP[1] - 150.0)
    m = 1.0 - math.exp(-0.5 * (283.0 ** 2 / 80000.0 + 150.0 ** 2 / 24000.0))
    out = core.step(inputs(pixel=px, yaw=yaw, nb=ideal_neighbours(yaw)))
    # a = (m, -m) heading frame (forward, right); world: rot by pi/2 -> (m, m)
    v = ALPHA * m
    assert out.mode == "target"
    assert out.predicted_velocity == pytest.approx((v, v), rel=1e-9)
    assert out.setpoint[:2] == pytest.approx((Q * v * DT, Q * v * DT), rel=1e-9)


def test_original_agreement_with_neighbours():
    core = FollowerCore(params("original"))
    px = (PP[0], PP[1] - 100.0)
    out = core.step(inputs(pixel=px, nb=ideal_neighbours(), nb_vel=((1.0, 0.5), (3.0, -0.5))))
    # (12): v = (2, 0); the own candidate is still shared
    m = 1.0 - math.exp(-0.5 * 100.0 ** 2 / 24000.0)
    assert out.predicted_velocity == pytest.approx((ALPHA * m, 0.0))
    assert out.setpoint[:2] == pytest.approx((Q * 2.0 * DT, 0.0))
    # the next candidate builds on the agreed v[k-1] = (2, 0): (10)
    out = core.step(inputs(t=DT, pixel=px, nb=ideal_neighbours()))
    assert out.predicted_velocity == pytest.approx((2.0 + ALPHA * m, 0.0))


def test_max_velocity_limits_the_shared_velocity():
    core = FollowerCore(params("original", maxVelocity=0.1, alpha=10.0))
    out = core.step(inputs(pixel=(PP[0] - 500, PP[1]), nb=ideal_neighbours()))
    assert out.predicted_velocity == pytest.approx((0.0, 0.1))  # left, limited (32)


# --------------------------------------------------------------------------- (b) exact
@pytest.mark.parametrize("roll, pitch, yaw", [(0.0, 0.0, 0.0), (0.12, -0.08, 0.3),
                                              (-0.3, 0.25, -2.0)])
def test_exact_reprojection_and_thrust(roll, pitch, yaw):
    core = FollowerCore(params("exact"))
    ix, iy = ideal_point_by_hand()
    off_h = (0.8, -0.45)  # target offset from the ideal point, heading frame, metres
    tx, ty = rot(ix + off_h[0], iy + off_h[1], yaw)
    pos = (2.0, -1.0, H_UAV)
    X = (pos[0] + tx, pos[1] + ty, H_TGT)
    px = pixel_of(core, X, pos=pos, roll=roll, pitch=pitch, yaw=yaw)
    out = core.step(inputs(pixel=px, roll=roll, pitch=pitch, yaw=yaw, pos=pos,
                           nb=ideal_neighbours(yaw)))
    assert out.target_estimate == pytest.approx(X, abs=1e-6)
    # (46) in millimetres, (47)-(48) along the offset, (7) to the world
    m = 1.0 - math.exp(-0.5 * ((800.0 ** 2) / 80000.0 + (450.0 ** 2) / 24000.0))
    assert out.magnitude == pytest.approx(m, abs=1e-6)
    n = math.hypot(*off_h)
    a_w = rot(m * off_h[0] / n, m * off_h[1] / n, yaw)
    assert out.mode == "target"
    assert out.predicted_velocity == pytest.approx((ALPHA * a_w[0], ALPHA * a_w[1]), abs=1e-6)
    assert out.setpoint[:2] == pytest.approx((Q * ALPHA * a_w[0] * DT,
                                              Q * ALPHA * a_w[1] * DT), abs=1e-7)


def test_exact_target_on_the_ideal_point_gives_no_thrust():
    core = FollowerCore(params("exact"))
    ix, _ = ideal_point_by_hand()
    px = pixel_of(core, (ix, 0.0, H_TGT))
    out = core.step(inputs(pixel=px, nb=ideal_neighbours()))
    assert out.magnitude == pytest.approx(0.0, abs=1e-9)
    assert out.setpoint == pytest.approx((0.0, 0.0, 0.0), abs=1e-9)


def test_exact_with_distortion_and_undistortTarget():
    core = FollowerCore(params("exact", undistortTarget=True))
    X = (6.0, 1.5, H_TGT)
    px = pixel_of(core, X, roll=0.05, pitch=0.1, distort=True)
    out = core.step(inputs(pixel=px, roll=0.05, pitch=0.1, nb=ideal_neighbours()))
    assert out.target_estimate == pytest.approx(X, abs=1e-6)


def test_exact_formation_centre_ideal():
    core = FollowerCore(params("exact", idealTarget="formation_centre"))
    R = A / math.sqrt(3)  # circumradius of the triangle
    X = (R + 1.0, 0.0, H_TGT)  # 1 m beyond the centre
    out = core.step(inputs(pixel=pixel_of(core, X), nb=ideal_neighbours()))
    m = 1.0 - math.exp(-0.5 * 1000.0 ** 2 / 80000.0)
    assert out.magnitude == pytest.approx(m, abs=1e-6)
    assert out.setpoint[:2] == pytest.approx((Q * ALPHA * m * DT, 0.0), abs=1e-7)


def test_exact_uses_the_pose_the_image_was_taken_from():
    # the image was taken at pose A (tilted); the UAV has since moved and levelled (B)
    core = FollowerCore(params("exact"))
    pos_a, rpy_a = (1.0, -0.5, H_UAV), (0.1, 0.15, 0.2)
    X = (7.0, 0.5, H_TGT)
    px = pixel_of(core, X, pos=pos_a, roll=rpy_a[0], pitch=rpy_a[1], yaw=rpy_a[2])
    inp = inputs(pixel=px, pos=(1.3, -0.4, H_UAV), yaw=0.25, nb=ideal_neighbours(0.25))
    inp.pixel_pose = (pos_a, rpy_a)
    out = core.step(inp)
    assert out.target_estimate == pytest.approx(X, abs=1e-6)


def test_outlier_gate():
    core = FollowerCore(params("exact", targetGate=1.5, maxTargetSpeed=5.0, maxOutlierRun=3))
    near, far = (6.0, 0.0, H_TGT), (6.0, 4.0, H_TGT)
    out = core.step(inputs(t=0.0, pixel=pixel_of(core, near), nb=ideal_neighbours()))
    assert out.target_estimate == pytest.approx(near, abs=1e-6)
    # 4 m away after 0.04 s: beyond 1.5 + 5 * 0.04 = 1.7 m -> dropped, counted
    for k in range(1, 4):
        out = core.step(inputs(t=k * DT, pixel=pixel_of(core, far), nb=ideal_neighbours()))
        assert out.target_estimate is None and out.magnitude is None, k
    assert core.rejected["outlier"] == 3
    # after maxOutlierRun rejections in a row the next one is taken
    out = core.step(inputs(t=4 * DT, pixel=pixel_of(core, far), nb=ideal_neighbours()))
    assert out.target_estimate == pytest.approx(far, abs=1e-6)
    # a plausible move (1 m in 0.04 s < 1.7 m) passes
    nxt = (6.0, 3.0, H_TGT)
    out = core.step(inputs(t=5 * DT, pixel=pixel_of(core, nxt), nb=ideal_neighbours()))
    assert out.target_estimate == pytest.approx(nxt, abs=1e-6)


def test_separation_guard_shortens_the_setpoint():
    # the intersection lies 1 m from the left neighbour; safetyDistance 2 m keeps the goal
    # 2 m away from it: the step is shortened along its own direction
    core = FollowerCore(params("original", safetyDistance=2.0, expFiltConst=1.0,
                               maxSetpoint=50.0))
    out = core.step(inputs(nb=((0.0, 9.0, 0.0), None)))  # single neighbour, 9 m left
    assert out.setpoint[:2] == pytest.approx((0.0, 3.0))  # goal 6 m from it: allowed
    core = FollowerCore(params("original", safetyDistance=7.0, expFiltConst=1.0,
                               maxSetpoint=50.0))
    out = core.step(inputs(nb=((0.0, 9.0, 0.0), None)))
    assert out.setpoint[:2] == pytest.approx((0.0, 2.0))  # stops 7 m from it


# --------------------------------------------------------------------------- (c) mixing
@pytest.mark.parametrize("w", [0.0, 0.5, -1.0, 1.0])
def test_mixing_by_hand_yawed(w):
    beta = 1.5
    core = FollowerCore(params("mixing", formationShapeWeight=w))
    yaw = math.pi / 2
    ix, iy = ideal_point_by_hand()
    off_h = (1.0, 0.5)
    tx, ty = rot(ix + off_h[0], iy + off_h[1], yaw)
    X = (tx, ty, H_TGT)
    px = pixel_of(core, X, yaw=yaw)
    shift = (0.3, -0.4)  # both neighbours moved: the intersection moves with them
    out = core.step(inputs(pixel=px, yaw=yaw, nb=ideal_neighbours(yaw, shift=shift)))
    x_t = rot(*off_h, yaw)  # (-0.5, 1.0): (50) to world axes
    assert x_t == pytest.approx((-0.5, 1.0))
    p = shift  # the closer intersection, relative to the UAV
    assert out.intersection == pytest.approx(p, abs=1e-9)
    mixed = (beta * ((1 + w) * x_t[0] + (1 - w) * p[0]) / 2,  # (49)
             beta * ((1 + w) * x_t[1] + (1 - w) * p[1]) / 2)
    assert out.mode == "mixing"
    assert out.setpoint[:2] == pytest.approx((Q * mixed[0], Q * mixed[1]), abs=1e-6)  # (31)


def test_mixing_fallbacks():
    beta = 1.5
    core = FollowerCore(params("mixing"))
    # no target: (51) the intersection alone, beta p
    shift = (0.5, 0.25)
    out = core.step(inputs(nb=ideal_neighbours(shift=shift)))
    assert out.mode == "mixing"
    assert out.setpoint[:2] == pytest.approx((Q * beta * 0.5, Q * beta * 0.25), abs=1e-9)
    # no neighbours: the target alone
    core = FollowerCore(params("mixing"))
    ix, _ = ideal_point_by_hand()
    out = core.step(inputs(pixel=pixel_of(core, (ix + 1.0, 0.0, H_TGT))))
    assert out.mode == "mixing"
    assert out.setpoint[:2] == pytest.approx((Q * beta * 1.0, 0.0), abs=1e-6)
    # neither: hold
    core = FollowerCore(params("mixing"))
    out = core.step(inputs())
    assert out.mode == "hold" and out.setpoint == (0.0, 0.0, 0.0)
