"""Moment ellipses of pixel regions and the conic of a region's moments (K (57), D (58)).

Masks in pixels, (x, y) = (column, row); a uniform ellipse with semi-axes a, b has
covariance eigenvalues a**2 / 4, b**2 / 4.
"""

from __future__ import annotations

import cv2
import numpy as np

__all__ = [
    "conic_from_moments",
    "ellipse_axes",
    "ellipse_coords",
    "off_ellipse",
    "pixel_moments",
    "weighted_moments",
]


def ellipse_axes(cov: np.ndarray) -> tuple[float, float]:
    """Semi-axes (a >= b) of the uniform ellipse with covariance ``cov`` (2, 2)."""
    ev = np.linalg.eigvalsh(cov)
    return 2.0 * float(np.sqrt(max(ev[1], 0.0))), 2.0 * float(np.sqrt(max(ev[0], 0.0)))


def pixel_moments(mask: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """Area (pixels), centroid (2,) (x, y) and covariance (2, 2) of a mask."""
    M = cv2.moments(mask.view(np.uint8), binaryImage=True)
    a = M["m00"]
    if a <= 0:
        return 0.0, np.zeros(2), np.zeros((2, 2))
    mu = np.array([M["m10"] / a, M["m01"] / a])
    cov = np.array([[M["mu20"], M["mu11"]], [M["mu11"], M["mu02"]]]) / a
    return float(a), mu, cov


def ellipse_coords(shape: tuple[int, int], mu: np.ndarray,
                   cov: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Elliptic radius ``s`` (1 on the ellipse) and radial gap (px, < 0 inside) on an (h, w) grid.

    ``mu`` (2,) and ``cov`` (2, 2) are the moment ellipse in grid pixels.
    """
    S = np.linalg.inv(4.0 * cov).astype(np.float32)
    dx = np.arange(shape[1], dtype=np.float32)[None, :] - np.float32(mu[0])
    dy = np.arange(shape[0], dtype=np.float32)[:, None] - np.float32(mu[1])
    s = np.sqrt(S[0, 0] * dx * dx + 2.0 * S[0, 1] * dx * dy + S[1, 1] * dy * dy)
    with np.errstate(divide="ignore", invalid="ignore"):
        gap = np.hypot(dx, dy) * (1.0 - 1.0 / s)
    gap[s <= 0.0] = -np.inf
    return s, gap


def off_ellipse(mask: np.ndarray, gap: np.ndarray, band: float) -> int:
    """Shape error, px: mask pixels over ``band`` outside the ellipse, non-mask ones inside."""
    return int(np.count_nonzero(mask & (gap > band)) + np.count_nonzero(~mask & (gap < -band)))


def weighted_moments(mask: np.ndarray, xs: np.ndarray, ys: np.ndarray,
                     jac: np.ndarray) -> np.ndarray:
    """Moments of a raw-image region in the undistorted normalised plane.

    ``xs``, ``ys``: undistorted coordinates and ``jac``: undistorted area of each pixel
    (h, w). Returns (area, mean x, mean y, var x, cov xy, var y).
    """
    w = jac[mask]
    x = xs[mask]
    y = ys[mask]
    s = w.sum()
    mx = (w * x).sum() / s
    my = (w * y).sum() / s
    dx, dy = x - mx, y - my
    return np.array([s, mx, my, (w * dx * dx).sum() / s, (w * dx * dy).sum() / s,
                     (w * dy * dy).sum() / s])


def conic_from_moments(m: np.ndarray) -> np.ndarray:
    """Conic Q (3, 3) of the ellipse with the moments ``m`` (6,) of ``weighted_moments``.

    ``[x, y, 1] Q [x, y, 1]^T`` is 0 on the ellipse and < 0 inside.
    """
    mu = m[1:3]
    S = np.linalg.inv(4.0 * np.array([[m[3], m[4]], [m[4], m[5]]]))
    Q = np.empty((3, 3))
    Q[:2, :2] = S
    Q[:2, 2] = Q[2, :2] = -S @ mu
    Q[2, 2] = float(mu @ S @ mu) - 1.0
    return Q
