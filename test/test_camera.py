"""Tests of formation_follower.core.camera.model against hand calculations, OpenCV and numpy."""

import math

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from formation_follower.core.camera.intrinsics import CameraIntrinsics
from formation_follower.core.camera.model import CameraModel
from formation_follower.core.camera.mount import R_C_CV, CameraMount

K57 = np.array([[652.245476, 0.0, 632.510830], [0.0, 736.408955, 356.789219], [0.0, 0.0, 1.0]])
D58 = np.array([-0.291999, 0.055179, 0.002330, -0.001738, 0.000000])


# Rotations written out again here, independently of core.geometry.
def Rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def Ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def Rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def R_zyx(roll, pitch, yaw):
    return Rz(yaw) @ Ry(pitch) @ Rx(roll)


@pytest.fixture(scope="module")
def cam():
    return CameraModel(CameraIntrinsics.thesis_default(), CameraMount.thesis_text())


def ray_plane_heading(u, v, roll, pitch, yaw, p_uav, h, K=K57, t_bc=(0.211, 0, -0.05), cpitch=0.7):
    """Independent reference: world ray of the ideal pixel (u, v) meets z = p_z - h.

    Returns the intersection in the heading frame (or None), computed with numpy only.
    """
    R_wb = R_zyx(roll, pitch, yaw)
    R_bc = Ry(cpitch)
    # optical (z fwd, x right, y down) -> camera FLU: columns are the images of x, y, z
    R_c_cv = np.column_stack(([0, -1, 0], [0, 0, -1], [1, 0, 0]))
    c_w = np.asarray(p_uav) + R_wb @ np.asarray(t_bc, float)
    d_w = R_wb @ R_bc @ R_c_cv @ np.linalg.solve(K, [u, v, 1.0])
    z_plane = p_uav[2] - h
    if abs(d_w[2]) < 1e-15:
        return None
    s = (z_plane - c_w[2]) / d_w[2]
    if s <= 0:
        return None
    X_w = c_w + s * d_w
    return Rz(yaw).T @ (X_w - p_uav), X_w


# --------------------------------------------------------------------------- constants


def test_thesis_defaults_and_printed_matrices():
    ins = CameraIntrinsics.thesis_default()
    assert (ins.width, ins.height) == (1280, 720)
    np.testing.assert_array_equal(ins.K, K57)
    np.testing.assert_array_equal(ins.D, D58)
    assert (ins.fx, ins.fy, ins.cx, ins.cy) == (652.245476, 736.408955, 632.510830, 356.789219)
    # (37) as printed (3x3 parts)
    R_xCV = np.array([[1, 0, 0], [0, 0, 1], [0, -1, 0]])
    R_zCV = np.array([[0, 1, 0], [-1, 0, 0], [0, 0, 1]])
    np.testing.assert_array_equal(R_C_CV, R_zCV @ R_xCV)
    np.testing.assert_array_equal(R_C_CV, [[0, 0, 1], [-1, 0, 0], [0, -1, 0]])
    # (36) as printed
    m = CameraMount.thesis_text()
    c, s = math.cos(0.7), math.sin(0.7)
    np.testing.assert_allclose(m.R_bc, [[c, 0, s], [0, 1, 0], [-s, 0, c]], atol=1e-15)
    np.testing.assert_array_equal(m.t, [0.211, 0.0, -0.05])
    # positive camera pitch tilts the optical axis down
    axis = m.R_bc @ R_C_CV @ [0, 0, 1]
    np.testing.assert_allclose(axis, [c, 0, -s], atol=1e-15)


def test_value_semantics():
    a = CameraIntrinsics.thesis_default()
    b = CameraIntrinsics(1280, 720, K57.copy(), D58.copy())
    assert a == b and hash(a) == hash(b)
    assert a.undistorted() != a and not a.undistorted().has_distortion
    assert a.undistorted().with_distortion(D58) == a
    with pytest.raises(ValueError):
        a.K[0, 0] = 1.0  # read-only
    assert CameraMount.thesis_text() == CameraMount(np.array([0.211, 0, -0.05]), 0, 0.7, 0)
    assert len({CameraMount.thesis_text(), CameraMount.thesis_text()}) == 1


