"""Tests of formation_follower.core.formation against hand calculations and second methods."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from formation_follower.core import formation as fm
from formation_follower.core import intersection as ix
from formation_follower.core import shape_verification as sv
from formation_follower.core import yaw_rules as yr
from formation_follower.core.geometry import rotate2, wrap_angle

TOL = 1e-9
SQ3 = math.sqrt(3.0)


def dist(p, q):
    return math.hypot(p[0] - q[0], p[1] - q[1])


# ----------------------------------------------------------------------------- polygon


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
    # 2.1.2: uav2's left neighbour is uav1: from uav2 facing the centre, uav1 is to its left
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


# ----------------------------------------------------------------------------- circles

coord = st.floats(-100.0, 100.0, allow_nan=False)


@settings(max_examples=400, deadline=None)
@given(
    x1=coord,
    y1=coord,
    ang=st.floats(-math.pi, math.pi),
    d=st.floats(0.01, 100.0),
    r1=st.floats(0.01, 100.0),
    t=st.floats(1e-6, 1.0 - 1e-6),
)
def test_intersections_lie_on_both_circles(x1, y1, ang, d, r1, t):
    c1 = (x1, y1)
    c2 = (x1 + d * math.cos(ang), y1 + d * math.sin(ang))
    d = dist(c1, c2)
    assume(d > 1e-3)
    lo, hi = abs(d - r1), d + r1
    r2 = lo + t * (hi - lo)  # r2 in [|d - r1|, d + r1]: the circles meet
    pts = ix.circle_intersections(c1, r1, c2, r2)
    assert 1 <= len(pts) <= 2
    for p in pts:
        assert dist(p, c1) == pytest.approx(r1, abs=TOL)
        assert dist(p, c2) == pytest.approx(r2, abs=TOL)
    if len(pts) == 2:
        # ordered: first on the right of c1 -> c2
        ux, uy = c2[0] - c1[0], c2[1] - c1[1]
        side = [ux * (p[1] - c1[1]) - uy * (p[0] - c1[0]) for p in pts]
        assert side[0] < 0.0 < side[1]


@settings(max_examples=200, deadline=None)
@given(
    x1=coord,
    y1=coord,
    x2=coord,
    y2=coord,
    r1=st.floats(0.01, 100.0),
    r2=st.floats(0.01, 100.0),
    qx=coord,
    qy=coord,
)
def test_closer_intersection_chooses_closer(x1, y1, x2, y2, r1, r2, qx, qy):
    c1, c2, q = (x1, y1), (x2, y2), (qx, qy)
    d = dist(c1, c2)
    assume(d > 1e-3 and abs(r1 - r2) + 1e-6 < d < r1 + r2 - 1e-6)
    pts = ix.circle_intersections(c1, r1, c2, r2)
    assert len(pts) == 2
    p, case = ix.closer_intersection(q, c1, r1, c2, r2)
    assert case == "intersection"
    assert dist(p, q) <= min(dist(pts[0], q), dist(pts[1], q)) + 1e-12
    assert p in pts


def test_circle_intersections_by_hand():
    # unit circles at (0,0) and (1,0): (1/2, -+sqrt3/2), right of +x first
    pts = ix.circle_intersections((0.0, 0.0), 1.0, (1.0, 0.0), 1.0)
    assert pts[0] == pytest.approx((0.5, -SQ3 / 2), abs=TOL)
    assert pts[1] == pytest.approx((0.5, SQ3 / 2), abs=TOL)
    # 3-4-5: circles r=5 at (0,0) and r=5 at (8,0) meet at (4, -+3)
    pts = ix.circle_intersections((0.0, 0.0), 5.0, (8.0, 0.0), 5.0)
    assert pts[0] == pytest.approx((4.0, -3.0), abs=TOL)
    assert pts[1] == pytest.approx((4.0, 3.0), abs=TOL)
    # unequal radii, both orders: r=5 at (0,0), r=sqrt(52) at (9,0) meet at (3, -+4)
    for c1, r1, c2, r2, first in [
        ((0.0, 0.0), 5.0, (9.0, 0.0), math.sqrt(52.0), (3.0, -4.0)),
        ((9.0, 0.0), math.sqrt(52.0), (0.0, 0.0), 5.0, (3.0, 4.0)),
    ]:
        pts = ix.circle_intersections(c1, r1, c2, r2)
        assert len(pts) == 2 and pts[0] == pytest.approx(first, abs=TOL)
    # tangent outside and inside: one point
    (p,) = ix.circle_intersections((0.0, 0.0), 1.0, (3.0, 0.0), 2.0)
    assert p == pytest.approx((1.0, 0.0), abs=TOL)
    (p,) = ix.circle_intersections((0.0, 0.0), 3.0, (1.0, 0.0), 2.0)
    assert p == pytest.approx((3.0, 0.0), abs=TOL)
    (p,) = ix.circle_intersections((1.0, 0.0), 2.0, (0.0, 0.0), 3.0)
    assert p == pytest.approx((3.0, 0.0), abs=TOL)
    # disjoint, nested, concentric, identical: none
    assert ix.circle_intersections((0.0, 0.0), 1.0, (5.0, 0.0), 2.0) == ()
    assert ix.circle_intersections((0.0, 0.0), 5.0, (1.0, 0.0), 1.0) == ()
    assert ix.circle_intersections((0.0, 0.0), 5.0, (0.0, 0.0), 1.0) == ()
    assert ix.circle_intersections((1.0, 1.0), 2.0, (1.0, 1.0), 2.0) == ()


def test_closer_intersection_cases_by_hand():
    L, R = (0.0, 0.0), (8.0, 0.0)
    # intersections (4, -3) and (4, 3): candidate above -> (4, 3)
    assert ix.closer_intersection((3.0, 1.0), L, 5.0, R, 5.0) == ((4.0, 3.0), "intersection")
    p, case = ix.closer_intersection((5.0, -0.5), L, 5.0, R, 5.0)
    assert case == "intersection" and p == pytest.approx((4.0, -3.0), abs=TOL)
    # tie (candidate on the chord) -> the right of L -> R, i.e. (4, -3)
    p, _ = ix.closer_intersection((4.0, 0.0), L, 5.0, R, 5.0)
    assert p == pytest.approx((4.0, -3.0), abs=TOL)
    # tangent: the single touching point
    p, case = ix.closer_intersection((9.0, 9.0), L, 3.0, (5.0, 0.0), 2.0)
    assert case == "intersection" and p == pytest.approx((3.0, 0.0), abs=TOL)
    # too far apart: segment split 1 : 3 -> (2, 0)
    p, case = ix.closer_intersection((0.0, 5.0), L, 1.0, R, 3.0)
    assert case == "disjoint" and p == pytest.approx((2.0, 0.0), abs=TOL)
    # nested (R inside L's circle): same split rule, 10 : 2 of the segment (0,0)-(1,0)
    p, case = ix.closer_intersection((0.0, 5.0), L, 10.0, (1.0, 0.0), 2.0)
    assert case == "disjoint" and p == pytest.approx((10.0 / 12.0, 0.0), abs=TOL)
    # single neighbour: d along neighbour -> UAV (3-4-5 direction)
    p, case = ix.closer_intersection((3.0, 4.0), None, None, (0.0, 0.0), 10.0)
    assert case == "single" and p == pytest.approx((6.0, 8.0), abs=TOL)
    p, case = ix.closer_intersection((1.0, 1.0), (1.0, 5.0), 2.0, None, None)
    assert case == "single" and p == pytest.approx((1.0, 3.0), abs=TOL)
    # own position given separately from the candidate
    p, case = ix.closer_intersection((9.0, 9.0), (0.0, 0.0), 2.0, None, None, own=(0.0, -1.0))
    assert case == "single" and p == pytest.approx((0.0, -2.0), abs=TOL)
    # UAV on the neighbour: no direction -> hold; no neighbour -> hold
    assert ix.closer_intersection((1.0, 5.0), (1.0, 5.0), 2.0, None, None) == (None, "none")
    assert ix.closer_intersection((1.0, 1.0), None, None, None, None) == (None, "none")
    # coincident centres (ring of two): single rule with the mean distance
    p, case = ix.closer_intersection((0.0, 3.0), (0.0, 0.0), 4.0, (0.0, 0.0), 6.0)
    assert case == "single" and p == pytest.approx((0.0, 5.0), abs=TOL)
    assert ix.single_neighbour_point((1.0, 1.0), 2.0, (1.0, 1.0)) is None


def test_closer_intersection_restores_triangle():
    # UAV 1 of the a = 6 triangle pushed off; the rule sends it back to its vertex
    poses = fm.regular_polygon(3, 6.0)
    own = (poses[0][0] - 1.0, poses[0][1] + 0.7)
    p, case = ix.closer_intersection(own, poses[2][:2], 6.0, poses[1][:2], 6.0)
    assert case == "intersection"
    assert p == pytest.approx(poses[0][:2], abs=TOL)


# ----------------------------------------------------------------------------- shape

# Figure 7: N = 3, a = 6, eps = 1, neighbours of the UAV at (-3, 0) and (3, 0)
FIG7_L, FIG7_R = (-3.0, 0.0), (3.0, 0.0)


def test_shape_errors_by_hand():
    zL, zR = sv.shape_errors((0.0, 4.0), FIG7_L, FIG7_R, 6.0, 6.0)  # 3-4-5
    assert zL == pytest.approx(-1.0, abs=TOL) and zR == pytest.approx(-1.0, abs=TOL)
    zL, zR = sv.shape_errors((3.0, 12.0), (-2.0, 0.0), (3.0, 8.0), 6.0, 5.0)  # 5-12-13 and 4
    assert zL == pytest.approx(7.0, abs=TOL) and zR == pytest.approx(-1.0, abs=TOL)
    assert sv.shape_errors((0.0, 4.0), None, FIG7_R, None, 6.0) == (None, pytest.approx(-1.0))
    assert sv.shape_errors((0.0, 4.0), None, None, None, None) == (None, None)


@pytest.mark.parametrize(
    "uav, original_bad, naive_bad",
    [
        ((0.0, 3.0 * SQ3), False, False),  # the ideal vertex: zeta = 0, 0
        ((0.0, 4.0), False, False),  # 3-4-5: zeta = -1, -1 (naive boundary, not > eps)
        ((0.0, 0.5), False, True),  # in the corridor next to the chord: zeta ~ -2.96
        ((0.0, -3.0 * SQ3), False, False),  # mirrored vertex: good for both (distances ok)
        ((0.0, 8.0), True, True),  # too far: zeta = sqrt(73) - 6 = 2.54
        ((1.5, 3.0 * SQ3), False, False),  # slid towards R: zeta_L = 0.874, zeta_R = -0.592
        ((2.0, 3.0), False, True),  # zeta_L = sqrt(34) - 6 = -0.17, zeta_R = sqrt(10) - 6 = -2.84
        ((-6.0, 0.0), True, True),  # zeta_L = -3, zeta_R = +3
    ],
)
def test_shape_rules_figure7(uav, original_bad, naive_bad):
    zL, zR = sv.shape_errors(uav, FIG7_L, FIG7_R, 6.0, 6.0)
    assert sv.shape_is_bad(zL, zR, 1.0, "original") is original_bad
    assert sv.shape_is_bad(zL, zR, 1.0, "naive") is naive_bad


def test_shape_rules_grid_vs_annuli():
    # (34) false <=> the UAV in both annuli 5 <= |x - L| <= 7, 5 <= |x - R| <= 7 (figure 7)
    # (18) true  <=> |x - L| < 7 and |x - R| < 7
    for x in np.linspace(-10.0, 10.0, 41):
        for y in np.linspace(-10.0, 10.0, 41):
            u = (float(x), float(y))
            dL, dR = dist(u, FIG7_L), dist(u, FIG7_R)
            if min(abs(dL - 5), abs(dL - 7), abs(dR - 5), abs(dR - 7)) < 1e-9:
                continue  # skip exact boundaries (rounding)
            zL, zR = sv.shape_errors(u, FIG7_L, FIG7_R, 6.0, 6.0)
            naive_good = 5.0 <= dL <= 7.0 and 5.0 <= dR <= 7.0
            orig_good = dL < 7.0 and dR < 7.0
            assert sv.shape_is_bad(zL, zR, 1.0, "naive") is (not naive_good)
            assert sv.shape_is_bad(zL, zR, 1.0, "original") is (not orig_good)


def test_shape_rules_missing_and_boundaries():
    # (18) is strict: zeta == eps is bad; (34) is strict the other way: |zeta| == eps is good
    assert sv.shape_is_bad(1.0, 0.0, 1.0, "original") is True
    assert sv.shape_is_bad(1.0, 0.0, 1.0, "naive") is False
    assert sv.shape_is_bad(-1.0, -1.0, 1.0, "naive") is False
    # a missing neighbour's term is ignored
    assert sv.shape_is_bad(None, 0.5, 1.0, "original") is False
    assert sv.shape_is_bad(None, 1.5, 1.0, "original") is True
    assert sv.shape_is_bad(-2.0, None, 1.0, "naive") is True
    assert sv.shape_is_bad(-2.0, None, 1.0, "original") is False
    assert sv.shape_is_bad(None, None, 1.0, "naive") is False
    assert sv.shape_is_bad(None, None, 1.0, "original") is False
    with pytest.raises(ValueError, match="intersectionRule"):
        sv.shape_is_bad(0.0, 0.0, 1.0, "exact")


def test_hysteresis_timing():
    h = sv.ShapeHysteresis(0.3)
    dt = 0.04  # 25 Hz
    pattern = [False, True, True] + [False] * 12 + [True] + [False] * 10
    flags = [h.update(b, k * dt) for k, b in enumerate(pattern)]
    # bad at ticks 1, 2 (t = 0.08) -> follow until t <= 0.38: ticks 3..9 (0.12 .. 0.36)
    expected = [False, True, True] + [True] * 7 + [False] * 5 + [True] + [True] * 7 + [False] * 3
    assert flags == expected
    h.reset()
    assert h.update(False, 0.0) is False
    # boundary: exactly timeout after the last bad tick still follows
    h2 = sv.ShapeHysteresis(0.5)
    assert h2.update(True, 1.0) is True
    assert h2.update(False, 1.5) is True
    assert h2.update(False, 1.5000001) is False
    # timeout 0: only while bad
    h0 = sv.ShapeHysteresis(0.0)
    assert [h0.update(b, t) for t, b in enumerate([True, False, True])] == [True, False, True]
    with pytest.raises(ValueError, match="earlier"):
        h0.update(False, 0.5)
    with pytest.raises(ValueError, match="distanceTimeout"):
        sv.ShapeHysteresis(-1.0)


# ----------------------------------------------------------------------------- yaw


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
    assert h == pytest.approx(R * (1.0 - SQ3 / 2.0), abs=TOL)  # docs/design.md: 1.55 m at N = 12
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
