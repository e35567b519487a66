"""WhyCon-style patterns: renderer ground truth, detector accuracy, ID decoding, roles.

The counts here are small (the suite budget); benchmarks/bench_vision.py runs the full
1,000-frame measurements and writes docs/vision.md.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from formation_follower.vision import (
    Detection,
    Marker,
    SceneSpec,
    WhyconDetector,
    WhyconPattern,
    assign_by_id,
    assign_roles,
    canonical_rotation,
    circle_poses,
    random_scene,
    render_frame,
    render_scene,
    true_pixel,
    valid_ids,
    world_to_optical,
)
from formation_follower.vision.render import match_truth, undistortion_grid
from formation_follower.vision.whycon import conic_from_moments

# Thesis camera, (57) and (58).
K = np.array([[652.245476, 0.0, 632.510830], [0.0, 736.408955, 356.789219], [0.0, 0.0, 1.0]])
D = np.array([-0.291999, 0.055179, 0.002330, -0.001738, 0.0])
W, H = 1280, 720
# Camera looking straight down from 5 m: optical x -> east, y -> south, z -> down.
R_DOWN = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])
P_UP = np.array([0.0, 0.0, 5.0])


# ------------------------------------------------------------------ pattern
def test_valid_ids_are_aperiodic_canonical_necklaces():
    ids = valid_ids(8)
    assert len(ids) == 30  # Lyndon words of length 8
    for code in ids:
        rots = {((code >> j) | (code << (8 - j))) & 0xFF for j in range(8)}
        assert len(rots) == 8 and min(rots) == code
    assert 0 not in ids and 0xFF not in ids
    assert len(valid_ids(6)) == 9


@given(st.sampled_from(valid_ids(8)), st.integers(0, 7))
def test_canonical_rotation_is_rotation_invariant(code, shift):
    rotated = ((code << shift) | (code >> (8 - shift))) & 0xFF
    assert canonical_rotation(rotated, 8) == code


def test_pattern_defaults_and_validation():
    p = WhyconPattern()
    assert p.outer_diameter == 0.4
    assert p.inner_diameter == pytest.approx(0.4 * 50 / 122)
    assert p.area_ratio == pytest.approx((50 / 122) ** 2)
    for kwargs in ({"outer_diameter": -1.0}, {"inner_diameter": 0.5},
                   {"id_bits": 8, "id": 2}, {"id_bits": 8}, {"id": 3},
                   {"id_bits": 2, "id": 1}, {"id_bits": 8, "id": 1, "id_band": (0.3, 0.8)},
                   {"paper": 0.5}):
        with pytest.raises(ValueError):
            WhyconPattern(**kwargs)


def test_reflectance_layout():
    p = WhyconPattern(id_bits=8, id=valid_ids(8)[3])  # 7 = sectors 0, 1, 2 black
    ro = p.outer_radius
    white, inside = p.reflectance(np.array([0.0, 0.5 * ro, 0.9 * ro, 0.7 * ro, 0.7 * ro, 1.1 * ro]),
                                  np.array([0.0, 0.0, 0.0, 0.05 * ro, -0.05 * ro, 0.0]))
    # centre white, inner band black, outer band black, sector 0 black, sector 7 white, paper
    assert white.tolist() == [True, False, False, False, True, True]
    assert inside.all()


# ------------------------------------------------------------------- render
def test_grid_inverts_projection():
    g = undistortion_grid(K, D, W, H)
    sel = (slice(None, None, 37), slice(None, None, 41))
    X = np.stack([g.x_n[sel].ravel(), g.y_n[sel].ravel(), np.ones(g.x_n[sel].size)], 1)
    uv = true_pixel(K, D, np.zeros(3), np.eye(3), X)
    vv, uu = np.mgrid[0:H, 0:W]
    assert np.max(np.abs(uv[:, 0] - uu[sel].ravel())) < 1e-6
    assert np.max(np.abs(uv[:, 1] - vv[sel].ravel())) < 1e-6


def test_rendered_ring_area_and_centroid_match_geometry():
    # fronto-parallel pattern, pinhole: the ink area is pi (ro^2 - ri^2) (f/Z)^2 pixels
    pat = WhyconPattern(paper=0.0)
    m = Marker(pat, [0.13, -0.07, 0.0], black=0.0, white=200.0)
    img = render_frame(K, D, W, H, P_UP, R_DOWN, [m], background=200.0, distort=False)
    ink = (200.0 - img.astype(float)) / 200.0
    fx, fy = K[0, 0], K[1, 1]
    expected = np.pi * (pat.outer_radius**2 - pat.inner_radius**2) * fx * fy / 25.0
    assert ink.sum() == pytest.approx(expected, rel=3e-3)
    vv, uu = np.mgrid[0:H, 0:W]
    u0, v0 = true_pixel(K, None, P_UP, R_DOWN, m.centre)
    assert (ink * uu).sum() / ink.sum() == pytest.approx(u0, abs=0.02)
    assert (ink * vv).sum() / ink.sum() == pytest.approx(v0, abs=0.02)


def test_rendered_distorted_small_disc_centroid_is_true_pixel():
    # a small pattern far off-axis: distortion moves it; its ink centroid follows
    pat = WhyconPattern(outer_diameter=0.1, paper=0.0)
    m = Marker(pat, [4.0, 2.0, 0.0], black=0.0, white=200.0)
    img = render_frame(K, D, W, H, P_UP, R_DOWN, [m], background=200.0)
    ink = (200.0 - img.astype(float)) / 200.0
    vv, uu = np.mgrid[0:H, 0:W]
    u0, v0 = true_pixel(K, D, P_UP, R_DOWN, m.centre)
    u_pin, v_pin = true_pixel(K, None, P_UP, R_DOWN, m.centre)
    assert np.hypot(u0 - u_pin, v0 - v_pin) > 50.0  # distortion is strong there
    assert (ink * uu).sum() / ink.sum() == pytest.approx(u0, abs=0.15)
    assert (ink * vv).sum() / ink.sum() == pytest.approx(v0, abs=0.15)


def test_render_is_deterministic_and_validates():
    m = [Marker(WhyconPattern(), [0.0, 0.0, 0.0])]
    a = render_frame(K, D, W, H, P_UP, R_DOWN, m, noise_std=3.0, rng=np.random.default_rng(5))
    b = render_frame(K, D, W, H, P_UP, R_DOWN, m, noise_std=3.0, rng=np.random.default_rng(5))
    assert a.dtype == np.uint8 and a.shape == (H, W) and np.array_equal(a, b)
    with pytest.raises(ValueError):
        render_frame(K, D, W, H, P_UP, R_DOWN, m, noise_std=1.0)
    with pytest.raises(ValueError):
        render_frame(K[:2], D, W, H, P_UP, R_DOWN, m)
    with pytest.raises(ValueError):
        render_frame(K, D, W, H, P_UP, 2.0 * R_DOWN, m)
    # the back face of a pattern is not drawn
    back = [Marker(WhyconPattern(), [0.0, 0.0, 0.0], normal=[0.0, 0.0, -1.0])]
    assert np.all(render_frame(K, D, W, H, P_UP, R_DOWN, back) == 128)


# ------------------------------------------------------------------ geometry
def test_circle_poses_recovers_the_circle():
    rng = np.random.default_rng(3)
    for _ in range(20):
        C = np.array([rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(2, 10)])
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        n = -n if n @ C > 0 else n
        e1 = np.cross(n, [0.0, 1.0, 0.0])
        e1 /= np.linalg.norm(e1)
        Hm = np.stack([0.2 * e1, 0.2 * np.cross(n, e1), C], 1)
        Hi = np.linalg.inv(Hm)
        Q = Hi.T @ np.diag([1.0, 1.0, -1.0]) @ Hi
        errs = [(np.linalg.norm(c - C), np.linalg.norm(m - n)) for c, m in circle_poses(Q, 0.2)]
        assert min(e[0] for e in errs) < 1e-9 and min(e[1] for e in errs) < 1e-9


def test_conic_from_moments_of_a_uniform_ellipse():
    a, b, th, mu = 3.0, 1.5, 0.4, np.array([0.3, -0.2])
    R = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    cov = R @ np.diag([a * a / 4, b * b / 4]) @ R.T
    Q = conic_from_moments(np.array([np.pi * a * b, *mu, cov[0, 0], cov[0, 1], cov[1, 1]]))
    p = mu + R @ np.array([a * np.cos(1.0), b * np.sin(1.0)])
    assert np.r_[p, 1.0] @ Q @ np.r_[p, 1.0] == pytest.approx(0.0, abs=1e-12)
    assert np.r_[mu, 1.0] @ Q @ np.r_[mu, 1.0] < 0


# ------------------------------------------------------------------ detector
def _run(detector, rng, patterns, frames, spec=None):
    results = []
    for _ in range(frames):
        sc = random_scene(rng, K, D, W, H, patterns, spec)
        img = render_scene(K, D, W, H, sc, rng)
        detector.reset()
        results.append(match_truth(K, D, sc, detector.detect(img)))
    cat = {k: np.concatenate([getattr(r, k) for r in results])
           for k in ("size_px", "found", "centre_err_px", "range_err", "id_ok")}
    cat["fp"] = sum(r.false_positives for r in results)
    return cat


def test_detector_single_pattern_truth():
    m = Marker(WhyconPattern(), [0.6, 0.3, 0.0], normal=[0.3, -0.2, 1.0], angle=0.3)
    img = render_frame(K, D, W, H, P_UP, R_DOWN, [m], blur_sigma=0.7, noise_std=2.0,
                       rng=np.random.default_rng(0))
    det = WhyconDetector(K, D, W, H, 0.4)
    (d,) = det.detect(img)
    uv = true_pixel(K, D, P_UP, R_DOWN, m.centre)
    X = world_to_optical(P_UP, R_DOWN, m.centre)[0]
    assert np.hypot(d.u - uv[0], d.v - uv[1]) < 0.3
    assert np.linalg.norm(d.position - X) < 0.01 * np.linalg.norm(X)
    n_true = R_DOWN.T @ m.normal
    assert np.degrees(np.arccos(np.clip(d.normal @ n_true, -1, 1))) < 5.0
    assert d.id is None and 0.5 < d.roundness <= 1.0 and d.major_px >= d.minor_px


def test_detector_accuracy_on_random_scenes():
    det = WhyconDetector(K, D, W, H, 0.4)
    r = _run(det, np.random.default_rng(101), [WhyconPattern()], 40)
    big = r["size_px"] >= 20.0
    assert big.sum() >= 60
    assert r["found"][big].mean() >= 0.99
    ok = big & r["found"]
    assert np.sqrt(np.mean(r["centre_err_px"][ok] ** 2)) <= 0.5
    assert np.sqrt(np.mean(r["range_err"][ok] ** 2)) <= 0.02
    assert np.quantile(r["range_err"][ok], 0.95) <= 0.02
    assert r["fp"] == 0


def test_detector_ids_on_random_scenes():
    ids = valid_ids(8)
    pats = [WhyconPattern(id_bits=8, id=i) for i in ids]
    det = WhyconDetector(K, D, W, H, 0.4, None, id_bits=8)
    rng = np.random.default_rng(202)
    rng.shuffle(pats)
    r = _run(det, rng, pats, 30)
    big = r["size_px"] >= 20.0
    assert big.sum() >= 45
    assert r["found"][big].mean() >= 0.98
    assert r["id_ok"][big & r["found"]].mean() >= 0.98
    assert r["fp"] == 0


def test_no_false_positives_on_clutter_and_noise():
    det = WhyconDetector(K, D, W, H, 0.4)
    det8 = WhyconDetector(K, D, W, H, 0.4, id_bits=8)
    rng = np.random.default_rng(303)
    spec = SceneSpec(clutter=40)
    n = 0
    for i in range(24):
        sc = random_scene(rng, K, D, W, H, [WhyconPattern()], spec, n_markers=0)
        if i % 4 == 0:  # pure noise
            sc.background[:] = rng.uniform(40, 200)
            sc.noise_std = 12.0
        img = render_scene(K, D, W, H, sc, rng)
        for d in (det, det8):
            d.reset()
            n += len(d.detect(img))
    assert n == 0


def test_search_window_then_fallback():
    det = WhyconDetector(K, D, W, H, 0.4)
    rng = np.random.default_rng(7)
    uv_prev = None
    for k, x in enumerate([0.0, 0.05, 0.1, 0.15, -1.5]):
        m = Marker(WhyconPattern(), [x, 0.2, 0.0])
        img = render_frame(K, D, W, H, P_UP, R_DOWN, [m], blur_sigma=0.5, noise_std=2.0,
                           rng=rng)
        (d,) = det.detect(img)
        uv = true_pixel(K, D, P_UP, R_DOWN, m.centre)
        assert np.hypot(d.u - uv[0], d.v - uv[1]) < 0.3
        if k == 0:
            assert det.last_search == "full"
        elif k < 4:
            assert det.last_search == "window"
            assert d.u > uv_prev[0]
        else:  # jumped out of the window: found by the full-frame fallback
            assert det.last_search == "fallback"
        uv_prev = uv
    det.reset()
    assert det.detect(np.full((H, W), 128, np.uint8)) == []
    assert det.last_search == "full"


def test_detector_validates_input():
    det = WhyconDetector(K, D, W, H)
    with pytest.raises(ValueError):
        det.detect(np.zeros((H, W), np.float32))
    with pytest.raises(ValueError):
        det.detect(np.zeros((W, H), np.uint8))
    with pytest.raises(ValueError):
        WhyconDetector(K, D, W, H, outer_diameter=0.0)


def test_detector_without_distortion():
    m = Marker(WhyconPattern(), [-0.8, 0.5, 0.0], normal=[0.2, 0.3, 1.0])
    img = render_frame(K, None, W, H, P_UP, R_DOWN, [m], blur_sigma=0.5)
    (d,) = WhyconDetector(K, None, W, H).detect(img)
    uv = true_pixel(K, None, P_UP, R_DOWN, m.centre)
    assert np.hypot(d.u - uv[0], d.v - uv[1]) < 0.2
    X = world_to_optical(P_UP, R_DOWN, m.centre)[0]
    assert np.linalg.norm(d.position - X) < 0.005 * np.linalg.norm(X)


# --------------------------------------------------------------------- roles
def _det_at(u, v, ident=None):
    return Detection(u, v, np.zeros(3), np.array([0.0, 0.0, -1.0]), ident, 100, 10.0, 10.0,
                     1.0, (0, 0, 1, 1))


def _pixel(tilt, depression, azimuth):
    """Pixel (no distortion) of a level-frame direction for a camera tilted down by tilt."""
    ray_l = np.array([np.cos(depression) * np.sin(azimuth), np.sin(depression),
                      np.cos(depression) * np.cos(azimuth)])
    ct, s = np.cos(tilt), np.sin(tilt)
    R_l_cv = np.array([[1.0, 0.0, 0.0], [0.0, ct, s], [0.0, -s, ct]])
    ray = R_l_cv.T @ ray_l
    p = K @ (ray / ray[2])
    return p[0], p[1]


def test_assign_roles_by_image_area():
    tilt = 0.5
    t = _det_at(*_pixel(tilt, 0.9, 0.05))
    left = _det_at(*_pixel(tilt, 0.02, -0.5))
    right = _det_at(*_pixel(tilt, -0.05, 0.45))
    got = assign_roles([right, t, left], K, tilt)
    assert got[0] is t and got[1] is left and got[2] is right and got[3] == []
    # the same pixels with no tilt: the horizon moves, all of them are 'below' it
    two = _det_at(*_pixel(tilt, 0.7, -0.3))
    tgt, _, _, errors = assign_roles([t, two, left], K, tilt)
    assert tgt is None and any("target area" in e for e in errors)
    high = _det_at(*_pixel(tilt, -0.6, 0.0))
    *_, errors = assign_roles([t, high], K, tilt)
    assert any("above" in e for e in errors)
    assert assign_roles([], K, tilt) == (None, None, None, [])


def test_assign_roles_follows_roll():
    tilt, roll = 0.5, 0.3
    # a neighbour on the right, at the horizon, in a camera rolled right side down
    ray_l = np.array([np.sin(0.4), 0.0, np.cos(0.4)])
    ct, s = np.cos(tilt), np.sin(tilt)
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, ct, s], [0.0, -s, ct]])
    cr, sr = np.cos(roll), np.sin(roll)
    Rz = np.array([[cr, -sr, 0.0], [sr, cr, 0.0], [0.0, 0.0, 1.0]])
    ray = (Rx @ Rz).T @ ray_l
    p = K @ (ray / ray[2])
    d = _det_at(p[0], p[1])
    assert assign_roles([d], K, tilt, roll=roll)[2] is d
    assert assign_roles([d], K, 0.0, R_level_cv=Rx @ Rz)[2] is d


def test_assign_by_id():
    a, b, c, c2 = (_det_at(100.0 * i, 50.0, ident) for i, ident in
                   enumerate([1, 3, 5, 5]))
    none = _det_at(500.0, 5.0)
    tgt, left, right, errors = assign_by_id([a, b, c, none], 1, 3, 5)
    assert (tgt, left, right) == (a, b, c) and len(errors) == 1
    tgt, left, right, errors = assign_by_id([a, c, c2], 1, 3, 5)
    assert left is None and right is None and any("seen 2 times" in e for e in errors)
    with pytest.raises(ValueError):
        assign_by_id([a], 1, 1, 5)


@settings(deadline=None, max_examples=5)
@given(st.integers(0, 10_000))
def test_end_to_end_roles_from_rendered_frame(seed):
    """Thesis 2.6: a UAV 7 m up with the camera 0.3 rad down sees the target below and
    two neighbours' patterns (facing it) up left and up right."""
    rng = np.random.default_rng(seed)
    tilt = 0.3
    ct, s = np.cos(tilt), np.sin(tilt)
    # world ENU, UAV at (0, 0, 7) facing +x; optical z = forward-down, x = -y_world
    R_w_cv = np.array([[0.0, -s, ct], [-1.0, 0.0, 0.0], [0.0, -ct, -s]])
    p_c = np.array([0.0, 0.0, 7.0])
    x_t = rng.uniform(8.5, 10.0)
    target = Marker(WhyconPattern(), [x_t, rng.uniform(-0.5, 0.5), 0.5])
    nbs = []
    for side in (1.0, -1.0):  # left (+y), right (-y)
        c = np.array([5.2, side * 3.0, 7.0 + rng.uniform(-0.2, 0.2)])
        nbs.append(Marker(WhyconPattern(), c, normal=p_c - c))
    img = render_frame(K, D, W, H, p_c, R_w_cv, [target, *nbs], background=110.0,
                       blur_sigma=0.6, noise_std=2.0, rng=rng)
    dets = WhyconDetector(K, D, W, H).detect(img)
    tgt, left, right, errors = assign_roles(dets, K, tilt, D=D)
    assert errors == []
    for d, m in ((tgt, target), (left, nbs[0]), (right, nbs[1])):
        uv = true_pixel(K, D, p_c, R_w_cv, m.centre)
        assert np.hypot(d.u - uv[0], d.v - uv[1]) < 0.5
