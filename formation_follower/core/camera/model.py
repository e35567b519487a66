"""``CameraModel``: the projection (35)-(39) and the reprojection onto the target plane
(40)-(45). Frames as in docs/architecture.md (``R_wb = Rz(yaw) R_hb``); raw-image pixels
(u, v), origin top-left, u right, v down."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from ..geometry import BoolArray, FloatArray, matrix_to_euler
from .distortion import LensDistortion
from .intrinsics import CameraIntrinsics
from .mount import R_C_CV, CameraMount

__all__ = ["CameraModel"]

Row4 = tuple[float, float, float, float]


def _checked_pose(p_uav: npt.ArrayLike, R_wb: npt.ArrayLike,
                  what: str) -> tuple[FloatArray, FloatArray]:
    """``p_uav`` (3,) and ``R_wb`` (3, 3) as finite float arrays, else a ValueError."""
    p_uav = np.asarray(p_uav, dtype=float)
    R_wb = np.asarray(R_wb, dtype=float)
    if p_uav.shape != (3,) or not np.all(np.isfinite(p_uav)):
        raise ValueError(f"{what}: p_uav={p_uav.tolist()} must be 3 finite numbers")
    if R_wb.shape != (3, 3) or not np.all(np.isfinite(R_wb)):
        raise ValueError(f"{what}: R_wb shape {R_wb.shape} must be a finite (3, 3)")
    return p_uav, R_wb


class CameraModel(LensDistortion):
    """A calibrated camera mounted on a UAV."""

    def __init__(self, intrinsics: CameraIntrinsics, mount: CameraMount) -> None:
        super().__init__(intrinsics)
        self.mount = mount
        K = intrinsics.K
        self._R_bc = mount.R_bc
        self._t_bc = np.array(mount.t, dtype=float)
        self._R_b_cv = self._R_bc @ R_C_CV
        K_inv = np.linalg.inv(K)
        B = self._R_b_cv @ K_inv  # (40) x_b = B [u N3, v N3, N3] + t_bc
        self._B = tuple(tuple(float(x) for x in row) for row in B)
        self._t = tuple(float(x) for x in self._t_bc)
        self._K_inv = K_inv
        self._axis = tuple(float(c) for c in self._R_b_cv[:, 2])
        self._P_body = tuple(tuple(float(x) for x in row) for row in K @ self._R_b_cv.T)

    def camera_pose(self, p_uav: npt.ArrayLike,
                    R_wb: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
        """The optical centre (3,), metres, and R_w_cv (3, 3) of the camera in the world."""
        p_uav, R_wb = _checked_pose(p_uav, R_wb, "camera pose")
        p_c = p_uav + R_wb @ self._t_bc  # T_UAV^W R_UAV^W T_camera^UAV
        R_w_cv = R_wb @ self._R_b_cv  # R_UAV^W R_camera^UAV R_zCV R_xCV
        return p_c, R_w_cv

    def pinhole_pixel(
        self,
        X_w: Sequence[float],
        p_uav: Sequence[float],
        R_wb: Sequence[Sequence[float]],
    ) -> tuple[float, float] | None:
        """The ideal pinhole pixel (35), (38)-(39) of a world point, also outside the image;
        None behind it. The one projection, in plain floats (numpy costs more here)."""
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R_wb
        dx, dy, dz = X_w[0] - p_uav[0], X_w[1] - p_uav[1], X_w[2] - p_uav[2]
        tx, ty, tz = self._t
        bx = r00 * dx + r10 * dy + r20 * dz - tx
        by = r01 * dx + r11 * dy + r21 * dz - ty
        bz = r02 * dx + r12 * dy + r22 * dz - tz
        (p00, p01, p02), (p10, p11, p12), (p20, p21, p22) = self._P_body
        # (38) N = P R_cv_b (R_bw (x_w - p_uav) - t_bc), grouped as (K R_cv_b) x_b
        n1, n2, n3 = (
            p00 * bx + p01 * by + p02 * bz,
            p10 * bx + p11 * by + p12 * bz,
            p20 * bx + p21 * by + p22 * bz,
        )
        if not n3 > 0.0:
            return None
        return n1 / n3, n2 / n3  # (39) u = N1/N3, v = N2/N3

    def project(
        self,
        X_w: npt.ArrayLike,
        p_uav: npt.ArrayLike,
        R_wb: npt.ArrayLike,
        distort: bool = True,
    ) -> tuple[FloatArray, BoolArray]:
        """``pinhole_pixel`` (raw with ``distort``) of points (n, 3): pixels (n, 2), NaN
        behind the camera, and the in-front mask (n,)."""
        X_w = np.atleast_2d(np.asarray(X_w, dtype=float))
        if X_w.ndim != 2 or X_w.shape[1] != 3:
            raise ValueError(f"project: X_w shape {X_w.shape} must be (3,) or (n, 3)")
        p_uav, R_wb = _checked_pose(p_uav, R_wb, "project")
        p, R = p_uav.tolist(), R_wb.tolist()
        uv = np.full((X_w.shape[0], 2), np.nan)
        in_front = np.zeros(X_w.shape[0], dtype=bool)
        for k, X in enumerate(X_w.tolist()):
            px = self.pinhole_pixel(X, p, R)
            if px is not None:
                uv[k] = self.distort_point(*px) if distort else px
                in_front[k] = True
        return uv, in_front

    def project_point(
        self,
        X_w: Sequence[float],
        p_uav: Sequence[float],
        R_wb: Sequence[Sequence[float]],
        distort: bool = True,
    ) -> tuple[float, float] | None:
        """The pixel of one point as the camera sees it; None unless inside the image."""
        uv = self.pinhole_pixel(X_w, p_uav, R_wb)
        if uv is None:
            return None
        u, v = self.distort_point(*uv) if distort else uv
        ins = self.intrinsics
        if 0.0 <= u < ins.width and 0.0 <= v < ins.height:
            return u, v
        return None

    def in_image(self, uv: npt.ArrayLike, in_front: npt.ArrayLike) -> BoolArray:
        """Mask (n,) of pixels inside [0, W) x [0, H) and in front of the camera."""
        px: FloatArray = np.atleast_2d(np.asarray(uv, dtype=np.float64))
        u, v = px[:, 0], px[:, 1]
        ins = self.intrinsics
        with np.errstate(invalid="ignore"):
            inside: BoolArray = (u >= 0.0) & (u < ins.width) & (v >= 0.0) & (v < ins.height)
        return inside & np.asarray(in_front, dtype=np.bool_)

    def optical_centre_heading(self, roll: float, pitch: float) -> tuple[float, float, float]:
        """Optical centre in the heading frame, metres: ``R_hb t_bc`` = (m14, m24, m34)."""
        cr, sr = math.cos(roll), math.sin(roll)
        cp, sp = math.cos(pitch), math.sin(pitch)
        tx, ty, tz = self._t
        return (  # R_hb = Ry(pitch) Rx(roll)
            cp * tx + sp * sr * ty + sp * cr * tz,
            cr * ty - sr * tz,
            -sp * tx + cp * sr * ty + cp * cr * tz,
        )

    def reproject(
        self, u: float, v: float, roll: float, pitch: float, h: float
    ) -> tuple[float, float, float] | None:
        """(x_t, y_t, -h) in the heading frame, metres, of an undistorted pixel on the plane
        ``h`` metres below the UAV (40)-(45), roll and pitch (radians) compensated; None
        when the ray misses the plane ahead."""
        if not h > 0.0:
            raise ValueError(f"reproject: height h={h} must be > 0 (metres above the target)")
        (m11, m12, m13, m14), (m21, m22, m23, m24), (m31, m32, m33, m34) = (
            self.reprojection_rows(roll, pitch))
        z_t = -h
        den = m31 * u + m32 * v + m33
        if not abs(den) > 1e-12:
            return None
        # (44) N3 = (z_t - m34) / (m31 u + m32 v + m33), z_t = -h (printed: -z_t, z_t = h)
        N3 = (z_t - m34) / den
        if not N3 > 0.0:
            return None
        # (45) x_t = m11 u N3 + m12 v N3 + m13 N3 + m14 (erratum: m13 N3, not m13 c)
        x_t = m11 * u * N3 + m12 * v * N3 + m13 * N3 + m14
        # (45) y_t = m21 u N3 + m22 v N3 + m23 N3 + m24
        y_t = m21 * u * N3 + m22 * v * N3 + m23 * N3 + m24
        return x_t, y_t, z_t

    def reprojection_rows(self, roll: float, pitch: float) -> tuple[Row4, Row4, Row4]:
        """Rows 1..3 of M of (42)-(43) at ``roll``, ``pitch`` (radians)."""
        cr, sr = math.cos(roll), math.sin(roll)
        cp, sp = math.cos(pitch), math.sin(pitch)
        # (41) read as the tilt R_hb = Ry(pitch) Rx(roll); its yaw turns the heading frame
        a11, a12, a13 = cp, sp * sr, sp * cr
        a22, a23 = cr, -sr
        a31, a32, a33 = -sp, cp * sr, cp * cr
        (b11, b12, b13), (b21, b22, b23), (b31, b32, b33) = self._B
        tx, ty, tz = self._t
        # (42)-(43) M = R_hb [R_bc R_zCV R_xCV P^-1 | t_bc], the rows 1..3 of the 4x4
        return ((a11 * b11 + a12 * b21 + a13 * b31, a11 * b12 + a12 * b22 + a13 * b32,
                 a11 * b13 + a12 * b23 + a13 * b33, a11 * tx + a12 * ty + a13 * tz),
                (a22 * b21 + a23 * b31, a22 * b22 + a23 * b32, a22 * b23 + a23 * b33,
                 a22 * ty + a23 * tz),
                (a31 * b11 + a32 * b21 + a33 * b31, a31 * b12 + a32 * b22 + a33 * b32,
                 a31 * b13 + a32 * b23 + a33 * b33, a31 * tx + a32 * ty + a33 * tz))

    def ideal_point(self, h: float) -> tuple[float, float, float]:
        """Where the optical axis of a level UAV meets the plane ``h`` metres below it, heading
        frame, metres (the metric image centre); ValueError when it never does ahead."""
        if not h > 0.0:
            raise ValueError(f"ideal_point: height h={h} must be > 0 (metres above the target)")
        dx, dy, dz = self._axis
        tx, ty, tz = self._t
        if not dz < -1e-12:
            raise ValueError(
                f"ideal_point: optical axis z component {dz} must be < 0 to meet the plane"
            )
        s = (-h - tz) / dz
        if not s > 0.0:
            raise ValueError(
                f"ideal_point: height h={h} puts the target plane above the camera "
                f"(camera at z={tz})"
            )
        return tx + s * dx, ty + s * dy, -h

    def reproject_world(
        self, u: float, v: float, p_uav: npt.ArrayLike, R_wb: npt.ArrayLike, h: float
    ) -> FloatArray | None:
        """``reproject`` in the world (ENU), metres; None when the ray misses the plane."""
        roll, pitch, yaw = matrix_to_euler(np.asarray(R_wb, dtype=float))
        x_h = self.reproject(u, v, roll, pitch, h)
        if x_h is None:
            return None
        c, s = math.cos(yaw), math.sin(yaw)
        x, y, z = x_h
        offset = np.array([c * x - s * y, s * x + c * y, z], dtype=np.float64)
        return np.asarray(p_uav, dtype=np.float64) + offset
