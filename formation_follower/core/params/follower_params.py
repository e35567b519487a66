"""The follower's parameters: one typed, validated object with the thesis's key names.

Each field of ``FollowerParams`` is one key: its annotation is the type, its ``param(...)``
the default, unit, range and meaning (the rows of ``PARAM_SPECS``, from which the ROS node
declares its parameters and docs/parameters.md is generated). To add a parameter, add a
field here; ``make_params`` validates a mapping of thesis keys over the defaults, then the
combinations (``combinations.py``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any, ClassVar, Protocol, TypeVar, get_type_hints

from .combinations import check_combinations, resolve_law
from .feed_forward import FeedForwardParams
from .specs import ALGORITHMS, BLOCK_KEY, ParamSpec, ParamValue, block, param, spec_of


class KeyGroup(Protocol):
    """A dataclass whose fields are named by thesis keys (the input of one law)."""

    __dataclass_fields__: ClassVar[dict[str, Any]]


G = TypeVar("G", bound=KeyGroup)


@dataclass(frozen=True, slots=True)
class FollowerParams:
    """All follower parameters, one attribute per thesis key (units: ``PARAM_SPECS``).

    Build it with :func:`make_params` or ``files.load_params_file``: the constructor alone
    does not validate.
    """

    # --- formation (Table 4) ---
    formationSize: int = param(3, "", "N, the number of UAVs in the formation", min=1, max=1000)
    formationAltitude: float = param(7.0, "m",
        "h, height the UAVs keep above the ground", min=0.0, min_open=True)
    supposedInitialHeight: float = param(3.0, "m",
        "height of the target above the ground (figures 34-35)", min=0.0)
    defaultDistance: float = param(6.0, "m",
        "a, initial distance between neighbours", min=0.0, min_open=True)
    leftDistance: float = param(0.0, "m",
        "d_L,init, initial distance to the left neighbour; 0 = defaultDistance", min=0.0)
    rightDistance: float = param(0.0, "m",
        "d_R,init, initial distance to the right neighbour; 0 = defaultDistance", min=0.0)
    targetName: str = param("target", "", "name of the followed object (informational)")
    # --- camera mounting (36) ---
    cx: float = param(0.211, "m", "camera x offset in the body frame (36)")
    cy: float = param(0.0, "m", "camera y offset in the body frame (36)")
    cz: float = param(-0.05, "m", "camera z offset in the body frame (36)")
    croll: float = param(0.0, "rad", "camera roll in the body frame", min=-math.pi, max=math.pi)
    cpitch: float = param(0.7, "rad",
        "camera pitch (downward tilt) in the body frame (36)", min=-math.pi, max=math.pi)
    cyaw: float = param(0.0, "rad", "camera yaw in the body frame", min=-math.pi, max=math.pi)
    # --- control type (Table 4) ---
    algorithm: str = param("", "",
        "original | exact | mixing; empty = from controlInput and controlOutput",
        choices=("",) + ALGORITHMS)
    controlInput: str = param("", "",
        "cameraCoords (original) | relativeDifference (exact, mixing)",
        choices=("", "cameraCoords", "relativeDifference"))
    controlOutput: str = param("", "",
        "velocity (original, exact) | relativeMove (mixing)",
        choices=("", "velocity", "relativeMove"))
    intersectionRule: str = param("naive", "",
        "shape verification: original (18) or naive (34)", choices=("original", "naive"))
    whyconSet: str = param("target_only", "",
        "what the detector provides: all | target_only", choices=("all", "target_only"))
    useTargetKalman: bool = param(False, "", "smooth and predict the target with a Kalman filter")
    useNeighboursKalman: bool = param(False, "",
        "smooth and predict the neighbours with Kalman filters")
    usePositionPrediction: bool = param(False, "",
        "use predicted positions in (14)-(17) instead of the current ones ((28)-(30) "
        "omit the prediction)")
    useCorrectedTarget: bool = param(False, "", "refine the target on a slanted plane (52)-(56)")
    undistortTarget: bool = param(False, "", "undistort the detected pixel (K (57), D (58))")
    useLASER: bool = param(True, "", "use the downward distance sensor (range) as the height")
    idealTarget: str = param("optical_axis", "",
        "zero error of the exact and mixing laws: optical_axis (where the optical axis meets "
        "the target plane) | formation_centre (the circumradius ahead)",
        choices=("optical_axis", "formation_centre"))
    pixelTarget: str = param("principal_point", "",
        "zero error of the original law: principal_point (as printed, (1), (3)-(4)) | "
        "formation_centre (extension, not in the thesis: the pixel where a level UAV sees the "
        "point the circumradius ahead, core/camera/ideal_pixel.py)",
        choices=("principal_point", "formation_centre"))
    levelPixel: bool = param(False, "",
        "extension, not in the thesis (core/target_stage.py): the original law's pixel error "
        "is that of the target estimate seen from the UAV held level (yaw only), so the tilt "
        "of its own acceleration does not move the zero error (the exact law's (40)-(45) "
        "compensate it); false = the detected pixel, as printed")
    yawRule: str = param("neighbours_midpoint", "",
        "heading rule: neighbours_midpoint (20)-(22) | formation_centre | target",
        choices=("neighbours_midpoint", "formation_centre", "target"))
    targetYawMaxSize: int = param(0, "",
        "extension, not in the thesis (core/follower.py): a formation of at most this many UAVs "
        "(formationSize) heads towards its target estimate whatever yawRule; 0 = never (a UAV "
        "with one neighbour always does)", min=0, max=1000, runtime=True)
    targetYawSpeed: float = param(0.0, "m/s",
        "extension, not in the thesis (core/laws/yaw_rules.py target_yaw_weight): the heading of "
        "targetYawMaxSize is blended in with speed, the faster of the UAV's and the fused "
        "target's: the rule's heading at rest, the bearing to the target from this speed on; "
        "0 = the bearing at any speed", min=0.0, max=100.0, runtime=True)
    yawTargetBand: float = param(0.0, "rad",
        "extension, not in the thesis (core/laws/yaw_rules.py yaw_within_band): the heading of "
        "yawRule neighbours_midpoint or formation_centre is kept within this angle of the "
        "bearing to the target estimate; 0 = off (as printed)", min=0.0, max=math.pi, runtime=True)
    # --- original algorithm constants ---
    rate: float = param(25.0, "Hz",
        "processing rate of the control loop", min=0.0, min_open=True, max=1000.0)
    tau_a: int = param(5, "samples", "tau_a of (8)-(9)", min=1, max=1000)
    c11: float = param(80000.0, "px^2 | mm^2", "Sigma_m[0,0] of (1)/(46)")
    c12: float = param(0.0, "px^2 | mm^2", "Sigma_m[0,1]")
    c21: float = param(0.0, "px^2 | mm^2", "Sigma_m[1,0]")
    c22: float = param(24000.0, "px^2 | mm^2", "Sigma_m[1,1]")
    distanceThreshold: float = param(2.0, "m",
        "epsilon of (18)/(34)", min=0.0, min_open=True, runtime=True)
    alpha: float = param(1.5, "m/s", "alpha of (10)-(11)", min=0.0, max=100.0, runtime=True)
    velocityRelaxation: float = param(0.0, "1/s",
        "extension, not in the thesis (core/laws/velocity.py relaxed_velocity): where (10)-(11) "
        "hold v (a_dot <= 0) it relaxes towards alpha a at this rate; 0 = as printed",
        min=0.0, max=1000.0, runtime=True)
    # --- additional algorithm parameters (Table 4) ---
    noDoZone: float = param(0.0, "",
        "deadband on the magnitude m of (33)", min=0.0, max=1.0, runtime=True)
    formationShapeWeight: float = param(0.5, "", "w of (49)", min=-1.0, max=1.0, runtime=True)
    yawDifferenceConstant: float = param(0.13, "",
        "gamma, heading change scale", min=0.0, max=1.0, runtime=True)
    distanceTimeout: float = param(0.3, "s",
        "hysteresis of the shape verification (18)/(34)", min=0.0)
    maxVelocity: float = param(100.0, "m/s",
        "v_max, anti-windup of (32)", min=0.0, min_open=True, runtime=True)
    beta: float = param(1.0, "", "beta of (27)/(49)", min=0.0, max=100.0, runtime=True)
    expFiltConst: float = param(0.2, "", "q of (31)", min=0.0, min_open=True, max=1.0, runtime=True)
    maxSetpoint: float = param(5.0, "m",
        "safety bound on the length of the relative setpoint", min=0.0, min_open=True, runtime=True)
    maxHeadingChange: float = param(0.5, "rad",
        "safety bound on the heading change per tick", min=0.0, max=math.pi, runtime=True)
    ringSpacingGain: float = param(0.0, "",
        "extension, not in the thesis (core/laws/ring_spacing.py): fraction of the way towards "
        "the bearing midway between the neighbours' (seen from the target estimate) added to x^r "
        "each tick; 0 = the laws as printed", min=0.0, max=1.0, runtime=True)
    ringSpacingMinSize: int = param(3, "",
        "extension, not in the thesis (core/laws/ring_spacing.py): the ring-spacing term acts "
        "only when formationSize is at least this; 4 leaves the triangle (N = 3, rigid with "
        "equal sides) to the formation term alone", min=3, max=1000, runtime=True)
    ringSpacingPairAngle: float = param(100.0 * math.pi / 180.0, "rad",
        "extension, not in the thesis (core/laws/ring_spacing.py): in a ring of two (a formation "
        "of three that lost one) the ring-spacing term keeps the pair at least this far apart "
        "seen from the target, whatever ringSpacingMinSize; below the 120 degrees the formation "
        "term holds", min=0.0, min_open=True, max=math.pi, runtime=True)
    liveFormationSize: bool = param(False, "",
        "extension (core/laws/live_size.py): the formation centre's distance and the "
        "ringSpacingMinSize gate use the live UAVs (formationSize less the peers unheard for "
        "delayThreshold; a/2 for two) instead of formationSize", runtime=True)
    liveRingSpacing: bool = param(False, "",
        "extension (core/laws/live_size.py): after a loss the neighbour distances of (15)-(19) "
        "become the side of the N_live-gon on the circle of N (the ring spreads evenly at its "
        "radius) instead of d_L, d_R", runtime=True)
    liveRingRadius: bool = param(False, "",
        "extension (core/laws/live_size.py): after a loss the intersection of (15)-(19) is moved "
        "along the ray from the target estimate onto the circle of N (radius a / (2 sin(pi / "
        "N))), so the survivors re-form along the ring, not across it", runtime=True)
    safetyDistance: float = param(2.0, "m",
        "d_safe: a setpoint is shortened so that its goal stays this far from each neighbour; 0 "
        "disables", min=0.0, max=1000.0, runtime=True)
    # --- collision avoidance between every pair of UAVs (core/avoidance/voronoi.py) ---
    collisionAvoidance: bool = param(True, "",
        "keep the goal in the buffered Voronoi cell of the peers (every pair of UAVs at least "
        "collisionRadius apart)", runtime=True)
    collisionRadius: float = param(2.0, "m",
        "the smallest distance between two UAVs", min=0.0, min_open=True, max=1000.0, runtime=True)
    avoidanceMargin: float = param(0.25, "m",
        "added to each UAV's half of collisionRadius (tracking error, odometry delay)",
        min=0.0, max=100.0, runtime=True)
    avoidancePeers: str = param("", "",
        "the UAVs to avoid: comma-separated uav<i> or <i>; empty = every UAV of the formation")
    peerStateRate: float = param(10.0, "Hz",
        "rate of formation/peer_state (own position and velocity for the others' avoidance)",
        min=0.0, min_open=True, max=1000.0)
    peerTimeout: float = param(0.5, "s",
        "a peer state older than this is no longer predicted: the peer is kept clear of at its "
        "last position", min=0.0, max=100.0, runtime=True)
    peerMaxSpeed: float = param(4.0, "m/s",
        "a peer's fastest speed: bounds its prediction and the growth of the margin of a stale "
        "peer", min=0.0, max=100.0, runtime=True)
    peerMaxAccel: float = param(2.0, "m/s^2",
        "a peer's largest acceleration: the margin of a predicted peer",
        min=0.0, max=100.0, runtime=True)
    peerMarginMax: float = param(0.5, "m",
        "the largest margin added for a peer state's age", min=0.0, max=100.0, runtime=True)
    peerForgetTime: float = param(0.0, "s",
        "a peer unheard for longer than this is no longer avoided (its last position dropped "
        "from the cell); 0 = never: a lost UAV stays an obstacle where it was last heard",
        min=0.0, max=1.0e6, runtime=True)
    peerRangeLimit: bool = param(True, "",
        "keep only the peers that can bind the cell: within 2 (L + r) + 2 peerMaxSpeed "
        "peerTimeout at a state's stamp (core/avoidance/peers.py peer_range); false = every peer")
    avoidanceHorizon: float = param(0.25, "s",
        "receding horizon T: only the part of the setpoint the UAV can fly before it could stop, "
        "v T + v^2 / (2 peerMaxAccel) with v = min(own speed + peerMaxAccel T, peerMaxSpeed), is "
        "kept in the cell (a tick, a peer state's age and the tracker's lag: 0.2 s, rounded up)",
        min=0.0, min_open=True, max=100.0, runtime=True)
    avoidanceRightShift: float = param(0.2, "",
        "right-hand rule: the goal slides right along the binding cell boundary by this fraction "
        "of the cut", min=0.0, max=10.0, runtime=True)
    avoidanceHeldShift: float = param(1.0, "",
        "the same slide along the boundary of a peer held where it was last heard, to the goal's "
        "side: 1 = the whole cut (a disc that does not move is gone round at the commanded "
        "speed)", min=0.0, max=10.0, runtime=True)
    avoidanceSideHold: float = param(1.0, "s",
        "the side a held peer is passed on, once chosen, is kept for this long, then chosen "
        "afresh (0 = each tick)", min=0.0, max=100.0, runtime=True)
    heldSweepTime: float = param(0.0, "s",
        "with feed-forward, a held peer's disc, fixed in the world, is swept through the "
        "target's frame by -v_T times this, and the UAV keeps clear of the sweep (it passes the "
        "disc to the side, core/avoidance/avoid.py swept_plane); 0 = the whole motion, lead "
        "included, kept out of the disc's side (the UAV stops before it)",
        min=0.0, max=100.0, runtime=True)
    heldBrakeAccel: float = param(0.0, "m/s^2",
        "a_b of (H1): a UAV that cannot stop short of a held peer's disc at its closing speed "
        "v_c, braking at this, d - r < v_c avoidanceHorizon + v_c^2 / (2 a_b), has its goal set "
        "back by the missing length and slid round the disc (core/avoidance/avoid.py "
        "braking_plane); 0 = off", min=0.0, max=100.0, runtime=True)
    liveBrakeAccel: float = param(
        0.0, "m/s^2", "a_b of (H2): two live UAVs closing at v_c that, both braking at this, "
        "cannot stop 2 r apart, d - 2 r < v_c avoidanceHorizon + v_c^2 / (4 a_b), each set "
        "their goal back by half the missing length (core/avoidance/avoid.py "
        "live_braking_plane); 0 = off", min=0.0, max=100.0, runtime=True)
    # --- target-motion feed-forward, the shared target estimate (core/laws/feed_forward.py) ---
    feed_forward: FeedForwardParams = block(FeedForwardParams)
    # --- geofence ---
    geofenceMinX: float = param(-1.0e4, "m", "geofence box, world frame: minimum x")
    geofenceMaxX: float = param(1.0e4, "m", "geofence box, world frame: maximum x")
    geofenceMinY: float = param(-1.0e4, "m", "geofence box, world frame: minimum y")
    geofenceMaxY: float = param(1.0e4, "m", "geofence box, world frame: maximum y")
    targetGate: float = param(1.5, "m",
        "a target estimate farther than this (plus maxTargetSpeed times the time since the last "
        "one) from the last is an outlier", min=0.0, min_open=True)
    maxTargetSpeed: float = param(5.0, "m/s",
        "fastest plausible target speed (outlier gate)", min=0.0)
    maxOutlierRun: int = param(5, "samples",
        "after this many gated detections in a row the next is accepted (the target did move)",
        min=0, max=1000)
    delayThreshold: float = param(0.8, "s",
        "data older than this is ignored", min=0.0, min_open=True)
    # --- trust in the members (core/security/members.py) ---
    rejectImplausibleMembers: bool = param(True, "",
        "a member whose reported position is implausible (jumps faster than memberMaxSpeed) "
        "is never followed as a ring neighbour and is avoided as a worst case (held, "
        "collisionRadius plus peerMarginMax, not counted on to yield)", runtime=True)
    memberMaxSpeed: float = param(10.0, "m/s",
        "no member flies faster: a reported position farther from the member's previous one "
        "than this speed allows (plus memberJumpTolerance) is implausible",
        min=0.0, min_open=True, max=1000.0, runtime=True)
    memberJumpTolerance: float = param(1.0, "m",
        "the jump always accepted between two reports (odometry noise, a reset)",
        min=0.0, max=1000.0, runtime=True)
    memberQuarantine: float = param(0.0, "s",
        "an implausible member stays suspect this long after the last evidence; 0 = for the "
        "rest of the run", min=0.0, max=1.0e6, runtime=True)
    # --- sources (informational here) ---
    targetPositionType: str = param("fake", "",
        "fake (camera simulator) | whycon (detector)", choices=("fake", "whycon"))
    neighbourPositionType: str = param("odometry", "",
        "odometry | whycon", choices=("odometry", "whycon"))
    neighboursPxOffset: float = param(100.0, "px", "detector grouping: pixel offset", min=0.0)
    neighboursMOffset: float = param(2.0, "m", "detector grouping: metric offset", min=0.0)
    NNpxRadius: float = param(80.0, "px", "detector grouping: pixel radius", min=0.0)
    NNmRadius: float = param(1.0, "m", "detector grouping: metric radius", min=0.0)
    # --- printed by the thesis, meaning not given: accepted, no effect ---
    samplingTime: float = param(0.0, "ms",
        "printed in figure 33; the step uses 1/rate", effect=False)
    partialMoveRatio: float = param(0.5, "",
        "printed in figures 34-35, never explained", effect=False)
    addNoise: bool = param(False, "",
        "simulator noise switch; use the scenario's camera.noise_px", effect=False)
    odometryDelay: float = param(0.0, "s",
        "printed in figures 33-35, never explained", effect=False)
    trajectoryLength: float = param(1.0, "",
        "printed in figure 33 (trajectory output)", effect=False)

    @property
    def law(self) -> str:
        """The control law: 'original', 'exact' or 'mixing'."""
        return self.algorithm

    @property
    def dt(self) -> float:
        """Delta_k, the control period, seconds (1 / rate)."""
        return 1.0 / self.rate

    @property
    def d_left(self) -> float:
        """d_L,init, metres."""
        return self.leftDistance or self.defaultDistance

    @property
    def d_right(self) -> float:
        """d_R,init, metres."""
        return self.rightDistance or self.defaultDistance

    @property
    def sigma_inv(self) -> tuple[float, float, float, float]:
        """Sigma_m^-1 of (1)/(46) as (i11, i12, i21, i22)."""
        c11, c12, c21, c22 = self.c11, self.c12, self.c21, self.c22
        det = c11 * c22 - c12 * c21
        return c22 / det, -c12 / det, -c21 / det, c11 / det

    @property
    def geofence_box(self) -> tuple[float, float, float, float]:
        """The geofence (x_min, x_max, y_min, y_max), world frame, metres."""
        return self.geofenceMinX, self.geofenceMaxX, self.geofenceMinY, self.geofenceMaxY

    @property
    def target_depth(self) -> float:
        """Height of the UAV above the target plane, metres (formation minus target height)."""
        return self.formationAltitude - self.supposedInitialHeight

    def value(self, name: str) -> ParamValue:
        """The value of key ``name`` (``block.key`` inside a block)."""
        obj: Any = self
        for part in name.split("."):
            obj = getattr(obj, part)
        return obj  # type: ignore[no-any-return]

    @property
    def values(self) -> dict[str, ParamValue]:
        """Every key (thesis names) and its value, in the order of the spec table."""
        return {s.name: self.value(s.name) for s in PARAM_SPECS}

    def replace(self, where: str = "", **changes: object) -> FollowerParams:
        """A new validated object with ``changes`` applied (thesis key names)."""
        return make_params({**self.values, **changes}, where=where)

    def subset(self, group: type[G]) -> G:
        """The values of the keys that ``group``'s fields name, as a ``group``."""
        return group(**{f.name: getattr(self, f.name) for f in fields(group)})

    def as_dict(self) -> dict[str, ParamValue]:
        """A plain dict of every key and its value."""
        return self.values


