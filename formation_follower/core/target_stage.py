"""Stage 1 of ``FollowerCore.step``: the target term, from the camera or the fused estimate (as
if the camera saw it). World frame in, heading frame out; the mixing offset in world axes."""

from __future__ import annotations

from .camera.ideal_pixel import ideal_pixel
from .camera.model import CameraModel
from .estimation.fusion import Predictions
from .estimation.shared_target import SharedTargetSettings, TargetMotion
from .estimation.slope import slope_corrected_target
from .estimation.target_memory import TargetGate
from .follower_io import FollowerInputs, FollowerState, NeighbourInput, Vec2, Vec3
from .geometry import quat_from_euler, quat_to_rows, rotate2
from .laws.live_size import centre_distance
from .laws.thrust import exact_rule, magnitude, sign_rule
from .params.follower_params import FollowerParams

# (m, thrust (heading frame), offset (frame r), world estimate)
Measured = tuple[float | None, Vec2, Vec2 | None, Vec3 | None]
NOT_SEEN: Measured = (None, (0.0, 0.0), None, None)


class TargetStage:
    """The target term of ``FollowerCore`` (a base class: the core's attributes below)."""

    params: FollowerParams
    camera: CameraModel
    state: FollowerState
    shared_keys: SharedTargetSettings
    predictions: Predictions  # of the peers' estimates: shared by a lockstep formation
    target_gate: TargetGate
    uav: int
    size: int

    def formation_centre_offset(self) -> Vec2:
        """The formation's centre seen from a ring UAV (the circumradius ahead), heading frame."""
        p = self.params
        return centre_distance(self.size, p.defaultDistance, p.liveFormationSize), 0.0

    def ideal_offset(self, h: float) -> Vec2 | None:
        """The ideal relative target position (heading frame, m); None: the axis misses it."""
        if self.params.idealTarget == "formation_centre":
            return self.formation_centre_offset()
        try:
            x, y, _ = self.camera.ideal_point(h)
        except ValueError:
            return None
        return x, y

    def _target(self, inp: FollowerInputs, h: float, left: NeighbourInput | None,
                right: NeighbourInput | None) -> tuple[Measured, bool, TargetMotion | None]:
        """The term, whether the own camera gave it, the motion; ``h``: m above the target plane."""
        seen = self._observe(inp, h, left, right)
        s = self.state
        motion = None
        if self.params.feed_forward.enabled:
            motion = s.shared.motion(inp.target_estimates, inp.t, self.shared_keys, self.uav,
                                     self.predictions)
        if seen is not None:
            uv, est = seen
            if motion is not None and est is not None and inp.pixel_stamp is not None:
                age, (vx, vy) = inp.t - inp.pixel_stamp, motion.velocity
                est = (est[0] + vx * age, est[1] + vy * age, est[2])  # (F1)
            term = self._term(inp, h, uv, est)
            return term, term[0] is not None, motion
        if motion is None or h <= 0.0:
            return NOT_SEEN, False, motion
        world = motion.fused.position
        return self._term(inp, h, self._pixel_of(inp, world), world), False, motion

    def _observe(self, inp: FollowerInputs, h: float, left: NeighbourInput | None,
                 right: NeighbourInput | None) -> tuple[Vec2, Vec3 | None] | None:
        """The detected pixel and its target estimate (world, m); None when not seen or gated."""
        p, s = self.params, self.state
        if inp.pixel is None or h <= 0.0:
            return None
        u, v = inp.pixel
        cam = self.camera
        if p.undistortTarget:
            (u, v), = cam.undistort_pixels(((u, v),))
            u, v = float(u), float(v)
        # the pose when the image was taken: the tilt to compensate is that one
        img_pos, (roll, pitch, yaw_img) = inp.pixel_pose or (
            inp.position, (inp.roll, inp.pitch, inp.yaw))
        x_t = cam.reproject(u, v, roll, pitch, h)  # (40)-(45), heading frame
        if x_t is not None and p.useCorrectedTarget and left is not None and right is not None:
            l_h = rotate2(left.rel[0], left.rel[1], -yaw_img) + (left.rel[2],)
            r_h = rotate2(right.rel[0], right.rel[1], -yaw_img) + (right.rel[2],)
            origin = cam.optical_centre_heading(roll, pitch)
            x_t = slope_corrected_target(x_t, l_h, r_h, h, origin=origin) or x_t  # (52)-(56)
        if x_t is None:
            return (u, v), None
        rx, ry = rotate2(x_t[0], x_t[1], yaw_img)
        raw = (img_pos[0] + rx, img_pos[1] + ry, img_pos[2] + x_t[2])
        estimate = s.target.accept(raw, inp.t, self.target_gate)  # gate, filter
        if estimate is None:
            return None
        if p.feed_forward.enabled:
            stamp = inp.t if inp.pixel_stamp is None else inp.pixel_stamp
            s.shared.observe(raw, stamp, self.shared_keys)
        return (u, v), estimate

    def _pixel_of(self, inp: FollowerInputs, world: Vec3, level: bool = False) -> Vec2 | None:
        """The pixel of ``world`` (m) now, or held ``level``; None: behind, or not original."""
        if self.params.law != "original":
            return None
        cam = self.camera
        roll, pitch = (0.0, 0.0) if level else (inp.roll, inp.pitch)
        uv = cam.pinhole_pixel(world, inp.position, quat_to_rows(*quat_from_euler(
            roll, pitch, inp.yaw)))
        if uv is not None and not self.params.undistortTarget:
            uv = cam.distort_point(*uv)
        return uv

    def _term(self, inp: FollowerInputs, h: float, uv: Vec2 | None,
              estimate: Vec3 | None) -> Measured:
        """``Measured`` of the pixel ``uv`` (original) or the target at ``estimate`` (m, world)."""
        p, cam, omega, own = self.params, self.camera, inp.yaw, inp.position
        if p.law == "original":
            if p.levelPixel and estimate is not None:  # extension: the tilt compensated
                uv = self._pixel_of(inp, estimate, level=True) or uv
            if uv is None:
                return NOT_SEEN
            intr = cam.intrinsics
            zero = (intr.cx, intr.cy)  # centred error of (1), (3)-(4)
            if p.pixelTarget == "formation_centre":
                # extension: zero error at the formation centre's pixel
                zero = ideal_pixel(cam, h, self.formation_centre_offset()[0],
                                   not p.undistortTarget) or zero
            ex, ey = uv[0] - zero[0], uv[1] - zero[1]
            m = magnitude(ex, ey, p.sigma_inv)  # (1)
            return m, sign_rule(ex, ey, m, p.cyaw), None, estimate  # (3)-(6)
        if estimate is None:
            return NOT_SEEN
        # the target relative to the UAV now, heading frame
        x_t = rotate2(estimate[0] - own[0], estimate[1] - own[1], -omega) + (
            estimate[2] - own[2],)
        ideal = self.ideal_offset(h)
        if ideal is None:  # no zero error defined: the target term is not usable
            return None, (0.0, 0.0), None, estimate
        ox, oy = x_t[0] - ideal[0], x_t[1] - ideal[1]  # offset from the ideal relative position
        m = magnitude(1000.0 * ox, 1000.0 * oy, p.sigma_inv)  # (46), millimetres
        return m, exact_rule(ox, oy, m), rotate2(ox, oy, omega), estimate  # (47)-(48)

