"""Tests of core.estimation.slope: tilted planes built here, hand cases, OpenCV."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from formation_follower.core.camera.intrinsics import CameraIntrinsics
from formation_follower.core.camera.model import CameraModel
from formation_follower.core.camera.mount import CameraMount
from formation_follower.core.estimation.slope import plane_normal, slope_corrected_target


def Rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def Ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def Rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def sloped_scene(rng, H=7.0, h_t=0.5):
    """A ground z = sx x + sy y + c, a UAV and two neighbours H above it, a target h_t above.

    Returns the heading-frame positions (neighbours, target; the target is resampled until
    it lies at least 1 m below the UAV) and the height difference h.
    """
    sx, sy = rng.uniform(-0.3, 0.3, 2)
    c0 = rng.uniform(-5, 5)

    def ground(x, y):
        return sx * x + sy * y + c0

    xy = rng.uniform(-30, 30, 2)
    yaw = rng.uniform(-math.pi, math.pi)
    P = np.array([*xy, ground(*xy) + H])
    # neighbours: ahead-left and ahead-right of the UAV (ring order), 4..8 m away
    a, b = rng.uniform(2, 5), rng.uniform(2, 6)
    nbrs = []
    for side in (+1, -1):
        q = xy + Rz(yaw)[:2, :2] @ [a + rng.uniform(-1, 1), side * b]
        nbrs.append(np.array([*q, ground(*q) + H]))
    tq = xy + Rz(yaw)[:2, :2] @ [rng.uniform(2, 20), rng.uniform(-8, 8)]
    T = np.array([*tq, ground(*tq) + h_t])
    to_h = Rz(yaw).T
    x_L, x_R = (to_h @ (n - P) for n in nbrs)
    X = to_h @ (T - P)
    if X[2] > -1.0:  # up the slope and above the UAV: no camera ray sees it from above
        return sloped_scene(rng, H, h_t)
    return x_L, x_R, X, H - h_t, (P, yaw, to_h)


def horizontal_hit(origin, X, h):
    """The ray from ``origin`` through ``X`` meets the horizontal plane z = -h."""
    d = X - origin
    s = (-h - origin[2]) / d[2]
    return origin + s * d


def test_plane_normal_is_cross_product():
    rng = np.random.default_rng(10)
    for _ in range(50):
        x_L, x_R = rng.normal(size=(2, 3))
        np.testing.assert_allclose(plane_normal(x_L, x_R), np.cross(x_R, x_L), atol=1e-14)
    # ring order: left neighbour at +y, right at -y -> the normal points up
    assert plane_normal([3.0, 2.0, 0.0], [3.0, -2.0, 0.0])[2] > 0


def test_hand_computed_slope():
    # ground z = s x: neighbours at (a, +-b, s a); n = (-2abs, 0, 2ab)
    a, b, s, h = 3.0, 2.0, 0.1, 4.0
    assert plane_normal([a, b, s * a], [a, -b, s * a]) == pytest.approx(
        (-2 * a * b * s, 0.0, 2 * a * b), abs=1e-14
    )
    t = (6.0, 0.0, -h)
    # the line (6p, 0, -4p) meets z = 0.1 x - 4 at -4p = 0.6p - 4, p = 4 / 4.6
    p = 4.0 / 4.6
    got = slope_corrected_target(t, [a, b, s * a], [a, -b, s * a], h)
    assert got == pytest.approx((6.0 * p, 0.0, -4.0 * p), abs=1e-14)
    assert got[2] == pytest.approx(0.1 * got[0] - 4.0, abs=1e-14)


def test_tilted_plane_recovers_target_thesis_line():
    """Ray from the UAV origin (thesis (55)): the correction is exact."""
    rng = np.random.default_rng(11)
    for _ in range(500):
        x_L, x_R, X_true, h, _ = sloped_scene(rng)
        t = horizontal_hit(np.zeros(3), X_true, h)
        assert t[2] == pytest.approx(-h)
        got = slope_corrected_target(t, x_L, x_R, h)
        np.testing.assert_allclose(got, X_true, atol=1e-9, rtol=0)


def test_tilted_plane_recovers_target_from_camera_origin():
    """Ray from an offset optical centre: exact with ``origin`` = that centre."""
    rng = np.random.default_rng(12)
    for _ in range(500):
        x_L, x_R, X_true, h, _ = sloped_scene(rng)
        c = np.array([0.211, 0.03, -0.05]) + rng.uniform(-0.1, 0.1, 3)
        t = horizontal_hit(c, X_true, h)
        got = slope_corrected_target(t, x_L, x_R, h, origin=c)
        np.testing.assert_allclose(got, X_true, atol=1e-9, rtol=0)


def test_full_pipeline_with_camera():
    """Distorted pixel -> undistort -> reproject (attitude compensated) -> slope correction."""
    cam = CameraModel(CameraIntrinsics.thesis_default(), CameraMount.thesis_text())
    rng = np.random.default_rng(13)
    seen = 0
    literal_err = []
    for _ in range(400):
        x_L, x_R, X_true, h, (P, yaw, to_h) = sloped_scene(rng)
        roll, pitch = rng.uniform(-0.2, 0.2, 2)
        R_wb = Rz(yaw) @ Ry(pitch) @ Rx(roll)
        X_w = P + to_h.T @ X_true
        raw, front = cam.project(X_w, P, R_wb)
        if not cam.in_image(raw, front)[0]:
            continue
        seen += 1
        u, v = cam.undistort_pixels(raw)[0]
        t = cam.reproject(u, v, roll, pitch, h)
        c = cam.optical_centre_heading(roll, pitch)
        got = slope_corrected_target(t, x_L, x_R, h, origin=c)
        np.testing.assert_allclose(got, X_true, atol=1e-6, rtol=0)
        lit = slope_corrected_target(t, x_L, x_R, h)
        literal_err.append(np.linalg.norm(np.subtract(lit, X_true)))
    assert seen > 100
    # the literal thesis line through the body origin is close but not exact
    assert 1e-4 < max(literal_err) < 1.0


@settings(max_examples=200, deadline=None)
@given(
    t1=st.floats(-30, 30),
    t2=st.floats(-30, 30),
    h=st.floats(0.1, 50),
    lx=st.floats(0.5, 10),
    ly=st.floats(0.5, 10),
    rx=st.floats(0.5, 10),
    ry=st.floats(-10, -0.5),
)
def test_flat_ground_leaves_target_unchanged(t1, t2, h, lx, ly, rx, ry):
    t = (t1, t2, -h)
    got = slope_corrected_target(t, (lx, ly, 0.0), (rx, ry, 0.0), h)
    assert got == pytest.approx(t, abs=1e-12)


def test_degenerate_inputs_return_none():
    t = (5.0, 1.0, -4.0)
    # neighbours collinear with the UAV
    assert slope_corrected_target(t, (3.0, 2.0, 0.1), (-3.0, -2.0, -0.1), 4.0) is None
    assert slope_corrected_target(t, (3.0, 2.0, 0.1), (6.0, 4.0, 0.2), 4.0) is None
    assert slope_corrected_target(t, (0.0, 0.0, 0.0), (6.0, 4.0, 0.2), 4.0) is None
    # vertical formation plane (n3 = 0)
    assert slope_corrected_target(t, (3.0, 0.0, 1.0), (3.0, 0.0, -1.0), 4.0) is None
    # formation plane z = 0.8 x through the UAV, target plane z = 0.8 x - 4
    x_L, x_R = (3.0, 2.0, 2.4), (3.0, -2.0, 2.4)
    # line through the origin along (5, 0, 4), parallel to the planes: never meets them
    assert slope_corrected_target((5.0, 0.0, 4.0), x_L, x_R, 4.0) is None
    # (-10p, 0, -4p) meets the target plane at p = 4 / (4 - 8) = -1: behind the UAV
    assert slope_corrected_target((-10.0, 0.0, -4.0), x_L, x_R, 4.0) is None
    # ... while (-4, 0, -4) meets it at p = 4 / (4 - 3.2) = 5, ahead
    assert slope_corrected_target((-4.0, 0.0, -4.0), x_L, x_R, 4.0) == pytest.approx(
        (-20.0, 0.0, -20.0), abs=1e-12
    )
    assert slope_corrected_target((5.0, 0.0, math.nan), x_L, x_R, 4.0) is None
    with pytest.raises(ValueError, match="h=0"):
        slope_corrected_target(t, x_L, x_R, 0)
