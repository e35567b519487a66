"""The inlined ``FollowerCore.step`` against the composition of the helpers it inlines.

``ReferenceCore`` is the step as it was written before it was flattened into plain
floats for speed: each stage calls the public helper of formation, shaping, safety,
thrust and velocity. Random ticks of every law and option, with neighbours and
detections coming and going, must give bitwise the same outputs and states, so the
fast step cannot drift from the helpers (and their tests) it stands for. The bookkeeping
methods that were not inlined (``_neighbour``, the outlier gate, the target filter)
are inherited, not copied.
"""

from __future__ import annotations

import math
import random
from dataclasses import asdict
from pathlib import Path

import pytest

from formation_follower.core.follower import (
    FollowerCore,
    FollowerInputs,
    FollowerOutput,
    NeighbourInput,
)
from formation_follower.core.formation import (
    circumradius,
    closer_intersection,
    heading_change,
    shape_errors,
    shape_is_bad,
    yaw_formation_centre,
    yaw_neighbours_midpoint,
    yaw_to_point,
)
from formation_follower.core.geometry import rotate2
from formation_follower.core.ideal_pixel import ideal_pixel
from formation_follower.core.params import load_params_file
from formation_follower.core.ring_spacing import ring_spacing_offset
from formation_follower.core.safety import geofence, keep_separation
from formation_follower.core.shaping import clamp_length, deadband, mix, scale
from formation_follower.core.slope import slope_corrected_target
from formation_follower.core.thrust import exact_rule, magnitude, sign_rule
from formation_follower.core.velocity import agree_velocity, candidate_velocity, limit_speed

CONFIG = Path(__file__).resolve().parents[1] / "config"
Vec2 = tuple[float, float]
Vec3 = tuple[float, float, float]


