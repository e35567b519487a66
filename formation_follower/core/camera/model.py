"""Pinhole camera with plumb_bob distortion: projection, reprojection, undistortion.

Thesis section 2.3.2 (projection, (35)-(39)), 2.3.3 (reprojection onto the target
plane, (40)-(45)) and 4.4 (calibration (57)-(58), ``cv2.undistortPoints``).

Frames (docs/architecture.md): world ``w`` ENU; body ``b`` FLU; camera ``c`` FLU-like,
fixed to the body by the mount ``(t_bc, R_bc)`` of (36); optical ``cv`` (z along the
optical axis, x right, y down), ``R_c_cv = R_C_CV`` of (37); heading ``h`` (origin at the
UAV body origin, z up, x the UAV heading projected on the horizontal plane), so that
``R_wb = Rz(yaw) @ R_hb`` with ``R_hb = Ry(pitch) @ Rx(roll)``.

Pixels ``(u, v)`` are raw-image pixels, origin top-left, u right, v down.

Layout: ``CameraIntrinsics`` (57)-(58) is in ``core.camera.intrinsics``, ``CameraMount``
(36) and ``R_C_CV`` (37) in ``core.camera.mount``, and the lens distortion and
undistortion (``CameraModel.distort_point``, ``CameraModel.undistort_pixels``) in
``core.camera.distortion``; this module holds ``CameraModel``, its projection and
reprojection. The projection is computed once, in plain floats, by ``pinhole_pixel``;
``project`` (arrays) and ``project_point`` (the camera simulator) are built on it.
"""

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
    """A calibrated camera mounted on a UAV.

    Parameters
    ----------
    intrinsics : CameraIntrinsics
        Image size, K, D.
    mount : CameraMount
        Camera pose in the body frame.
    """

    def __init__(self, intrinsics: CameraIntrinsics, mount: CameraMount) -> None:
        super().__init__(intrinsics)
        self.mount = mount
        K = intrinsics.K
        self._R_bc = mount.R_bc
        self._t_bc = np.array(mount.t, dtype=float)
        # body <- optical rotation, R_bc R_zCV R_xCV of (40)
        self._R_b_cv = self._R_bc @ R_C_CV
        K_inv = np.linalg.inv(K)
        # (40) the constant part of M: body-frame ray per unit depth N3 of pixel (u, v, 1):
        # x_b = B @ [u N3, v N3, N3] + t_bc with B = R_bc R_zCV R_xCV K^-1
        B = self._R_b_cv @ K_inv
        self._B = tuple(tuple(float(x) for x in row) for row in B)
        self._t = tuple(float(x) for x in self._t_bc)
        self._K_inv = K_inv
        # the optical axis in the body frame, R_bc R_C_CV e_z (for ideal_point)
        self._axis = tuple(float(c) for c in self._R_b_cv[:, 2])
        # pinhole_pixel: K R_cv_b, the body-frame part of the projection, as floats
        self._P_body = tuple(tuple(float(x) for x in row) for row in K @ self._R_b_cv.T)

    # ------------------------------------------------------------------ projection

    def camera_pose(self, p_uav: npt.ArrayLike,
                    R_wb: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Optical centre and orientation of the camera in the world.

        Parameters
        ----------
        p_uav : numpy.ndarray, shape (3,)
            UAV body origin in the world (ENU), metres.
        R_wb : numpy.ndarray, shape (3, 3)
            Rotation body -> world.

        Returns
        -------
        p_c : numpy.ndarray, shape (3,)
            Optical centre in the world, metres.
        R_w_cv : numpy.ndarray, shape (3, 3)
            Rotation optical frame -> world.
        """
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
        """Ideal pinhole pixel of one world point (thesis (38)-(39)), in plain floats.

        The one implementation of the projection: ``project`` maps it over points and
        ``project_point`` (the camera simulator, every frame of every UAV) adds the lens
        distortion and the image bounds. Plain floats because a 3-vector in numpy costs
        more than its arithmetic.

        Parameters
        ----------
        X_w : (float, float, float)
            The point in the world frame, metres.
        p_uav : (float, float, float)
            UAV body origin in the world, metres.
        R_wb : 3 rows of 3 floats
            Rotation body -> world (see ``geometry.quat_to_rows``).

        Returns
        -------
        (u, v) or None
            Pixel of the undistorted pinhole K (u right, v down, origin top-left), any
            value, also outside the image; None when the point is not in front of the
            optical centre (depth N3 <= 0).
        """
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R_wb
        dx, dy, dz = X_w[0] - p_uav[0], X_w[1] - p_uav[1], X_w[2] - p_uav[2]
        tx, ty, tz = self._t
        # body frame, relative to the optical centre: R_wb^T (X_w - p_uav) - t_bc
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
            return None  # behind the camera
        return n1 / n3, n2 / n3  # (39) u = N1/N3, v = N2/N3

    def project(
        self,
        X_w: npt.ArrayLike,
        p_uav: npt.ArrayLike,
        R_wb: npt.ArrayLike,
        distort: bool = True,
    ) -> tuple[FloatArray, BoolArray]:
        """``pinhole_pixel`` (and ``distort_point``) of each point (tests, benchmarks).

        Parameters
        ----------
        X_w : numpy.ndarray, shape (3,) or (n, 3)
            Points in the world frame, metres.
        p_uav : numpy.ndarray, shape (3,)
            UAV body origin in the world, metres.
        R_wb : numpy.ndarray, shape (3, 3)
            Rotation body -> world (full attitude).
        distort : bool
            Apply the lens distortion D (raw-image pixels, as cv2.projectPoints);
            False gives the ideal pinhole pixels.

        Returns
        -------
        uv : numpy.ndarray, shape (n, 2)
            Pixels (u right, v down, origin top-left). NaN for points not in front.
        in_front : numpy.ndarray, shape (n,), bool
            True where the point lies in front of the optical centre (depth N3 > 0).
        """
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
        """The pixel of one point as the camera sees it: ``project`` and ``in_image``.

        Parameters
        ----------
        X_w, p_uav, R_wb
            World point (metres), UAV body origin (metres), rotation body -> world, as
            in ``pinhole_pixel``.
        distort : bool
            Apply the lens distortion D (raw-image pixels).

        Returns
        -------
        (u, v) or None
            The pixel when the point is in front of the camera and strictly inside the
            image, else None.
        """
        uv = self.pinhole_pixel(X_w, p_uav, R_wb)
        if uv is None:
            return None
        u, v = self.distort_point(*uv) if distort else uv
        ins = self.intrinsics
        if 0.0 <= u < ins.width and 0.0 <= v < ins.height:
            return u, v
        return None

    def in_image(self, uv: npt.ArrayLike, in_front: npt.ArrayLike) -> BoolArray:
        """Mask (n,) of pixels strictly inside [0, W) x [0, H) and in front of the camera."""
        px: FloatArray = np.atleast_2d(np.asarray(uv, dtype=np.float64))
        u, v = px[:, 0], px[:, 1]
        ins = self.intrinsics
        with np.errstate(invalid="ignore"):
            inside: BoolArray = (u >= 0.0) & (u < ins.width) & (v >= 0.0) & (v < ins.height)
        return inside & np.asarray(in_front, dtype=np.bool_)

    # ---------------------------------------------------------------- reprojection

    def optical_centre_heading(self, roll: float, pitch: float) -> tuple[float, float, float]:
        """Optical centre in the heading frame, metres: ``R_hb t_bc`` = (m14, m24, m34)."""
        cr, sr = math.cos(roll), math.sin(roll)
        cp, sp = math.cos(pitch), math.sin(pitch)
        tx, ty, tz = self._t
        # R_hb = Ry(pitch) Rx(roll)
        return (
            cp * tx + sp * sr * ty + sp * cr * tz,
            cr * ty - sr * tz,
            -sp * tx + cp * sr * ty + cp * cr * tz,
        )

    def reproject(
        self, u: float, v: float, roll: float, pitch: float, h: float
    ) -> tuple[float, float, float] | None:
        """Target position in the heading frame from an undistorted pixel (thesis (40)-(45)).

        The target is assumed on the horizontal plane ``z = -h`` of the heading frame.
        The UAV's roll and pitch are compensated (2.3.1); its yaw is not needed since the
        heading frame turns with it.

        Parameters
        ----------
        u, v : float
            Undistorted pixel (see ``undistort_pixels``), pixels.
        roll, pitch : float
            UAV attitude (ZYX Euler angles of R_wb), radians.
        h : float
            Height of the UAV body origin above the target plane, metres, > 0.

        Returns
        -------
        tuple of 3 float or None
            ``(x_t, y_t, z_t)`` in the heading frame, metres (``z_t = -h``); None when the
            pixel's ray does not meet the plane in front of the camera.
        """
        if not h > 0.0:
            raise ValueError(f"reproject: height h={h} must be > 0 (metres above the target)")
        (m11, m12, m13, m14), (m21, m22, m23, m24), (m31, m32, m33, m34) = (
            self.reprojection_rows(roll, pitch))
        z_t = -h  # the target plane; the thesis's z_t in (44) is the height h, hence its -z_t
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
        """The rows 1..3 of M of (42)-(43) for a UAV at ``roll``, ``pitch`` (radians)."""
        cr, sr = math.cos(roll), math.sin(roll)
        cp, sp = math.cos(pitch), math.sin(pitch)
        # tilt R_hb = Ry(pitch) Rx(roll): body -> heading (the (41) rotation, read as the
        # roll/pitch compensation; the yaw of (41) is about z and is left out here)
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
        """Where the optical axis meets the target plane ``z = -h`` with the UAV level.

        The metric twin of the image centre (docs/design.md section 6), heading frame, metres.

        Parameters
        ----------
        h : float
            Height of the UAV body origin above the target plane, metres, > 0.

        Raises
        ------
        ValueError
            If ``h <= 0`` or the optical axis (level UAV) never meets the plane ahead.
        """
        if not h > 0.0:
            raise ValueError(f"ideal_point: height h={h} must be > 0 (metres above the target)")
        # optical axis in the body frame: R_bc R_C_CV e_z, from the optical centre t_bc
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
        """World position of the target seen at undistorted pixel (u, v).

        Parameters
        ----------
        u, v : float
            Undistorted pixel, pixels.
        p_uav : numpy.ndarray, shape (3,)
            UAV body origin in the world, metres.
        R_wb : numpy.ndarray, shape (3, 3)
            Rotation body -> world.
        h : float
            Height of the UAV above the target plane, metres, > 0 (the plane is
            ``z = p_uav[2] - h``).

        Returns
        -------
        numpy.ndarray, shape (3,), or None
            World point, metres; None when the ray misses the plane ahead.
        """
        roll, pitch, yaw = matrix_to_euler(np.asarray(R_wb, dtype=float))
        x_h = self.reproject(u, v, roll, pitch, h)
        if x_h is None:
            return None
        c, s = math.cos(yaw), math.sin(yaw)
        x, y, z = x_h
        offset = np.array([c * x - s * y, s * x + c * y, z], dtype=np.float64)
        return np.asarray(p_uav, dtype=np.float64) + offset