def specs_of(cls: type, prefix: str = "") -> tuple[ParamSpec, ...]:
    """The rows of the fields of ``cls``, a block's as ``<field>.<key>``, in declaration order."""
    hints = get_type_hints(cls)
    rows: list[ParamSpec] = []
    for f in fields(cls):
        sub = f.metadata.get(BLOCK_KEY)
        rows.extend(specs_of(sub, f"{prefix}{f.name}.") if sub is not None else
                    (spec_of(prefix + f.name, hints[f.name], f.metadata),))
    return tuple(rows)


def nested(cls: type, flat: Mapping[str, Any], prefix: str = "") -> Any:
    """An instance of ``cls`` from the flat mapping of its keys (a block's ``<field>.<key>``)."""
    return cls(**{f.name: nested(f.metadata[BLOCK_KEY], flat, f"{prefix}{f.name}.")
                  if BLOCK_KEY in f.metadata else flat[prefix + f.name] for f in fields(cls)})


def flattened(values: Mapping[str, object], prefix: str = "") -> dict[str, object]:
    """``values`` with each nested mapping (a YAML block) as ``<block>.<key>`` keys."""
    out: dict[str, object] = {}
    for key, value in values.items():
        if isinstance(value, Mapping):
            out.update(flattened(value, f"{prefix}{key}."))
        else:
            out[prefix + str(key)] = value
    return out


