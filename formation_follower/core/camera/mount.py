"""The camera's pose on the body (36) and the optical-frame rotation (37); frames as in
docs/architecture.md."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..geometry import FloatArray, euler_to_matrix, frozen_floats

__all__ = ["R_C_CV", "CameraMount"]

# (37) R_zCV @ R_xCV: optical frame (z forward, x right, y down) -> camera FLU frame
R_C_CV = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
R_C_CV.setflags(write=False)


@dataclass(frozen=True)
class CameraMount:
    """The camera on the body (36): ``t`` = (cx, cy, cz) in the body frame, metres, and
    the ZYX angles croll, cpitch, cyaw, radians (a positive pitch looks down)."""

    t: FloatArray
    roll: float = 0.0
    pitch: float = 0.0
    yaw: float = 0.0

    def __post_init__(self) -> None:
        t = frozen_floats(self.t)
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
    def R_bc(self) -> FloatArray:
        """Rotation (3, 3) camera frame -> body frame: Rz(yaw) Ry(pitch) Rx(roll) (36)."""
        return euler_to_matrix(self.roll, self.pitch, self.yaw)

    @classmethod
    def thesis_text(cls) -> CameraMount:
        """The mount printed in (36): t = (0.211, 0, -0.05) m, pitch 0.7 rad."""
        return cls(np.array([0.211, 0.0, -0.05]), 0.0, 0.7, 0.0)  # (36)