# ------------------------------------------------------------------------- camera_info


def test_from_camera_info_matches_default_and_pads():
    ins = CameraIntrinsics.from_camera_info(1280, 720, K57.ravel().tolist(), D58.tolist())
    assert ins == CameraIntrinsics.thesis_default()
    assert not CameraIntrinsics.from_camera_info(640, 480, K57.ravel(), []).has_distortion
    four = CameraIntrinsics.from_camera_info(640, 480, K57.ravel(), [0.1, 0.2, 0.3, 0.4])
    np.testing.assert_array_equal(four.D, [0.1, 0.2, 0.3, 0.4, 0.0])
    eight = CameraIntrinsics.from_camera_info(640, 480, K57.ravel(), [*D58, 0.0, 0.0, 0.0])
    np.testing.assert_array_equal(eight.D, D58)


@pytest.mark.parametrize(
    ("width", "height", "k", "d", "needle"),
    [
        (1280, 720, [0.0, 0, 632, 0, 736, 356, 0, 0, 1], [], "fx=0.0 must be > 0"),
        (1280, 720, [652, 0, 632, 0, -1.0, 356, 0, 0, 1], [], "fy=-1.0 must be > 0"),
        (1280, 720, [652, 0, math.nan, 0, 736, 356, 0, 0, 1], [], "finite"),
        (1280, 720, [652, 0, 632, 0, 736, 356, 0, 0, 1], [math.nan], "finite"),
        (1280, 720, [652, 0, 632, 0, 736, 356, 0, 0], [], "9"),
        (1280, 720, [652, 2.0, 632, 0, 736, 356, 0, 0, 1], [], "skew"),
        (1280, 720, [652, 0, 632, 0, 736, 356, 0, 0, 2], [], "last row"),
        (0, 720, [652, 0, 632, 0, 736, 356, 0, 0, 1], [], "width=0"),
        (1280, -5, [652, 0, 632, 0, 736, 356, 0, 0, 1], [], "height=-5"),
        (1280, 720, [652, 0, 632, 0, 736, 356, 0, 0, 1], [0.0] * 9, "at most 8"),
        (1280, 720, [652, 0, 632, 0, 736, 356, 0, 0, 1], [0, 0, 0, 0, 0, 0.1], "d[5:]"),
    ],
)
def test_from_camera_info_rejects(width, height, k, d, needle):
    with pytest.raises(ValueError, match="camera_info") as err:
        CameraIntrinsics.from_camera_info(width, height, k, d)
    assert needle in str(err.value) and "\n" not in str(err.value)


def test_mount_rejects_bad_values():
    with pytest.raises(ValueError, match="CameraMount: t="):
        CameraMount(np.array([0.0, 0.0]))
    with pytest.raises(ValueError, match="pitch=nan"):
        CameraMount(np.zeros(3), pitch=math.nan)


# -------------------------------------------------------------------------- projection


def random_pose(rng, max_tilt=0.3):
    roll, pitch = rng.uniform(-max_tilt, max_tilt, 2)
    yaw = rng.uniform(-math.pi, math.pi)
    p_uav = np.array([*rng.uniform(-50, 50, 2), rng.uniform(2.0, 15.0)])
    return roll, pitch, yaw, p_uav


