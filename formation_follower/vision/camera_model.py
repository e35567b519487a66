"""The camera model shared by renderer and detector: pinhole ``K`` + plumb_bob ``D``.

Pose: optical centre ``p_c`` (3,) in the world (ENU, m), ``R_w_cv`` (3, 3) optical frame
to world; pixels are OpenCV's (the centre of pixel (row i, column j) is (u, v) = (j, i)).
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
    """Undistorted coordinates of every raw pixel of one camera (read-only, (H, W) each).

    ``x_n``, ``y_n``: normalised undistorted coordinates; ``map_u``, ``map_v``: the same as
    ideal pixels (the ``cv2.remap`` maps); ``jac``: pixel area in the normalised plane;
    ``extent``: (u_min, u_max, v_min, v_max) of the maps.
    """

    x_n: np.ndarray
    y_n: np.ndarray
    map_u: np.ndarray
    map_v: np.ndarray
    jac: np.ndarray
    extent: tuple[float, float, float, float]


def check_camera(K: np.ndarray, D: np.ndarray | None, width: int, height: int):
    """Validated ``K`` (3, 3) and ``D`` (5,) as float64 (``D`` zeros when None)."""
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
    """The cached ``UndistortionGrid`` of a camera (``K`` pixels, ``D`` plumb_bob)."""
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
    """Raw (distorted) pixels (N, 2) of points (N, 3) in the optical frame (m, z > 0)."""
    X = np.ascontiguousarray(np.asarray(X_cv, dtype=float).reshape(-1, 1, 3))
    D = np.zeros(5) if D is None else np.asarray(D, dtype=float)
    uv, _ = cv2.projectPoints(X, np.zeros(3), np.zeros(3), np.asarray(K, float), D)
    return uv.reshape(-1, 2)


def world_to_optical(p_c: np.ndarray, R_w_cv: np.ndarray, X_w: np.ndarray) -> np.ndarray:
    """World points (N, 3) or (3,) to the optical frame (N, 3): ``R_w_cv^T (X_w - p_c)``."""
    X_w = np.asarray(X_w, dtype=float).reshape(-1, 3)
    return (X_w - np.asarray(p_c, dtype=float).reshape(1, 3)) @ np.asarray(R_w_cv, float)


def true_pixel(
    K: np.ndarray, D: np.ndarray | None, p_c: np.ndarray, R_w_cv: np.ndarray, X_w: np.ndarray
) -> np.ndarray:
    """Ground-truth raw pixel (2,) or (N, 2) of world points (``cv2.projectPoints``).

    NaN for points not in front of the camera.
    """
    single = np.asarray(X_w).ndim == 1
    X_cv = world_to_optical(p_c, R_w_cv, X_w)
    uv = project_points(K, D, X_cv)
    uv[X_cv[:, 2] <= 0.0] = np.nan
    return uv[0] if single else uv
