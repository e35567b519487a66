"""The table of the follower's parameters: type, default, unit, range and meaning of each key.

Every key of Table 4 and of the thesis's parameter files (figures 33-35) is
accepted under its printed name. Each has a type, a default, a unit, a valid
range and a description (``PARAM_SPECS``); the ROS node declares its parameters
from the same table. Keys the thesis prints but whose meaning it never gives
(``samplingTime``, ``partialMoveRatio``, ...) are accepted and reported as
having no effect. Unknown keys are warned about and never used.

Where the text and the files disagree (docs/design.md section 6), the defaults are
the text's: ``defaultDistance`` 6 m (files: 10), camera offset (36)
``cx, cz = 0.211, -0.05`` (files: 0.22, -0.07), ``tau_a`` 5 (text: 20; the
files, which ran, say 5).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

ALGORITHMS = ("original", "exact", "mixing")
# Table 4: the three laws as (controlInput, controlOutput).
LAW_KEYS = {
    "original": ("cameraCoords", "velocity"),
    "exact": ("relativeDifference", "velocity"),
    "mixing": ("relativeDifference", "relativeMove"),
}


class ParameterError(ValueError):
    """A parameter value, file or combination that cannot be used; the message is one line."""


@dataclass(frozen=True)
class ParamSpec:
    """Type, default, unit, range and meaning of one parameter."""

    name: str
    type: type
    default: Any
    unit: str
    description: str
    min: float | None = None
    max: float | None = None
    choices: tuple[str, ...] | None = None
    runtime: bool = False  # may change while the node runs
    effect: bool = True  # False: printed by the thesis, accepted, no effect here
    min_open: bool = False  # True: the minimum itself is not allowed

    def check(self, value: Any, where: str = "") -> Any:
        """Coerce ``value`` to this parameter's type and check its range.

        Raises
        ------
        ParameterError
            Naming ``where``, the key, the value and the reason.
        """
        prefix = f"{where}: " if where else ""
        bad = f"{prefix}{self.name} = {value!r}"
        v = _coerce(self.type, value)
        if v is None:
            raise ParameterError(f"{bad}: expected {self.type.__name__}")
        if self.type in (int, float):
            if not math.isfinite(v):
                raise ParameterError(f"{bad}: must be finite")
            if self.min is not None and (v < self.min or (self.min_open and v == self.min)):
                op = ">" if self.min_open else ">="
                raise ParameterError(f"{bad}: must be {op} {self.min} {self.unit}".rstrip())
            if self.max is not None and v > self.max:
                raise ParameterError(f"{bad}: must be <= {self.max} {self.unit}".rstrip())
        if self.choices is not None and v not in self.choices:
            raise ParameterError(f"{bad}: must be one of {', '.join(self.choices)}")
        return v


def _coerce(t: type, value: Any) -> Any:
    """Return ``value`` as type ``t``, or None when it cannot be read as one."""
    if t is bool:
        if isinstance(value, bool):
            return value
        if isinstance(value, str) and value.strip().lower() in ("yes", "true", "on", "1"):
            return True
        if isinstance(value, str) and value.strip().lower() in ("no", "false", "off", "0"):
            return False
        return None
    if t is int:
        if isinstance(value, bool):
            return None
        if isinstance(value, int):
            return value
        if isinstance(value, float) and value.is_integer():
            return int(value)
        return None
    if t is float:
        if isinstance(value, bool):
            return None
        if isinstance(value, (int, float)):
            return float(value)
        if isinstance(value, str):  # YAML 1.1 reads 1e3 as a string
            try:
                return float(value)
            except ValueError:
                return None
        return None
    if t is str:
        return value if isinstance(value, str) else None
    raise TypeError(t)


def _S(name, t, default, unit, desc, **kw) -> ParamSpec:
    return ParamSpec(name, t, default, unit, desc, **kw)


PARAM_SPECS: tuple[ParamSpec, ...] = (
    # --- formation (Table 4) ---
    _S("formationSize", int, 3, "", "N, the number of UAVs in the formation", min=1, max=1000),
    _S("formationAltitude", float, 7.0, "m", "h, height the UAVs keep above the ground",
       min=0.0, min_open=True),
    _S("supposedInitialHeight", float, 3.0, "m",
       "height of the target above the ground (figures 34-35)", min=0.0),
    _S("defaultDistance", float, 6.0, "m", "a, initial distance between neighbours",
       min=0.0, min_open=True),
    _S("leftDistance", float, 0.0, "m",
       "d_L,init, initial distance to the left neighbour; 0 = defaultDistance", min=0.0),
    _S("rightDistance", float, 0.0, "m",
       "d_R,init, initial distance to the right neighbour; 0 = defaultDistance", min=0.0),
    _S("targetName", str, "target", "", "name of the followed object (informational)"),
    # --- camera mounting (36) ---
    _S("cx", float, 0.211, "m", "camera x offset in the body frame (36)"),
    _S("cy", float, 0.0, "m", "camera y offset in the body frame (36)"),
    _S("cz", float, -0.05, "m", "camera z offset in the body frame (36)"),
    _S("croll", float, 0.0, "rad", "camera roll in the body frame", min=-math.pi, max=math.pi),
    _S("cpitch", float, 0.7, "rad", "camera pitch (downward tilt) in the body frame (36)",
       min=-math.pi, max=math.pi),
    _S("cyaw", float, 0.0, "rad", "camera yaw in the body frame", min=-math.pi, max=math.pi),
    # --- control type (Table 4) ---
    _S("algorithm", str, "", "", "original | exact | mixing; empty = from controlInput and "
       "controlOutput", choices=("",) + ALGORITHMS),
    _S("controlInput", str, "", "", "cameraCoords (original) | relativeDifference (exact, "
       "mixing)", choices=("", "cameraCoords", "relativeDifference")),
    _S("controlOutput", str, "", "", "velocity (original, exact) | relativeMove (mixing)",
       choices=("", "velocity", "relativeMove")),
    _S("intersectionRule", str, "naive", "", "shape verification: original (18) or naive (34)",
       choices=("original", "naive")),
    _S("whyconSet", str, "target_only", "", "what the detector provides: all | target_only",
       choices=("all", "target_only")),
    _S("useTargetKalman", bool, False, "", "smooth and predict the target with a Kalman filter"),
    _S("useNeighboursKalman", bool, False, "", "smooth and predict the neighbours with Kalman "
       "filters"),
    _S("usePositionPrediction", bool, False, "", "use predicted positions in (14)-(17) instead "
       "of the current ones (2.2.4 omits the prediction)"),
    _S("useCorrectedTarget", bool, False, "", "refine the target on a slanted plane (52)-(56)"),
    _S("undistortTarget", bool, False, "", "undistort the detected pixel (section 4.4)"),
    _S("useLASER", bool, True, "", "use the downward distance sensor (range) as the height"),
    _S("idealTarget", str, "optical_axis", "", "zero error of the exact and mixing laws: "
       "optical_axis | formation_centre (docs/design.md section 6)",
       choices=("optical_axis", "formation_centre")),
    _S("pixelTarget", str, "principal_point", "", "zero error of the original law: "
       "principal_point (as printed, 2.1.3) | formation_centre (extension, not in the "
       "thesis: the pixel where a level UAV sees the point the circumradius ahead, "
       "core/camera/ideal_pixel.py)", choices=("principal_point", "formation_centre")),
    _S("yawRule", str, "neighbours_midpoint", "", "heading rule: neighbours_midpoint (20)-(22) "
       "| formation_centre | target", choices=("neighbours_midpoint", "formation_centre",
                                               "target")),
    _S("targetYawMaxSize", int, 0, "", "extension, not in the thesis (core/follower.py): a "
       "formation of at most this many UAVs (formationSize) heads towards its target "
       "estimate whatever yawRule; 0 = never (a UAV with one neighbour always does)",
       min=0, max=1000, runtime=True),
    _S("yawTargetBand", float, 0.0, "rad", "extension, not in the thesis (core/laws/yaw_rules.py "
       "yaw_within_band): the heading of yawRule neighbours_midpoint or formation_centre is "
       "kept within this angle of the bearing to the target estimate; 0 = off (as printed)",
       min=0.0, max=math.pi, runtime=True),
    # --- original algorithm constants ---
    _S("rate", float, 25.0, "Hz", "processing rate of the control loop", min=0.0,
       min_open=True, max=1000.0),
    _S("tau_a", int, 5, "samples", "tau_a of (8)-(9)", min=1, max=1000),
    _S("c11", float, 80000.0, "px^2 | mm^2", "Sigma_m[0,0] of (1)/(46)"),
    _S("c12", float, 0.0, "px^2 | mm^2", "Sigma_m[0,1]"),
    _S("c21", float, 0.0, "px^2 | mm^2", "Sigma_m[1,0]"),
    _S("c22", float, 24000.0, "px^2 | mm^2", "Sigma_m[1,1]"),
    _S("distanceThreshold", float, 2.0, "m", "epsilon of (18)/(34)", min=0.0, min_open=True,
       runtime=True),
    _S("alpha", float, 1.5, "m/s", "alpha of (10)-(11)", min=0.0, max=100.0, runtime=True),
    _S("velocityRelaxation", float, 0.0, "1/s", "extension, not in the thesis "
       "(core/laws/velocity.py relaxed_velocity): where (10)-(11) hold v (a_dot <= 0) it relaxes "
       "towards alpha a at this rate; 0 = as printed", min=0.0, max=1000.0, runtime=True),
    # --- additional parameters (2.2.5) ---
    _S("noDoZone", float, 0.0, "", "deadband on the magnitude m of (33)", min=0.0, max=1.0,
       runtime=True),
    _S("formationShapeWeight", float, 0.5, "", "w of (49)", min=-1.0, max=1.0, runtime=True),
    _S("yawDifferenceConstant", float, 0.13, "", "gamma, heading change scale", min=0.0,
       max=1.0, runtime=True),
    _S("distanceTimeout", float, 0.3, "s", "hysteresis of the shape verification (2.2.5)",
       min=0.0),
    _S("maxVelocity", float, 100.0, "m/s", "v_max, anti-windup of (32)", min=0.0,
       min_open=True, runtime=True),
    _S("beta", float, 1.0, "", "beta of (27)/(49)", min=0.0, max=100.0, runtime=True),
    _S("expFiltConst", float, 0.2, "", "q of (31)", min=0.0, min_open=True, max=1.0,
       runtime=True),
    _S("maxSetpoint", float, 5.0, "m", "safety bound on the length of the relative setpoint",
       min=0.0, min_open=True, runtime=True),
    _S("maxHeadingChange", float, 0.5, "rad", "safety bound on the heading change per tick",
       min=0.0, max=math.pi, runtime=True),
    _S("ringSpacingGain", float, 0.0, "",
       "extension, not in the thesis (core/laws/ring_spacing.py): "
       "fraction of the way towards the bearing midway between the neighbours' (seen from "
       "the target estimate) added to x^r each tick; 0 = the laws as printed", min=0.0,
       max=1.0, runtime=True),
    _S("ringSpacingMinSize", int, 3, "",
       "extension, not in the thesis (core/laws/ring_spacing.py): "
       "the ring-spacing term acts only when formationSize is at least this; 4 leaves the "
       "triangle (N = 3, rigid with equal sides) to the formation term alone", min=3,
       max=1000, runtime=True),
    _S("ringSpacingPairAngle", float, 100.0 * math.pi / 180.0, "rad", "extension, not in "
       "the thesis (core/laws/ring_spacing.py): in a ring of two (a formation of three that lost "
       "one) the ring-spacing term keeps the pair at least this far apart seen from the "
       "target, whatever ringSpacingMinSize; below the 120 degrees the formation term holds",
       min=0.0, min_open=True, max=math.pi, runtime=True),
    _S("liveFormationSize", bool, False, "", "extension (core/laws/live_size.py): the formation "
       "centre's distance and the ringSpacingMinSize gate use the live UAVs (formationSize "
       "less the peers unheard for delayThreshold; a/2 for two) instead of formationSize",
       runtime=True),
    _S("liveRingSpacing", bool, False, "", "extension (core/laws/live_size.py): after a loss the "
       "neighbour distances of (15)-(19) become the side of the N_live-gon on the circle of "
       "N (the ring spreads evenly at its radius) instead of d_L, d_R", runtime=True),
    _S("safetyDistance", float, 2.0, "m", "d_safe: a setpoint is shortened so that its goal "
       "stays this far from each neighbour; 0 disables", min=0.0, max=1000.0, runtime=True),
    # --- collision avoidance between every pair of UAVs (issue 16; core/avoidance/voronoi.py) ---
    _S("collisionAvoidance", bool, True, "", "keep the goal in the buffered Voronoi cell of "
       "the peers (every pair of UAVs at least collisionRadius apart)", runtime=True),
    _S("collisionRadius", float, 2.0, "m", "the smallest distance between two UAVs",
       min=0.0, min_open=True, max=1000.0, runtime=True),
    _S("avoidanceMargin", float, 0.25, "m", "added to each UAV's half of collisionRadius "
       "(tracking error, odometry delay)", min=0.0, max=100.0, runtime=True),
    _S("avoidancePeers", str, "", "", "the UAVs to avoid: comma-separated uav<i> or <i>; "
       "empty = every UAV of the formation"),
    _S("peerStateRate", float, 10.0, "Hz", "rate of formation/peer_state (own position and "
       "velocity for the others' avoidance)", min=0.0, min_open=True, max=1000.0),
    _S("peerTimeout", float, 0.5, "s", "a peer state older than this is no longer predicted: "
       "the peer is kept clear of at its last position", min=0.0, max=100.0, runtime=True),
    _S("peerMaxSpeed", float, 4.0, "m/s", "a peer's fastest speed: bounds its prediction and "
       "the growth of the margin of a stale peer", min=0.0, max=100.0, runtime=True),
    _S("peerMaxAccel", float, 2.0, "m/s^2", "a peer's largest acceleration: the margin of a "
       "predicted peer", min=0.0, max=100.0, runtime=True),
    _S("peerMarginMax", float, 0.5, "m", "the largest margin added for a peer state's age",
       min=0.0, max=100.0, runtime=True),
    _S("peerForgetTime", float, 0.0, "s", "a peer unheard for longer than this is no longer "
       "avoided (its last position dropped from the cell); 0 = never: a lost UAV stays an "
       "obstacle where it was last heard", min=0.0, max=1.0e6, runtime=True),
    _S("avoidanceHorizon", float, 0.25, "s", "receding horizon T: only the part of the "
       "setpoint the UAV can fly before it could stop, v T + v^2 / (2 peerMaxAccel) with v = "
       "min(own speed + peerMaxAccel T, peerMaxSpeed), is kept in the cell (a tick, a peer "
       "state's age and the tracker's lag: 0.2 s, rounded up)", min=0.0, min_open=True,
       max=100.0, runtime=True),
    _S("avoidanceRightShift", float, 0.2, "", "right-hand rule: the goal slides right along "
       "the binding cell boundary by this fraction of the cut", min=0.0, max=10.0,
       runtime=True),
    _S("avoidanceHeldShift", float, 1.0, "", "the same slide along the boundary of a peer "
       "held where it was last heard, to the goal's side: 1 = the whole cut (a disc that "
       "does not move is gone round at the commanded speed)", min=0.0, max=10.0,
       runtime=True),
    _S("avoidanceSideHold", float, 1.0, "s", "the side a held peer is passed on, once "
       "chosen, is kept for this long, then chosen afresh (0 = each tick)",
       min=0.0, max=100.0, runtime=True),
    # --- geofence ---
    _S("geofenceMinX", float, -1.0e4, "m", "geofence box, world frame: minimum x"),
    _S("geofenceMaxX", float, 1.0e4, "m", "geofence box, world frame: maximum x"),
    _S("geofenceMinY", float, -1.0e4, "m", "geofence box, world frame: minimum y"),
    _S("geofenceMaxY", float, 1.0e4, "m", "geofence box, world frame: maximum y"),
    _S("targetGate", float, 1.5, "m", "a target estimate farther than this (plus "
       "maxTargetSpeed times the time since the last one) from the last is an outlier",
       min=0.0, min_open=True),
    _S("maxTargetSpeed", float, 5.0, "m/s", "fastest plausible target speed (outlier gate)",
       min=0.0),
    _S("maxOutlierRun", int, 5, "samples", "after this many gated detections in a row the "
       "next is accepted (the target did move)", min=0, max=1000),
    _S("delayThreshold", float, 0.8, "s", "data older than this is ignored", min=0.0,
       min_open=True),
    # --- sources (informational here) ---
    _S("targetPositionType", str, "fake", "", "fake (camera simulator) | whycon (detector)",
       choices=("fake", "whycon")),
    _S("neighbourPositionType", str, "odometry", "", "odometry | whycon",
       choices=("odometry", "whycon")),
    _S("neighboursPxOffset", float, 100.0, "px", "detector grouping: pixel offset", min=0.0),
    _S("neighboursMOffset", float, 2.0, "m", "detector grouping: metric offset", min=0.0),
    _S("NNpxRadius", float, 80.0, "px", "detector grouping: pixel radius", min=0.0),
    _S("NNmRadius", float, 1.0, "m", "detector grouping: metric radius", min=0.0),
    # --- printed by the thesis, meaning not given: accepted, no effect ---
    _S("samplingTime", float, 0.0, "ms", "printed in figure 33; the step uses 1/rate",
       effect=False),
    _S("partialMoveRatio", float, 0.5, "", "printed in figures 34-35, never explained",
       effect=False),
    _S("addNoise", bool, False, "", "simulator noise switch; use the scenario's camera.noise_px",
       effect=False),
    _S("odometryDelay", float, 0.0, "s", "printed in figures 33-35, never explained",
       effect=False),
    _S("trajectoryLength", float, 1.0, "", "printed in figure 33 (trajectory output)",
       effect=False),
)
SPEC_BY_NAME: dict[str, ParamSpec] = {s.name: s for s in PARAM_SPECS}
RUNTIME_KEYS: tuple[str, ...] = tuple(s.name for s in PARAM_SPECS if s.runtime)
