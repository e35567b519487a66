"""Pinhole camera with plumb_bob distortion: projection, reprojection, undistortion.

Thesis section 2.3.2 (projection, (35)-(39)), 2.3.3 (reprojection onto the target
plane, (40)-(45)) and 4.4 (calibration (57)-(58), ``cv2.undistortPoints``).

Frames (docs/architecture.md): world ``w`` ENU; body ``b`` FLU; camera ``c`` FLU-like,
fixed to the body by the mount ``(t_bc, R_bc)`` of (36); optical ``cv`` (z along the
optical axis, x right, y down), ``R_c_cv = R_C_CV`` of (37); heading ``h`` (origin at the
UAV body origin, z up, x the UAV heading projected on the horizontal plane), so that
``R_wb = Rz(yaw) @ R_hb`` with ``R_hb = Ry(pitch) @ Rx(roll)``.

Pixels ``(u, v)`` are raw-image pixels, origin top-left, u right, v down.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from formation_follower.core.geometry import euler_to_matrix, matrix_to_euler

# (37) R_zCV @ R_xCV: optical-frame vectors (z forward, x right, y down) -> camera FLU frame.
R_C_CV = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
R_C_CV.setflags(write=False)


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def _check_intrinsics(width: int, height: int, K: np.ndarray, D: np.ndarray, what: str) -> None:
    """Raise ``ValueError`` naming ``what`` when the intrinsics are unusable."""
    if not (isinstance(width, (int, np.integer)) and width > 0):
        raise ValueError(f"{what}: width={width!r} must be a positive integer")
    if not (isinstance(height, (int, np.integer)) and height > 0):
        raise ValueError(f"{what}: height={height!r} must be a positive integer")
    if K.shape != (3, 3):
        raise ValueError(f"{what}: K shape {K.shape} must be (3, 3)")
    if not np.all(np.isfinite(K)):
        raise ValueError(f"{what}: K={K.ravel().tolist()} must be finite")
    if not K[0, 0] > 0.0:
        raise ValueError(f"{what}: focal length fx={float(K[0, 0])} must be > 0")
    if not K[1, 1] > 0.0:
        raise ValueError(f"{what}: focal length fy={float(K[1, 1])} must be > 0")
    if K[0, 1] != 0.0 or K[1, 0] != 0.0:
        raise ValueError(
            f"{what}: K skew ({float(K[0, 1])}, {float(K[1, 0])}) must be 0 "
            "(OpenCV's distortion model ignores it)"
        )
    if K[2, 0] != 0.0 or K[2, 1] != 0.0 or K[2, 2] != 1.0:
        raise ValueError(f"{what}: K last row {K[2].tolist()} must be [0, 0, 1]")
    if D.shape != (5,):
        raise ValueError(f"{what}: D shape {D.shape} must be (5,) (plumb_bob k1 k2 p1 p2 k3)")
    if not np.all(np.isfinite(D)):
        raise ValueError(f"{what}: distortion D={D.tolist()} must be finite")


@dataclass(frozen=True)
class CameraIntrinsics:
    """Image size, camera matrix and plumb_bob distortion of a calibrated camera.

    Attributes
    ----------
    width, height : int
        Image size, pixels.
    K : numpy.ndarray, shape (3, 3)
        Camera matrix ``[[fx, 0, cx], [0, fy, cy], [0, 0, 1]]``, pixels (thesis (57)).
    D : numpy.ndarray, shape (5,)
        plumb_bob distortion ``(k1, k2, p1, p2, k3)``, dimensionless (thesis (58)).

    Instances are immutable (read-only arrays) and compare by value.
    """

    width: int
    height: int
    K: np.ndarray
    D: np.ndarray

    def __post_init__(self) -> None:
        K = _readonly(self.K)
        D = _readonly(self.D)
        _check_intrinsics(self.width, self.height, K, D, "CameraIntrinsics")
        object.__setattr__(self, "width", int(self.width))
        object.__setattr__(self, "height", int(self.height))
        object.__setattr__(self, "K", K)
        object.__setattr__(self, "D", D)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, CameraIntrinsics):
            return NotImplemented
        return (
            self.width == other.width
            and self.height == other.height
            and np.array_equal(self.K, other.K)
            and np.array_equal(self.D, other.D)
        )

    def __hash__(self) -> int:
        return hash((self.width, self.height, self.K.tobytes(), self.D.tobytes()))

    @property
    def fx(self) -> float:
        """Horizontal focal length, pixels."""
        return float(self.K[0, 0])

    @property
    def fy(self) -> float:
        """Vertical focal length, pixels."""
        return float(self.K[1, 1])

    @property
    def cx(self) -> float:
        """Principal point u, pixels."""
        return float(self.K[0, 2])

    @property
    def cy(self) -> float:
        """Principal point v, pixels."""
        return float(self.K[1, 2])

    @property
    def has_distortion(self) -> bool:
        """True when any distortion coefficient is non-zero."""
        return bool(np.any(self.D != 0.0))

    @classmethod
    def thesis_default(cls) -> CameraIntrinsics:
        """The calibrated Mobius camera of thesis 4.4: 1280 x 720, K of (57), D of (58)."""
        K = np.array(
            [
                [652.245476, 0.0, 632.510830],  # (57)
                [0.0, 736.408955, 356.789219],
                [0.0, 0.0, 1.0],
            ]
        )
        D = np.array([-0.291999, 0.055179, 0.002330, -0.001738, 0.000000])  # (58)
        return cls(1280, 720, K, D)

    @classmethod
    def from_camera_info(
        cls, width: int, height: int, k9: Sequence[float], d: Sequence[float]
    ) -> CameraIntrinsics:
        """Build from the fields of a sensor_msgs/CameraInfo.

        Parameters
        ----------
        width, height : int
            ``CameraInfo.width``, ``CameraInfo.height``, pixels, > 0.
        k9 : sequence of 9 float
            ``CameraInfo.k``, the row-major camera matrix, pixels.
        d : sequence of 0..8 float
            ``CameraInfo.d``. Shorter than 5: padded with zeros (an empty ``d`` means no
            distortion). Longer (the rational model's k4, k5, k6): accepted only when the
            extra coefficients are zero, since the model here is plumb_bob.

        Raises
        ------
        ValueError
            One line starting with ``camera_info:`` naming the bad field and value.
        """
        what = "camera_info"
        k = np.asarray(k9, dtype=float).ravel()
        if k.shape != (9,):
            raise ValueError(f"{what}: k has {k.size} elements, must have 9")
        dd = np.asarray(d, dtype=float).ravel()
        if dd.size > 8:
            raise ValueError(f"{what}: d has {dd.size} elements, at most 8 are supported")
        if not np.all(np.isfinite(dd)):
            raise ValueError(f"{what}: distortion d={dd.tolist()} must be finite")
        if dd.size > 5 and np.any(dd[5:] != 0.0):
            raise ValueError(
                f"{what}: d[5:]={dd[5:].tolist()} must be zero (only plumb_bob is supported)"
            )
        D = np.zeros(5)
        D[: min(5, dd.size)] = dd[:5]
        K = k.reshape(3, 3)
        _check_intrinsics(width, height, K, D, what)
        return cls(int(width), int(height), K, D)

    def with_distortion(self, D: Sequence[float]) -> CameraIntrinsics:
        """The same camera with distortion ``D`` (5,) ``(k1, k2, p1, p2, k3)``."""
        return CameraIntrinsics(self.width, self.height, self.K, np.asarray(D, dtype=float))

    def undistorted(self) -> CameraIntrinsics:
        """The same camera without distortion (D = 0): the ideal pinhole of (38)-(39)."""
        return CameraIntrinsics(self.width, self.height, self.K, np.zeros(5))


@dataclass(frozen=True)
class CameraMount:
    """Pose of the camera on the UAV body (thesis (36); Table 4 cx, cy, cz, croll...).

    Attributes
    ----------
    t : numpy.ndarray, shape (3,)
        ``t_bc = (cx, cy, cz)``: camera origin in the body (FLU) frame, metres.
    roll, pitch, yaw : float
        ``croll, cpitch, cyaw``: ZYX Euler angles of the camera frame in the body frame,
        radians. A positive pitch tilts the optical axis down.
    """

    t: np.ndarray
    roll: float = 0.0
    pitch: float = 0.0
    yaw: float = 0.0

    def __post_init__(self) -> None:
        t = _readonly(self.t)
        if t.shape != (3,) or not np.all(np.isfinite(t)):
            raise ValueError(f"CameraMount: t={t.tolist()} must be 3 finite numbers (metres)")
        for name in ("roll", "pitch", "yaw"):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ValueError(f"CameraMount: {name}={value} must be finite (radians)")
            object.__setattr__(self, name, float(value))
        object.__setattr__(self, "t", t)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, CameraMount):
            return NotImplemented
        return np.array_equal(self.t, other.t) and (self.roll, self.pitch, self.yaw) == (
            other.roll,
            other.pitch,
            other.yaw,
        )

    def __hash__(self) -> int:
        return hash((self.t.tobytes(), self.roll, self.pitch, self.yaw))

    @property
    def R_bc(self) -> np.ndarray:
        """Rotation (3, 3) camera frame -> body frame: Rz(yaw) Ry(pitch) Rx(roll) (36)."""
        return euler_to_matrix(self.roll, self.pitch, self.yaw)

    @classmethod
    def thesis_text(cls) -> CameraMount:
        """The mount printed in (36): t = (0.211, 0, -0.05) m, pitch 0.7 rad."""
        return cls(np.array([0.211, 0.0, -0.05]), 0.0, 0.7, 0.0)  # (36)


class CameraModel:
    """A calibrated camera mounted on a UAV.

    Parameters
    ----------
    intrinsics : CameraIntrinsics
        Image size, K, D.
    mount : CameraMount
        Camera pose in the body frame.
    """

    def __init__(self, intrinsics: CameraIntrinsics, mount: CameraMount) -> None:
        self.intrinsics = intrinsics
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
        # project_point: N = P R_cv_b (x_b - t_bc) of (38), P = K R_b_cv^T as floats
        self._P_body = tuple(tuple(float(x) for x in row) for row in K @ self._R_b_cv.T)
        self._has_distortion = intrinsics.has_distortion
        self._fxy_cxy = (intrinsics.fx, intrinsics.fy, intrinsics.cx, intrinsics.cy)
        self._D = tuple(float(c) for c in intrinsics.D)

    # ------------------------------------------------------------------ projection

    def camera_pose(self, p_uav: np.ndarray, R_wb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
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
        p_uav = np.asarray(p_uav, dtype=float)
        R_wb = np.asarray(R_wb, dtype=float)
        if p_uav.shape != (3,) or not np.all(np.isfinite(p_uav)):
            raise ValueError(f"camera pose: p_uav={p_uav.tolist()} must be 3 finite numbers")
        if R_wb.shape != (3, 3) or not np.all(np.isfinite(R_wb)):
            raise ValueError(f"camera pose: R_wb shape {R_wb.shape} must be a finite (3, 3)")
        p_c = p_uav + R_wb @ self._t_bc  # (38) T_UAV^W R_UAV^W T_camera^UAV
        R_w_cv = R_wb @ self._R_b_cv  # (38) R_UAV^W R_camera^UAV R_zCV R_xCV
        return p_c, R_w_cv

    def distort_pixels(self, uv: np.ndarray) -> np.ndarray:
        """Apply the lens distortion D to ideal (pinhole) pixels, as cv2.projectPoints does.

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
        ins = self.intrinsics
        if not ins.has_distortion:
            return uv.copy()
        k1, k2, p1, p2, k3 = (float(c) for c in ins.D)
        x = (uv[:, 0] - ins.cx) / ins.fx
        y = (uv[:, 1] - ins.cy) / ins.fy
        r2 = x * x + y * y
        radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
        xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x)
        yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y
        return np.column_stack((ins.fx * xd + ins.cx, ins.fy * yd + ins.cy))

    def project(
        self,
        X_w: np.ndarray,
        p_uav: np.ndarray,
        R_wb: np.ndarray,
        distort: bool = True,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Project world points into the image (thesis (35)-(39)).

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
            False gives the ideal pinhole pixels of (39).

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
        p_c, R_w_cv = self.camera_pose(p_uav, R_wb)
        # (38) optical-frame coordinates: R_cv_w (x_w - p_c)
        X_cv = (X_w - p_c) @ R_w_cv
        N = X_cv @ self.intrinsics.K.T  # (38) N = P X_cv
        N3 = N[:, 2]
        in_front = N3 > 0.0
        uv = np.full((X_w.shape[0], 2), np.nan)
        uv[in_front] = N[in_front, :2] / N3[in_front, None]  # (39) u = N1/N3, v = N2/N3
        if distort and self.intrinsics.has_distortion:
            uv[in_front] = self.distort_pixels(uv[in_front])
        return uv, in_front

    def project_point(
        self,
        X_w: Sequence[float],
        p_uav: Sequence[float],
        R_wb: Sequence[Sequence[float]],
        distort: bool = True,
    ) -> tuple[float, float] | None:
        """``project`` and ``in_image`` of one point in plain floats (the camera simulator).

        Parameters
        ----------
        X_w : (float, float, float)
            The point in the world frame, metres.
        p_uav : (float, float, float)
            UAV body origin in the world, metres.
        R_wb : 3 rows of 3 floats
            Rotation body -> world (see ``geometry.quat_to_rows``).
        distort : bool
            Apply the lens distortion D (raw-image pixels).

        Returns
        -------
        (u, v) or None
            The pixel when the point is in front of the camera and strictly inside the
            image, else None. The same equations (38)-(39) as ``project``, grouped as
            ``N = K R_cv_b (R_bw (X_w - p_uav) - t_bc)``: the numbers agree with it to
            rounding (1e-12 px).
        """
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R_wb
        dx, dy, dz = X_w[0] - p_uav[0], X_w[1] - p_uav[1], X_w[2] - p_uav[2]
        tx, ty, tz = self._t
        # body frame, relative to the optical centre: R_wb^T (X_w - p_uav) - t_bc (38)
        bx = r00 * dx + r10 * dy + r20 * dz - tx
        by = r01 * dx + r11 * dy + r21 * dz - ty
        bz = r02 * dx + r12 * dy + r22 * dz - tz
        (p00, p01, p02), (p10, p11, p12), (p20, p21, p22) = self._P_body
        n3 = p20 * bx + p21 * by + p22 * bz
        if not n3 > 0.0:
            return None  # behind the camera
        u = (p00 * bx + p01 * by + p02 * bz) / n3  # (39)
        v = (p10 * bx + p11 * by + p12 * bz) / n3
        ins = self.intrinsics
        if distort and self._has_distortion:
            fx, fy, cx, cy = self._fxy_cxy
            k1, k2, p1, p2, k3 = self._D
            x = (u - cx) / fx
            y = (v - cy) / fy
            r2 = x * x + y * y
            radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
            xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x)
            yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y
            u, v = fx * xd + cx, fy * yd + cy
        if 0.0 <= u < ins.width and 0.0 <= v < ins.height:
            return u, v
        return None

    def in_image(self, uv: np.ndarray, in_front: np.ndarray) -> np.ndarray:
        """Mask (n,) of pixels strictly inside [0, W) x [0, H) and in front of the camera."""
        uv = np.atleast_2d(np.asarray(uv, dtype=float))
        ins = self.intrinsics
        with np.errstate(invalid="ignore"):
            inside = (
                (uv[:, 0] >= 0.0)
                & (uv[:, 0] < ins.width)
                & (uv[:, 1] >= 0.0)
                & (uv[:, 1] < ins.height)
            )
        return inside & np.asarray(in_front, dtype=bool)

    def undistort_pixels(
        self, uv: np.ndarray, max_iter: int = 100, eps_px: float = 1e-9
    ) -> np.ndarray:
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
        criteria = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, int(max_iter), eps_px)
        out = cv2.undistortPoints(uv.reshape(-1, 1, 2), ins.K, ins.D, P=ins.K, criteria=criteria)
        return out.reshape(-1, 2)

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
        m11 = a11 * b11 + a12 * b21 + a13 * b31
        m12 = a11 * b12 + a12 * b22 + a13 * b32
        m13 = a11 * b13 + a12 * b23 + a13 * b33
        m14 = a11 * tx + a12 * ty + a13 * tz
        m21 = a22 * b21 + a23 * b31
        m22 = a22 * b22 + a23 * b32
        m23 = a22 * b23 + a23 * b33
        m24 = a22 * ty + a23 * tz
        m31 = a31 * b11 + a32 * b21 + a33 * b31
        m32 = a31 * b12 + a32 * b22 + a33 * b32
        m33 = a31 * b13 + a32 * b23 + a33 * b33
        m34 = a31 * tx + a32 * ty + a33 * tz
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

    def ideal_point(self, h: float) -> tuple[float, float, float]:
        """Where the optical axis meets the target plane ``z = -h`` with the UAV level.

        The metric twin of the image centre (DESIGN.md section 5), heading frame, metres.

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
        self, u: float, v: float, p_uav: np.ndarray, R_wb: np.ndarray, h: float
    ) -> np.ndarray | None:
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
        return np.asarray(p_uav, dtype=float) + np.array([c * x - s * y, s * x + c * y, z])