class ReferenceCore(FollowerCore):
    """FollowerCore with the step composed of the public helpers (the original form)."""

    def step(self, inp: FollowerInputs, dt: float | None = None) -> FollowerOutput:
        """Advance one tick.

        Parameters
        ----------
        inp : FollowerInputs
            This tick's fresh inputs.
        dt : float, optional
            Delta_k, seconds; defaults to 1 / rate.
        """
        p, s = self.params, self.state
        dt = p.dt if dt is None else dt
        if s.last_t is not None and inp.t < s.last_t:
            self.reset()  # time ran backwards: a simulation reset
            s = self.state
        s.last_t = inp.t
        s.ticks += 1
        omega = inp.yaw
        own = inp.position
        left = self._neighbour("left", inp.left, own, dt)
        right = self._neighbour("right", inp.right, own, dt)

        # ---- 1. the target measurement
        h_ground = inp.height if (p.useLASER and inp.height is not None) else p.formationAltitude
        h = h_ground - p.supposedInitialHeight
        m, a_h, offset_r, estimate = self._measure(inp, h, left, right)
        sees = m is not None

        # ---- 2. thrust to the world frame and candidate velocity
        a_w = rotate2(a_h[0], a_h[1], omega)  # (7)
        a_dot = s.history.push(a_w[0], a_w[1])  # (8)-(9)
        v_cand = limit_speed(candidate_velocity(a_w, a_dot, s.v_prev, p.alpha), p.maxVelocity)
        shared = v_cand if sees else None

        # ---- 3. agreement (12)-(13), candidate point (23)
        v = agree_velocity(left.predicted_velocity if left else None,
                           right.predicted_velocity if right else None, shared)
        if v is not None:
            v = limit_speed(v, p.maxVelocity)  # (32)
            s.v_prev = v
        else:
            s.v_prev = inp.velocity if inp.velocity is not None else (0.0, 0.0)
        x_c = (v[0] * dt, v[1] * dt) if v is not None else (0.0, 0.0)  # (23)

        # ---- 4. formation: intersection (24), verification (16)-(18)/(34)
        c_l = (left.rel[0], left.rel[1]) if left else None
        c_r = (right.rel[0], right.rel[1]) if right else None
        p_c, kind = closer_intersection(x_c, c_l, p.d_left, c_r, p.d_right,
                                      own=(0.0, 0.0))  # (24), 2.2.7
        own_ref = x_c if p.usePositionPrediction else (0.0, 0.0)  # (28)-(30)
        zeta = shape_errors(own_ref, c_l, c_r, p.d_left, p.d_right)  # (16)-(17)
        bad = (c_l is not None or c_r is not None) and shape_is_bad(
            zeta[0], zeta[1], p.distanceThreshold, p.intersectionRule)
        follow_p = s.hysteresis.update(bad, inp.t)

        if p.law == "mixing":
            x_r = mix(offset_r if sees else None, p_c, p.formationShapeWeight, 1.0)  # (49)-(51)
            mode = "mixing" if (sees or p_c is not None) else "hold"
        elif v is not None and (not follow_p or p_c is None):  # no point: target
            x_r, mode = x_c, "target"  # (26), first case
        elif p_c is not None:
            x_r, mode = p_c, "intersection"  # (26), second case
        else:
            x_r, mode = (0.0, 0.0), "hold"  # 2.2.7: stay in place
        if p.ringSpacingGain > 0.0 and sees and estimate is not None and c_l and c_r:
            d = ring_spacing_offset((estimate[0] - own[0], estimate[1] - own[1]), c_l, c_r,
                                    p.ringSpacingGain)  # extension, core/ring_spacing.py
            x_r = (x_r[0] + d[0], x_r[1] + d[1])

        # ---- 5. shaping: (33), (27), (31), bound
        x_r = deadband(x_r, m, p.noDoZone)  # (33)
        x_r = scale(x_r, p.beta)  # (27) / the beta of (49)
        x_r = s.filt(x_r)  # (31)
        # safety: the geofence, the neighbours' safety circles, then the length bound last
        # (a UAV far outside the box is sent back at most maxSetpoint per tick)
        x_r = geofence(x_r, (own[0], own[1]), (p.geofenceMinX, p.geofenceMaxX, p.geofenceMinY,
                                               p.geofenceMaxY))
        x_r = keep_separation(x_r, [c for c in (c_l, c_r) if c is not None], p.safetyDistance)
        x_r = clamp_length(x_r, p.maxSetpoint)

        # ---- 6. heading
        dpsi = self._heading_change(omega, own, c_l, c_r, lost=v is None)
        return FollowerOutput(
            setpoint=(x_r[0], x_r[1], 0.0), heading_change=dpsi, predicted_velocity=shared,
            target_estimate=estimate, mode=mode, magnitude=m, intersection=p_c,
            intersection_kind=kind, shape_bad=bad, zeta=zeta)

    # -- pieces ------------------------------------------------------------------
    def _measure(self, inp: FollowerInputs, h: float, left: NeighbourInput | None,
                 right: NeighbourInput | None):
        """The target term: (m, thrust in the heading frame, offset (r frame), world estimate)."""
        p, s = self.params, self.state
        if inp.pixel is None or h <= 0.0:
            return None, (0.0, 0.0), None, None
        u, v = inp.pixel
        cam = self.camera
        if p.undistortTarget:
            (u, v), = cam.undistort_pixels(((u, v),))
            u, v = float(u), float(v)
        omega = inp.yaw
        own = inp.position
        # the pose when the image was taken: the tilt to compensate is that one (2.3.1)
        img_pos, (roll, pitch, yaw_img) = inp.pixel_pose or (own, (inp.roll, inp.pitch, omega))
        x_t = cam.reproject(u, v, roll, pitch, h)  # (40)-(45), heading frame
        if x_t is not None and p.useCorrectedTarget and left is not None and right is not None:
            l_h = rotate2(left.rel[0], left.rel[1], -yaw_img) + (left.rel[2],)
            r_h = rotate2(right.rel[0], right.rel[1], -yaw_img) + (right.rel[2],)
            origin = cam.optical_centre_heading(roll, pitch)  # the ray's start
            x_t = slope_corrected_target(x_t, l_h, r_h, h, origin=origin) or x_t  # (52)-(56)
        estimate = None
        if x_t is not None:
            rx, ry = rotate2(x_t[0], x_t[1], yaw_img)
            estimate = (img_pos[0] + rx, img_pos[1] + ry, img_pos[2] + x_t[2])
            if self._is_outlier(estimate, inp.t):
                return None, (0.0, 0.0), None, None
            if p.useTargetKalman:
                estimate = self._filter_target(estimate, inp.t)
            # the target relative to the UAV now, heading frame
            rx, ry = estimate[0] - own[0], estimate[1] - own[1]
            x_t = rotate2(rx, ry, -omega) + (estimate[2] - own[2],)
            s.last_target = estimate
        if p.law == "original":
            zero = (cam.intrinsics.cx, cam.intrinsics.cy)  # centred error, 2.1.3
            if p.idealTarget == "formation_centre":  # extension, core/ideal_pixel.py
                zero = ideal_pixel(cam, h, self.ideal_offset(h)[0], not p.undistortTarget) or zero
            ex, ey = u - zero[0], v - zero[1]
            m = magnitude(ex, ey, p.sigma_inv)  # (1)
            return m, sign_rule(ex, ey, m, p.cyaw), None, estimate  # (3)-(6)
        if x_t is None:
            return None, (0.0, 0.0), None, None
        ideal = self.ideal_offset(h)
        if ideal is None:  # no zero error defined: the target term is not usable
            return None, (0.0, 0.0), None, estimate
        ix, iy = ideal
        ox, oy = x_t[0] - ix, x_t[1] - iy  # offset from the ideal relative position
        m = magnitude(1000.0 * ox, 1000.0 * oy, p.sigma_inv)  # (46), millimetres
        a_h = exact_rule(ox, oy, m)  # (47)-(48)
        return m, a_h, rotate2(ox, oy, omega), estimate

    def _heading_change(self, omega: float, own: Vec3, c_l: Vec2 | None, c_r: Vec2 | None,
                        lost: bool) -> float:
        """Heading rule (20)-(22) or an alternative, scaled by gamma (2.2.5).

        While neither this UAV nor its neighbours see the target (``lost``), it turns
        towards the last target estimate it had; with no neighbours it always does.
        """
        p, s = self.params, self.state
        psi = None
        if c_l is not None and c_r is not None and not (lost and s.last_target is not None):
            if p.yawRule == "neighbours_midpoint":
                psi = yaw_neighbours_midpoint(c_l, c_r)  # (20)-(22)
            elif p.yawRule == "formation_centre":
                psi = yaw_formation_centre(c_l, c_r)
        if psi is None and s.last_target is not None:
            tgt = s.last_target
            psi = yaw_to_point((tgt[0] - own[0], tgt[1] - own[1]))
        if psi is None:
            return 0.0
        dpsi = heading_change(psi, omega, p.yawDifferenceConstant)
        return max(-p.maxHeadingChange, min(p.maxHeadingChange, dpsi))

    def ideal_offset(self, h: float) -> Vec2 | None:
        """The ideal relative target position, heading frame (DESIGN.md section 5), metres.

        None when the optical axis never meets the target plane ahead (a camera not
        tilted down, or the plane less than -cz below the UAV).
        """
        p = self.params
        if p.idealTarget == "formation_centre":
            n = p.formationSize
            return (circumradius(n, p.defaultDistance) if n >= 3 else p.defaultDistance), 0.0
        try:
            x, y, _ = self.camera.ideal_point(h)
        except ValueError:
            return None
        return x, y



