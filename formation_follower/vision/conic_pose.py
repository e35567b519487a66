"""3-D pose of a circle of known radius from its image conic (WhyCon's method).

Conics and image points in normalised undistorted coordinates of the optical frame;
centres and radii in metres, normals unit vectors towards the camera.
"""

from __future__ import annotations

import numpy as np

__all__ = ["circle_image_centre", "circle_poses"]


def circle_poses(Q: np.ndarray, radius: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """The two circles of radius ``radius`` (m) whose image is the conic ``Q`` (3, 3).

    Returns (centre (3,) with z > 0, unit normal (3,) towards the camera) pairs; empty when
    ``Q`` is not the image of a circle in front of the camera. With the eigenvalues
    ``l1 >= l2 > 0 > l3`` of ``Q``, the distance is ``d = r l2 / sqrt(-l1 l3)`` (docs/vision.md).
    """
    lam, V = np.linalg.eigh(Q)
    if np.sum(lam > 0) == 1:
        lam = -lam
    order = np.argsort(-lam)
    l1, l2, l3 = lam[order]
    V = V[:, order]
    if not (l2 > 0.0 > l3):
        return []
    d = radius * l2 / np.sqrt(-l1 * l3)
    g = np.sqrt(max(l1 - l2, 0.0))
    h = np.sqrt(l2 - l3)
    k = np.sqrt(l1 - l3)
    out = []
    for s1 in ((1.0, -1.0) if g > 0.0 else (1.0,)):
        n_e = np.array([s1 * g, 0.0, h]) / k
        m_e = np.array([s1 * g, 0.0, -h])
        S_e = -k * d * m_e / (2.0 * l2)
        C = V @ (S_e + d * (l1 + l3) / (2.0 * l2) * n_e)
        n = V @ n_e
        if C[2] < 0.0:
            C, n = -C, -n
        if float(n @ C) > 0.0:
            n = -n
        out.append((C, n))
    return out


def circle_image_centre(C: np.ndarray, n: np.ndarray, radius: float) -> np.ndarray:
    """Centre (2,) of the image ellipse of a circle (centre ``C`` m, unit normal ``n``)."""
    e1 = np.cross(n, [0.0, 1.0, 0.0] if abs(n[1]) < 0.9 else [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    H = np.stack([radius * e1, radius * e2, C], axis=1)  # plane (a, b, 1) -> ray
    Hi = np.linalg.inv(H)
    Qi = Hi.T @ np.diag([1.0, 1.0, -1.0]) @ Hi
    return -np.linalg.solve(Qi[:2, :2], Qi[:2, 2])
