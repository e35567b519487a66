"""The intersection of the neighbours' circles (formation_follower.core.laws.intersection):
properties (the points lie on both circles, the closer one is chosen) and hand cases
(3-4-5 triangles, tangent, disjoint, nested and single-neighbour rules, the triangle
restored).
"""

from __future__ import annotations

import math

import pytest
from formation_fixtures import SQ3, TOL, dist
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from formation_follower.core.laws import formation as fm
from formation_follower.core.laws import intersection as ix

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
