"""One UAV's control step: the three laws of the thesis behind one deterministic ``step``
(docs/laws.md, "One tick"). World frame (ENU); the setpoint relative, world axes."""

from __future__ import annotations

from collections import Counter
from functools import lru_cache
from math import hypot

import numpy as np

from .avoidance.avoid import AvoidanceSettings, avoid
from .avoidance.safety import geofence, keep_separation
from .camera.intrinsics import CameraIntrinsics
from .camera.model import CameraModel
from .camera.mount import CameraMount
from .estimation.fusion import FusionLimits, Predictions
from .estimation.kalman import ConstantVelocityKF, KalmanSettings
from .estimation.shared_target import SharedTarget, SharedTargetSettings, TargetMotion
from .estimation.target_memory import TargetGate, TargetMemory
from .follower_io import FollowerInputs, FollowerOutput, FollowerState, NeighbourInput, Vec2, Vec3
from .geometry import rotate2
from .laws.feed_forward import lead, relative_velocity, velocity_at, with_lead
from .laws.intersection import closer_intersection
from .laws.live_size import RingSize, formation_size, on_ring, ring_radius, ring_sides
from .laws.ring_spacing import RingSpacing, spacing_move
from .laws.shape_verification import ShapeHysteresis, formation_goal, shape_errors, shape_is_bad
from .laws.shaping import ExponentialFilter, clamp_length, deadband, scale
from .laws.velocity import (
    ThrustHistory,
    agree_velocity,
    candidate_point,
    candidate_velocity,
    limit_speed,
    relaxed_velocity,
)
from .laws.yaw_rules import (
    heading_change,
    target_yaw_weight,
    yaw_formation_centre,
    yaw_neighbours_midpoint,
    yaw_to_point,
    yaw_towards,
    yaw_within_band,
)
from .params.feed_forward import FeedForwardParams
from .params.follower_params import FollowerParams
from .security.members import MemberCheck, MemberSettings
from .target_stage import TargetStage


def default_camera(params: FollowerParams,
                   intrinsics: CameraIntrinsics | None = None) -> CameraModel:
    """The camera of the parameters (mount cx..cyaw) with the given or thesis intrinsics."""
    mount = CameraMount(t=np.array([params.cx, params.cy, params.cz]), roll=params.croll,
                        pitch=params.cpitch, yaw=params.cyaw)
    return CameraModel(intrinsics or CameraIntrinsics.thesis_default(), mount)


NEIGHBOUR_KF = KalmanSettings(dim=3, accel_std=1.0, meas_std=0.1)  # world frame, metres


@lru_cache(maxsize=16)
def shared_keys(ff: FeedForwardParams, gate: float, max_speed: float) -> SharedTargetSettings:
    """The shared estimate's settings: one object for equal parameters (the fusions of a
    formation that share their predictions compare their limits by identity first)."""
    return SharedTargetSettings(ff.jerk_std, ff.measurement_std, FusionLimits(
        ff.max_age, ff.accel_std, gate, max_speed), ff.accel_time, ff.max_accel, ff.shared)


