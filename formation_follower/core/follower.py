"""One UAV's control step: the three laws of the thesis behind one deterministic ``step``.

``FollowerCore(params).step(inputs, dt) -> FollowerOutput`` runs, for one UAV
and one tick (25 Hz):

1. the target measurement: pixel error and magnitude (1), sign rule (3)-(6)
   (original); reprojection (40)-(45), optional slope correction (52)-(56),
   offset from the ideal relative position, magnitude (46) and direction
   (47)-(48) (exact, mixing);
2. thrust to the world frame (7), derivative (8)-(9), candidate velocity
   (10)-(11) with the anti-windup (32);
3. velocity agreement (12)-(13) and the candidate point (14)/(23);
4. the intersection rule (15)/(24) with its fall-backs, shape verification
   (16)-(18)/(34) with the hysteresis of 2.2.5, the choice (19)/(26)
   (original, exact) or the mixing (49)-(51);
5. deadband (33), beta (27), exponential filter (31), the length bound;
6. the heading rule (20)-(22) (or an alternative) scaled by gamma.

Frames: inputs in the world frame (ENU); the setpoint is relative to the UAV
with world axes (frame ``uav<i>/relative``); the heading frame is the level
body frame (docs/architecture.md).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from math import atan2, cos, hypot, pi, sin, sqrt

from .avoidance import PeerState, avoid
from .camera import CameraIntrinsics, CameraModel, CameraMount
from .formation import (
    _TANGENT_REL,
    DISJOINT,
    INTERSECTION,
    NONE,
    SINGLE,
    ShapeHysteresis,
    circumradius,
)
from .geometry import TWO_PI, rotate2
from .kalman import ConstantVelocityKF
from .params import FollowerParams
from .safety import keep_separation
from .shaping import ExponentialFilter, mix
from .slope import slope_corrected_target
from .thrust import exact_rule, magnitude, sign_rule
from .velocity import ThrustHistory

Vec2 = tuple[float, float]
Vec3 = tuple[float, float, float]


@dataclass(slots=True)
class NeighbourInput:
    """What this UAV knows of one neighbour at this tick.

    Attributes
    ----------
    rel : (float, float, float)
        Neighbour position relative to this UAV, world axes, metres.
    predicted_velocity : (float, float) or None
        Its shared v' (world frame, m/s); None when stale, missing, or it does not see
        the target (13).
    """

    rel: Vec3
    predicted_velocity: Vec2 | None = None


@dataclass(slots=True)
class FollowerInputs:
    """One tick's inputs of one UAV (all fresh; the node drops stale data before this).

    Attributes
    ----------
    t : float
        Time, seconds (simulated or wall).
    position : (float, float, float)
        Own position, world frame, metres.
    roll, pitch, yaw : float
        Own attitude (ZYX), radians.
    pixel : (float, float) or None
        Target detection (u, v), raw image pixels, origin top-left; None when not seen.
    pixel_pose : ((x, y, z), (roll, pitch, yaw)) or None
        The UAV's pose when that image was taken (metres, world; radians); None: the
        current pose.
    height : float or None
        Measured height above the ground under the UAV (range sensor), metres.
    left, right : NeighbourInput or None
        The two neighbours; None when unknown or stale.
    velocity : (float, float) or None
        Own measured horizontal velocity, world frame, m/s (odometry).
    peers : tuple of PeerState
        The last state heard from each avoided peer (collision avoidance, issue 16).
    """

    t: float
    position: Vec3
    roll: float = 0.0
    pitch: float = 0.0
    yaw: float = 0.0
    pixel: Vec2 | None = None
    pixel_pose: tuple[Vec3, Vec3] | None = None
    height: float | None = None
    left: NeighbourInput | None = None
    right: NeighbourInput | None = None
    velocity: Vec2 | None = None
    peers: tuple[PeerState, ...] = ()  # issue 16: collision avoidance


@dataclass(slots=True)
class FollowerOutput:
    """One tick's result.

    Attributes
    ----------
    setpoint : (float, float, float)
        Relative setpoint, metres, world axes, origin at the UAV ((26)/(27)/(49)).
    heading_change : float
        Requested change of heading, radians (gamma-scaled).
    predicted_velocity : (float, float) or None
        v' to share with the neighbours; None while the target is not seen.
    target_estimate : (float, float, float) or None
        Reprojected target position, world frame, metres.
    mode : str
        'target', 'intersection', 'mixing', 'hold'.
    magnitude : float or None
        m of (1)/(46) when the target is seen.
    avoided : bool
        True when collision avoidance changed the setpoint (issue 16).
    """

    setpoint: Vec3
    heading_change: float
    predicted_velocity: Vec2 | None
    target_estimate: Vec3 | None
    mode: str
    magnitude: float | None = None
    intersection: Vec2 | None = None
    intersection_kind: str = "none"
    shape_bad: bool = False
    zeta: tuple[float | None, float | None] = (None, None)
    avoided: bool = False  # issue 16


@dataclass(slots=True)
class FollowerState:
    """Everything one UAV's controller remembers between ticks."""

    history: ThrustHistory
    filt: ExponentialFilter
    hysteresis: ShapeHysteresis
    v_prev: Vec2 = (0.0, 0.0)
    last_t: float | None = None
    last_target: Vec3 | None = None
    target_kf: ConstantVelocityKF | None = None
    target_t: float | None = None
    last_target_t: float | None = None
    outlier_run: int = 0
    neighbour_kf: dict[str, ConstantVelocityKF] = field(default_factory=dict)
    ticks: int = 0


