"""What one UAV's control step takes, returns and remembers (``FollowerCore``): inputs in the
world frame (ENU), the setpoint relative to the UAV with world axes (docs/architecture.md)."""

from __future__ import annotations

from dataclasses import dataclass, field

from .avoidance.voronoi import HeldSides, PeerState
from .estimation.fusion import TargetEstimate
from .estimation.kalman import ConstantVelocityKF
from .estimation.shared_target import SharedTarget
from .estimation.target_memory import TargetMemory
from .laws.shape_verification import ShapeHysteresis
from .laws.shaping import ExponentialFilter
from .laws.velocity import ThrustHistory

Vec2 = tuple[float, float]
Vec3 = tuple[float, float, float]


@dataclass(slots=True)
class NeighbourInput:
    """What this UAV knows of one neighbour at this tick."""

    rel: Vec3  # relative to this UAV, world axes, m
    predicted_velocity: Vec2 | None = None  # its shared v', m/s; None: unusable (13)


@dataclass(slots=True)
class FollowerInputs:
    """One tick's fresh inputs of one UAV: s; m and m/s, world frame; ZYX attitude, rad."""

    t: float
    position: Vec3
    roll: float = 0.0
    pitch: float = 0.0
    yaw: float = 0.0
    pixel: Vec2 | None = None  # raw (u, v), px, origin top-left; None: not seen
    pixel_pose: tuple[Vec3, Vec3] | None = None  # the pose at that image; None: the current
    height: float | None = None  # above the ground under the UAV (range sensor)
    left: NeighbourInput | None = None
    right: NeighbourInput | None = None
    velocity: Vec2 | None = None  # own horizontal (odometry)
    peers: tuple[PeerState, ...] = ()
    pixel_stamp: float | None = None  # None: t
    target_estimates: tuple[TargetEstimate, ...] = ()
    camera_distrusted: bool = False  # a stranger publishes detections (core/security)


@dataclass(slots=True)
class FollowerOutput:
    """One tick's result: metres and m/s in the world frame (axes), radians."""

    setpoint: Vec3  # relative to the UAV (26)/(27)/(49)
    heading_change: float
    predicted_velocity: Vec2 | None  # v' for the neighbours; None while the target is unseen
    target_estimate: Vec3 | None
    mode: str  # 'target', 'intersection', 'mixing', 'hold'
    magnitude: float | None = None  # m of (1)/(46) when the target is seen
    intersection: Vec2 | None = None
    intersection_kind: str = "none"
    shape_bad: bool = False
    zeta: tuple[float | None, float | None] = (None, None)
    avoided: bool = False  # collision avoidance changed the setpoint
    reference_velocity: Vec2 | None = None  # feed-forward: the target's; None: setpoint only
    lead: float = 0.0  # s after now at which setpoint and references are meant (FF1)
    reference_acceleration: Vec2 = (0.0, 0.0)  # m/s^2 (FF4)
    own_estimate: TargetEstimate | None = None  # to share, when the camera updated it


@dataclass(slots=True)
class FollowerState:
    """Everything one UAV's controller remembers between ticks."""

    history: ThrustHistory
    filt: ExponentialFilter
    hysteresis: ShapeHysteresis
    target: TargetMemory
    shared: SharedTarget
    v_prev: Vec2 = (0.0, 0.0)
    last_t: float | None = None
    neighbour_kf: dict[str, ConstantVelocityKF] = field(default_factory=dict)
    held_sides: HeldSides = field(default_factory=HeldSides)
    ticks: int = 0

    @property
    def last_target(self) -> Vec3 | None:
        """The last accepted target estimate, world frame, metres."""
        return self.target.last
