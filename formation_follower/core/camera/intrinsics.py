"""The intrinsics of a calibrated camera: image size, K (57) and plumb_bob D (58),
validated and read-only, from the thesis camera or a sensor_msgs/CameraInfo."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..geometry import FloatArray, frozen_floats

__all__ = ["CameraIntrinsics"]


def _check_intrinsics(width: int, height: int, K: FloatArray, D: FloatArray, what: str) -> None:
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
    """Image size and K (3, 3) in pixels, D = (k1, k2, p1, p2, k3); compares by value."""

    width: int
    height: int
    K: FloatArray
    D: FloatArray

    def __post_init__(self) -> None:
        K = frozen_floats(self.K)
        D = frozen_floats(self.D)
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
        """The calibrated Mobius camera of the thesis: 1280 x 720, K of (57), D of (58)."""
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
        """From the fields of a sensor_msgs/CameraInfo: ``d`` shorter than 5 is padded with
        zeros; longer (k4..k6 of the rational model) must be zero beyond plumb_bob's five."""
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
        """The same camera with distortion ``D`` (5,)."""
        return CameraIntrinsics(self.width, self.height, self.K, np.asarray(D, dtype=float))

    def undistorted(self) -> CameraIntrinsics:
        """The same camera without distortion (D = 0): the ideal pinhole of (38)-(39)."""
        return CameraIntrinsics(self.width, self.height, self.K, np.zeros(5))
