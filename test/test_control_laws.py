"""The control-law pieces: thrust.py (1)-(6), (46)-(48); velocity.py (8)-(13), (32);
shaping.py (27), (31), (33), (49)-(51); the rotation (7) of geometry.py.

Every expected value is a hand calculation written out in the test.
"""

from __future__ import annotations

import math

import pytest

from formation_follower.core.geometry import rotate2
from formation_follower.core.laws.shaping import (
    ExponentialFilter,
    clamp_length,
    deadband,
    mix,
    scale,
)
from formation_follower.core.laws.thrust import exact_rule, magnitude, sign_rule
from formation_follower.core.laws.velocity import (
    ThrustHistory,
    agree_velocity,
    candidate_velocity,
    limit_speed,
)

# Sigma_m of (2) and its inverse by hand: diag(1/80000, 1/24000)
SIGMA_INV = (1.0 / 80000.0, 0.0, 0.0, 1.0 / 24000.0)


def close(a, b, tol=1e-12):
    return all(math.isclose(x, y, rel_tol=tol, abs_tol=tol) for x, y in zip(a, b, strict=True))


# --------------------------------------------------------------------------- (1)/(46)
def test_magnitude_horizontal_error_by_hand():
    d2 = 283.0 ** 2 / 80000.0  # = 1.0011125
    assert math.isclose(magnitude(283.0, 0.0, SIGMA_INV), 1.0 - math.exp(-d2 / 2.0))
    assert math.isclose(magnitude(283.0, 0.0, SIGMA_INV), 0.393807, abs_tol=1e-6)


def test_magnitude_vertical_error_uses_c22():
    d2 = 155.0 ** 2 / 24000.0
    assert math.isclose(magnitude(0.0, -155.0, SIGMA_INV), 1.0 - math.exp(-d2 / 2.0))


def test_magnitude_zero_and_saturation():
    assert magnitude(0.0, 0.0, SIGMA_INV) == 0.0
    assert magnitude(1e6, 1e6, SIGMA_INV) == 1.0
    assert 0.0 <= magnitude(-640.0, 360.0, SIGMA_INV) < 1.0


def test_magnitude_off_diagonal_by_hand():
    # Sigma = [[4, 1], [1, 2]] -> Sigma^-1 = [[2, -1], [-1, 4]] / 7
    inv = (2 / 7, -1 / 7, -1 / 7, 4 / 7)
    e = (1.0, 2.0)
    d2 = (2 * 1 * 1 - 1 * 1 * 2 - 1 * 2 * 1 + 4 * 2 * 2) / 7  # x^T S^-1 x = 14 / 7 = 2
    assert math.isclose(d2, 2.0)
    assert math.isclose(magnitude(*e, inv), 1.0 - math.exp(-1.0))


def test_magnitude_46_in_millimetres():
    # the exact law: 0.3 m forward = 300 mm; d2 = 300^2 / 80000 = 1.125
    assert math.isclose(magnitude(300.0, 0.0, SIGMA_INV), 1.0 - math.exp(-0.5625))


# --------------------------------------------------------------------------- (3)-(6)
M = 0.4


@pytest.mark.parametrize("e, expected", [
    ((0.0, -100.0), (M, 0.0)),      # above the principal point -> forward
    ((0.0, 100.0), (-M, 0.0)),      # below -> backward
    ((100.0, 0.0), (0.0, -M)),      # right -> to the right (-y, body y left)
    ((-100.0, 0.0), (0.0, M)),      # left -> to the left
    ((50.0, -20.0), (M, -M)),       # above right -> diagonal forward-right
    ((-50.0, 20.0), (-M, M)),
    ((0.0, 0.0), (0.0, 0.0)),
])
def test_sign_rule_3_4(e, expected):
    assert sign_rule(e[0], e[1], M) == expected


@pytest.mark.parametrize("e, expected", [
    # camera yawed +90 deg: it looks along body +y (left); its image right is body forward
    ((0.0, -100.0), (0.0, M)),      # above the centre -> towards the camera's view: left
    ((0.0, 100.0), (0.0, -M)),
    ((100.0, 0.0), (M, 0.0)),       # right of the centre -> body forward
    ((-100.0, 0.0), (-M, 0.0)),
    ((30.0, -10.0), (M, M)),
])
def test_sign_rule_5_6_camera_yaw_half_pi(e, expected):
    # (5)-(6): e_x = R_c [1,0], e_y = R_c [0,1]; with cyaw = pi/2 exactly one axis
    # carries the error, the other must be exactly zero (no diagonal from rounding)
    assert sign_rule(e[0], e[1], M, cyaw=math.pi / 2) == expected


