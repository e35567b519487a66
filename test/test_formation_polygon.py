"""The regular polygon of the formation and its ring of neighbours
(formation_follower.core.laws.formation) against hand calculations: circumradius and side, the
poses' sides, circle, heading and order, the small rings, ring_neighbours skipping dead UAVs.
"""

from __future__ import annotations

import math

import pytest
from formation_fixtures import SQ3, TOL, dist

from formation_follower.core.geometry import rotate2, wrap_angle
from formation_follower.core.laws import formation as fm


def test_circumradius_hand_values():
    # triangle: R = a / sqrt(3); square: R = a / sqrt(2); hexagon: R = a
    assert fm.circumradius(3, 6.0) == pytest.approx(6.0 / SQ3, abs=TOL)
    assert fm.circumradius(4, 2.0) == pytest.approx(math.sqrt(2.0), abs=TOL)
    assert fm.circumradius(6, 7.0) == pytest.approx(7.0, abs=TOL)
    assert fm.circumradius(2, 6.0) == pytest.approx(3.0, abs=TOL)
    for n in range(2, 20):
        assert fm.polygon_side(n, fm.circumradius(n, 5.5)) == pytest.approx(5.5, abs=TOL)


@pytest.mark.parametrize(
    "n, side", [(1, 6.0), (0, 6.0), (3, 0.0), (3, -1.0), (3, math.nan), (2.5, 6.0), (True, 1.0)]
)
def test_circumradius_rejects(n, side):
    with pytest.raises(ValueError):
        fm.circumradius(n, side)


@pytest.mark.parametrize("n", range(3, 13))
@pytest.mark.parametrize("phase", [0.0, 0.7, -2.5])
def test_regular_polygon_sides_yaw_order(n, phase):
    a = 6.0
    centre = (3.0, -4.0)
    poses = fm.regular_polygon(n, a, centre, phase)
    assert len(poses) == n
    R = a / (2.0 * math.sin(math.pi / n))
    for k, (x, y, yaw) in enumerate(poses):
        nxt = poses[(k + 1) % n]
        # every side = a
        assert dist((x, y), nxt) == pytest.approx(a, abs=TOL)
        # on the circumcircle, facing the centre
        assert dist((x, y), centre) == pytest.approx(R, abs=TOL)
        to_c = math.atan2(centre[1] - y, centre[0] - x)
        assert abs(wrap_angle(yaw - to_c)) < TOL
        # counter-clockwise: cross((p_k - c), (p_k+1 - c)) > 0
        cross = (x - centre[0]) * (nxt[1] - centre[1]) - (y - centre[1]) * (nxt[0] - centre[0])
        assert cross > 0.0
        # left neighbour (k-1) is on the UAV's left (+y of its heading frame), right on its right
        prv = poses[(k - 1) % n]
        _, ly = rotate2(prv[0] - x, prv[1] - y, -yaw)
        _, ry = rotate2(nxt[0] - x, nxt[1] - y, -yaw)
        assert ly > 0.0 and ry < 0.0
    # UAV 1 has yaw = phase, and sits at centre - R (cos, sin) phase
    assert abs(wrap_angle(poses[0][2] - phase)) < TOL
    assert poses[0][0] == pytest.approx(centre[0] - R * math.cos(phase), abs=TOL)
    assert poses[0][1] == pytest.approx(centre[1] - R * math.sin(phase), abs=TOL)


def test_regular_polygon_triangle_by_hand():
    # a = 6: R = 2 sqrt 3; uav1 at (-2 sqrt3, 0), uav2 at 300 deg, uav3 at 60 deg
    poses = fm.regular_polygon(3, 6.0)
    r = 2.0 * SQ3
    expected = [(-r, 0.0, 0.0), (r / 2, -3.0, 2 * math.pi / 3), (r / 2, 3.0, -2 * math.pi / 3)]
    for got, exp in zip(poses, expected, strict=True):
        assert got == pytest.approx(exp, abs=TOL)
    # uav2's left neighbour is uav1: from uav2 facing the centre, uav1 is to its left
    x2, y2, yaw2 = poses[1]
    _, left_y = rotate2(poses[0][0] - x2, poses[0][1] - y2, -yaw2)
    assert left_y == pytest.approx(3.0, abs=TOL)  # a sin(30 deg): the base angle is 60 deg
    assert fm.ring_neighbours(1, [True] * 3) == (0, 2)


def test_regular_polygon_small():
    (p,) = fm.regular_polygon(1, 6.0, (1.0, 2.0))
    assert p == pytest.approx((-5.0, 2.0, 0.0), abs=TOL)  # behind the target, facing +x
    (q,) = fm.regular_polygon(1, 6.0, (1.0, 2.0), math.pi / 2)
    assert q == pytest.approx((1.0, -4.0, math.pi / 2), abs=TOL)
    p1, p2 = fm.regular_polygon(2, 6.0)
    assert p1 == pytest.approx((-3.0, 0.0, 0.0), abs=TOL)
    assert p2[:2] == pytest.approx((3.0, 0.0), abs=TOL)
    assert abs(wrap_angle(p2[2] - math.pi)) < TOL
    with pytest.raises(ValueError, match="polygon side"):
        fm.regular_polygon(3, -1.0)
    with pytest.raises(ValueError, match="formation size"):
        fm.regular_polygon(0, 1.0)


def test_ring_neighbours():
    assert fm.ring_neighbours(1, [True, True, True]) == (0, 2)
    assert fm.ring_neighbours(0, [True, True, True]) == (2, 1)
    assert fm.ring_neighbours(2, [True, True, True]) == (1, 0)
    # dead UAVs are skipped, the ring closes
    alive = [True, False, True, False, True]
    assert fm.ring_neighbours(2, alive) == (0, 4)
    assert fm.ring_neighbours(0, alive) == (4, 2)
    assert fm.ring_neighbours(1, alive) == (0, 2)  # a dead UAV's would-be neighbours
    # one other live UAV: it is both neighbours; none: (None, None)
    assert fm.ring_neighbours(0, [True, False, True]) == (2, 2)
    assert fm.ring_neighbours(0, [True, False, False]) == (None, None)
    assert fm.ring_neighbours(0, [True]) == (None, None)
    with pytest.raises(ValueError, match="UAV index"):
        fm.ring_neighbours(3, [True] * 3)