OPTIONS = {
    "idealTarget": ("optical_axis", "formation_centre"),
    "yawRule": ("neighbours_midpoint", "formation_centre", "target"),
    "intersectionRule": ("naive", "original"),
    "usePositionPrediction": (False, True),
    "useTargetKalman": (False, True),
    "useNeighboursKalman": (False, True),
    "useCorrectedTarget": (False, True),
    "undistortTarget": (False, True),
    "useLASER": (True, False),
    "noDoZone": (0.0, 0.3),
    "safetyDistance": (2.0, 0.0, 5.0),
    "maxSetpoint": (5.0, 0.5),
    "maxVelocity": (100.0, 0.3),
    "distanceThreshold": (2.0, 0.2),
    "formationShapeWeight": (0.0, 0.5, -0.7),
    "ringSpacingGain": (0.0, 0.5, 1.0),
}


def _config(rng: random.Random) -> dict:
    over = {k: rng.choice(v) for k, v in OPTIONS.items()}
    if rng.random() < 0.2:
        over.update(geofenceMinX=-3.0, geofenceMaxX=3.0, geofenceMinY=-2.0, geofenceMaxY=2.0)
    return over


def _neighbour(rng: random.Random, side: float, yaw: float) -> NeighbourInput | None:
    r = rng.random()
    if r < 0.1:
        return None
    a = 6.0 * (rng.uniform(0.2, 3.0) if r < 0.2 else rng.uniform(0.8, 1.2))
    x, y = rotate2(a * math.sqrt(3) / 2, side * a / 2, yaw)
    v = None if rng.random() < 0.3 else (rng.uniform(-2, 2), rng.uniform(-2, 2))
    return NeighbourInput(rel=(x + rng.gauss(0, 0.5), y + rng.gauss(0, 0.5), rng.gauss(0, 0.3)),
                          predicted_velocity=v)