def test_sign_rule_camera_yaw_pi():
    # camera looking backwards: above the centre -> backwards, right -> to the body's left
    assert sign_rule(0.0, -100.0, M, cyaw=math.pi) == (-M, 0.0)
    assert sign_rule(100.0, 0.0, M, cyaw=math.pi) == (0.0, M)


def test_sign_rule_camera_yaw_quarter_pi():
    # cyaw = pi/4: forward error (1, 0) rotates to (0.707, 0.707): both signs positive
    assert sign_rule(0.0, -100.0, M, cyaw=math.pi / 4) == (M, M)


# --------------------------------------------------------------------------- (47)-(48)
def test_exact_rule_direction_and_length():
    m = 0.6
    ax, ay = exact_rule(3.0, -4.0, m)  # nu = atan2(-4, 3)
    assert math.isclose(ax, m * 0.6) and math.isclose(ay, m * -0.8)
    assert math.isclose(math.hypot(ax, ay), m)
    ax, ay = exact_rule(-2.0, 0.0, m)
    assert (ax, ay) == (-m, 0.0)
    assert exact_rule(0.0, 0.0, m) == (0.0, 0.0)


def test_exact_rule_matches_printed_rotation():
    # (48): [[cos nu, -sin nu], [sin nu, cos nu]] [m, 0]
    x, y, m = -1.3, 2.2, 0.37
    nu = math.atan2(y, x)
    assert close(exact_rule(x, y, m), (math.cos(nu) * m, math.sin(nu) * m))


# --------------------------------------------------------------------------- (7)
def test_rotation_7():
    s2 = math.sqrt(0.5)
    assert close(rotate2(1.0, 0.0, math.pi / 2), (0.0, 1.0))
    assert close(rotate2(0.0, 1.0, math.pi / 2), (-1.0, 0.0))
    assert close(rotate2(1.0, 0.0, math.pi / 4), (s2, s2))
    assert close(rotate2(2.0, -1.0, math.pi), (-2.0, 1.0))
    assert close(rotate2(1.0, 1.0, -math.pi / 2), (1.0, -1.0))


# --------------------------------------------------------------------------- (8)-(9)
def test_thrust_history_derivative_by_hand():
    h = ThrustHistory(3)
    seq = [(0.1, -0.5), (-0.2, 0.4), (0.3, 0.0), (-0.1, -0.1), (0.6, 0.2), (0.0, 0.0)]
    absx = [abs(a) for a, _ in seq]
    absy = [abs(b) for _, b in seq]
    got = [h.push(*a) for a in seq]
    # k < tau_a: the missing a[k - tau_a] counts as zero
    assert close(got[0], (0.1, 0.5))
    assert close(got[1], (0.2, 0.4))
    assert close(got[2], (0.3, 0.0))
    # k >= tau_a: |a[k]| - |a[k - 3]|
    assert close(got[3], (absx[3] - absx[0], absy[3] - absy[0]))  # (0.1-0.1, 0.1-0.5)
    assert close(got[4], (0.6 - 0.2, 0.2 - 0.4))
    assert close(got[5], (0.0 - 0.3, 0.0 - 0.0))


def test_thrust_history_tau_1_and_reset():
    h = ThrustHistory(1)
    assert close(h.push(0.5, 0.5), (0.5, 0.5))
    assert close(h.push(0.2, 0.7), (-0.3, 0.2))
    h.reset()
    assert close(h.push(0.2, 0.7), (0.2, 0.7))
    with pytest.raises(ValueError):
        ThrustHistory(0)


# --------------------------------------------------------------------------- (10)-(11)
def test_candidate_velocity_both_branches():
    alpha = 1.5
    v_prev = (0.2, -0.3)
    a = (0.4, -0.6)
    # a_dot > 0 on both axes: v' = alpha a + v_prev
    assert close(candidate_velocity(a, (0.1, 0.2), v_prev, alpha), (0.8, -1.2))
    # a_dot <= 0 on both: v' = v_prev
    assert candidate_velocity(a, (0.0, -0.2), v_prev, alpha) == v_prev
    # mixed: x grows, y does not
    assert close(candidate_velocity(a, (0.5, -1e-9), v_prev, alpha), (0.8, -0.3))


