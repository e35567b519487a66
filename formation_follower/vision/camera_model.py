"""The camera model shared by the renderer and the detector: pinhole ``K`` + plumb_bob ``D``.

Camera: ``K`` (3, 3) in pixels, ``D`` (5,) plumb_bob (k1, k2, p1, p2, k3), ``width`` x
``height`` pixels; pose: the optical centre ``p_c`` (3,) in the world (ENU, metres) and
``R_w_cv`` (3, 3), the rotation from the optical frame (z forward, x right, y down) to
the world. Pixel coordinates are OpenCV's: the centre of pixel (row i, column j) is
(u, v) = (j, i).

Holds the camera validation (``check_camera``), the world-to-optical transform
(``world_to_optical``), the projection of points to raw (distorted) pixels
(``project_points``, ``true_pixel``: the ground truth of the renderer) and the cached
per-camera ``UndistortionGrid``: for every raw pixel its undistorted coordinates
(``cv2.undistortPoints`` iterated to convergence), the ``cv2.remap`` maps of the
renderer's lens distortion and the pixel areas used by the detector.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np

#: cv2.undistortPoints: iterate to convergence (the default 5 iterations leave pixels of
#: error in the corners of the thesis camera).
UNDISTORT_CRITERIA = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 100, 1e-10)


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
        xy = cv2.undistortPoints(pts, K, D, criteria=UNDISTORT_CRITERIA).reshape(-1, 2)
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