def test_project_matches_cv2_projectPoints(cam):
    rng = np.random.default_rng(1)
    for _ in range(30):
        roll, pitch, yaw, p_uav = random_pose(rng)
        R_wb = R_zyx(roll, pitch, yaw)
        X_w = p_uav + rng.uniform(-20, 20, (200, 3))
        uv, in_front = cam.project(X_w, p_uav, R_wb)
        # OpenCV: world -> optical frame by rvec, tvec
        R_w_cv = R_wb @ Ry(0.7) @ np.column_stack(([0, -1, 0], [0, 0, -1], [1, 0, 0]))
        c_w = p_uav + R_wb @ [0.211, 0, -0.05]
        R_cv_w = R_w_cv.T
        rvec, _ = cv2.Rodrigues(R_cv_w)
        depth = (X_w - c_w) @ R_w_cv[:, 2]
        np.testing.assert_array_equal(in_front, depth > 0)
        # keep points where the plumb_bob polynomial is used as in an image (r < 1.5)
        Xc = (X_w - c_w) @ R_w_cv
        r = np.hypot(Xc[:, 0], Xc[:, 1]) / np.where(depth > 0, depth, np.nan)
        keep = in_front & (r < 1.5)
        assert keep.sum() > 20
        uv_cv, _ = cv2.projectPoints(X_w[keep], rvec, -R_cv_w @ c_w, K57, D58)
        np.testing.assert_allclose(uv[keep], uv_cv.reshape(-1, 2), atol=1e-6, rtol=0)
        assert np.all(np.isnan(uv[~in_front]))
        # and without distortion
        uv0, _ = cam.project(X_w[keep], p_uav, R_wb, distort=False)
        uv0_cv, _ = cv2.projectPoints(X_w[keep], rvec, -R_cv_w @ c_w, K57, np.zeros(5))
        np.testing.assert_allclose(uv0, uv0_cv.reshape(-1, 2), atol=1e-6, rtol=0)


def test_project_single_point_and_pose(cam):
    # level UAV at the origin, point straight along the optical axis -> principal point
    p_uav = np.zeros(3)
    p_c, R_w_cv = cam.camera_pose(p_uav, np.eye(3))
    np.testing.assert_allclose(p_c, [0.211, 0, -0.05])
    X = p_c + 5.0 * np.array([math.cos(0.7), 0, -math.sin(0.7)])
    uv, front = cam.project(X, p_uav, np.eye(3))
    assert uv.shape == (1, 2) and front.tolist() == [True]
    np.testing.assert_allclose(uv[0], [632.510830, 356.789219], atol=1e-9)
    # a point 1 m to the left of the axis appears left of the centre (u smaller)
    uvl, _ = cam.project(X + [0, 1.0, 0], p_uav, np.eye(3))
    assert uvl[0, 0] < 632.5


def test_in_image_boundaries(cam):
    uv = np.array(
        [
            [0.0, 0.0],
            [1279.999, 719.999],
            [1280.0, 10.0],
            [10.0, 720.0],
            [-1e-9, 5],
            [np.nan, 5],
            [100.0, 100.0],
        ]
    )
    front = np.array([True, True, True, True, True, True, False])
    assert cam.in_image(uv, front).tolist() == [True, True, False, False, False, False, False]


# ------------------------------------------------------------------------ undistortion


def test_distort_pixels_matches_cv2(cam):
    rng = np.random.default_rng(2)
    xn = rng.uniform(-1.2, 1.2, (500, 2))
    ideal = xn * [K57[0, 0], K57[1, 1]] + [K57[0, 2], K57[1, 2]]
    uv_cv, _ = cv2.projectPoints(np.c_[xn, np.ones(500)], np.zeros(3), np.zeros(3), K57, D58)
    np.testing.assert_allclose(cam.distort_pixels(ideal), uv_cv.reshape(-1, 2), atol=1e-6)


def test_undistort_distort_round_trip(cam):
    rng = np.random.default_rng(3)
    # ideal pixels whose distorted image lies inside the raw image
    ideal = np.column_stack((rng.uniform(-700, 2000, 5000), rng.uniform(-300, 1000, 5000)))
    raw = cam.distort_pixels(ideal)
    inside = cam.in_image(raw, np.ones(len(raw), bool))
    assert inside.sum() > 1000
    back = cam.undistort_pixels(raw[inside])
    err = np.abs(back - ideal[inside]).max()
    assert err < 1e-3
    # the corners are covered (the hard part: strong barrel distortion)
    assert raw[inside][:, 0].min() < 30 and raw[inside][:, 1].max() > 690
    # distort(undistort(raw)) also returns the raw pixel
    np.testing.assert_allclose(cam.distort_pixels(back), raw[inside], atol=1e-3)