def _ticks(rng: random.Random, n: int):
    t, pos, yaw = 0.0, [0.0, 0.0, 7.0], 0.0
    for _ in range(n):
        t = t + 0.04 if rng.random() > 0.01 else max(0.0, t - 1.0)  # sometimes back in time
        pos = [pos[0] + rng.gauss(0, 0.05), pos[1] + rng.gauss(0, 0.05), 7.0 + rng.gauss(0, 0.1)]
        yaw += rng.gauss(0, 0.05)
        left, right = _neighbour(rng, 1.0, yaw), _neighbour(rng, -1.0, yaw)
        if rng.random() < 0.03 and left is not None and right is not None:
            right = NeighbourInput(rel=left.rel, predicted_velocity=right.predicted_velocity)
        pixel = None if rng.random() < 0.2 else (rng.uniform(0, 1279), rng.uniform(0, 719))
        pose = None
        if pixel is not None and rng.random() < 0.5:
            pose = ((pos[0] - 0.02, pos[1], pos[2]), (rng.gauss(0, 0.05), rng.gauss(0, 0.05), yaw))
        yield FollowerInputs(
            t=t, position=tuple(pos), roll=rng.gauss(0, 0.05), pitch=rng.gauss(0, 0.05), yaw=yaw,
            pixel=pixel, pixel_pose=pose,
            height=None if rng.random() < 0.1 else pos[2] + rng.gauss(0, 0.05),
            left=left, right=right,
            velocity=None if rng.random() < 0.1 else (rng.gauss(0, 1), rng.gauss(0, 1)))


def _state(core: FollowerCore):
    s = core.state
    return (s.v_prev, s.filt.y, s.last_t, s.last_target, s.target_t, s.last_target_t,
            s.outlier_run, s.ticks, tuple(s.history._abs), s.hysteresis._t_bad,
            s.hysteresis._t_last, dict(core.rejected))


@pytest.mark.parametrize("law", ("original", "exact", "mixing"))
@pytest.mark.parametrize("seed", range(12))
def test_step_equals_the_composition_of_the_helpers(law, seed):
    rng = random.Random(1000 * seed + len(law))
    params = load_params_file(CONFIG / f"{law}.yaml", overrides=_config(rng))
    fast, ref = FollowerCore(params), ReferenceCore(params)
    for k, inp in enumerate(_ticks(rng, 250)):
        a, b = fast.step(inp), ref.step(inp)
        assert asdict(a) == asdict(b), (k, params.values, asdict(a), asdict(b))
        assert _state(fast) == _state(ref), k
