"""Rendering of WhyCon-style markers into a mono8 camera image with known ground truth.

Markers are ray-traced in the ideal pinhole image and remapped through the lens
(docs/vision.md, Renderer); the camera model is in ``camera_model``, scenes in ``scene``.
"""

from __future__ import annotations

import cv2
import numpy as np

from .camera_model import (
    UndistortionGrid,
    check_camera,
    project_points,
    true_pixel,
    undistortion_grid,
    world_to_optical,
)
from .pattern import Marker
from .scene import (
    FrameTruth,
    Scene,
    SceneSpec,
    clutter_background,
    match_truth,
    random_scene,
)

__all__ = [
    "FrameTruth",
    "Scene",
    "SceneSpec",
    "UndistortionGrid",
    "check_camera",
    "clutter_background",
    "match_truth",
    "project_points",
    "random_scene",
    "render_frame",
    "render_scene",
    "true_pixel",
    "undistortion_grid",
    "world_to_optical",
]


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
    """Ray-trace one marker over the ideal-image box ``u0, v0, w, h``, ``ss`` rays a side.

    ``c`` (3,) and the rows e1, e2, n of ``axes`` in the optical frame; returns (value
    premultiplied by coverage, coverage), (h, w) float32.
    """
    e1, e2, n = axes
    off = (np.arange(ss) + 0.5) / ss - 0.5
    us = (u0 + np.arange(w)[:, None] + off[None, :]).ravel()
    value = np.empty((h, w), np.float32)
    alpha = np.empty((h, w), np.float32)
    # ray d = Kinv [u, v, 1] (linear in u, v); plane n.(X - c) = 0 -> t = n.c / n.d
    nc, e1c, e2c = float(n @ c), float(e1 @ c), float(e2 @ c)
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
    """Render markers, far to near and front faces only, into a raw (H, W) uint8 image.

    ``background`` grey level(s) in the raw image; ``blur_sigma`` px; ``noise_std`` grey
    levels, drawn from ``rng``; ``distort`` False renders the pinhole image; ``supersample``
    rays per pixel a side; ``max_samples`` rays per chunk (memory).
    """
    K, D = check_camera(K, D, width, height)
    p_c, R = _check_pose(p_c, R_w_cv)
    width, height = int(width), int(height)
    _check_image_options(blur_sigma, noise_std, rng, supersample)
    img = _blank_image(background, width, height)
    distort = bool(distort) and bool(np.any(D != 0.0))
    grid = undistortion_grid(K, D, width, height) if distort else None
    if grid is not None:
        ext = grid.extent
    else:
        ext = (0.0, width - 1.0, 0.0, height - 1.0)
    Kinv = np.linalg.inv(K)
    for m, c, axes in _front_faces_far_to_near(p_c, R, markers):
        box = _ideal_box(K, c, axes, m.pattern.half_extent, ext)
        if box is None:
            continue
        iu0, iv0, iu1, iv1 = box
        val, alp = _ideal_patch(Kinv, m, c, axes, iu0, iv0, iu1 - iu0 + 1, iv1 - iv0 + 1,
                                int(supersample), max_samples)
        if grid is None:
            patch = _pinhole_patch(val, alp, box, width, height)
        else:
            patch = _distorted_patch(val, alp, box, K, D, Kinv, grid, width, height)
        if patch is None:
            continue
        x0, y0, x1, y1, A, P = patch
        roi = img[y0:y1, x0:x1]
        roi *= 1.0 - A
        roi += P
    return _finish_image(img, blur_sigma, noise_std, rng)


def _check_image_options(blur_sigma: float, noise_std: float, rng: np.random.Generator | None,
                         supersample: int) -> None:
    if blur_sigma < 0.0 or noise_std < 0.0 or not np.isfinite(blur_sigma + noise_std):
        raise ValueError(f"blur_sigma {blur_sigma} and noise_std {noise_std} must be >= 0")
    if noise_std > 0.0 and rng is None:
        raise ValueError("noise_std > 0 needs rng, a numpy Generator")
    if int(supersample) < 1:
        raise ValueError(f"supersample {supersample} must be >= 1")


def _blank_image(background: float | np.ndarray, width: int, height: int) -> np.ndarray:
    """The float32 (H, W) image of the background grey level(s)."""
    if np.ndim(background) == 0:
        return np.full((height, width), float(background), np.float32)
    img = np.array(background, dtype=np.float32)
    if img.shape != (height, width):
        raise ValueError(f"background shape {img.shape} != image ({height}, {width})")
    return img


