"""The thesis' camera simulator without ROS: the detected pixel (raw image, origin top-left;
None out of view) with optional noise, distortion and faults, and the range.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.camera.model import CameraModel
from ...core.geometry import quat_to_rows
from .faults import FaultSpec
from .terrain import Terrain


@dataclass(frozen=True)
class CameraSimConfig:
    """Options of the simulated camera: pixel noise (px), lens distortion D, range noise (m)."""

    noise_px: float = 0.0
    distort: bool = False
    range_noise: float = 0.0


class CameraSimulator:
    """Projects the target into one UAV's camera; ``rng`` is the only source of randomness."""

    def __init__(self, camera: CameraModel, terrain: Terrain, config: CameraSimConfig,
                 rng: np.random.Generator, faults: FaultSpec | None = None) -> None:
        self.camera = camera
        self.terrain = terrain
        self.config = config
        self.rng = rng
        self.faults = faults or FaultSpec()

    def detect(self, pos: tuple, quat: tuple, target: tuple,
               t: float = 0.0) -> tuple[float, float] | None:
        """The target's pixel (u, v) or None; ``pos``, ``target`` m ENU, ``quat`` body->world."""
        if self.faults.dark(t):
            return None
        uv = self.camera.project_point(target, pos, quat_to_rows(*quat),
                                       distort=self.config.distort)
        if uv is None:
            return None
        return self.perturb(uv[0], uv[1])

    def perturb(self, u: float, v: float) -> tuple[float, float] | None:
        """Pixel noise and the faults (loss, outlier) applied to a detected pixel (u, v)."""
        cfg = self.config
        ins = self.camera.intrinsics
        if not (cfg.noise_px or self.faults.corrupts_detections or cfg.range_noise):
            # no randomness configured: skipping the draws changes nothing
            u, v = float(u), float(v)
            return (u, v) if 0.0 <= u < ins.width and 0.0 <= v < ins.height else None
        noise = self.rng.normal(0.0, 1.0, 2) * cfg.noise_px
        faulted, pixel = self.faults.corrupt_detection(self.rng, ins.width, ins.height)
        if faulted:
            return pixel
        u, v = u + float(noise[0]), v + float(noise[1])
        if not (0.0 <= u < ins.width and 0.0 <= v < ins.height):
            return None
        return u, v

    def height(self, pos: tuple) -> float:
        """The range sensor: height above the terrain directly below the UAV, metres."""
        h = pos[2] - self.terrain.height(pos[0], pos[1])
        if self.config.range_noise > 0.0:
            h += float(self.rng.normal(0.0, self.config.range_noise))
        return h
