"""FollowerCore.step on hand-built inputs (core/follower.py).

Geometry of the hand calculations: test/follower_fixtures.py (the UAV 4 m above the
target plane, the ideal triangle of side a = 6 m with this UAV facing the centre).

Expected values come from the equations written out here (and, for pixels, from
CameraModel.project, the forward model, independent of the reprojection under test).
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from follower_fixtures import H_TGT, H_UAV, A, ideal_neighbours, inputs, pixel_of, rot
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from formation_follower.core.camera_intrinsics import CameraIntrinsics
from formation_follower.core.follower import FollowerCore
from formation_follower.core.follower_io import FollowerInputs, FollowerOutput, NeighbourInput
from formation_follower.core.params_file import load_params_file

CONFIG = Path(__file__).resolve().parents[1] / "config"
DT = 0.04
ALPHA = 1.5
Q = 0.2
K = CameraIntrinsics.thesis_default()
PP = (K.cx, K.cy)  # principal point (57)


def params(law: str, **over):
    return load_params_file(CONFIG / f"thesis_{law}.yaml", overrides=over or None)  # as printed


def ideal_point_by_hand(h=H_UAV - H_TGT, cx=0.211, cz=-0.05, cpitch=0.7):
    """Optical axis (cos p, 0, -sin p) from (cx, 0, cz) meets z = -h."""
    s = (h + cz) / math.sin(cpitch)
    return cx + s * math.cos(cpitch), 0.0


def circle_point_by_hand(c1, r1, c2, r2, near):
    """Intersection of two circles by the law of cosines, the one nearer ``near``."""
    dx, dy = c2[0] - c1[0], c2[1] - c1[1]
    d = math.hypot(dx, dy)
    phi = math.acos((d * d + r1 * r1 - r2 * r2) / (2 * d * r1))
    base = math.atan2(dy, dx)
    pts = [(c1[0] + r1 * math.cos(base + s * phi), c1[1] + r1 * math.sin(base + s * phi))
           for s in (1, -1)]
    return min(pts, key=lambda p: math.hypot(p[0] - near[0], p[1] - near[1]))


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


# --------------------------------------------------------------------------- (d) shape
@pytest.mark.parametrize("law", ["original", "exact"])
def test_neighbour_too_far_goes_to_the_intersection_with_hysteresis(law):
    core = FollowerCore(params(law))
    t0 = 10.0
    px = (PP[0], PP[1] - 60.0)
    far = ideal_neighbours(left_scale=1.5)  # left neighbour 9 m away: zeta_L = 3 > 2
    out = core.step(inputs(t=t0, pixel=px, nb=far))
    assert out.shape_bad and out.mode == "intersection"
    assert out.zeta[0] == pytest.approx(3.0) and out.zeta[1] == pytest.approx(0.0, abs=1e-9)
    p = circle_point_by_hand(far[0][:2], A, far[1][:2], A, near=(0.0, 0.0))
    assert out.intersection == pytest.approx(p, abs=1e-9)
    assert out.setpoint[:2] == pytest.approx((Q * p[0], Q * p[1]), abs=1e-9)  # beta 1
    # back in shape: the intersection is kept for distanceTimeout = 0.3 s
    good = ideal_neighbours()
    for k in range(1, 8):  # t0 + 0.04 ... t0 + 0.28
        out = core.step(inputs(t=t0 + k * DT, pixel=px, nb=good))
        assert not out.shape_bad and out.mode == "intersection", k
    out = core.step(inputs(t=t0 + 8 * DT, pixel=px, nb=good))  # 0.32 s after
    assert out.mode == "target"


def test_neighbours_lost_during_the_hysteresis_follows_the_target():
    # bad shape at t0, then both neighbours vanish within distanceTimeout: there is no
    # intersection to follow, so the candidate of (26) (the target) is used, not 'hold'
    core = FollowerCore(params("original"))
    px = (PP[0], PP[1] - 60.0)
    assert core.step(inputs(t=1.0, pixel=px, nb=ideal_neighbours(left_scale=1.5))).mode == (
        "intersection")
    out = core.step(inputs(t=1.0 + DT, pixel=px))
    assert out.mode == "target"
    assert out.setpoint[0] > 0.0


def test_shape_rules_too_close():
    close_nb = ideal_neighbours(left_scale=0.5)  # 3 m: zeta_L = -3
    naive = FollowerCore(params("original", intersectionRule="naive"))
    orig = FollowerCore(params("original", intersectionRule="original"))
    px = (PP[0], PP[1] - 60.0)
    assert naive.step(inputs(pixel=px, nb=close_nb)).mode == "intersection"  # (34)
    assert orig.step(inputs(pixel=px, nb=close_nb)).mode == "target"  # (18)


def test_single_neighbour_without_target():
    core = FollowerCore(params("original"))
    # only the left neighbour, 9 m to the left: go to 6 m from it on the line to us
    out = core.step(inputs(nb=((0.0, 9.0, 0.0), None)))
    assert out.mode == "intersection" and out.intersection_kind == "single"
    assert out.intersection == pytest.approx((0.0, 3.0))
    assert out.setpoint[:2] == pytest.approx((0.0, Q * 3.0))
    assert out.predicted_velocity is None


# --------------------------------------------------------------------------- (e) hold
@pytest.mark.parametrize("law", ["original", "exact", "mixing"])
def test_nothing_known_holds(law):
    core = FollowerCore(params(law))
    for k in range(3):
        out = core.step(inputs(t=k * DT, vel=(0.5, -0.2)))
        assert out.mode == "hold"
        assert out.setpoint == (0.0, 0.0, 0.0)
        assert out.heading_change == 0.0
        assert out.predicted_velocity is None and out.target_estimate is None


# --------------------------------------------------------------------------- (f) reset
def _sequence():
    seq = []
    for k in range(15):
        px = (PP[0] + 20.0 * math.sin(k), PP[1] - 80.0 + 5.0 * k) if k % 4 != 3 else None
        nb = ideal_neighbours(shift=(0.1 * k, -0.05 * k))
        seq.append(inputs(t=5.0 + k * DT, pixel=px, nb=nb, yaw=0.02 * k,
                          nb_vel=((0.3, 0.0) if k > 5 else None, None)))
    return seq


@pytest.mark.parametrize("law", ["original", "exact", "mixing"])
def test_backwards_time_jump_resets(law):
    seq = _sequence()
    core = FollowerCore(params(law))
    first = [core.step(i) for i in seq]
    second = [core.step(i) for i in seq]  # t jumps back to 5.0
    fresh = FollowerCore(params(law))
    expected = [fresh.step(i) for i in seq]
    assert second == expected
    assert first == expected  # and the step is deterministic
    # a non-trivial sequence
    assert any(o.setpoint != (0.0, 0.0, 0.0) for o in expected)


def test_reset_method():
    seq = _sequence()
    core = FollowerCore(params("original"))
    a = [core.step(i) for i in seq]
    core.reset()
    assert [core.step(i) for i in seq] == a


# --------------------------------------------------------------------------- (g) yaw
def test_yaw_rule_neighbours_midpoint():
    core = FollowerCore(params("original"))
    nb = ideal_neighbours(shift=(0.0, 1.0))  # midpoint (3 sqrt 3, 1)
    out = core.step(inputs(pixel=(PP[0], PP[1] - 50), nb=nb))
    psi = math.atan2(1.0, 3.0 * math.sqrt(3.0))  # (22)
    assert out.heading_change == pytest.approx(0.13 * psi, abs=1e-12)
    # yawed UAV: the same picture turned by pi/2; change relative to the current yaw
    core = FollowerCore(params("original"))
    yaw = math.pi / 2
    nb = ideal_neighbours(yaw, shift=rot(0.0, 1.0, yaw))
    out = core.step(inputs(yaw=yaw, nb=nb))
    assert out.heading_change == pytest.approx(0.13 * psi, abs=1e-12)
    # ideal triangle: straight ahead already
    core = FollowerCore(params("original"))
    out = core.step(inputs(yaw=0.7, nb=ideal_neighbours(0.7)))
    assert out.heading_change == pytest.approx(0.0, abs=1e-12)


def test_yaw_rule_bounded():
    core = FollowerCore(params("original", yawDifferenceConstant=1.0, maxHeadingChange=0.05))
    out = core.step(inputs(nb=ideal_neighbours(shift=(0.0, 3.0))))
    assert out.heading_change == pytest.approx(0.05)
    core = FollowerCore(params("original", yawDifferenceConstant=1.0, maxHeadingChange=0.05))
    out = core.step(inputs(nb=ideal_neighbours(shift=(0.0, -3.0))))
    assert out.heading_change == pytest.approx(-0.05)


def test_yaw_towards_last_target_when_lost():
    core = FollowerCore(params("exact", yawDifferenceConstant=0.5))
    X = (6.0, 2.0, H_TGT)
    core.step(inputs(pixel=pixel_of(core, X), nb=ideal_neighbours()))
    out = core.step(inputs(t=DT, nb=ideal_neighbours()))  # nobody sees it now
    assert out.heading_change == pytest.approx(0.5 * math.atan2(2.0, 6.0), abs=1e-6)


def test_yaw_formation_centre_rule():
    core = FollowerCore(params("original", yawRule="formation_centre"))
    # the chord L - R along +y: the centre is straight ahead however the UAV slipped
    out = core.step(inputs(nb=ideal_neighbours(shift=(0.0, 1.0))))
    assert out.heading_change == pytest.approx(0.0, abs=1e-12)


# --------------------------------------------------------------------------- edge cases
def test_exact_target_plane_just_below_the_body_origin():
    # h = 3.03 - 3 = 0.03 m: the plane is above the camera (cz = -0.05); a pixel near the
    # centre of the image seen with the nose up (the camera rises to z = +0.06) meets it.
    for law in ("exact", "mixing"):
        core = FollowerCore(params(law))
        inp = inputs(pixel=(640.0, 360.0), pitch=-0.5, nb=ideal_neighbours())
        inp.height = 3.03
        out = core.step(inp)
        assert all(math.isfinite(c) for c in out.setpoint)
        assert out.magnitude is None and out.predicted_velocity is None


def test_exact_level_camera_has_no_ideal_point():
    # cpitch = 0 is a valid mount: the optical axis never meets the plane, so the
    # optical_axis zero error is undefined; the step must not raise
    for law in ("exact", "mixing"):
        core = FollowerCore(params(law, cpitch=0.0))
        out = core.step(inputs(pixel=(640.0, 600.0), nb=ideal_neighbours()))
        assert out.target_estimate is not None and out.magnitude is None
        assert all(math.isfinite(c) for c in out.setpoint)


def test_kalman_options_run():
    for law in ("original", "exact", "mixing"):
        core = FollowerCore(params(law, useTargetKalman=True, useNeighboursKalman=True,
                                   usePositionPrediction=True, useCorrectedTarget=True))
        for i in _sequence():
            out = core.step(i)
            assert all(math.isfinite(c) for c in out.setpoint)


# --------------------------------------------------------------------------- properties
coord = st.floats(-200.0, 200.0)
angle = st.floats(-0.5, 0.5)
pixel = st.one_of(st.none(), st.tuples(st.floats(0.0, 1279.999), st.floats(0.0, 719.999)))
vel = st.one_of(st.none(), st.tuples(st.floats(-300.0, 300.0), st.floats(-300.0, 300.0)))
neighbour = st.one_of(
    st.none(),
    st.builds(NeighbourInput,
              rel=st.tuples(st.floats(-40.0, 40.0), st.floats(-40.0, 40.0),
                            st.floats(-5.0, 5.0)),
              predicted_velocity=vel))
tick = st.builds(
    lambda dt_, pos, r, p, y, px, h, left, right, v: (dt_, dict(
        position=pos, roll=r, pitch=p, yaw=y, pixel=px, height=h, left=left, right=right,
        velocity=v)),
    st.floats(0.001, 0.2), st.tuples(coord, coord, st.floats(0.5, 50.0)), angle, angle,
    st.floats(-math.pi, math.pi), pixel,
    st.one_of(st.none(), st.floats(0.5, 50.0, exclude_min=True, exclude_max=True)),
    neighbour, neighbour, vel)


overrides = st.fixed_dictionaries({
    "alpha": st.floats(0.0, 100.0),
    "beta": st.floats(0.0, 100.0),
    "formationShapeWeight": st.floats(-1.0, 1.0),
    "expFiltConst": st.floats(1e-6, 1.0),
    "maxSetpoint": st.floats(1e-3, 50.0),
    "maxVelocity": st.floats(1e-3, 200.0),
    "maxHeadingChange": st.floats(0.0, math.pi),
    "yawDifferenceConstant": st.floats(0.0, 1.0),
    "noDoZone": st.floats(0.0, 1.0),
    "tau_a": st.integers(1, 20),
    "distanceTimeout": st.floats(0.0, 2.0),
    "intersectionRule": st.sampled_from(["original", "naive"]),
    "idealTarget": st.sampled_from(["optical_axis", "formation_centre"]),
    "yawRule": st.sampled_from(["neighbours_midpoint", "formation_centre", "target"]),
    "useLASER": st.booleans(),
    "undistortTarget": st.booleans(),
    "useTargetKalman": st.booleans(),
    "useNeighboursKalman": st.booleans(),
    "usePositionPrediction": st.booleans(),
    "useCorrectedTarget": st.booleans(),
    "cpitch": st.floats(-1.0, 1.5),
    "cz": st.floats(-0.3, 0.3),
    "cyaw": st.sampled_from([0.0, math.pi / 2, -0.4]),
    "formationSize": st.integers(1, 12),
})


def _check_output(out: FollowerOutput, p) -> None:
    vals = list(out.setpoint) + [out.heading_change]
    for group in (out.predicted_velocity, out.target_estimate, out.intersection):
        if group is not None:
            vals += list(group)
    vals += [z for z in out.zeta if z is not None]
    if out.magnitude is not None:
        vals.append(out.magnitude)
        assert 0.0 <= out.magnitude <= 1.0
    assert all(math.isfinite(x) for x in vals), out
    assert math.hypot(*out.setpoint) <= p.maxSetpoint + 1e-9
    assert abs(out.heading_change) <= p.maxHeadingChange + 1e-12
    if out.predicted_velocity is not None:
        assert math.hypot(*out.predicted_velocity) <= p.maxVelocity * (1 + 1e-12)
    assert out.mode in ("target", "intersection", "mixing", "hold")


@pytest.mark.parametrize("law", ["original", "exact", "mixing"])
@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(over=overrides, ticks=st.lists(tick, min_size=1, max_size=4))
def test_property_outputs_finite_and_bounded(law, over, ticks):
    p = params(law, **over)
    core = FollowerCore(p)
    t = 0.0
    for dt_, kw in ticks:
        t += dt_
        out = core.step(FollowerInputs(t=t, **kw), dt_)
        _check_output(out, p)
