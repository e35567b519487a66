"""``follower``: one UAV's controller node, a thin adapter over ``core.follower``.

Topics and QoS: docs/nodes.md. Sensor-like streams (odometry, peer states, detections,
camera_info, range) are subscribed best effort, shared state and publications reliable.
Run: ``follower --ros-args --params-file config/mixing.yaml -r __ns:=/uav1``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from geometry_msgs.msg import Point, PointStamped, PoseStamped, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.qos import QoSProfile
from sensor_msgs.msg import CameraInfo, Range
from std_msgs.msg import Header
from trajectory_msgs.msg import MultiDOFJointTrajectory
from visualization_msgs.msg import Marker, MarkerArray

from ..core.avoidance.peers import LATE, PeerBuffer, PeerRange
from ..core.estimation.estimate_buffer import EstimateBuffer
from ..core.follower import FollowerCore
from ..core.follower_io import FollowerInputs, FollowerOutput
from ..core.follower_port import follower_tick
from ..core.inputs import InputBuffer
from ..core.laws.formation import peer_names, ring_names
from ..core.params.follower_params import RUNTIME_KEYS, make_params
from ..core.params.specs import ParameterError
from ..sim.world.faults import MessageLoss, estimate_link_seed, peer_link_seed
from .common import (
    DEFAULT_QOS,
    SENSOR_QOS,
    FFNode,
    RateLimit,
    Rejects,
    declare,
    declare_core_parameters,
    runtime_parameter_callback,
    spin_node,
    uav_index,
)
from .messages import (
    CameraInfoReader,
    estimate_msg,
    estimate_of,
    fill_odometry,
    new,
    point_msg,
    reference_msg,
    stamp_seconds,
    time_msg,
    trajectory_msg,
    velocity_msg,
)

if TYPE_CHECKING:  # the messages the nodes handle are rosbags'
    from rosbags.typesys.stores.ros2_jazzy import (
        geometry_msgs__msg__PointStamped as PointStampedMsg,
    )
    from rosbags.typesys.stores.ros2_jazzy import (
        geometry_msgs__msg__TwistStamped as TwistStampedMsg,
    )
    from rosbags.typesys.stores.ros2_jazzy import nav_msgs__msg__Odometry as OdometryMsg
    from rosbags.typesys.stores.ros2_jazzy import sensor_msgs__msg__CameraInfo as CameraInfoMsg
    from rosbags.typesys.stores.ros2_jazzy import sensor_msgs__msg__Range as RangeMsg


class FollowerNode(FFNode):
    """The follower of one UAV; ``qos_sensor`` for sensor streams, ``qos_state`` for the
    publications and shared state."""

    def __init__(self, qos_sensor: QoSProfile = SENSOR_QOS, qos_state: QoSProfile = DEFAULT_QOS,
                 **kwargs) -> None:
        super().__init__("follower", **kwargs)
        values = declare_core_parameters(self)
        self.params = make_params(values, where=f"{self.get_fully_qualified_name()} parameters")
        ns_index = uav_index(self.get_namespace())
        self.uav = declare(self, "uav_name", self.get_namespace().strip("/") or f"uav{ns_index}",
                           "this UAV's name (namespace)")
        left, right = self._declare_ring(ns_index)
        det_timeout = declare(self, "detection_timeout", 0.1, "a detection older than this "
                              "counts as not seen [s]", min=0.0, max=10.0)
        self._declare_faults()
        self.frame_world = declare(self, "world_frame", "world", "frame of odometry and the "
                                   "shared velocity")
        self.debug_due = RateLimit(float(declare(
            self, "debug_rate", 5.0, "the most ~/debug marker arrays a second, sent only "
            "while someone subscribes (0: none) [Hz]", min=0.0, max=1000.0)))
        self.frame_rel = f"{self.uav}/relative"
        self.inputs = InputBuffer(self.params.delayThreshold, det_timeout,
                                  tuple(n for n in left if n), tuple(n for n in right if n))
        self.core = FollowerCore(self.params, rejected=self.inputs.rejected)
        self.inputs.members = self.core.members
        self.rejects = Rejects(self, self.inputs.rejected)
        self.camera_info = CameraInfoReader(self.rejects)
        self.last_output: FollowerOutput | None = None
        self.tick_position: tuple[float, float, float] = (0.0, 0.0, 0.0)  # of the last tick
        self._init_peers(ns_index, qos_sensor, qos_state)
        self._connect(qos_sensor, qos_state)
        self.add_on_set_parameters_callback(
            runtime_parameter_callback(self._apply_runtime, RUNTIME_KEYS))
        self.timer = self.create_timer(self.params.dt, self._tick)
        self.rejected = self.inputs.rejected  # the buffer's and the core's drops
        self.start_diagnostics(self.uav)
        self._last_now = None
        self._no_odometry_warned = -float("inf")  # node clock [s] of the last such warning
        self.get_logger().info(
            f"{self.params.law} law at {self.params.rate:g} Hz; left {self.inputs.left_ring}, "
            f"right {self.inputs.right_ring}")

    def _declare_ring(self, index: int) -> tuple[list[str], list[str]]:
        """The ring members watched on the left and on the right, nearest first."""
        reach = declare(self, "ring_reach", 2, "ring members watched on each side (the next "
                        "ones take over when a neighbour is lost)", min=1, max=50)
        default_l, default_r = ring_names(index, self.params.formationSize, reach)
        left = declare(self, "left_neighbours", list(default_l) or [""],
                       "left ring members, nearest first")
        right = declare(self, "right_neighbours", list(default_r) or [""],
                        "right ring members, nearest first")
        return left, right

    def _declare_faults(self) -> None:
        """The simulated loss of ring members' messages, peer states and target estimates."""
        drop = float(declare(self, "fault_drop_rate", 0.0, "simulated loss of neighbour "
                             "messages (tests)", min=0.0, max=1.0))
        seed = int(declare(self, "fault_seed", 0, "seed of the simulated loss", min=0,
                           max=2**31 - 1))
        self.link_loss = MessageLoss(drop, seed)
        self.peer_loss = MessageLoss(drop, peer_link_seed(seed))
        self.estimate_loss = MessageLoss(drop, estimate_link_seed(seed))

    def _connect(self, qos_sensor: QoSProfile, qos_state: QoSProfile) -> None:
        """The tick's publishers; the own sensors' and the ring members' subscriptions."""
        # the tracker of this process reads the references as published (shares: a new
        # message each tick); the other messages of the tick are refilled
        self.pub_ref = self.publisher(PoseStamped, "reference", qos_state, shares=True)
        self.pub_vel = self.publisher(TwistStamped, "formation/predicted_velocity", qos_state)
        self.pub_est = self.publisher(PointStamped, "~/target_estimate", qos_state)
        self.pub_dbg = self.publisher(MarkerArray, "~/debug", qos_state)
        self.msgs = {cls: new(cls) for cls in (TwistStamped, PointStamped)}
        # camera_info first: it comes with a frame, before the frame's detection
        self.subscribe(CameraInfo, "camera_info", self._on_camera_info, qos_sensor)
        self.subscribe(Odometry, "odometry", self._on_odometry, qos_sensor)
        det = self.subscribe(PointStamped, "target_detection", self._on_detection, qos_sensor)
        self.detection_gate = self._gates[det.topic_name]
        self.subscribe(Range, "range", self._on_range, qos_sensor)
        # a ring member's odometry comes at its tracker's rate, faster than the ticks, and
        # only the newest is used: decoded and checked at the tick (the lockstep simulator
        # hands on the newest of a run as well); the simulated loss drawn per message
        lost = self.link_loss.lost if self.link_loss.rate > 0.0 else None
        self.neighbour_feeds = {}
        for name in dict.fromkeys(self.inputs.left_ring + self.inputs.right_ring):
            self.neighbour_feeds[name] = self.subscribe_newest(Odometry, f"/{name}/odometry",
                                                               qos_sensor, lost=lost)
            self.subscribe(TwistStamped, f"/{name}/formation/predicted_velocity",
                           lambda m, n=name: self._on_neighbour_velocity(n, m), qos_state)

    # -- collision avoidance -------------------------------------------------------
    def _declare_peers(self, index: int) -> dict[str, int]:
        """The UAVs it avoids, name -> id (the avoidance's tie-break): ``avoided_peers`` and
        ``avoided_peer_ids``, by default its formation's of ``avoidancePeers``."""
        p = self.params
        self.core.uav = int(declare(self, "uav_id", index, "this UAV's id in the airspace "
                                    "(default: the namespace's i)", min=1, max=1_000_000))
        names = [n for n in declare(self, "avoided_peers", [""], "the UAVs it avoids, "
                                    "by name (default: avoidancePeers of its formation)") if n]
        ids = [int(i) for i in declare(self, "avoided_peer_ids", [0], "their ids, in the "
                                       "order of avoided_peers") if names]
        if names:
            if len(ids) != len(names):
                raise ParameterError(f"avoided_peer_ids {ids}: {len(ids)} ids for "
                                     f"{len(names)} avoided_peers")
            return dict(zip(names, ids, strict=True))
        prefix = self.uav.rpartition("/")[0]
        try:
            own = peer_names(p.avoidancePeers, index, p.formationSize)
        except ValueError as e:
            raise ParameterError(str(e)) from None
        first = self.core.uav - index  # the ids of its formation: first + i
        return {f"{prefix}/{n}" if prefix else n: first + int(n[3:]) for n in own}

    def _init_peers(self, index: int, qos_sensor: QoSProfile, qos_state: QoSProfile) -> None:
        """Own peer state out at ``peerStateRate``, every avoided peer's in."""
        p = self.params
        self.fault_latency = float(declare(self, "fault_latency", 0.0, "simulated delay of "
                                           "the peer states [s] (tests)", min=0.0, max=10.0))
        peers = self._declare_peers(index)
        names = tuple(sorted(peers, key=peers.__getitem__))
        formation = self.uav.rpartition("/")[0]
        self.mates = tuple(n for n in names if n.rpartition("/")[0] == formation)
        self.core.mates = frozenset(peers[n] for n in self.mates)
        scope = self.mates if p.liveFormationSize or p.liveRingSpacing or p.liveRingRadius else ()
        self.peers = PeerBuffer(peers, p.delayThreshold,
                                self.fault_latency, rejected=self.inputs.rejected,
                                limits=PeerRange.of(p), scope=scope, members=self.core.members,
                                silence=p.peerTimeout)
        self.avoided_stamps: list[float] = []  # ticks whose setpoint avoidance changed
        self.pub_avoided = self.publisher(Header, "~/avoided", qos_state)
        self.pub_peer = self.publisher(Odometry, "formation/peer_state", qos_state)
        self.peer_msg = new(Odometry)
        for name in names:  # ascending index: the order the lockstep simulator delivers
            self.subscribe(Odometry, f"/{name}/formation/peer_state",
                                     lambda m, n=name: self._on_peer_state(n, m), qos_sensor)
        self.peer_timer = self.create_timer(1.0 / p.peerStateRate, self._publish_peer_state)
        self._init_shared({n: peers[n] for n in self.mates}, qos_state)

    def _init_shared(self, mates: dict[str, int], qos_state: QoSProfile) -> None:
        """Feed-forward: own target estimate and trajectory point out, the formation's avoided
        peers' estimates in (ascending id, the lockstep simulator's order)."""
        p = self.params
        names = tuple(mates)
        self.estimates = EstimateBuffer(mates, p.delayThreshold,
                                        self.fault_latency, rejected=self.inputs.rejected,
                                        members=self.core.members)
        self.pub_shared = self.pub_traj = None
        if not p.feed_forward.enabled:
            return
        self.pub_shared = self.publisher(Odometry, "formation/target_estimate", qos_state)
        self.pub_traj = self.publisher(MultiDOFJointTrajectory, "reference_trajectory",
                                       qos_state, shares=True)
        self.shared_msg = new(Odometry)
        for name in names:
            self.subscribe(Odometry, f"/{name}/formation/target_estimate",
                           lambda m, n=name: self._on_target_estimate(n, m), qos_state)

    def _on_target_estimate(self, name: str, msg: Odometry) -> None:
        if self.estimate_loss.lost() or not self._frame_ok(
                "target_estimate", msg.header.frame_id, (self.frame_world, "map")):
            return
        stamp, pos, vel, pos_var, vel_var = estimate_of(msg)
        self._drop("target_estimate", self.estimates.add(name, stamp, self.now(), pos, vel,
                                                         pos_var, vel_var))

    def _publish_peer_state(self) -> None:
        own = self.inputs.own
        now = self.now()
        if own is None or now - own.stamp > self.inputs.delay_threshold:
            return
        pos, _, (vx, vy) = own.value
        self.pub_peer.publish(fill_odometry(self.peer_msg, own.stamp, self.frame_world, self.uav,
                                            pos, (0.0, 0.0, 0.0, 1.0), (vx, vy, 0.0)))

    def _on_peer_state(self, name: str, msg: OdometryMsg) -> None:
        p = msg.pose.pose.position
        stamp = stamp_seconds(msg.header.stamp)
        # out of range first (a deployment's filter drops it before the process), then the
        # simulated loss of what is heard: the lockstep simulator's order
        own = self.inputs.position_at(stamp)
        v = msg.twist.twist.linear
        if not self.peers.hears(name, (p.x, p.y), own):
            self.peers.park(name, stamp, (p.x, p.y), (v.x, v.y))  # kept if it falls silent
            return
        if self.peer_loss.lost():
            return
        if not self._frame_ok("peer_state", msg.header.frame_id, (self.frame_world, "map")):
            return
        self._drop("peer_state", self.peers.add(name, stamp, self.now(), (p.x, p.y),
                                                (v.x, v.y), own))
        if self.peers.late:  # used all the same (core/avoidance/peers.py), counted
            self.rejects.warn(LATE, f"{name}: {self.peers.late}", verb="used")

    # -- helpers ----------------------------------------------------------------

    def _drop(self, kind: str, why: str | None) -> None:
        if why:  # already counted by the input buffer
            self.rejects.warn(kind, why)

    def _frame_ok(self, kind: str, frame: str, expected: tuple[str, ...]) -> bool:
        if frame and frame not in expected:
            self.rejects(kind, f"unexpected frame_id {frame!r} (expected {expected[0]!r})")
            return False
        return True

    # -- callbacks ------------------------------------------------------------------
    def _on_odometry(self, msg: OdometryMsg) -> None:
        if not self._frame_ok("odometry", msg.header.frame_id, (self.frame_world, "map")):
            return
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        v = msg.twist.twist.linear  # world frame
        self._drop("odometry", self.inputs.add_odometry(
            stamp_seconds(msg.header.stamp), self.now(), (p.x, p.y, p.z), (q.x, q.y, q.z, q.w),
            (v.x, v.y, v.z)))

    def _on_detection(self, msg: PointStampedMsg) -> None:
        # x = u, y = v: raw pixels, origin top-left
        self._drop("detection", self.inputs.add_detection(
            stamp_seconds(msg.header.stamp), self.now(), msg.point.x, msg.point.y))

    def _on_range(self, msg: RangeMsg) -> None:
        self._drop("range", self.inputs.add_height(stamp_seconds(msg.header.stamp),
                                                   self.now(), msg.range))

    def _on_camera_info(self, msg: CameraInfoMsg) -> None:
        intr = self.camera_info(msg)
        if intr is None:
            return
        self.core.set_camera(intr)
        self.inputs.image_size = (intr.width, intr.height)

    def _on_neighbour_odometry(self, name: str, msg: OdometryMsg) -> None:
        """A ring member's newest odometry, taken at the tick (its loss drawn on arrival)."""
        if not self._frame_ok("neighbour_odometry", msg.header.frame_id,
                              (self.frame_world, "map")):
            return
        p = msg.pose.pose.position  # world frame
        self._drop("neighbour_odometry", self.inputs.add_neighbour_odometry(
            name, stamp_seconds(msg.header.stamp), self.now(), (p.x, p.y, p.z)))

    def _on_neighbour_velocity(self, name: str, msg: TwistStampedMsg) -> None:
        if self.link_loss.lost():
            return
        v = msg.twist.linear  # world frame
        self._drop("predicted_velocity", self.inputs.add_neighbour_velocity(
            name, stamp_seconds(msg.header.stamp), self.now(), (v.x, v.y)))

    def _report_suspects(self) -> None:
        """Log the members found implausible since the last tick; their status at once."""
        for line in self.core.members.news:
            self.get_logger().error(line + ": not followed, avoided as a worst case")
        self.core.members.news.clear()
        self.send_statuses(self.more_statuses())

    def more_statuses(self) -> list:
        """The members' status (``core/security/members.py``): ERROR while one is suspect."""
        level, message, values = self.core.members.status(self.now())
        return [(f"{self.uav}/{self.get_name()}/members", self.uav, level, message, values)]

    def _apply_runtime(self, changes: dict) -> str | None:
        try:
            new = self.params.replace(where="set_parameters", **changes)
        except ParameterError as e:
            return str(e)
        self.params = new
        self.core.set_params(new)
        self.get_logger().info(f"parameters changed: {changes}")
        return None

    # -- the 25 Hz tick -------------------------------------------------------------
    def _tick(self) -> None:
        now = self.now()
        if self._last_now is not None and now < self._last_now:
            self.get_logger().warning(f"clock jumped back {self._last_now:.3f} -> {now:.3f} s: "
                                      "state reset")
            self.core.reset()
            self.inputs.reset()
            self.peers.reset()
            self.estimates.reset()
        self._last_now = now
        for name, feed in self.neighbour_feeds.items():
            msg = feed.take()
            if msg is not None:
                self._on_neighbour_odometry(name, msg)
        if self.core.members.news:
            self._report_suspects()
        if follower_tick(self.core, self, now, now) is None:
            # at most once a second of the node's clock, throttled here: rclpy's own
            # throttling looks up the caller's file on every call (costly at 25 Hz)
            if now - self._no_odometry_warned >= 1.0 or now < self._no_odometry_warned:
                self._no_odometry_warned = now
                self.get_logger().warning("no fresh own odometry: no setpoint")

    # -- the FollowerPort of the core: messages in, messages out ------------------------
    def inputs_at(self, t: float) -> FollowerInputs | None:
        """The input buffer's assembly at ``t`` [s] with the peer states and target
        estimates heard."""
        inp = self.inputs.assemble(t)
        if inp is not None:
            inp.peers = self.peers.states(t)
            inp.target_estimates = self.estimates.estimates(t)
            if self.detection_gate.blocked:  # a stranger's detections may be among them
                inp.camera_distrusted, inp.pixel, inp.pixel_pose = True, None, None
                inp.pixel_stamp = None
            self.tick_position = inp.position
        return inp

    def publish_outputs(self, stamp: float, out: FollowerOutput) -> None:
        """The tick's messages, stamped ``stamp`` [s]."""
        self.last_output = out
        self._publish_shared(stamp, out)
        if out.avoided:
            self.avoided_stamps.append(stamp)
            self.pub_avoided.publish(new(Header, stamp=time_msg(stamp),
                                         frame_id=self.frame_rel))
        msgs = self.msgs
        self.pub_ref.publish(reference_msg(stamp, self.frame_rel, out.setpoint,
                                           out.heading_change))
        if out.predicted_velocity is not None:
            self.pub_vel.publish(velocity_msg(stamp, self.frame_world, out.predicted_velocity,
                                              into=msgs[TwistStamped]))
        if out.target_estimate is not None:
            self.pub_est.publish(point_msg(stamp, self.frame_world, out.target_estimate,
                                           into=msgs[PointStamped]))
        if self.debug_due(stamp) and self.pub_dbg.get_subscription_count():
            self.pub_dbg.publish(self._markers(stamp, self.tick_position, out))

    def _publish_shared(self, now: float, out) -> None:
        """Feed-forward: the setpoint's trajectory point and the own estimate out."""
        if self.pub_traj is None:
            return
        if out.reference_velocity is not None:
            self.pub_traj.publish(trajectory_msg(
                now, self.frame_rel, out.setpoint, out.heading_change, out.reference_velocity,
                out.reference_acceleration, out.lead))
        if out.own_estimate is not None:
            self.pub_shared.publish(estimate_msg(out.own_estimate, self.frame_world,
                                                 f"{self.uav}/target", into=self.shared_msg))
        fusion = self.core.state.shared.fusion
        if fusion.why:
            self.rejects.warn(fusion.kind, fusion.why, verb="left out")

    def _markers(self, now: float, own, out) -> MarkerArray:
        """Setpoint arrow, intersection point and target estimate for RViz / Foxglove."""
        arr = new(MarkerArray)
        pts = [("setpoint", Marker.ARROW, (own[0] + out.setpoint[0], own[1] + out.setpoint[1],
                                           own[2]), (0.1, 0.8, 0.2))]
        if out.intersection is not None:
            pts.append(("intersection", Marker.SPHERE, (own[0] + out.intersection[0],
                                                        own[1] + out.intersection[1], own[2]),
                        (0.9, 0.6, 0.1)))
        if out.target_estimate is not None:
            pts.append(("target_estimate", Marker.SPHERE, out.target_estimate, (0.9, 0.1, 0.1)))
        for i, (ns, kind, p, rgb) in enumerate(pts):
            m = new(Marker)
            m.header.stamp = time_msg(now)
            m.header.frame_id = self.frame_world
            m.ns, m.id, m.type, m.action = ns, i, kind, Marker.ADD
            m.scale.x = m.scale.y = m.scale.z = 0.3
            m.color.r, m.color.g, m.color.b, m.color.a = (*rgb, 1.0)
            if kind == Marker.ARROW:
                m.scale.x, m.scale.y, m.scale.z = 0.08, 0.15, 0.15
                m.points = [new(Point, x=float(own[0]), y=float(own[1]), z=float(own[2])),
                            new(Point, x=float(p[0]), y=float(p[1]), z=float(p[2]))]
            else:
                m.pose.position.x, m.pose.position.y, m.pose.position.z = (float(c) for c in p)
                m.pose.orientation.w = 1.0
            arr.markers.append(m)
        return arr


def main(args: list[str] | None = None) -> int:
    """Console script ``follower``."""
    return spin_node(FollowerNode, args)


if __name__ == "__main__":
    raise SystemExit(main())