PARAM_SPECS: tuple[ParamSpec, ...] = specs_of(FollowerParams)
SPEC_BY_NAME: dict[str, ParamSpec] = {s.name: s for s in PARAM_SPECS}
RUNTIME_KEYS: tuple[str, ...] = tuple(s.name for s in PARAM_SPECS if s.runtime)


def make_params(values: Mapping[str, object] | None = None, where: str = "",
                warnings: list[str] | None = None) -> FollowerParams:
    """Validate ``values`` (thesis key names) over the defaults.

    Parameters
    ----------
    values : mapping, optional
        Keys of Table 4 (and this project's additions); missing keys take defaults.
    where : str
        Names the source in error messages (a file path, "override", ...).
    warnings : list, optional
        Receives one line per unknown key (never used) and per key without effect.

    Raises
    ------
    ParameterError
        One line naming ``where``, the key, the value and the reason.
    """
    values = flattened(values or {})
    out: dict[str, Any] = {}
    for key in values:
        if key not in SPEC_BY_NAME and warnings is not None:
            warnings.append(f"{where or 'parameters'}: unknown key {key!r} ignored")
    for spec in PARAM_SPECS:
        if spec.name in values:
            out[spec.name] = spec.check(values[spec.name], where)
            if not spec.effect and warnings is not None:
                warnings.append(f"{where or 'parameters'}: {spec.name} has no effect here "
                                f"({spec.description})")
        else:
            out[spec.name] = spec.default
    resolve_law(out, where)
    check_combinations(out, where)
    return nested(FollowerParams, out)  # type: ignore[no-any-return]
