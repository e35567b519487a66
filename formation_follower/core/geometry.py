"""Rotations, quaternions and angles: ENU world, FLU body, ``R_ab`` maps b to a, ZYX Euler
angles, quaternions (x, y, z, w) as geometry_msgs; the scalar helpers in plain floats."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

TWO_PI = 2.0 * math.pi
FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]
# (x, y) metres and (x, y, yaw) metres and radians, in one common frame
Point = tuple[float, float]
Pose2 = tuple[float, float, float]


def wrap_angle(angle: float) -> float:
    """The angle in radians wrapped to [-pi, pi)."""
    return (angle + math.pi) % TWO_PI - math.pi


def rotate2(x: float, y: float, angle: float) -> tuple[float, float]:
    """(x, y) turned ccw by ``angle`` rad: the yaw, heading frame to world axes (7), (25), (50)."""
    c = math.cos(angle)
    s = math.sin(angle)
    # (7) [a_x^W, a_y^W] = [[cos w, -sin w], [sin w, cos w]] [a_x, a_y]
    return c * x - s * y, s * x + c * y


def frozen_floats(a: npt.ArrayLike) -> FloatArray:
    """A read-only float copy of ``a`` (the arrays of the frozen camera dataclasses)."""
    out = np.array(a, dtype=float)
    out.setflags(write=False)
    return out


def rot_x(a: float) -> FloatArray:
    """Rotation matrix (3, 3) about x by ``a`` radians."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> FloatArray:
    """Rotation matrix (3, 3) about y by ``a`` radians (the camera tilt of (36))."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> FloatArray:
    """Rotation matrix (3, 3) about z by ``a`` radians (the yaw; erratum of (41))."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def euler_to_matrix(roll: float, pitch: float, yaw: float) -> FloatArray:
    """ZYX Euler angles (radians) to a rotation matrix (3, 3): Rz(yaw) Ry(pitch) Rx(roll)."""
    return rot_z(yaw) @ rot_y(pitch) @ rot_x(roll)


def matrix_to_euler(R: FloatArray) -> tuple[float, float, float]:
    """Rotation matrix (3, 3) to ZYX Euler angles (roll, pitch, yaw), radians."""
    pitch = -math.asin(max(-1.0, min(1.0, float(R[2, 0]))))
    roll = math.atan2(float(R[2, 1]), float(R[2, 2]))
    yaw = math.atan2(float(R[1, 0]), float(R[0, 0]))
    return roll, pitch, yaw


def quat_to_matrix(x: float, y: float, z: float, w: float) -> FloatArray:
    """The rotation matrix (3, 3) of a quaternion (x, y, z, w), normalised first."""
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if not n > 1e-9 or not math.isfinite(n):
        raise ValueError(f"quaternion ({x}, {y}, {z}, {w}): zero or not finite")
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def quat_to_rows(x: float, y: float, z: float, w: float) -> tuple[tuple[float, float, float],
                                                                  tuple[float, float, float],
                                                                  tuple[float, float, float]]:
    """``quat_to_matrix`` as three rows of plain floats (the same numbers)."""
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if not n > 1e-9 or not math.isfinite(n):
        raise ValueError(f"quaternion ({x}, {y}, {z}, {w}): zero or not finite")
    x, y, z, w = x / n, y / n, z / n, w / n
    return (
        (1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)),
        (2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)),
        (2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)),
    )


def quat_from_euler(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    """ZYX Euler angles (radians) to a quaternion (x, y, z, w)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    )


def euler_from_quat(x: float, y: float, z: float, w: float) -> tuple[float, float, float]:
    """Quaternion (x, y, z, w) to ZYX Euler angles (roll, pitch, yaw), radians."""
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if not n > 1e-9 or not math.isfinite(n):
        raise ValueError(f"quaternion ({x}, {y}, {z}, {w}): zero or not finite")
    x, y, z, w = x / n, y / n, z / n, w / n
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


def yaw_from_quat(x: float, y: float, z: float, w: float) -> float:
    """Heading (yaw about world z, radians) of a quaternion (x, y, z, w)."""
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
