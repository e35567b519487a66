"""The lockstep simulator with vision in the loop (``camera: {render: true}``)."""

from __future__ import annotations

import numpy as np

from ..core.geometry import euler_from_quat
from ..sim.scenario.world import World
from ..sim.world.faults import camera_seed, render_seed
from ..vision.pipeline import DetectorPipeline, RenderConfig, RenderedCamera
from .lockstep import LockstepSim


class RenderedLockstepSim(LockstepSim):
    """The lockstep simulator with rendered images and the detector in the camera loop:
    the detected target pixel (raw image) goes to the follower, faults on top."""

    def __init__(self, world: World, config: RenderConfig | None = None) -> None:
        super().__init__(world)
        self.render_config = cfg = config or RenderConfig()
        self.rendered: dict[int, RenderedCamera] = {}
        self.pipelines: dict[int, DetectorPipeline] = {}
        for a in self.agents:
            cam = a.camera.camera
            ins = cam.intrinsics
            self.rendered[a.index] = RenderedCamera(
                cam, cfg, np.random.default_rng(render_seed(camera_seed(world.seed, a.index))))
            self.pipelines[a.index] = DetectorPipeline(
                ins.K, ins.D if cfg.distort else np.zeros(5), ins.width, ins.height,
                cfg.pattern, cam.mount.pitch)
            # the calibration of the rendering camera's camera_info
            a.core.set_camera(ins if cfg.distort else ins.undistorted())
        self.frames = 0

    def _detect(self, a, pos: tuple, quat: tuple, pose_stamp: float,
                target_pos: tuple) -> tuple | None:
        """The detected target pixel of the image rendered from this pose, perturbed; None
        when dark or not found."""
        if a.camera.faults.dark(pose_stamp):
            return None
        others = [b.last_odometry[0] for b in self.agents
                  if b is not a and b.last_odometry is not None]
        image = self.rendered[a.index].frame(pos, quat, target_pos, others)
        roll, pitch, _ = euler_from_quat(*quat)
        _, target, _, _ = self.pipelines[a.index](image, pitch, roll)
        self.frames += 1
        if target is None:
            return None
        return a.camera.perturb(target.u, target.v)