class FollowerCore(TargetStage):
    """The control core of one UAV; ``rejected`` is shared with the input buffer."""

    def __init__(self, params: FollowerParams, camera: CameraModel | None = None,
                 rejected: Counter[str] | None = None) -> None:
        self.params = params
        self._take_groups(params)
        self.camera = camera or default_camera(params)
        self.rejected: Counter[str] = Counter() if rejected is None else rejected
        self.members = MemberCheck(params.subset(MemberSettings), self.rejected)
        self.state = self._fresh_state()
        self.predictions = Predictions()
        self.uav = 0  # its index i of uav<i>: the tie-break of collision avoidance
        self.mates: frozenset[int] | None = None  # its formation's peers (None: every peer)
        self.size = params.formationSize  # N of the size terms: N_live (core/laws/live_size.py)

    def _take_groups(self, params: FollowerParams) -> None:
        """The parameter groups the laws take (set_params keeps them current)."""
        self.avoidance = params.subset(AvoidanceSettings)
        self.ring_size = params.subset(RingSize)
        self.ring_spacing = params.subset(RingSpacing)
        self.target_gate = params.subset(TargetGate)
        self.shared_keys = shared_keys(params.feed_forward, params.targetGate,
                                       params.maxTargetSpeed)

    def _fresh_state(self) -> FollowerState:
        p = self.params
        return FollowerState(history=ThrustHistory(p.tau_a), filt=ExponentialFilter(
            p.expFiltConst), hysteresis=ShapeHysteresis(p.distanceTimeout),
            target=TargetMemory(self.rejected), shared=SharedTarget(self.rejected))

    def reset(self) -> None:
        """Forget every memory (a simulation reset or a backwards time jump)."""
        self.state = self._fresh_state()
        self.members.reset()

    def set_params(self, params: FollowerParams) -> None:
        """Apply new parameters, keeping the state where the structure allows it."""
        old = self.params
        self.params = params
        self._take_groups(params)
        self.members.keys = params.subset(MemberSettings)
        if params.tau_a != old.tau_a or params.distanceTimeout != old.distanceTimeout:
            self.state.history = ThrustHistory(params.tau_a)
            self.state.hysteresis = ShapeHysteresis(params.distanceTimeout)
        self.state.filt.q = params.expFiltConst
        if (params.cx, params.cy, params.cz, params.croll, params.cpitch, params.cyaw) != (
                old.cx, old.cy, old.cz, old.croll, old.cpitch, old.cyaw):
            self.camera = default_camera(params, self.camera.intrinsics)

    def set_camera(self, intrinsics: CameraIntrinsics) -> None:
        """Use new intrinsics (a camera_info that differs from the current one)."""
        self.camera = CameraModel(intrinsics, self.camera.mount)

    def step(self, inp: FollowerInputs, dt: float | None = None) -> FollowerOutput:
        """Advance one tick of Delta_k = ``dt`` seconds (default 1 / rate)."""
        p, s = self.params, self.state
        dt = p.dt if dt is None else dt
        if s.last_t is not None and inp.t < s.last_t:
            self.reset()  # time ran backwards: a simulation reset
            s = self.state
        s.last_t = inp.t
        s.ticks += 1
        n_live = formation_size(self.ring_size, self.uav, inp.peers, inp.t)
        self.size = n_live if p.liveFormationSize else p.formationSize
        omega, own = inp.yaw, inp.position
        left = self._neighbour("left", inp.left, own, dt)
        right = self._neighbour("right", inp.right, own, dt)
        # 1. the target term m, a (heading frame), the offset; the target's motion (FF)
        h_ground = inp.height if (p.useLASER and inp.height is not None) else p.formationAltitude
        (m, a_h, offset_r, estimate), detected, motion = self._target(
            inp, h_ground - p.supposedInitialHeight, left, right)
        sees = m is not None
        # 2.-3. thrust and velocity (7)-(13), (32), the candidate point (23)
        shared, v = self._velocity(a_h, omega, detected, left, right, inp.velocity, dt,
                                   None if motion is None else motion.velocity)
        x_c = candidate_point(v, dt)  # (23)
        # 4. formation: intersection (24), verification (16)-(18)/(34), choice (26)/(49)
        c_l = (left.rel[0], left.rel[1]) if left else None
        c_r = (right.rel[0], right.rel[1]) if right else None
        d_l, d_r = ring_sides(self.ring_size, n_live)  # d_L, d_R (liveRingSpacing)
        p_c, kind = closer_intersection(x_c, c_l, d_l, c_r, d_r, own=(0.0, 0.0))
        r_ring = ring_radius(self.ring_size, n_live)  # liveRingRadius
        if r_ring is not None and p_c is not None and estimate is not None:
            p_c = on_ring(p_c, (estimate[0] - own[0], estimate[1] - own[1]), r_ring)
        own_ref = x_c if p.usePositionPrediction else (0.0, 0.0)  # (28)-(30)
        zeta = shape_errors(own_ref, c_l, c_r, d_l, d_r)
        bad = shape_is_bad(zeta[0], zeta[1], p.distanceThreshold, p.intersectionRule)
        follow_p = s.hysteresis.update(bad, inp.t)  # distanceTimeout
        x_r, mode = formation_goal(p.law, v, x_c, p_c, follow_p, offset_r if sees else None,
                                   p.formationShapeWeight)
        if p.ringSpacingGain > 0.0 and sees and estimate is not None:
            x_r = self._spread(x_r, estimate, own, c_l, c_r, n_live)  # extension
        # 5. shaping: deadband (33), beta (27), exponential filter (31)
        x_r = s.filt(scale(deadband(x_r, m, p.noDoZone), p.beta))
        # 6. safety, avoidance, the length bound last (a UAV far outside the fence returns slowly)
        x_r = self._safety(x_r, inp, [c for c in (c_l, c_r) if c is not None])
        x_r, avoided = self._avoid(x_r, inp, motion)
        x_r = clamp_length(x_r, p.maxSetpoint)
        x_r, ref_v, ref_a = self._lead(x_r, own, motion)  # (FF1)
        if detected:  # the estimate moved on to now (F1): the image's target is behind it
            tgt = s.target.last if estimate is None else estimate
        else:
            tgt = s.target.last if motion is None else motion.fused.position
        dpsi = self._heading(inp.camera_distrusted and motion is None, omega, own, c_l, c_r,
                             v is None, tgt, inp.velocity, motion)
        return FollowerOutput(
            (x_r[0], x_r[1], 0.0), dpsi, shared, estimate, mode, m, p_c, kind, bad, zeta,
            avoided, ref_v, 0.0 if ref_v is None else p.feed_forward.lead_time, ref_a,
            s.shared.own(self.uav) if detected and s.shared.updated else None)

    def _velocity(self, a_h: Vec2, omega: float, sees: bool, left: NeighbourInput | None,
                  right: NeighbourInput | None, own_velocity: Vec2 | None,
                  dt: float, v_t: Vec2 | None) -> tuple[Vec2 | None, Vec2 | None]:
        """The v' this UAV shares and the agreed v (world, m/s; relative to ``v_t``, (FF2))."""
        p, s = self.params, self.state
        a_w = rotate2(a_h[0], a_h[1], omega)  # (7)
        a_dot = s.history.push(a_w[0], a_w[1])  # (8)-(9)
        v_cand = candidate_velocity(a_w, a_dot, s.v_prev, p.alpha)  # (10)-(11)
        v_cand = relaxed_velocity(v_cand, a_w, a_dot, p.alpha, p.velocityRelaxation, dt)
        v_cand = limit_speed(v_cand, p.maxVelocity)  # (32)
        shared = v_cand if sees else None
        v = agree_velocity(left.predicted_velocity if left else None,
                           right.predicted_velocity if right else None, shared)  # (12)-(13)
        if v is not None:
            v = limit_speed(v, p.maxVelocity)  # (32)
            s.v_prev = v
        else:
            s.v_prev = own_velocity if own_velocity is not None else (0.0, 0.0)
            if v_t is not None:
                s.v_prev = relative_velocity(s.v_prev, v_t)  # (FF2)
        return shared, v

    def _spread(self, x: Vec2, estimate: Vec3, own: Vec3, c_l: Vec2 | None, c_r: Vec2 | None,
                n_live: int) -> Vec2:
        """The setpoint ``x`` (m) with the ring-spacing move (an extension)."""
        move = spacing_move((estimate[0] - own[0], estimate[1] - own[1]), c_l, c_r,
                            self.ring_spacing, self.size, n_live)
        return x if move is None else (x[0] + move[0], x[1] + move[1])

    def _safety(self, x: Vec2, inp: FollowerInputs, neighbours: list[Vec2]) -> Vec2:
        """The geofence, then the neighbours' safety circles (relative, world axes, m)."""
        p = self.params
        x = geofence(x, (inp.position[0], inp.position[1]), p.geofence_box)
        return keep_separation(x, neighbours, p.safetyDistance)

    def _avoid(self, x: Vec2, inp: FollowerInputs,
               motion: TargetMotion | None) -> tuple[Vec2, bool]:
        """Collision avoidance of ``x`` (m; with ``motion`` in the target's frame, (FF3))."""
        p = self.params
        if not (p.collisionAvoidance and inp.peers):
            return x, False
        vel, frame = inp.velocity, None
        if motion is not None:
            frame = (motion.velocity, lead(motion.velocity, motion.accel,
                                           p.feed_forward.lead_time))
            vel = None if vel is None else relative_velocity(vel, motion.velocity)
        speed = None if vel is None else hypot(vel[0], vel[1])
        return avoid(x, (inp.position[0], inp.position[1]), self.uav, inp.peers, inp.t,
                     self.avoidance, speed, self.state.held_sides, frame, self.mates,
                     inp.velocity)

    def _lead(self, x: Vec2, own: Vec3, motion: TargetMotion | None,
              ) -> tuple[Vec2, Vec2 | None, Vec2]:
        """(FF1): the setpoint (m), its velocity (m/s), acceleration (m/s^2); a fence stops it."""
        if motion is None:
            return x, None, (0.0, 0.0)
        t_l, v_t, a_t = self.params.feed_forward.lead_time, motion.velocity, motion.accel
        x_ff = with_lead(x, v_t, a_t, t_l)
        x0, x1, y0, y1 = self.params.geofence_box
        if not (x0 <= own[0] + x_ff[0] <= x1 and y0 <= own[1] + x_ff[1] <= y1):
            return geofence(x_ff, (own[0], own[1]), self.params.geofence_box), None, (0.0, 0.0)
        return x_ff, velocity_at(v_t, a_t, t_l), a_t

    @staticmethod
    def _motion_speed(own_velocity: Vec2 | None, motion: TargetMotion | None) -> float:
        """The faster of the UAV's ground speed and the fused target's (m/s; 0 unknown)."""
        speed = 0.0 if own_velocity is None else hypot(own_velocity[0], own_velocity[1])
        if motion is not None:
            speed = max(speed, hypot(motion.velocity[0], motion.velocity[1]))
        return speed

    def _neighbour(self, side: str, nb: NeighbourInput | None, own: Vec3,
                   dt: float) -> NeighbourInput | None:
        """Optionally smooth (and predict) a neighbour with its Kalman filter."""
        p, s = self.params, self.state
        if not p.useNeighboursKalman:
            return nb
        kf = s.neighbour_kf.get(side)
        if kf is None:
            kf = s.neighbour_kf[side] = ConstantVelocityKF(NEIGHBOUR_KF)
        if kf.initialised:
            kf.predict(dt)
        if nb is None:
            return None
        kf.update((own[0] + nb.rel[0], own[1] + nb.rel[1], own[2] + nb.rel[2]))
        pos = kf.predicted_position(dt) if p.usePositionPrediction else kf.position
        rel = (pos[0] - own[0], pos[1] - own[1], pos[2] - own[2])
        return NeighbourInput(rel=rel, predicted_velocity=nb.predicted_velocity)

    def _heading(self, no_target: bool, omega: float, own: Vec3, c_l: Vec2 | None,
                 c_r: Vec2 | None, lost: bool, tgt: Vec3 | None, own_velocity: Vec2 | None,
                 motion: TargetMotion | None) -> float:
        """The heading change (rad); ``no_target``: face the ring's centre, not an old estimate."""
        psi = yaw_formation_centre(c_l, c_r) if no_target else None
        if psi is None:
            return self._heading_change(omega, own, c_l, c_r, lost, tgt, own_velocity, motion)
        p = self.params
        dpsi = heading_change(psi, omega, p.yawDifferenceConstant)
        return max(-p.maxHeadingChange, min(p.maxHeadingChange, dpsi))

    def _heading_change(self, omega: float, own: Vec3, c_l: Vec2 | None, c_r: Vec2 | None,
                        lost: bool, tgt: Vec3 | None, own_velocity: Vec2 | None,
                        motion: TargetMotion | None) -> float:
        """Heading rule (20)-(22) or an alternative, else towards ``tgt`` (m); damped by gamma;
        a small formation's blended towards ``tgt`` with its speed or the target's."""
        p = self.params
        psi = None
        bearing = None if tgt is None else yaw_to_point((tgt[0] - own[0], tgt[1] - own[1]))
        w = 0.0
        if p.formationSize <= p.targetYawMaxSize:
            w = target_yaw_weight(self._motion_speed(own_velocity, motion), p.targetYawSpeed)
        by_rule = w < 1.0 and not (lost and tgt is not None)
        if c_l is not None and c_r is not None and by_rule:
            if p.yawRule == "neighbours_midpoint":
                psi = yaw_neighbours_midpoint(c_l, c_r)  # (20)-(22)
            elif p.yawRule == "formation_centre":
                psi = yaw_formation_centre(c_l, c_r)
            if psi is not None and bearing is not None and p.yawTargetBand > 0.0:
                psi = yaw_within_band(psi, bearing, p.yawTargetBand)  # extension
            if psi is not None and bearing is not None and w > 0.0:
                psi = yaw_towards(psi, bearing, w)  # extension
        if psi is None:
            psi = bearing
        if psi is None:
            return 0.0
        dpsi = heading_change(psi, omega, p.yawDifferenceConstant)
        return max(-p.maxHeadingChange, min(p.maxHeadingChange, dpsi))