def test_undistort_identity_without_distortion():
    cam0 = CameraModel(CameraIntrinsics.thesis_default().undistorted(), CameraMount.thesis_text())
    uv = np.array([[1.0, 2.0], [1279.0, 719.0]])
    out = cam0.undistort_pixels(uv)
    np.testing.assert_array_equal(out, uv)
    assert out is not uv
    np.testing.assert_array_equal(cam0.distort_pixels(uv), uv)


# ------------------------------------------------------------------------ reprojection


def test_hand_computed_level_principal_point(cam):
    h = 4.0
    # camera 0.05 m below the body origin: 3.95 m above the plane; axis 0.7 rad below
    # the horizon; 0.211 m ahead of the body origin
    x_expected = 0.211 + (h - 0.05) / math.tan(0.7)
    assert x_expected == pytest.approx(4.900605236900384, abs=1e-12)
    x, y, z = cam.reproject(632.510830, 356.789219, 0.0, 0.0, h)
    assert (x, y, z) == pytest.approx((x_expected, 0.0, -h), abs=1e-12)
    assert cam.ideal_point(h) == pytest.approx((x_expected, 0.0, -h), abs=1e-12)


def test_hand_computed_pitched_principal_point(cam):
    # UAV pitched forward (nose down) by 0.1 rad: axis 0.8 rad below the horizon, the
    # optical centre rotated by Ry(0.1) about the body origin
    h, q = 4.0, 0.1
    cx_h = 0.211 * math.cos(q) - 0.05 * math.sin(q)
    cz_h = -0.211 * math.sin(q) - 0.05 * math.cos(q)
    x_expected = cx_h + (h + cz_h) / math.tan(0.8)
    assert cam.optical_centre_heading(0.0, q) == pytest.approx((cx_h, 0.0, cz_h), abs=1e-15)
    x, y, z = cam.reproject(632.510830, 356.789219, 0.0, q, h)
    assert (x, y, z) == pytest.approx((x_expected, 0.0, -h), abs=1e-12)


def test_pitch_compensation(cam):
    h, yaw = 5.0, 0.4
    p_uav = np.array([3.0, -2.0, 10.0])
    X_h = np.array([6.0, 1.0, -h])  # fixed ground point, heading frame
    X_w = p_uav + Rz(yaw) @ X_h
    uv_level, _ = cam.project(X_w, p_uav, R_zyx(0, 0, yaw), distort=False)
    uv_pitch, _ = cam.project(X_w, p_uav, R_zyx(0, 0.1, yaw), distort=False)
    # leaning forward moves the target up in the image (smaller v) by many pixels
    assert uv_level[0, 1] - uv_pitch[0, 1] > 50
    a = cam.reproject(*uv_level[0], 0.0, 0.0, h)
    b = cam.reproject(*uv_pitch[0], 0.0, 0.1, h)
    np.testing.assert_allclose(a, X_h, atol=1e-9)
    np.testing.assert_allclose(b, X_h, atol=1e-9)
    # ignoring the pitch puts the estimate metres off
    wrong = cam.reproject(*uv_pitch[0], 0.0, 0.0, h)
    assert np.linalg.norm(np.subtract(wrong, X_h)) > 1.0


def test_reproject_matches_independent_ray_plane(cam):
    rng = np.random.default_rng(4)
    n = 0
    for _ in range(2000):
        roll, pitch, yaw, p_uav = random_pose(rng)
        h = rng.uniform(0.5, p_uav[2])
        u, v = rng.uniform(0, 1280), rng.uniform(0, 720)
        ref = ray_plane_heading(u, v, roll, pitch, yaw, p_uav, h)
        got = cam.reproject(u, v, roll, pitch, h)
        if ref is None:
            assert got is None
            continue
        n += 1
        X_h = ref[0]
        assert got is not None
        tol = 1e-9 * max(1.0, np.linalg.norm(X_h))
        np.testing.assert_allclose(got, X_h, atol=tol, rtol=0)
        Xw = cam.reproject_world(u, v, p_uav, R_zyx(roll, pitch, yaw), h)
        np.testing.assert_allclose(Xw, ref[1], atol=tol, rtol=0)
    assert n > 1500


