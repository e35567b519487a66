"""Vision in the loop: rendered camera images through the WhyCon-style detector.

``RenderedCamera`` renders what one UAV's camera sees (the target's pattern and the
neighbours' patterns) with the thesis camera (K (57), D (58)), and
``DetectorPipeline`` turns a frame into the target's pixel (by ID, or by the image
areas of thesis 2.6). The camera simulator node, the detector node and the rendered
lockstep simulator (``runners.rendered``) use them.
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
    """How frames are rendered.

    Attributes
    ----------
    pattern : WhyconPattern
        The target's pattern (thesis 4.5: a plain pattern on the UGV).
    neighbour_pattern : WhyconPattern or None
        Printed on top of every UAV (None: the UAVs carry none).
    noise_std : float
        Image noise, grey levels.
    blur_sigma : float
        Gaussian blur, pixels.
    distort : bool
        Lens distortion D of (58) in the image (the follower then undistorts).
    supersample : int
        Anti-aliasing rays per pixel and axis.
    """

    pattern: WhyconPattern = WhyconPattern()
    neighbour_pattern: WhyconPattern | None = WhyconPattern()
    noise_std: float = 2.0
    blur_sigma: float = 0.6
    distort: bool = True
    supersample: int = 2


class RenderedCamera:
    """Renders one UAV's camera image.

    Parameters
    ----------
    camera : CameraModel
        Intrinsics (K, D, size) and mounting.
    config : RenderConfig
        Patterns, noise, blur, distortion.
    rng : numpy.random.Generator
        Source of the image noise.
    """

    def __init__(self, camera: CameraModel, config: RenderConfig,
                 rng: np.random.Generator) -> None:
        self.camera = camera
        self.config = config
        self.rng = rng

    def frame(self, pos, quat, target, neighbours=()) -> np.ndarray:
        """The mono8 image (H, W) seen from pose (pos (3,), quat xyzw) of the world.

        ``target`` is the target's position (its pattern lies flat, facing up);
        ``neighbours`` are positions of UAVs carrying ``neighbour_pattern`` on top.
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

    Parameters
    ----------
    K, D : numpy.ndarray
        Camera matrix (3, 3) and distortion (5,) of the raw image.
    width, height : int
        Image size, pixels.
    pattern : WhyconPattern
        Geometry of the patterns (outer and inner diameter, ID bits).
    tilt : float
        The optical axis below the horizontal when the UAV is level, radians (cpitch).
    ids : (int, int, int) or None
        IDs of the target, left and right neighbour; None: the image-area rule (2.6).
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
        """All detections and the target / left / right roles (None where not found).

        ``pitch`` and ``roll`` are the UAV's (radians): the image areas follow them.
        """
        dets = self.detector.detect(image)
        if self.ids is not None:
            t, l_, r, self.errors = assign_by_id(dets, *self.ids)
        else:
            t, l_, r, self.errors = assign_roles(dets, self.K, self.tilt + pitch, roll=roll,
                                                 D=self.D)
        return dets, t, l_, r
