"""FollowerCore.step's modes and heading by hand (core/follower.py): a bad shape sends the
UAV to the intersection, with hysteresis (d); nothing known holds (e); the yaw rules'
heading change (g).

Geometry and parameters of the hand calculations: test/follower_fixtures.py; the
intersection of the neighbours' circles by the law of cosines here.
"""

from __future__ import annotations

import math

import pytest
from follower_fixtures import DT, H_TGT, PP, A, Q, ideal_neighbours, inputs, params, pixel_of, rot

from formation_follower.core.follower import FollowerCore


def circle_point_by_hand(c1, r1, c2, r2, near):
    """Intersection of two circles by the law of cosines, the one nearer ``near``."""
    dx, dy = c2[0] - c1[0], c2[1] - c1[1]
    d = math.hypot(dx, dy)
    phi = math.acos((d * d + r1 * r1 - r2 * r2) / (2 * d * r1))
    base = math.atan2(dy, dx)
    pts = [(c1[0] + r1 * math.cos(base + s * phi), c1[1] + r1 * math.sin(base + s * phi))
           for s in (1, -1)]
    return min(pts, key=lambda p: math.hypot(p[0] - near[0], p[1] - near[1]))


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