def test_project_then_reproject_round_trip(cam):
    rng = np.random.default_rng(5)
    count = 0
    for _ in range(300):
        roll, pitch, yaw, p_uav = random_pose(rng)
        h = rng.uniform(1.0, p_uav[2])
        # targets on the plane z = p_z - h, around the camera footprint
        ahead = Rz(yaw) @ [rng.uniform(0, 25), rng.uniform(-15, 15), 0]
        X_w = p_uav + ahead
        X_w[2] = p_uav[2] - h
        R_wb = R_zyx(roll, pitch, yaw)
        raw, front = cam.project(X_w, p_uav, R_wb)  # distorted, as a detector sees it
        if not cam.in_image(raw, front)[0]:
            continue
        count += 1
        u, v = cam.undistort_pixels(raw)[0]
        got = cam.reproject(u, v, roll, pitch, h)
        np.testing.assert_allclose(got, Rz(yaw).T @ (X_w - p_uav), atol=1e-6, rtol=0)
    assert count > 50


@settings(max_examples=200, deadline=None)
@given(
    roll=st.floats(-0.3, 0.3),
    pitch=st.floats(-0.3, 0.3),
    h=st.floats(0.5, 30.0),
    fx=st.floats(-0.45, 0.45),
    fy=st.floats(0.1, 0.45),
)
def test_round_trip_property(cam, roll, pitch, h, fx, fy):
    # a target on the plane whose ideal pixel lies in the image: pick the pixel, build the
    # point from the independent reference, project it back, reproject it
    u, v = 632.5 + fx * 1280, 356.8 + fy * 720
    p_uav = np.array([0.0, 0.0, h + 1.0])
    ref = ray_plane_heading(u, v, roll, pitch, 0.3, p_uav, h)
    if ref is None:
        assert cam.reproject(u, v, roll, pitch, h) is None
        return
    X_h, X_w = ref
    uv, front = cam.project(X_w, p_uav, R_zyx(roll, pitch, 0.3), distort=False)
    assert front[0]
    np.testing.assert_allclose(uv[0], [u, v], atol=1e-6)
    got = cam.reproject(*uv[0], roll, pitch, h)
    np.testing.assert_allclose(got, X_h, atol=1e-6 * max(1.0, np.linalg.norm(X_h)), rtol=0)


def test_reproject_misses(cam):
    # the top rows look above the horizon when the camera is tilted 0.7 rad down and the
    # UAV leans back by 0.5 rad
    assert cam.reproject(640.0, 0.0, 0.0, -0.5, 4.0) is None
    assert cam.reproject(math.nan, 300.0, 0.0, 0.0, 4.0) is None
    with pytest.raises(ValueError, match="h=0.0"):
        cam.reproject(640.0, 400.0, 0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="h=-1"):
        cam.ideal_point(-1)
    flat = CameraModel(CameraIntrinsics.thesis_default(), CameraMount(np.zeros(3)))
    with pytest.raises(ValueError, match="optical axis"):
        flat.ideal_point(4.0)
    # plane above the camera (h smaller than the 0.05 m the camera sits below the body)
    with pytest.raises(ValueError, match="above the camera"):
        CameraModel(CameraIntrinsics.thesis_default(), CameraMount.thesis_text()).ideal_point(0.01)


def test_ideal_point_equals_reprojected_principal_point(cam):
    for h in (0.5, 3.0, 7.0, 20.0):
        ip = cam.ideal_point(h)
        rp = cam.reproject(cam.intrinsics.cx, cam.intrinsics.cy, 0.0, 0.0, h)
        np.testing.assert_allclose(ip, rp, atol=1e-12)
    m = CameraMount(np.array([0.1, 0.2, -0.3]), 0.05, 0.9, 0.2)
    other = CameraModel(CameraIntrinsics.thesis_default(), m)
    rp = other.reproject(other.intrinsics.cx, other.intrinsics.cy, 0.0, 0.0, 6.0)
    np.testing.assert_allclose(other.ideal_point(6.0), rp, atol=1e-12)