def default_camera(params: FollowerParams,
                   intrinsics: CameraIntrinsics | None = None) -> CameraModel:
    """The camera of the parameters (mount cx..cyaw) with the given or thesis intrinsics."""
    mount = CameraMount(t=(params.cx, params.cy, params.cz), roll=params.croll,
                        pitch=params.cpitch, yaw=params.cyaw)
    return CameraModel(intrinsics or CameraIntrinsics.thesis_default(), mount)


class _Flat:
    """The parameters as plain attributes, for the hot path.

    ``FollowerParams`` answers every ``params.key`` through ``__getattr__`` (a Python
    call per lookup, a few dozen per step); this snapshot is a plain instance dict,
    rebuilt whenever the core's parameters change.
    """

    def __init__(self, params: FollowerParams) -> None:
        self.__dict__.update(params.values)
        self.law = params.law
        self.dt = params.dt
        self.d_left = params.d_left
        self.d_right = params.d_right
        self.sigma_inv = params.sigma_inv
        self.geofence_box = (params.geofenceMinX, params.geofenceMaxX, params.geofenceMinY,
                             params.geofenceMaxY)
        n = params.formationSize
        self.ideal_centre = ((circumradius(n, params.defaultDistance) if n >= 3
                              else params.defaultDistance), 0.0)


_NOT_SEEN = (None, (0.0, 0.0), None, None)  # _measure: no usable target term


