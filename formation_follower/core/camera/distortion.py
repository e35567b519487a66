"""Lens distortion of a ``CameraModel``: plumb_bob forward (as cv2.projectPoints) and inverse.

Thesis 4.4: the raw image of the calibrated camera is distorted by the plumb_bob model
``D = (k1, k2, p1, p2, k3)`` of (58) about the pinhole ``K`` of (57).
``LensDistortion.distort_point`` maps an ideal pinhole pixel to a raw-image pixel (the one
implementation of the model; ``distort_pixels`` maps it over an array),
``LensDistortion.undistort_pixels`` maps raw pixels back (``cv2.undistortPoints`` with
``P = K``, iterated to convergence). Pixels ``(u, v)``: origin top-left, u right, v down.

``LensDistortion`` is a base class of ``core.camera.model.CameraModel`` (built from the model's
``intrinsics``), so these are methods of the camera model, with no extra call.
OpenCV is imported only by ``undistort_pixels``: importing the core needs no cv2.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ..geometry import FloatArray
from .intrinsics import CameraIntrinsics

__all__ = ["LensDistortion"]


class LensDistortion:
    """The distortion methods of ``CameraModel`` (they use its ``intrinsics`` only).

    Parameters
    ----------
    intrinsics : CameraIntrinsics
        Image size, K, D.
    """

    def __init__(self, intrinsics: CameraIntrinsics) -> None:
        self.intrinsics = intrinsics
        # K and D as plain floats: ``distort_point`` runs at every camera frame of every
        # UAV, where numpy scalars would cost more than the arithmetic
        self._lens = (
            (intrinsics.fx, intrinsics.fy, intrinsics.cx, intrinsics.cy,
             *(float(c) for c in intrinsics.D))
            if intrinsics.has_distortion
            else None
        )

    def distort_point(self, u: float, v: float) -> tuple[float, float]:
        """Apply the lens distortion D to one ideal (pinhole) pixel, as cv2.projectPoints.

        The plumb_bob model of OpenCV with ``D = (k1, k2, p1, p2, k3)`` of the calibration
        (thesis 4.4) about the pinhole K.

        Parameters
        ----------
        u, v : float
            Ideal pixel of the undistorted pinhole K, pixels.

        Returns
        -------
        (float, float)
            Distorted (raw-image) pixel; ``(u, v)`` unchanged when D is all zero.
        """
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
        """``distort_point`` of each ideal pixel (tests and benchmarks).

        Parameters
        ----------
        uv : numpy.ndarray, shape (n, 2) or (2,)
            Ideal pixels (u, v) of the undistorted pinhole K, pixels.

        Returns
        -------
        numpy.ndarray, shape (n, 2)
            Distorted (raw-image) pixels.
        """
        uv = np.atleast_2d(np.asarray(uv, dtype=float))
        if uv.ndim != 2 or uv.shape[1] != 2:
            raise ValueError(f"distort_pixels: uv shape {uv.shape} must be (n, 2)")
        out = [self.distort_point(float(u), float(v)) for u, v in uv]
        return np.array(out, dtype=float).reshape(-1, 2)

    def undistort_pixels(
        self, uv: npt.ArrayLike, max_iter: int = 100, eps_px: float = 1e-9
    ) -> FloatArray:
        """Remove the lens distortion from raw-image pixels (thesis 4.4).

        ``cv2.undistortPoints`` with ``P = K``, so the result is in pixels of the ideal
        pinhole K. OpenCV's default runs exactly 5 iterations, which with D of (58) leaves
        errors of about 19 px in the image corners; here it iterates to convergence.

        Parameters
        ----------
        uv : numpy.ndarray, shape (n, 2) or (2,)
            Raw (distorted) pixels.
        max_iter : int
            Iteration limit of the OpenCV solver.
        eps_px : float
            Convergence threshold of the OpenCV solver, pixels.

        Returns
        -------
        numpy.ndarray, shape (n, 2)
            Undistorted pixels. A copy of ``uv`` when D is all zero.
        """
        uv = np.atleast_2d(np.asarray(uv, dtype=float))
        if uv.ndim != 2 or uv.shape[1] != 2:
            raise ValueError(f"undistort_pixels: uv shape {uv.shape} must be (n, 2)")
        ins = self.intrinsics
        if not ins.has_distortion or uv.shape[0] == 0:
            return uv.copy()
        import cv2  # here only: the rest of the core runs without OpenCV

        criteria = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, int(max_iter), eps_px)
        out = cv2.undistortPoints(uv.reshape(-1, 1, 2), ins.K, ins.D, P=ins.K, criteria=criteria)
        return np.asarray(out, dtype=np.float64).reshape(-1, 2)
