"""What one UAV's control step takes, returns and remembers (``core.follower.FollowerCore``).

``FollowerInputs`` (with a ``NeighbourInput`` per neighbour) is one tick's fresh inputs,
``FollowerOutput`` the tick's setpoint, heading change and diagnostics, ``FollowerState``
the memories kept between ticks. Frames: inputs in the world frame (ENU); the setpoint
relative to the UAV with world axes (docs/architecture.md).
"""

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
    pixel_stamp : float or None
        The stamp of the image of ``pixel``, seconds (None: ``t``).
    target_estimates : tuple of TargetEstimate
        The peers' newest target estimates (``formation/target_estimate``; feed-forward).
    camera_distrusted : bool
        The own detections are not trusted (a stranger publishes on their topic): no
        ``pixel``; the UAV flies on the shared estimate (feed-forward) or, without one,
        faces the ring's centre instead of its ageing estimate.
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
    pixel_stamp: float | None = None
    target_estimates: tuple[TargetEstimate, ...] = ()
    camera_distrusted: bool = False  # a stranger publishes detections (core/security)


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
    reference_velocity : (float, float) or None
        The velocity that goes with the setpoint (feed-forward: the target's, m/s, world);
        None: the setpoint alone.
    lead : float
        Seconds after now at which the setpoint and ``reference_velocity`` are meant (the
        lead of (FF1)).
    reference_acceleration : (float, float)
        The acceleration that goes with them, m/s^2, world (feed-forward (FF4)).
    own_estimate : TargetEstimate or None
        This UAV's own target estimate to share, when its camera updated it this tick.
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
    reference_velocity: Vec2 | None = None
    lead: float = 0.0
    reference_acceleration: Vec2 = (0.0, 0.0)
    own_estimate: TargetEstimate | None = None


@dataclass(slots=True)
class FollowerState:
    """Everything one UAV's controller remembers between ticks."""

    history: ThrustHistory
    filt: ExponentialFilter
    hysteresis: ShapeHysteresis
    target: TargetMemory
    shared: SharedTarget  # feed-forward: the shared target estimate
    v_prev: Vec2 = (0.0, 0.0)
    last_t: float | None = None
    neighbour_kf: dict[str, ConstantVelocityKF] = field(default_factory=dict)
    held_sides: HeldSides = field(default_factory=HeldSides)  # issue 16, core/avoidance/voronoi.py
    ticks: int = 0

    @property
    def last_target(self) -> Vec3 | None:
        """The last accepted target estimate, world frame, metres."""
        return self.target.last
