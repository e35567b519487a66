"""The plumb_bob lens distortion D of (58) about the pinhole K of (57): forward as
cv2.projectPoints, inverse by cv2.undistortPoints; a base of ``CameraModel``. Pixels
(u, v), origin top-left; cv2 is imported only when undistorting."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ..geometry import FloatArray
from .intrinsics import CameraIntrinsics

__all__ = ["LensDistortion"]


class LensDistortion:
    """The distortion methods of ``CameraModel`` (they use its ``intrinsics`` only)."""

    def __init__(self, intrinsics: CameraIntrinsics) -> None:
        self.intrinsics = intrinsics
        # plain floats: numpy scalars would cost more than the arithmetic of a pixel
        self._lens = (
            (intrinsics.fx, intrinsics.fy, intrinsics.cx, intrinsics.cy,
             *(float(c) for c in intrinsics.D))
            if intrinsics.has_distortion
            else None
        )

    def distort_point(self, u: float, v: float) -> tuple[float, float]:
        """The raw-image pixel of an ideal pinhole pixel, as cv2.projectPoints."""
        if self._lens is None:
            return u, v
        fx, fy, cx, cy, k1, k2, p1, p2, k3 = self._lens
        x = (u - cx) / fx
        y = (v - cy) / fy
        r2 = x * x + y * y
        radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
        xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x)
        yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y
        return fx * xd + cx, fy * yd + cy

    def distort_pixels(self, uv: npt.ArrayLike) -> FloatArray:
        """``distort_point`` of each ideal pixel, (n, 2) or (2,) -> (n, 2)."""
        uv = np.atleast_2d(np.asarray(uv, dtype=float))
        if uv.ndim != 2 or uv.shape[1] != 2:
            raise ValueError(f"distort_pixels: uv shape {uv.shape} must be (n, 2)")
        out = [self.distort_point(float(u), float(v)) for u, v in uv]
        return np.array(out, dtype=float).reshape(-1, 2)

    def undistort_pixels(
        self, uv: npt.ArrayLike, max_iter: int = 100, eps_px: float = 1e-9
    ) -> FloatArray:
        """The ideal pinhole pixels (n, 2) of raw ones (``cv2.undistortPoints``, ``P = K``),
        iterated to convergence: OpenCV's 5 iterations leave ~19 px in the corners."""
        uv = np.atleast_2d(np.asarray(uv, dtype=float))
        if uv.ndim != 2 or uv.shape[1] != 2:
            raise ValueError(f"undistort_pixels: uv shape {uv.shape} must be (n, 2)")
        ins = self.intrinsics
        if not ins.has_distortion or uv.shape[0] == 0:
            return uv.copy()
        import cv2

        criteria = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, int(max_iter), eps_px)
        out = cv2.undistortPoints(uv.reshape(-1, 1, 2), ins.K, ins.D, P=ins.K, criteria=criteria)
        return np.asarray(out, dtype=np.float64).reshape(-1, 2)