class FollowerCore:
    """The control core of one UAV.

    Parameters
    ----------
    params : FollowerParams
        Validated parameters (thesis keys).
    camera : CameraModel, optional
        The camera (intrinsics from camera_info); the thesis camera by default.

    ``step`` is written out in plain floats (the helpers of formation, shaping, safety,
    thrust and velocity inlined, their arithmetic unchanged): test/test_follower_reference.py
    checks that it returns bitwise what the composition of those helpers returns.
    """

    def __init__(self, params: FollowerParams, camera: CameraModel | None = None,
                 rejected: Counter | None = None) -> None:
        self.params = params
        self.camera = camera or default_camera(params)
        self.state = self._fresh_state()
        self.rejected: Counter[str] = Counter() if rejected is None else rejected
        self.uav = 0  # its index i of uav<i>: the tie-break of collision avoidance (issue 16)

    @property
    def params(self) -> FollowerParams:
        """The parameters (assigning new ones refreshes the hot path's snapshot)."""
        return self._params

    @params.setter
    def params(self, params: FollowerParams) -> None:
        self._params = params
        self._p = _Flat(params)

    @property
    def camera(self) -> CameraModel:
        """The camera model."""
        return self._camera

    @camera.setter
    def camera(self, camera: CameraModel) -> None:
        self._camera = camera
        self._principal = (camera.intrinsics.cx, camera.intrinsics.cy)

    # -- configuration ------------------------------------------------------
    def _fresh_state(self) -> FollowerState:
        p = self.params
        return FollowerState(history=ThrustHistory(p.tau_a), filt=ExponentialFilter(
            p.expFiltConst), hysteresis=ShapeHysteresis(p.distanceTimeout))

    def reset(self) -> None:
        """Forget every memory (a simulation reset or a backwards time jump)."""
        self.state = self._fresh_state()

    def set_params(self, params: FollowerParams) -> None:
        """Apply new parameters, keeping the state where the structure allows it."""
        old = self.params
        self.params = params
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

    def ideal_offset(self, h: float) -> Vec2 | None:
        """The ideal relative target position, heading frame (DESIGN.md section 5), metres.

        None when the optical axis never meets the target plane ahead (a camera not
        tilted down, or the plane less than -cz below the UAV).
        """
        p = self._p
        if p.idealTarget == "formation_centre":
            return p.ideal_centre
        try:
            x, y, _ = self.camera.ideal_point(h)
        except ValueError:
            return None
        return x, y

    # -- the step --------------------------------------------------------------
    def step(self, inp: FollowerInputs, dt: float | None = None) -> FollowerOutput:
        """Advance one tick.

        Parameters
        ----------
        inp : FollowerInputs
            This tick's fresh inputs (finite numbers: the input buffer checks them).
        dt : float, optional
            Delta_k, seconds; defaults to 1 / rate.
        """
        p, s = self._p, self.state
        dt = p.dt if dt is None else dt
        t = inp.t
        if s.last_t is not None and t < s.last_t:
            self.reset()  # time ran backwards: a simulation reset
            s = self.state
        s.last_t = t
        s.ticks += 1
        omega = inp.yaw
        own = inp.position
        left, right = inp.left, inp.right
        if p.useNeighboursKalman:
            left = self._neighbour("left", left, own, dt)
            right = self._neighbour("right", right, own, dt)

        # ---- 1. the target measurement
        h_ground = inp.height if (p.useLASER and inp.height is not None) else p.formationAltitude
        h = h_ground - p.supposedInitialHeight
        m, a_h, offset_r, estimate = self._measure(inp, h, left, right)
        sees = m is not None

        # ---- 2. thrust to the world frame (7) and candidate velocity (8)-(11), (32)
        c, sn = cos(omega), sin(omega)
        ax, ay = a_h
        awx, awy = c * ax - sn * ay, sn * ax + c * ay  # (7)
        hist = s.history
        bx, by = abs(awx), abs(awy)
        hist._abs.append((bx, by))
        old = hist._abs[0] if len(hist._abs) == hist.tau_a + 1 else (0.0, 0.0)
        adx, ady = bx - old[0], by - old[1]  # (8)-(9)
        vpx, vpy = s.v_prev
        alpha = p.alpha
        vx = alpha * awx + vpx if adx > 0.0 else vpx  # (10)
        vy = alpha * awy + vpy if ady > 0.0 else vpy  # (11)
        v_max = p.maxVelocity
        speed = hypot(vx, vy)
        if speed <= v_max:
            v_cand = (vx, vy)
        else:
            k = v_max / speed  # (32)
            v_cand = (vx * k, vy * k)
        shared = v_cand if sees else None

        # ---- 3. agreement (12)-(13), candidate point (23)
        v_l = left.predicted_velocity if left is not None else None
        v_r = right.predicted_velocity if right is not None else None
        if v_l is not None and v_r is not None:
            v = (0.5 * (v_l[0] + v_r[0]), 0.5 * (v_l[1] + v_r[1]))  # (12)
        elif v_l is not None:
            v = v_l  # (13)
        elif v_r is not None:
            v = v_r
        else:
            v = shared
        if v is not None:
            speed = hypot(v[0], v[1])
            if not speed <= v_max:
                k = v_max / speed  # (32)
                v = (v[0] * k, v[1] * k)
            s.v_prev = v
            x_c = (v[0] * dt, v[1] * dt)  # (23)
        else:
            s.v_prev = inp.velocity if inp.velocity is not None else (0.0, 0.0)
            x_c = (0.0, 0.0)

        # ---- 4. formation: intersection (24), verification (16)-(18)/(34)
        c_l = (left.rel[0], left.rel[1]) if left is not None else None
        c_r = (right.rel[0], right.rel[1]) if right is not None else None
        p_c, kind = _closer_intersection(x_c, c_l, p.d_left, c_r, p.d_right)  # (24), 2.2.7
        xi, yi = x_c if p.usePositionPrediction else (0.0, 0.0)  # (28)-(30)
        zeta_l = hypot(xi - c_l[0], yi - c_l[1]) - p.d_left if c_l is not None else None  # (16)
        zeta_r = hypot(xi - c_r[0], yi - c_r[1]) - p.d_right if c_r is not None else None  # (17)
        bad = False
        if c_l is not None or c_r is not None:
            eps = float(p.distanceThreshold)
            if p.intersectionRule == "original":  # (18)
                bad = not ((zeta_l is None or zeta_l < eps) and (zeta_r is None or zeta_r < eps))
            else:  # (34)
                bad = ((zeta_l is not None and abs(zeta_l) > eps)
                       or (zeta_r is not None and abs(zeta_r) > eps))
        hyst = s.hysteresis  # 2.2.5
        t_f = float(t)
        hyst._t_last = t_f
        if bad:
            hyst._t_bad = t_f
            follow_p = True
        else:
            follow_p = hyst._t_bad is not None and t_f - hyst._t_bad <= hyst.timeout

        law = p.law
        if law == "mixing":
            x_r = mix(offset_r if sees else None, p_c, p.formationShapeWeight, 1.0)  # (49)-(51)
            mode = "mixing" if (sees or p_c is not None) else "hold"
        elif v is not None and (not follow_p or p_c is None):  # no point: target
            x_r, mode = x_c, "target"  # (26), first case
        elif p_c is not None:
            x_r, mode = p_c, "intersection"  # (26), second case
        else:
            x_r, mode = (0.0, 0.0), "hold"  # 2.2.7: stay in place

        # ---- 5. shaping: (33), (27), (31), bound
        if m is not None and abs(m) < p.noDoZone:
            x_r = (0.0, 0.0)  # (33)
        beta = p.beta
        x0, x1 = beta * x_r[0], beta * x_r[1]  # (27) / the beta of (49)
        filt = s.filt
        q = filt.q
        y0, y1 = filt.y
        filt.y = (q * x0 + (1.0 - q) * y0, q * x1 + (1.0 - q) * y1)  # (31)
        x0, x1 = filt.y
        # safety: the geofence, the neighbours' safety circles, then the length bound last
        # (a UAV far outside the box is sent back at most maxSetpoint per tick)
        o0, o1 = own[0], own[1]
        box = p.geofence_box
        x0 = min(max(o0 + x0, box[0]), box[1]) - o0
        x1 = min(max(o1 + x1, box[2]), box[3]) - o1
        if p.safetyDistance > 0.0:
            x0, x1 = keep_separation((x0, x1), [c for c in (c_l, c_r) if c is not None],
                                     p.safetyDistance)
        # collision avoidance with every peer (issue 16): the goal kept in the buffered
        # Voronoi cell (core/avoidance.py), after the safety stage, before the length bound
        avoided = False
        if p.collisionAvoidance and inp.peers:
            (x0, x1), avoided = avoid((x0, x1), (o0, o1), self.uav, inp.peers, t, p)
        n = hypot(x0, x1)
        limit = p.maxSetpoint
        if not n <= limit:
            k = limit / n
            x0, x1 = x0 * k, x1 * k

        # ---- 6. heading
        dpsi = self._heading_change(omega, own, c_l, c_r, lost=v is None)
        # positional (the fields in order): a keyword call costs more, at every tick
        return FollowerOutput((x0, x1, 0.0), dpsi, shared, estimate, mode, m, p_c, kind, bad,
                              (zeta_l, zeta_r), avoided)

    # -- pieces ------------------------------------------------------------------
    def _neighbour(self, side: str, nb: NeighbourInput | None, own: Vec3,
                   dt: float) -> NeighbourInput | None:
        """Optionally smooth (and predict) a neighbour with its Kalman filter."""
        p, s = self._p, self.state
        if not p.useNeighboursKalman:
            return nb
        kf = s.neighbour_kf.get(side)
        if kf is None:
            kf = s.neighbour_kf[side] = ConstantVelocityKF(dim=3, accel_std=1.0, meas_std=0.1)
        if kf.initialised:
            kf.predict(dt)
        if nb is None:
            return None
        kf.update((own[0] + nb.rel[0], own[1] + nb.rel[1], own[2] + nb.rel[2]))
        pos = kf.predicted_position(dt) if p.usePositionPrediction else kf.position
        rel = (pos[0] - own[0], pos[1] - own[1], pos[2] - own[2])
        return NeighbourInput(rel=rel, predicted_velocity=nb.predicted_velocity)

    def _measure(self, inp: FollowerInputs, h: float, left: NeighbourInput | None,
                 right: NeighbourInput | None):
        """The target term: (m, thrust in the heading frame, offset (r frame), world estimate)."""
        p, s = self._p, self.state
        if inp.pixel is None or h <= 0.0:
            return _NOT_SEEN
        u, v = inp.pixel
        cam = self._camera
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
            c, sn = cos(yaw_img), sin(yaw_img)
            xt0, xt1 = x_t[0], x_t[1]
            estimate = (img_pos[0] + (c * xt0 - sn * xt1), img_pos[1] + (sn * xt0 + c * xt1),
                        img_pos[2] + x_t[2])
            if self._is_outlier(estimate, inp.t):
                return _NOT_SEEN
            if p.useTargetKalman:
                estimate = self._filter_target(estimate, inp.t)
            # the target relative to the UAV now, heading frame
            rx, ry = estimate[0] - own[0], estimate[1] - own[1]
            c, sn = cos(-omega), sin(-omega)
            x_t = (c * rx - sn * ry, sn * rx + c * ry, estimate[2] - own[2])
            s.last_target = estimate
        if p.law == "original":
            ex, ey = u - self._principal[0], v - self._principal[1]  # centred error, 2.1.3
            m = magnitude(ex, ey, p.sigma_inv)  # (1)
            return m, sign_rule(ex, ey, m, p.cyaw), None, estimate  # (3)-(6)
        if x_t is None:
            return _NOT_SEEN
        ideal = self.ideal_offset(h)
        if ideal is None:  # no zero error defined: the target term is not usable
            return None, (0.0, 0.0), None, estimate
        ox, oy = x_t[0] - ideal[0], x_t[1] - ideal[1]  # offset from the ideal relative position
        m = magnitude(1000.0 * ox, 1000.0 * oy, p.sigma_inv)  # (46), millimetres
        a_h = exact_rule(ox, oy, m)  # (47)-(48)
        c, sn = cos(omega), sin(omega)
        return m, a_h, (c * ox - sn * oy, sn * ox + c * oy), estimate

    def _is_outlier(self, estimate: Vec3, t: float) -> bool:
        """The jump gate: an estimate implausibly far from the last accepted one.

        A single bad pixel would otherwise become a bad setpoint (DESIGN.md section 5).
        After ``maxOutlierRun`` rejections in a row the estimate is taken: the target did
        move (or the last one was the wrong one).
        """
        p, s = self._p, self.state
        last, t_last = s.last_target, s.last_target_t
        if last is not None and t_last is not None and s.outlier_run < p.maxOutlierRun:
            radius = p.targetGate + p.maxTargetSpeed * max(0.0, t - t_last)
            if hypot(estimate[0] - last[0], estimate[1] - last[1]) > radius:
                s.outlier_run += 1
                self.rejected["outlier"] += 1
                return True
        s.outlier_run = 0
        s.last_target_t = t
        return False

    def _filter_target(self, z: Vec3, t: float) -> Vec3:
        s = self.state
        kf = s.target_kf
        if kf is None:
            kf = s.target_kf = ConstantVelocityKF(dim=3, accel_std=1.0, meas_std=0.2)
        if kf.initialised and s.target_t is not None:
            kf.predict(max(0.0, t - s.target_t))
        s.target_t = t
        kf.update(z)
        return kf.position

    def _heading_change(self, omega: float, own: Vec3, c_l: Vec2 | None, c_r: Vec2 | None,
                        lost: bool) -> float:
        """Heading rule (20)-(22) or an alternative, scaled by gamma (2.2.5).

        While neither this UAV nor its neighbours see the target (``lost``), it turns
        towards the last target estimate it had; with no neighbours it always does.
        """
        p, s = self._p, self.state
        psi = None
        tgt = s.last_target
        if c_l is not None and c_r is not None and not (lost and tgt is not None):
            rule = p.yawRule
            if rule == "neighbours_midpoint":
                sx, sy = 0.5 * (c_l[0] + c_r[0]), 0.5 * (c_l[1] + c_r[1])  # (20)-(21)
                if sx != 0.0 or sy != 0.0:
                    psi = atan2(sy, sx)  # (22)
            elif rule == "formation_centre":
                cx, cy = c_l[0] - c_r[0], c_l[1] - c_r[1]
                if cx != 0.0 or cy != 0.0:
                    psi = atan2(-cx, cy)  # the chord L - R turned by -90 deg
        if psi is None and tgt is not None:
            px, py = tgt[0] - own[0], tgt[1] - own[1]
            if px != 0.0 or py != 0.0:
                psi = atan2(py, px)
        if psi is None:
            return 0.0
        dpsi = p.yawDifferenceConstant * ((psi - omega + pi) % TWO_PI - pi)  # gamma wrap(.)
        mh = p.maxHeadingChange
        return max(-mh, min(mh, dpsi))


