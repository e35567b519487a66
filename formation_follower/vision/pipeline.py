"""Vision in the loop: rendered camera images through the WhyCon-style detector.

Used by the camera simulator node, the detector node and ``runners.rendered``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.camera.model import CameraModel
from ..core.geometry import quat_to_matrix
from .pattern import Marker, WhyconPattern
from .render import render_frame
from .whycon import Detection, WhyconDetector, assign_by_id, assign_roles


@dataclass(frozen=True)
class RenderConfig:
    """How frames are rendered: noise (grey levels), blur (px), lens distortion of (58).

    ``neighbour_pattern`` is printed on top of every UAV (None: they carry none).
    """

    pattern: WhyconPattern = WhyconPattern()
    neighbour_pattern: WhyconPattern | None = WhyconPattern()
    noise_std: float = 2.0
    blur_sigma: float = 0.6
    distort: bool = True
    supersample: int = 2


class RenderedCamera:
    """Renders one UAV's camera image; ``rng`` draws the image noise."""

    def __init__(self, camera: CameraModel, config: RenderConfig,
                 rng: np.random.Generator) -> None:
        self.camera = camera
        self.config = config
        self.rng = rng

    def frame(self, pos, quat, target, neighbours=()) -> np.ndarray:
        """The mono8 image (H, W) seen from ``pos`` (3,), ``quat`` (xyzw) in the world.

        The target's pattern lies flat at ``target``; ``neighbours`` carry ``neighbour_pattern``.
        """
        cfg, ins = self.config, self.camera.intrinsics
        p_c, R_w_cv = self.camera.camera_pose(np.asarray(pos, dtype=float),
                                              quat_to_matrix(*quat))
        markers = [Marker(cfg.pattern, np.asarray(target, dtype=float))]
        if cfg.neighbour_pattern is not None:
            markers += [Marker(cfg.neighbour_pattern, np.asarray(n, dtype=float) +
                               np.array([0.0, 0.0, 0.15])) for n in neighbours]
        return render_frame(ins.K, ins.D, ins.width, ins.height, p_c, R_w_cv, markers,
                            blur_sigma=cfg.blur_sigma, noise_std=cfg.noise_std, rng=self.rng,
                            distort=cfg.distort, supersample=cfg.supersample)


class DetectorPipeline:
    """Frame -> detections -> (target, left, right) of one camera.

    ``tilt``: optical axis below the horizontal of the level UAV, rad; ``ids``: (target,
    left, right) IDs, or None for the thesis' role rules (image areas).
    """

    def __init__(self, K, D, width: int, height: int, pattern: WhyconPattern, tilt: float,
                 ids: tuple[int, int, int] | None = None) -> None:
        self.detector = WhyconDetector.from_pattern(K, D, width, height, pattern)
        self.K, self.D = np.asarray(K, dtype=float), np.asarray(D, dtype=float)
        self.tilt = tilt
        self.ids = ids
        self.errors: list[str] = []

    def __call__(self, image: np.ndarray, pitch: float = 0.0, roll: float = 0.0
                 ) -> tuple[list[Detection], Detection | None, Detection | None,
                            Detection | None]:
        """All detections and the target / left / right (None where not found).

        The image areas follow the UAV's ``pitch`` and ``roll`` (rad).
        """
        dets = self.detector.detect(image)
        if self.ids is not None:
            t, l_, r, self.errors = assign_by_id(dets, *self.ids)
        else:
            t, l_, r, self.errors = assign_roles(dets, self.K, self.tilt + pitch, roll=roll,
                                                 D=self.D)
        return dets, t, l_, r
