"""The yaw rules (formation_follower.core.laws.yaw_rules): the neighbours' midpoint and the
formation-centre rules point at the centre of every regular ring, a sideways slip swings
only the midpoint rule (by hand at N = 12), undefined cases, the bounded heading change.
"""

from __future__ import annotations

import math

import pytest
from formation_fixtures import SQ3, TOL

from formation_follower.core.geometry import rotate2, wrap_angle
from formation_follower.core.laws import formation as fm
from formation_follower.core.laws import yaw_rules as yr


def relative_neighbours(poses, k, slip=(0.0, 0.0)):
    """Neighbours of UAV k relative to it (world axes), after moving it by slip."""
    n = len(poses)
    x = poses[k][0] + slip[0]
    y = poses[k][1] + slip[1]
    L = poses[(k - 1) % n]
    R = poses[(k + 1) % n]
    return (L[0] - x, L[1] - y), (R[0] - x, R[1] - y), (x, y)


@pytest.mark.parametrize("n", range(3, 13))
def test_yaw_rules_point_at_centre(n):
    centre = (2.0, -1.0)
    poses = fm.regular_polygon(n, 6.0, centre, 0.3)
    for k in range(n):
        rel_L, rel_R, own = relative_neighbours(poses, k)
        to_centre = math.atan2(centre[1] - own[1], centre[0] - own[0])
        for rule in (yr.yaw_neighbours_midpoint, yr.yaw_formation_centre):
            assert abs(wrap_angle(rule(rel_L, rel_R) - to_centre)) < TOL
        assert (
            abs(wrap_angle(yr.yaw_to_point((centre[0] - own[0], centre[1] - own[1])) - to_centre))
            < TOL
        )
        # and the UAV's own yaw already is that heading
        assert abs(wrap_angle(poses[k][2] - to_centre)) < TOL


def test_yaw_rules_sideways_slip_n12():
    n, a, s = 12, 6.0, 0.3
    poses = fm.regular_polygon(n, a)
    k = 4
    yaw = poses[k][2]
    slip = rotate2(0.0, s, yaw)  # 0.3 m to the UAV's left, along the ring
    rel_L0, rel_R0, _ = relative_neighbours(poses, k)
    rel_L1, rel_R1, _ = relative_neighbours(poses, k, slip)
    swing_mid = abs(
        wrap_angle(
            yr.yaw_neighbours_midpoint(rel_L1, rel_R1) - yr.yaw_neighbours_midpoint(rel_L0, rel_R0)
        )
    )
    swing_ctr = abs(
        wrap_angle(
            yr.yaw_formation_centre(rel_L1, rel_R1) - yr.yaw_formation_centre(rel_L0, rel_R0)
        )
    )
    # hand value: the midpoint is h = R (1 - cos(2 pi / N)) ahead, the slip s sideways
    # measured on the polygon, and in closed form: R = 3 (sqrt6 + sqrt2), 1 - cos 30 deg
    h = math.hypot(0.5 * (rel_L0[0] + rel_R0[0]), 0.5 * (rel_L0[1] + rel_R0[1]))
    R = 3.0 * (math.sqrt(6.0) + math.sqrt(2.0))
    assert h == pytest.approx(R * (1.0 - SQ3 / 2.0), abs=TOL)  # docs/laws.md: 1.55 m at N = 12
    assert swing_mid == pytest.approx(math.atan(s / h), abs=TOL)  # 0.191 rad, 10.9 deg
    assert swing_ctr < 1e-12  # the chord direction does not depend on the UAV's position
    assert swing_mid > 1e6 * max(swing_ctr, 1e-15)
    # a radial slip (towards the centre) swings neither
    slip_r = rotate2(0.5, 0.0, yaw)
    rel_L2, rel_R2, _ = relative_neighbours(poses, k, slip_r)
    assert abs(wrap_angle(yr.yaw_neighbours_midpoint(rel_L2, rel_R2) - yaw)) < TOL
    assert abs(wrap_angle(yr.yaw_formation_centre(rel_L2, rel_R2) - yaw)) < TOL


def test_yaw_rules_by_hand_and_undefined():
    # L at (1, 1), R at (1, -1): midpoint (1, 0) -> 0; chord L-R = (0, 2) -> rot -90 = (2, 0) -> 0
    assert yr.yaw_neighbours_midpoint((1.0, 1.0), (1.0, -1.0)) == pytest.approx(0.0, abs=TOL)
    assert yr.yaw_formation_centre((1.0, 1.0), (1.0, -1.0)) == pytest.approx(0.0, abs=TOL)
    # UAV crossed the chord (midpoint behind it): the midpoint rule flips, the centre rule not
    assert yr.yaw_neighbours_midpoint((-1.0, 1.0), (-1.0, -1.0)) == pytest.approx(math.pi)
    assert yr.yaw_formation_centre((-1.0, 1.0), (-1.0, -1.0)) == pytest.approx(0.0, abs=TOL)
    assert yr.yaw_to_point((0.0, -2.0)) == pytest.approx(-math.pi / 2, abs=TOL)
    assert yr.yaw_neighbours_midpoint(None, (1.0, 0.0)) is None
    assert yr.yaw_neighbours_midpoint((1.0, 1.0), (-1.0, -1.0)) is None
    assert yr.yaw_formation_centre((1.0, 1.0), None) is None
    assert yr.yaw_formation_centre((1.0, 1.0), (1.0, 1.0)) is None
    assert yr.yaw_to_point(None) is None
    assert yr.yaw_to_point((0.0, 0.0)) is None


def test_heading_change():
    assert yr.heading_change(1.0, 0.5, 0.13) == pytest.approx(0.065, abs=TOL)
    # wraps the short way: from 170 deg to -170 deg is +20 deg
    d = yr.heading_change(math.radians(-170.0), math.radians(170.0), 0.5)
    assert d == pytest.approx(math.radians(10.0), abs=TOL)
    assert yr.heading_change(0.3, 0.3, 1.0) == 0.0