def _closer_intersection(candidate: Vec2, c_L: Vec2 | None, d_L: float, c_R: Vec2 | None,
                         d_R: float) -> tuple[Vec2 | None, str]:
    """``formation.closer_intersection(candidate, c_L, d_L, c_R, d_R, own=(0, 0))`` on
    trusted floats (finite, d > 0): the same arithmetic without the argument checks."""
    if c_L is not None and c_R is not None and c_L == c_R:
        d_L = 0.5 * (d_L + d_R)
        c_R = None
    if c_L is None and c_R is None:
        return None, NONE
    if c_L is None or c_R is None:
        (cx, cy), d = (c_L, d_L) if c_L is not None else (c_R, d_R)
        ex, ey = 0.0 - cx, 0.0 - cy  # single_neighbour_point towards the UAV (2.2.7)
        norm = hypot(ex, ey)
        if norm == 0.0:
            return None, NONE
        return (cx + d * ex / norm, cy + d * ey / norm), SINGLE
    qx, qy = candidate
    x1, y1 = c_L
    x2, y2 = c_R
    r1, r2 = d_L, d_R
    # circle_intersections (15)/(24)
    dx, dy = x2 - x1, y2 - y1
    d = hypot(dx, dy)
    if d != 0.0:
        ux, uy = dx / d, dy / d
        if r1 <= r2:
            sx, sy, r_s, r_b, ex, ey = x1, y1, r1, r2, ux, uy
        else:
            sx, sy, r_s, r_b, ex, ey = x2, y2, r2, r1, -ux, -uy
        a = (d * d + (r_s - r_b) * (r_s + r_b)) / (2.0 * d)
        h2 = (r_s - a) * (r_s + a)
        tol = _TANGENT_REL * r_s * (d + r_b + r_s)
        if h2 >= -tol:
            bx, by = sx + a * ex, sy + a * ey
            if h2 <= tol:
                return (bx, by), INTERSECTION
            h = sqrt(h2)
            p1 = (bx + h * uy, by - h * ux)
            p2 = (bx - h * uy, by + h * ux)
            # (15)/(24) p = argmin ||x - x_g^c|| over the intersections
            e1 = (p1[0] - qx) ** 2 + (p1[1] - qy) ** 2
            e2 = (p2[0] - qx) ** 2 + (p2[1] - qy) ** 2
            return (p2 if e2 < e1 else p1), INTERSECTION
    s = d_L / (d_L + d_R)
    return (x1 + (x2 - x1) * s, y1 + (y2 - y1) * s), DISJOINT