def _front_faces_far_to_near(p_c: np.ndarray, R: np.ndarray, markers: list[Marker]
                             ) -> list[tuple[Marker, np.ndarray, np.ndarray]]:
    """(marker, optical-frame centre, axes rows) of markers facing the camera, farthest first."""
    items = []
    for m in markers:
        c = world_to_optical(p_c, R, m.centre)[0]
        axes = m.axes() @ R
        if float(axes[2] @ c) >= 0.0:  # back face (or edge-on) towards the camera
            continue
        items.append((float(np.linalg.norm(c)), m, c, axes))
    items.sort(key=lambda it: -it[0])
    return [(m, c, axes) for _, m, c, axes in items]


def _ideal_box(K: np.ndarray, c: np.ndarray, axes: np.ndarray, hx: float,
               ext: tuple[float, float, float, float]) -> tuple[int, int, int, int] | None:
    """The ideal-image box (u0, v0, u1, v1) of a marker clipped to ``ext``; None out of view."""
    corners = c[None, :] + hx * np.array(
        [[1, 1], [1, -1], [-1, -1], [-1, 1]], float) @ axes[:2]
    u_lo, u_hi, v_lo, v_hi = ext[0] - 2, ext[1] + 2, ext[2] - 2, ext[3] + 2
    if np.all(corners[:, 2] > 1e-6):
        pu = corners @ K.T
        pu = pu[:, :2] / pu[:, 2:3]
        u_lo, u_hi = max(u_lo, pu[:, 0].min() - 1), min(u_hi, pu[:, 0].max() + 1)
        v_lo, v_hi = max(v_lo, pu[:, 1].min() - 1), min(v_hi, pu[:, 1].max() + 1)
    elif np.all(corners[:, 2] <= 0.0):
        return None
    if u_lo >= u_hi or v_lo >= v_hi:
        return None
    return (int(np.floor(u_lo)), int(np.floor(v_lo)), int(np.ceil(u_hi)),
            int(np.ceil(v_hi)))


Patch = tuple[int, int, int, int, np.ndarray, np.ndarray]


def _pinhole_patch(val: np.ndarray, alp: np.ndarray, box: tuple[int, int, int, int],
                   width: int, height: int) -> Patch | None:
    """(x0, y0, x1, y1, alpha, value) in the raw image: the ideal box is the raw box."""
    iu0, iv0, iu1, iv1 = box
    x0, y0 = max(0, iu0), max(0, iv0)
    x1, y1 = min(width, iu1 + 1), min(height, iv1 + 1)
    if x0 >= x1 or y0 >= y1:
        return None
    return (x0, y0, x1, y1, alp[y0 - iv0:y1 - iv0, x0 - iu0:x1 - iu0],
            val[y0 - iv0:y1 - iv0, x0 - iu0:x1 - iu0])


def _distorted_patch(val: np.ndarray, alp: np.ndarray, box: tuple[int, int, int, int],
                     K: np.ndarray, D: np.ndarray, Kinv: np.ndarray, grid, width: int,
                     height: int) -> Patch | None:
    """As ``_pinhole_patch`` through the lens: the ideal box's perimeter distorted, remapped."""
    iu0, iv0, iu1, iv1 = box
    w, h = iu1 - iu0 + 1, iv1 - iv0 + 1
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
        return None
    mu = grid.map_u[y0:y1, x0:x1] - np.float32(iu0)
    mv = grid.map_v[y0:y1, x0:x1] - np.float32(iv0)
    A = cv2.remap(alp, mu, mv, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT,
                  borderValue=0)
    P = cv2.remap(val, mu, mv, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT,
                  borderValue=0)
    return x0, y0, x1, y1, A, P


def _finish_image(img: np.ndarray, blur_sigma: float, noise_std: float,
                  rng: np.random.Generator | None) -> np.ndarray:
    """Blur, noise, rounding: the mono8 image."""
    if blur_sigma > 0.0:
        img = cv2.GaussianBlur(img, (0, 0), float(blur_sigma), borderType=cv2.BORDER_REPLICATE)
    if noise_std > 0.0 and rng is not None:
        noise = rng.standard_normal(img.shape, dtype=np.float32)
        noise *= np.float32(noise_std)
        img += noise
    np.rint(img, out=img)
    np.clip(img, 0, 255, out=img)
    return img.astype(np.uint8)


def render_scene(K, D, width, height, scene: Scene, rng: np.random.Generator,
                 **kwargs) -> np.ndarray:
    """``render_frame`` of a ``Scene`` (its background, blur and noise); (H, W) uint8."""
    return render_frame(K, D, width, height, scene.p_c, scene.R_w_cv, scene.markers,
                        background=scene.background, blur_sigma=scene.blur_sigma,
                        noise_std=scene.noise_std, rng=rng, **kwargs)