# --------------------------------------------------------------------------- (32)
def test_limit_speed_on_the_magnitude():
    assert limit_speed((-300.0, 0.0), 100.0) == (-100.0, 0.0)
    assert close(limit_speed((-300.0, 400.0), 100.0), (-60.0, 80.0))
    assert close(limit_speed((30.0, -40.0), 10.0), (6.0, -8.0))
    assert limit_speed((3.0, 4.0), 5.0) == (3.0, 4.0)  # at the limit: unchanged
    assert limit_speed((0.0, 0.0), 1.0) == (0.0, 0.0)


# --------------------------------------------------------------------------- (12)-(13)
def test_agree_velocity_four_cases():
    vl, vr, vo = (1.0, 2.0), (3.0, -4.0), (9.0, 9.0)
    assert agree_velocity(vl, vr, vo) == (2.0, -1.0)  # (12)
    assert agree_velocity(vl, vr, None) == (2.0, -1.0)
    assert agree_velocity(vl, None, vo) == vl  # (13)
    assert agree_velocity(None, vr, vo) == vr  # (13)
    assert agree_velocity(None, None, vo) == vo  # only this UAV sees the target
    assert agree_velocity(None, None, None) is None  # nobody: intersection rule


# --------------------------------------------------------------------------- (27), (31), (33)
def test_beta_scale():
    assert scale((1.0, -2.0), 1.5) == (1.5, -3.0)
    assert scale((1.0, -2.0), 0.0) == (0.0, 0.0)


def test_exponential_filter_unit_step_by_hand():
    f = ExponentialFilter(0.2)
    ys = [f((1.0, -1.0)) for _ in range(4)]
    # y1 = 0.2; y2 = 0.2 + 0.8 * 0.2 = 0.36; y3 = 0.2 + 0.8 * 0.36 = 0.488; y4 = 0.5904
    for y, e in zip(ys, (0.2, 0.36, 0.488, 0.5904), strict=True):
        assert math.isclose(y[0], e) and math.isclose(y[1], -e)
    f.reset()
    assert math.isclose(f((1.0, 0.0))[0], 0.2)


def test_exponential_filter_q1_passes_and_bad_q():
    f = ExponentialFilter(1.0)
    assert f((3.0, 4.0)) == (3.0, 4.0)
    assert f((-1.0, 0.5)) == (-1.0, 0.5)
    for q in (0.0, -0.1, 1.1):
        with pytest.raises(ValueError):
            ExponentialFilter(q)


def test_deadband_33():
    x = (1.0, 2.0)
    assert deadband(x, 0.05, 0.1) == (0.0, 0.0)
    assert deadband(x, 0.1, 0.1) == x  # |m| < m_max only
    assert deadband(x, 0.5, 0.1) == x
    assert deadband(x, None, 0.9) == x  # target not seen: no deadband
    assert deadband(x, 0.0, 0.0) == x  # noDoZone 0: never


# --------------------------------------------------------------------------- (49)-(51)
def test_mix_49_weights():
    xt, p, beta = (2.0, -1.0), (-4.0, 3.0), 1.5
    assert mix(xt, p, 1.0, beta) == (3.0, -1.5)  # w = 1: target only, beta xt
    assert mix(xt, p, -1.0, beta) == (-6.0, 4.5)  # w = -1: formation only, beta p
    # w = 0: beta (xt + p) / 2 = 1.5 * (-1, 1)
    assert close(mix(xt, p, 0.0, beta), (-1.5, 1.5))
    # w = 0.5: beta (1.5 xt + 0.5 p) / 2 = 1.5 * ((3 - 2) / 2, (-1.5 + 1.5) / 2)
    assert close(mix(xt, p, 0.5, beta), (0.75, 0.0))


def test_mix_51_fallbacks():
    xt, p, beta = (2.0, -1.0), (-4.0, 3.0), 2.0
    assert mix(xt, None, -1.0, beta) == (4.0, -2.0)  # the remaining point, whatever w
    assert mix(None, p, 1.0, beta) == (-8.0, 6.0)
    assert mix(None, None, 0.0, beta) == (0.0, 0.0)


def test_clamp_length():
    assert close(clamp_length((30.0, -40.0), 5.0), (3.0, -4.0))
    assert clamp_length((3.0, -4.0), 5.0) == (3.0, -4.0)
    assert clamp_length((0.0, 0.0), 5.0) == (0.0, 0.0)
    assert close(clamp_length((-10.0, 0.0), 2.5), (-2.5, 0.0))
