"""Rendering of WhyCon-style markers into a mono8 camera image with known ground truth.

Camera: ``K`` (3, 3), ``D`` (5,) plumb_bob, ``width`` x ``height`` pixels; pose: the
optical centre ``p_c`` (3,) in the world (ENU, metres) and ``R_w_cv`` (3, 3), the
rotation from the optical frame (z forward, x right, y down) to the world.
Pixel coordinates are OpenCV's: the centre of pixel (row i, column j) is (u, v) = (j, i).

Method: each marker is ray-traced in the ideal pinhole image (no distortion) over its
bounding box, with ``supersample`` x ``supersample`` rays per pixel (box-filter
anti-aliasing, so edges and centres are unbiased); the patch, premultiplied by its
coverage, is then pulled into the raw (distorted) image with ``cv2.remap`` through a
per-camera map that gives, for every raw pixel, its undistorted source pixel
(``cv2.undistortPoints`` on the pixel grid, iterated to convergence, cached). Then the
optional Gaussian blur (the optics) and additive Gaussian noise (the sensor).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np

from .pattern import Marker

#: cv2.undistortPoints: iterate to convergence (the default 5 iterations leave pixels of
#: error in the corners of the thesis camera).
_UNDISTORT_CRITERIA = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 100, 1e-10)


@dataclass(frozen=True)
class UndistortionGrid:
    """Undistorted coordinates of every raw pixel of one camera (read-only arrays).

    Attributes
    ----------
    x_n, y_n : np.ndarray, shape (H, W), float64
        Normalised undistorted coordinates (x/z, y/z in the optical frame) of each raw
        pixel centre.
    map_u, map_v : np.ndarray, shape (H, W), float32
        The same as ideal (pinhole, ``K``) pixel coordinates: the ``cv2.remap`` maps.
    jac : np.ndarray, shape (H, W), float64
        Area of each raw pixel in the normalised undistorted plane (Jacobian determinant).
    extent : tuple of float
        (u_min, u_max, v_min, v_max) of ``map_u``, ``map_v``: the ideal image the raw one sees.
    """

    x_n: np.ndarray
    y_n: np.ndarray
    map_u: np.ndarray
    map_v: np.ndarray
    jac: np.ndarray
    extent: tuple[float, float, float, float]


def check_camera(K: np.ndarray, D: np.ndarray | None, width: int, height: int):
    """Validate and normalise a camera.

    Returns
    -------
    K : np.ndarray, shape (3, 3), float64
    D : np.ndarray, shape (5,), float64 (zeros when None)
    """
    K = np.asarray(K, dtype=float)
    if K.shape != (3, 3) or not np.all(np.isfinite(K)) or K[0, 0] <= 0 or K[1, 1] <= 0:
        raise ValueError(f"camera matrix K must be a finite (3, 3) with fx, fy > 0, got {K!r}")
    D = np.zeros(5) if D is None else np.asarray(D, dtype=float).reshape(-1)
    if D.shape != (5,) or not np.all(np.isfinite(D)):
        raise ValueError(f"distortion D must be 5 finite plumb_bob coefficients, got {D!r}")
    if int(width) < 8 or int(height) < 8:
        raise ValueError(f"image size {width} x {height} must be at least 8 x 8 pixels")
    return K, D


def undistortion_grid(K: np.ndarray, D: np.ndarray | None, width: int, height: int):
    """The cached ``UndistortionGrid`` of a camera.

    Parameters
    ----------
    K : np.ndarray, shape (3, 3)
        Camera matrix, pixels.
    D : np.ndarray, shape (5,) or None
        plumb_bob distortion (k1, k2, p1, p2, k3).
    width, height : int
        Image size, pixels.
    """
    K, D = check_camera(K, D, width, height)
    return _grid(tuple(K.ravel()), tuple(D), int(width), int(height))


@lru_cache(maxsize=8)
def _grid(Kt: tuple, Dt: tuple, width: int, height: int) -> UndistortionGrid:
    K = np.array(Kt).reshape(3, 3)
    D = np.array(Dt)
    uu, vv = np.meshgrid(np.arange(width, dtype=float), np.arange(height, dtype=float))
    pts = np.stack([uu.ravel(), vv.ravel()], axis=1).reshape(-1, 1, 2)
    if np.any(D != 0.0):
        xy = cv2.undistortPoints(pts, K, D, criteria=_UNDISTORT_CRITERIA).reshape(-1, 2)
    else:
        xy = (np.linalg.solve(K, np.stack([uu.ravel(), vv.ravel(), np.ones(uu.size)]))[:2]).T
    x_n = xy[:, 0].reshape(height, width)
    y_n = xy[:, 1].reshape(height, width)
    map_u = (K[0, 0] * x_n + K[0, 1] * y_n + K[0, 2]).astype(np.float32)
    map_v = (K[1, 1] * y_n + K[1, 2]).astype(np.float32)
    dxu, dxv = np.gradient(x_n, axis=1), np.gradient(x_n, axis=0)
    dyu, dyv = np.gradient(y_n, axis=1), np.gradient(y_n, axis=0)
    jac = np.abs(dxu * dyv - dxv * dyu)
    for a in (x_n, y_n, map_u, map_v, jac):
        a.flags.writeable = False
    extent = (float(map_u.min()), float(map_u.max()), float(map_v.min()), float(map_v.max()))
    return UndistortionGrid(x_n, y_n, map_u, map_v, jac, extent)


def project_points(K: np.ndarray, D: np.ndarray | None, X_cv: np.ndarray) -> np.ndarray:
    """Raw (distorted) pixels of points given in the optical frame.

    Parameters
    ----------
    K : np.ndarray, shape (3, 3)
    D : np.ndarray, shape (5,) or None
    X_cv : np.ndarray, shape (N, 3)
        Points in the optical frame, metres, z > 0.

    Returns
    -------
    np.ndarray, shape (N, 2)
        (u, v) pixels of the raw image.
    """
    X = np.ascontiguousarray(np.asarray(X_cv, dtype=float).reshape(-1, 1, 3))
    D = np.zeros(5) if D is None else np.asarray(D, dtype=float)
    uv, _ = cv2.projectPoints(X, np.zeros(3), np.zeros(3), np.asarray(K, float), D)
    return uv.reshape(-1, 2)


def world_to_optical(p_c: np.ndarray, R_w_cv: np.ndarray, X_w: np.ndarray) -> np.ndarray:
    """Points from the world to the optical frame: ``X_cv = R_w_cv^T (X_w - p_c)``.

    Parameters
    ----------
    p_c : np.ndarray, shape (3,)
    R_w_cv : np.ndarray, shape (3, 3)
    X_w : np.ndarray, shape (N, 3) or (3,)

    Returns
    -------
    np.ndarray, shape (N, 3)
    """
    X_w = np.asarray(X_w, dtype=float).reshape(-1, 3)
    return (X_w - np.asarray(p_c, dtype=float).reshape(1, 3)) @ np.asarray(R_w_cv, float)


def true_pixel(
    K: np.ndarray, D: np.ndarray | None, p_c: np.ndarray, R_w_cv: np.ndarray, X_w: np.ndarray
) -> np.ndarray:
    """Ground-truth raw pixel of world points (``cv2.projectPoints`` with ``K``, ``D``).

    Parameters
    ----------
    K : np.ndarray, shape (3, 3)
    D : np.ndarray, shape (5,) or None
    p_c : np.ndarray, shape (3,)
        Optical centre in the world, metres.
    R_w_cv : np.ndarray, shape (3, 3)
        Optical frame to world rotation.
    X_w : np.ndarray, shape (3,) or (N, 3)
        World points (a marker centre), metres.

    Returns
    -------
    np.ndarray, shape (2,) or (N, 2)
        (u, v), pixels; NaN for points not in front of the camera.
    """
    single = np.asarray(X_w).ndim == 1
    X_cv = world_to_optical(p_c, R_w_cv, X_w)
    uv = project_points(K, D, X_cv)
    uv[X_cv[:, 2] <= 0.0] = np.nan
    return uv[0] if single else uv


def _check_pose(p_c: np.ndarray, R_w_cv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    p_c = np.asarray(p_c, dtype=float).reshape(-1)
    R = np.asarray(R_w_cv, dtype=float)
    if p_c.shape != (3,) or not np.all(np.isfinite(p_c)):
        raise ValueError(f"camera position p_c must be 3 finite numbers, got {p_c!r}")
    if R.shape != (3, 3) or not np.allclose(R @ R.T, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
        raise ValueError("camera rotation R_w_cv must be a (3, 3) rotation matrix")
    return p_c, R


def _ideal_patch(
    Kinv: np.ndarray, marker: Marker, c: np.ndarray, axes: np.ndarray,
    u0: int, v0: int, w: int, h: int, ss: int, max_samples: int,
) -> tuple[np.ndarray, np.ndarray]:
    """Ray-trace one marker over an ideal-image box.

    Parameters
    ----------
    Kinv : np.ndarray, shape (3, 3)
        Inverse camera matrix.
    marker : Marker
    c : np.ndarray, shape (3,)
        Marker centre in the optical frame, metres.
    axes : np.ndarray, shape (3, 3)
        Rows e1, e2, n of the marker in the optical frame.
    u0, v0, w, h : int
        Box: ideal pixels u0..u0+w-1, v0..v0+h-1.
    ss : int
        Rays per pixel along each axis.
    max_samples : int
        Rays traced at once (memory bound); rows are processed in chunks.

    Returns
    -------
    value : np.ndarray, shape (h, w), float32
        Grey level times coverage (premultiplied).
    alpha : np.ndarray, shape (h, w), float32
        Coverage of the pixel by the sheet, 0..1.
    """
    e1, e2, n = axes
    off = (np.arange(ss) + 0.5) / ss - 0.5
    us = (u0 + np.arange(w)[:, None] + off[None, :]).ravel()
    value = np.empty((h, w), np.float32)
    alpha = np.empty((h, w), np.float32)
    # ray d = Kinv [u, v, 1] (linear in u, v); plane n.(X - c) = 0 -> t = n.c / n.d
    nc, e1c, e2c = float(n @ c), float(e1 @ c), float(e2 @ c)
    # rows: d/du, d/dv and the constant of (n.d, e1.d, e2.d)
    gu, gv, g0 = Kinv.T @ np.stack([n, e1, e2], axis=1)
    rows = max(1, int(max_samples // max(1, w * ss * ss)))
    for r0 in range(0, h, rows):
        r1 = min(h, r0 + rows)
        vs = (v0 + np.arange(r0, r1)[:, None] + off[None, :]).ravel()
        U = us[None, :]
        V = vs[:, None]
        nd = gu[0] * U + gv[0] * V + g0[0]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = nc / nd
        ok = t > 0.0
        a = t * (gu[1] * U + gv[1] * V + g0[1]) - e1c
        b = t * (gu[2] * U + gv[2] * V + g0[2]) - e2c
        a = np.where(ok, a, 1e9)
        b = np.where(ok, b, 1e9)
        white, inside = marker.pattern.reflectance(a, b)
        grey = np.where(white, marker.white, marker.black)
        cov = inside.astype(np.float32)
        shp = (r1 - r0, ss, w, ss)
        alpha[r0:r1] = cov.reshape(shp).mean(axis=(1, 3))
        value[r0:r1] = (grey * cov).reshape(shp).mean(axis=(1, 3))
    return value, alpha


def render_frame(
    K: np.ndarray,
    D: np.ndarray | None,
    width: int,
    height: int,
    p_c: np.ndarray,
    R_w_cv: np.ndarray,
    markers: list[Marker],
    *,
    background: float | np.ndarray = 128.0,
    blur_sigma: float = 0.0,
    noise_std: float = 0.0,
    rng: np.random.Generator | None = None,
    distort: bool = True,
    supersample: int = 4,
    max_samples: int = 2_000_000,
) -> np.ndarray:
    """Render markers into a raw camera image.

    Parameters
    ----------
    K : np.ndarray, shape (3, 3)
        Camera matrix, pixels.
    D : np.ndarray, shape (5,) or None
        plumb_bob distortion (k1, k2, p1, p2, k3).
    width, height : int
        Image size, pixels.
    p_c : np.ndarray, shape (3,)
        Optical centre in the world (ENU), metres.
    R_w_cv : np.ndarray, shape (3, 3)
        Rotation from the optical frame to the world.
    markers : list of Marker
        Painted far to near; only front faces are drawn.
    background : float or np.ndarray, shape (H, W)
        Grey level(s) of the raw image behind the markers (used as is, undistorted).
    blur_sigma : float
        Standard deviation of the Gaussian blur, pixels (0 = none).
    noise_std : float
        Standard deviation of additive Gaussian noise, grey levels (needs ``rng``).
    rng : np.random.Generator or None
        Source of the noise.
    distort : bool
        Apply the lens distortion ``D``; False renders the pinhole image (``D`` ignored).
    supersample : int
        Rays per pixel along each axis (anti-aliasing).
    max_samples : int
        Rays traced at once per chunk (bounds memory).

    Returns
    -------
    np.ndarray, shape (H, W), uint8
        The mono8 image.
    """
    K, D = check_camera(K, D, width, height)
    p_c, R = _check_pose(p_c, R_w_cv)
    width, height = int(width), int(height)
    if blur_sigma < 0.0 or noise_std < 0.0 or not np.isfinite(blur_sigma + noise_std):
        raise ValueError(f"blur_sigma {blur_sigma} and noise_std {noise_std} must be >= 0")
    if noise_std > 0.0 and rng is None:
        raise ValueError("noise_std > 0 needs rng, a numpy Generator")
    if int(supersample) < 1:
        raise ValueError(f"supersample {supersample} must be >= 1")
    if np.ndim(background) == 0:
        img = np.full((height, width), float(background), np.float32)
    else:
        img = np.array(background, dtype=np.float32)
        if img.shape != (height, width):
            raise ValueError(f"background shape {img.shape} != image ({height}, {width})")
    distort = bool(distort) and bool(np.any(D != 0.0))
    grid = undistortion_grid(K, D, width, height) if distort else None
    if grid is not None:
        ext = grid.extent
    else:
        ext = (0.0, width - 1.0, 0.0, height - 1.0)
    Kinv = np.linalg.inv(K)

    items = []
    for m in markers:
        c = world_to_optical(p_c, R, m.centre)[0]
        axes = m.axes() @ R  # rows e1, e2, n in the optical frame
        if float(axes[2] @ c) >= 0.0:  # back face (or edge-on) towards the camera
            continue
        items.append((float(np.linalg.norm(c)), m, c, axes))
    items.sort(key=lambda it: -it[0])

    for _, m, c, axes in items:
        hx = m.pattern.half_extent
        corners = c[None, :] + hx * np.array(
            [[1, 1], [1, -1], [-1, -1], [-1, 1]], float) @ axes[:2]
        u_lo, u_hi, v_lo, v_hi = ext[0] - 2, ext[1] + 2, ext[2] - 2, ext[3] + 2
        if np.all(corners[:, 2] > 1e-6):
            pu = corners @ K.T
            pu = pu[:, :2] / pu[:, 2:3]
            u_lo, u_hi = max(u_lo, pu[:, 0].min() - 1), min(u_hi, pu[:, 0].max() + 1)
            v_lo, v_hi = max(v_lo, pu[:, 1].min() - 1), min(v_hi, pu[:, 1].max() + 1)
        elif np.all(corners[:, 2] <= 0.0):
            continue
        if u_lo >= u_hi or v_lo >= v_hi:
            continue
        iu0, iv0 = int(np.floor(u_lo)), int(np.floor(v_lo))
        iu1, iv1 = int(np.ceil(u_hi)), int(np.ceil(v_hi))
        w, h = iu1 - iu0 + 1, iv1 - iv0 + 1
        val, alp = _ideal_patch(Kinv, m, c, axes, iu0, iv0, w, h, int(supersample), max_samples)
        if grid is None:
            # pinhole: the ideal box is the raw box
            x0, y0 = max(0, iu0), max(0, iv0)
            x1, y1 = min(width, iu1 + 1), min(height, iv1 + 1)
            if x0 >= x1 or y0 >= y1:
                continue
            A = alp[y0 - iv0:y1 - iv0, x0 - iu0:x1 - iu0]
            P = val[y0 - iv0:y1 - iv0, x0 - iu0:x1 - iu0]
        else:
            # raw box: the distorted image of the ideal box's perimeter
            s = np.linspace(0.0, 1.0, 65)
            per = np.concatenate([
                np.stack([iu0 + s * (w - 1), np.full_like(s, iv0)], 1),
                np.stack([iu0 + s * (w - 1), np.full_like(s, iv1)], 1),
                np.stack([np.full_like(s, iu0), iv0 + s * (h - 1)], 1),
                np.stack([np.full_like(s, iu1), iv0 + s * (h - 1)], 1),
            ])
            ray = np.concatenate([per, np.ones((per.shape[0], 1))], 1) @ Kinv.T
            raw = project_points(K, D, ray)
            x0 = max(0, int(np.floor(raw[:, 0].min())) - 2)
            y0 = max(0, int(np.floor(raw[:, 1].min())) - 2)
            x1 = min(width, int(np.ceil(raw[:, 0].max())) + 3)
            y1 = min(height, int(np.ceil(raw[:, 1].max())) + 3)
            if x0 >= x1 or y0 >= y1:
                continue
            mu = grid.map_u[y0:y1, x0:x1] - np.float32(iu0)
            mv = grid.map_v[y0:y1, x0:x1] - np.float32(iv0)
            A = cv2.remap(alp, mu, mv, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT,
                          borderValue=0)
            P = cv2.remap(val, mu, mv, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT,
                          borderValue=0)
        roi = img[y0:y1, x0:x1]
        roi *= 1.0 - A
        roi += P

    if blur_sigma > 0.0:
        img = cv2.GaussianBlur(img, (0, 0), float(blur_sigma), borderType=cv2.BORDER_REPLICATE)
    if noise_std > 0.0:  # float32 draws and in-place arithmetic: the full frame is the cost
        noise = rng.standard_normal(img.shape, dtype=np.float32)
        noise *= np.float32(noise_std)
        img += noise
    np.rint(img, out=img)
    np.clip(img, 0, 255, out=img)
    return img.astype(np.uint8)


# ------------------------------------------------------------ random scenes
@dataclass(frozen=True)
class SceneSpec:
    """Ranges of the random scenes used to measure the detector.

    Parameters
    ----------
    size_px : tuple of float
        Apparent outer diameter of a pattern (f D / distance), pixels; log-uniform.
    max_view_angle : float
        Largest angle between a pattern's normal and the ray to the camera, radians.
    markers : tuple of int
        Fewest and most patterns per frame.
    black, white : tuple of float
        Grey level ranges of the ink and the paper.
    background : tuple of float
        Grey level range of the background.
    blur_sigma, noise_std : tuple of float
        Ranges of the Gaussian blur (pixels) and noise (grey levels).
    clutter : int
        Most random distractor shapes (rectangles, lines, discs, circles, ellipses, rings
        with a wrong ratio) drawn on the background.
    wrong_ratios : tuple of tuple of float
        Inner/outer diameter ranges of the distractor rings (WhyCon's is 0.41).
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
    """A random scene: camera pose, markers, background, image effects.

    Attributes
    ----------
    p_c : np.ndarray, shape (3,)
    R_w_cv : np.ndarray, shape (3, 3)
    markers : list of Marker
    background : np.ndarray, shape (H, W), float32
    blur_sigma, noise_std : float
    size_px : np.ndarray, shape (M,)
        Largest extent of each pattern's outer circle in the raw image, pixels.
    """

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
    """A background with a smooth gradient and random distractor shapes.

    Parameters
    ----------
    rng : np.random.Generator
    width, height : int
        Image size, pixels.
    spec : SceneSpec
    n_shapes : int
        Number of shapes.

    Returns
    -------
    np.ndarray, shape (H, W), float32
        Grey levels.
    """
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
        elif kind == 1:  # line
            p2 = (c[0] + int(rng.uniform(-200, 200)), c[1] + int(rng.uniform(-200, 200)))
            cv2.line(img, c, p2, col, th, cv2.LINE_AA)
        elif kind == 2:  # filled disc
            cv2.circle(img, c, r, col, -1, cv2.LINE_AA)
        elif kind == 3:  # plain circle without a ring, on paper
            # a thin line (inner/outer diameter > 0.7), not a WhyCon ring
            cv2.circle(img, c, int(r * 1.2), light, -1, cv2.LINE_AA)
            cv2.circle(img, c, r, dark, max(1, int(r * rng.uniform(0.02, 0.15))), cv2.LINE_AA)
        elif kind == 4:  # filled ellipse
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

    Parameters
    ----------
    rng : np.random.Generator
    K, D, width, height
        The camera.
    patterns : list of WhyconPattern
        Drawn from in turn for the markers.
    spec : SceneSpec or None
    n_markers : int or None
        Patterns in the frame (None: random in ``spec.markers``; 0: background only).

    Returns
    -------
    Scene
    """
    spec = spec if spec is not None else SceneSpec()
    K, D = check_camera(K, D, width, height)
    R_w_cv = _random_rotation(rng)
    p_c = rng.uniform(-20.0, 20.0, 3)
    if n_markers is None:
        n_markers = int(rng.integers(spec.markers[0], spec.markers[1] + 1))
    f = float(np.sqrt(K[0, 0] * K[1, 1]))
    markers, sizes, boxes = [], [], []
    phi = np.linspace(0.0, 2.0 * np.pi, 64, endpoint=False)
    tries = 0
    while len(markers) < n_markers and tries < 200:
        tries += 1
        pat = patterns[len(markers) % len(patterns)]
        s = float(np.exp(rng.uniform(np.log(spec.size_px[0]), np.log(spec.size_px[1]))))
        dist = f * pat.outer_diameter / s
        uv = np.array([[rng.uniform(0, width), rng.uniform(0, height)]])
        xy = cv2.undistortPoints(uv.reshape(1, 1, 2), K, D,
                                 criteria=_UNDISTORT_CRITERIA).reshape(2)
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
            continue
        ring = c_cv + pat.outer_radius * (np.cos(phi)[:, None] * ax[0] + np.sin(phi)[:, None]
                                          * ax[1])
        pts = project_points(K, D, np.concatenate([sheet, ring]))
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        if lo[0] < 2 or lo[1] < 2 or hi[0] > width - 3 or hi[1] > height - 3:
            continue
        box = (lo[0] - 3, lo[1] - 3, hi[0] + 3, hi[1] + 3)
        if any(box[0] < b[2] and b[0] < box[2] and box[1] < b[3] and b[1] < box[3]
               for b in boxes):
            continue
        rp = pts[4:]
        sizes.append(float(np.max(np.hypot(*(rp[:32] - rp[32:]).T))))
        boxes.append(box)
        markers.append(m)
    bg = clutter_background(rng, width, height, spec, int(rng.integers(0, spec.clutter + 1)))
    return Scene(p_c, R_w_cv, markers, bg, float(rng.uniform(*spec.blur_sigma)),
                 float(rng.uniform(*spec.noise_std)), np.array(sizes))


def render_scene(K, D, width, height, scene: Scene, rng: np.random.Generator,
                 **kwargs) -> np.ndarray:
    """``render_frame`` of a ``Scene`` (its background, blur and noise); (H, W) uint8."""
    return render_frame(K, D, width, height, scene.p_c, scene.R_w_cv, scene.markers,
                        background=scene.background, blur_sigma=scene.blur_sigma,
                        noise_std=scene.noise_std, rng=rng, **kwargs)


@dataclass
class FrameTruth:
    """Detections of one frame against its ground truth.

    Attributes
    ----------
    size_px : np.ndarray, shape (M,)
        Largest extent of each pattern's outer circle, pixels.
    found : np.ndarray, shape (M,), bool
        A detection lies within ``max(3, 0.25 size)`` px of the true centre pixel.
    centre_err_px : np.ndarray, shape (M,)
        Distance of the matched detection's (u, v) from ``true_pixel``, pixels (NaN if
        not found).
    range_err : np.ndarray, shape (M,)
        ``|position - truth| / |truth|`` of the matched detection (optical frame).
    id_ok : np.ndarray, shape (M,), bool
        The matched detection's id equals the pattern's id.
    false_positives : int
        Detections matched to no pattern.
    """

    size_px: np.ndarray
    found: np.ndarray
    centre_err_px: np.ndarray
    range_err: np.ndarray
    id_ok: np.ndarray
    false_positives: int


def match_truth(K: np.ndarray, D: np.ndarray | None, scene: Scene, detections: list) -> FrameTruth:
    """Match detections (objects with ``u``, ``v``, ``position``, ``id``) to a scene's truth.

    Parameters
    ----------
    K, D
        The camera.
    scene : Scene
    detections : list
        Detector output.

    Returns
    -------
    FrameTruth
    """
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
