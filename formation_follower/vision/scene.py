"""Random measurement scenes of WhyCon-style patterns and the scoring of detections.

Camera pose as in ``camera_model``; truth in raw pixels and optical-frame metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from .camera_model import (
    UNDISTORT_CRITERIA,
    check_camera,
    project_points,
    true_pixel,
    world_to_optical,
)
from .pattern import Marker


@dataclass(frozen=True)
class SceneSpec:
    """Ranges of the random scenes used to measure the detector (docs/vision.md).

    ``size_px``: apparent outer diameter, px, log-uniform; ``max_view_angle``: rad; grey
    levels for ink, paper and background; blur in px, noise in grey levels; ``clutter``:
    most distractor shapes; ``wrong_ratios``: inner/outer ranges of the distractor rings.
    """

    size_px: tuple[float, float] = (20.0, 200.0)
    max_view_angle: float = np.deg2rad(55.0)
    markers: tuple[int, int] = (1, 3)
    black: tuple[float, float] = (5.0, 60.0)
    white: tuple[float, float] = (180.0, 250.0)
    background: tuple[float, float] = (40.0, 200.0)
    blur_sigma: tuple[float, float] = (0.3, 1.0)
    noise_std: tuple[float, float] = (1.0, 4.0)
    clutter: int = 12
    wrong_ratios: tuple[tuple[float, float], ...] = ((0.08, 0.25), (0.58, 0.9))


@dataclass
class Scene:
    """A random scene; ``size_px`` (M,): largest raw extent of each outer circle, px."""

    p_c: np.ndarray
    R_w_cv: np.ndarray
    markers: list[Marker]
    background: np.ndarray
    blur_sigma: float
    noise_std: float
    size_px: np.ndarray


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    q = rng.normal(size=4)
    x, y, z, w = q / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def clutter_background(
    rng: np.random.Generator, width: int, height: int, spec: SceneSpec, n_shapes: int
) -> np.ndarray:
    """A (H, W) float32 grey background: a smooth gradient and ``n_shapes`` distractors."""
    lo, hi = spec.background
    g0, g1 = rng.uniform(lo, hi, 2)
    ang = rng.uniform(0, 2 * np.pi)
    uu, vv = np.meshgrid(np.linspace(-0.5, 0.5, width), np.linspace(-0.5, 0.5, height))
    img = (0.5 * (g0 + g1) + (g1 - g0) * (np.cos(ang) * uu + np.sin(ang) * vv)).astype(np.float32)
    for _ in range(n_shapes):
        kind = int(rng.integers(7))
        c = (int(rng.integers(0, width)), int(rng.integers(0, height)))
        r = int(rng.uniform(6, 90))
        dark = float(rng.uniform(*spec.black))
        light = float(rng.uniform(*spec.white))
        # light shapes only where they cannot make a concentric ring with a dark disc
        col = light if kind <= 1 and rng.random() < 0.4 else dark
        th = int(rng.integers(1, 8))
        if kind == 0:  # rectangle, filled or outline
            p2 = (c[0] + int(rng.uniform(8, 160)), c[1] + int(rng.uniform(8, 160)))
            cv2.rectangle(img, c, p2, col, -1 if rng.random() < 0.5 else th, cv2.LINE_AA)
        elif kind == 1:
            p2 = (c[0] + int(rng.uniform(-200, 200)), c[1] + int(rng.uniform(-200, 200)))
            cv2.line(img, c, p2, col, th, cv2.LINE_AA)
        elif kind == 2:
            cv2.circle(img, c, r, col, -1, cv2.LINE_AA)
        elif kind == 3:  # plain circle without a ring, on paper
            cv2.circle(img, c, int(r * 1.2), light, -1, cv2.LINE_AA)
            cv2.circle(img, c, r, dark, max(1, int(r * rng.uniform(0.02, 0.15))), cv2.LINE_AA)
        elif kind == 4:
            cv2.ellipse(img, c, (r, int(r * rng.uniform(0.2, 1.0))), rng.uniform(0, 180),
                        0, 360, col, -1, cv2.LINE_AA)
        else:  # ring with a wrong ratio on paper, possibly squashed
            band = spec.wrong_ratios[int(rng.integers(len(spec.wrong_ratios)))]
            q = rng.uniform(*band)
            sq = rng.uniform(0.5, 1.0)
            rot = rng.uniform(0, 180)
            r = max(r, 8)
            ax = (int(1.25 * r), int(1.25 * r * sq))
            cv2.ellipse(img, c, ax, rot, 0, 360, light, -1, cv2.LINE_AA)
            cv2.ellipse(img, c, (r, max(1, int(r * sq))), rot, 0, 360, dark, -1, cv2.LINE_AA)
            cv2.ellipse(img, c, (max(1, int(r * q)), max(1, int(r * q * sq))), rot, 0, 360,
                        light, -1, cv2.LINE_AA)
    return img


def random_scene(
    rng: np.random.Generator,
    K: np.ndarray,
    D: np.ndarray | None,
    width: int,
    height: int,
    patterns: list,
    spec: SceneSpec | None = None,
    *,
    n_markers: int | None = None,
) -> Scene:
    """A random camera pose with non-overlapping, fully visible patterns.

    ``n_markers`` None: random in ``spec.markers``; 0: background only.
    """
    spec = spec if spec is not None else SceneSpec()
    K, D = check_camera(K, D, width, height)
    R_w_cv = _random_rotation(rng)
    p_c = rng.uniform(-20.0, 20.0, 3)
    if n_markers is None:
        n_markers = int(rng.integers(spec.markers[0], spec.markers[1] + 1))
    markers, sizes, boxes = [], [], []
    tries = 0
    while len(markers) < n_markers and tries < 200:
        tries += 1
        pat = patterns[len(markers) % len(patterns)]
        placed = _place_marker(rng, K, D, width, height, pat, spec, p_c, R_w_cv)
        if placed is None:
            continue
        m, box, size = placed
        if any(box[0] < b[2] and b[0] < box[2] and box[1] < b[3] and b[1] < box[3]
               for b in boxes):
            continue
        sizes.append(size)
        boxes.append(box)
        markers.append(m)
    bg = clutter_background(rng, width, height, spec, int(rng.integers(0, spec.clutter + 1)))
    return Scene(p_c, R_w_cv, markers, bg, float(rng.uniform(*spec.blur_sigma)),
                 float(rng.uniform(*spec.noise_std)), np.array(sizes))


def _place_marker(rng: np.random.Generator, K: np.ndarray, D: np.ndarray, width: int,
                  height: int, pat, spec: SceneSpec, p_c: np.ndarray, R_w_cv: np.ndarray
                  ) -> tuple[Marker, tuple[float, ...], float] | None:
    """One random pattern in view: (marker, its padded pixel box, outer extent px) or None."""
    f = float(np.sqrt(K[0, 0] * K[1, 1]))
    s = float(np.exp(rng.uniform(np.log(spec.size_px[0]), np.log(spec.size_px[1]))))
    dist = f * pat.outer_diameter / s
    uv = np.array([[rng.uniform(0, width), rng.uniform(0, height)]])
    xy = cv2.undistortPoints(uv.reshape(1, 1, 2), K, D,
                             criteria=UNDISTORT_CRITERIA).reshape(2)
    ray = np.array([xy[0], xy[1], 1.0])
    ray /= np.linalg.norm(ray)
    c_cv = dist * ray
    # normal: within max_view_angle of the direction to the camera
    th = np.arccos(1.0 - rng.random() * (1.0 - np.cos(spec.max_view_angle)))
    ps = rng.uniform(0, 2 * np.pi)
    t1 = np.cross(ray, [0.0, 1.0, 0.0])
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(ray, t1)
    n_cv = -np.cos(th) * ray + np.sin(th) * (np.cos(ps) * t1 + np.sin(ps) * t2)
    m = Marker(pat, p_c + R_w_cv @ c_cv, R_w_cv @ n_cv, float(rng.uniform(0, 2 * np.pi)),
               float(rng.uniform(*spec.black)), float(rng.uniform(*spec.white)))
    ax = m.axes() @ R_w_cv
    h = pat.half_extent
    sheet = c_cv + h * np.array([[1, 1], [1, -1], [-1, -1], [-1, 1]], float) @ ax[:2]
    if np.any(sheet[:, 2] < 0.05):
        return None
    phi = np.linspace(0.0, 2.0 * np.pi, 64, endpoint=False)
    ring = c_cv + pat.outer_radius * (np.cos(phi)[:, None] * ax[0] + np.sin(phi)[:, None]
                                      * ax[1])
    pts = project_points(K, D, np.concatenate([sheet, ring]))
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    if lo[0] < 2 or lo[1] < 2 or hi[0] > width - 3 or hi[1] > height - 3:
        return None
    rp = pts[4:]
    size = float(np.max(np.hypot(*(rp[:32] - rp[32:]).T)))
    return m, (lo[0] - 3, lo[1] - 3, hi[0] + 3, hi[1] + 3), size


@dataclass
class FrameTruth:
    """Detections of one frame against its truth, per pattern (M,).

    ``found``: a detection within ``max(3, 0.25 size)`` px; ``centre_err_px`` against
    ``true_pixel`` (NaN if not found); ``range_err``: relative 3-D error.
    """

    size_px: np.ndarray
    found: np.ndarray
    centre_err_px: np.ndarray
    range_err: np.ndarray
    id_ok: np.ndarray
    false_positives: int


def match_truth(K: np.ndarray, D: np.ndarray | None, scene: Scene, detections: list) -> FrameTruth:
    """Match detections (``u``, ``v``, ``position``, ``id``) to a scene's truth."""
    M = len(scene.markers)
    found = np.zeros(M, bool)
    cerr = np.full(M, np.nan)
    rerr = np.full(M, np.nan)
    id_ok = np.zeros(M, bool)
    used = set()
    if M:
        C = np.array([m.centre for m in scene.markers])
        uv = true_pixel(K, D, scene.p_c, scene.R_w_cv, C)
        X = world_to_optical(scene.p_c, scene.R_w_cv, C)
        for j, m in enumerate(scene.markers):
            best, bi = max(3.0, 0.25 * float(scene.size_px[j])), None
            for i, d in enumerate(detections):
                e = float(np.hypot(d.u - uv[j, 0], d.v - uv[j, 1]))
                if i not in used and e < best:
                    best, bi = e, i
            if bi is None:
                continue
            used.add(bi)
            d = detections[bi]
            found[j] = True
            cerr[j] = best
            rerr[j] = float(np.linalg.norm(np.asarray(d.position) - X[j]) / np.linalg.norm(X[j]))
            id_ok[j] = d.id == m.pattern.id
    return FrameTruth(np.asarray(scene.size_px, float), found, cerr, rerr, id_ok,
                      len(detections) - len(used))
