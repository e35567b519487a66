"""The nodes' messages: rosbags' typestore, the decoder, encoder and publisher of the two
seams, and the builders of what the nodes publish. Every message is a rosbags one: rclpy's
field names, numeric arrays as numpy arrays, sequences of messages as lists."""

from __future__ import annotations

import functools
import importlib
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PointStamped, PoseStamped, Transform, Twist, TwistStamped
from nav_msgs.msg import Odometry
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from ..core.camera.intrinsics import CameraIntrinsics
from ..core.estimation.fusion import TargetEstimate
from ..core.geometry import quat_from_euler

if TYPE_CHECKING:
    from rosbags.typesys.stores.ros2_jazzy import builtin_interfaces__msg__Time as TimeMsg
    from rosbags.typesys.stores.ros2_jazzy import (
        geometry_msgs__msg__PointStamped as PointStampedMsg,
    )
    from rosbags.typesys.stores.ros2_jazzy import geometry_msgs__msg__PoseStamped as PoseStampedMsg
    from rosbags.typesys.stores.ros2_jazzy import (
        geometry_msgs__msg__TwistStamped as TwistStampedMsg,
    )
    from rosbags.typesys.stores.ros2_jazzy import nav_msgs__msg__Odometry as OdometryMsg
    from rosbags.typesys.stores.ros2_jazzy import sensor_msgs__msg__CameraInfo as CameraInfoMsg
    from rosbags.typesys.stores.ros2_jazzy import (
        trajectory_msgs__msg__MultiDOFJointTrajectory as MultiDOFJointTrajectoryMsg,
    )

#: numpy dtypes of the ROS base types whose names are not numpy's
_DTYPES = {"byte": "uint8", "char": "uint8", "bool": "bool"}


@functools.cache
def typestore():
    """The process's rosbags typestore of the ROS 2 Jazzy messages, made on first use (a
    slow import)."""
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


def type_name(msg_type) -> str:
    """The ROS name of an rclpy message class (``nav_msgs/msg/Odometry``)."""
    return f"{msg_type.__module__.partition('.')[0]}/msg/{msg_type.__name__}"


#: Decoded messages kept per type (a sample's copies reach the subscriptions in a row) ...
DECODED_KEPT = 32
#: ... of serialized messages up to this size (not images) [bytes].
DECODED_MAX_BYTES = 4096


@functools.cache
def shared_decode(name: str) -> SharedDecoder:
    """The process's decoder of the rosbags type ``name`` (:class:`SharedDecoder`)."""
    return SharedDecoder(name)


class SharedDecoder:
    """Decodes CDR bytes of one rosbags type: the same object for the same bytes while they
    are among the :data:`DECODED_KEPT` newest, decoded here or kept by a publisher of this
    process (:meth:`keep`).

    Why: DDS hands each subscription of a process its own copy of a sample (one odometry
    reaches a follower, a camera and the neighbours' followers); a lookup beats a decode.
    """

    __slots__ = ("deserialize", "kept", "name")

    def __init__(self, name: str) -> None:
        store = typestore()
        store.get_msgdef(name)  # generates the type's decoder now, not at the first message
        self.name, self.deserialize = name, store.deserialize_cdr
        self.kept: dict[bytes, object] = {}

    def __call__(self, data: bytes):
        """The message of ``data`` (shared: not to be modified)."""
        msg = self.kept.get(data)
        if msg is None:
            msg = self.deserialize(data, self.name)
            self.keep(data, msg)
        return msg

    def keep(self, data: bytes, msg) -> None:
        """Hand out ``msg`` for ``data`` from now on (messages up to
        :data:`DECODED_MAX_BYTES`; the oldest let go past :data:`DECODED_KEPT`)."""
        if len(data) <= DECODED_MAX_BYTES:
            kept = self.kept
            kept[data] = msg
            if len(kept) > DECODED_KEPT:
                del kept[next(iter(kept))]


def decodes_exactly(name: str) -> bool:
    """Whether every message of the rosbags type ``name`` decodes from its CDR bytes to
    the values it was encoded from: no float32 field (stored rounded)."""
    from rosbags.interfaces import Nodetype

    def exact(desc) -> bool:
        kind, rest = desc
        if kind == Nodetype.NAME:
            return decodes_exactly(rest)
        if kind == Nodetype.BASE:
            return rest[0] != "float32"
        return exact(rest[0])  # an array or a sequence: of its element type

    return all(exact(desc) for _, desc in typestore().get_msgdef(name).fields)


def encoder(msg_type) -> Callable[[object], bytes]:
    """The serializer of ``msg_type`` messages: a rosbags message to its CDR bytes."""
    store, name = typestore(), type_name(msg_type)
    store.get_msgdef(name)  # generates the type's encoder now
    serialize = store.serialize_cdr

    def encode(msg) -> bytes:
        return bytes(serialize(msg, name))

    return encode


class SerializedPublisher:
    """An rclpy publisher (of the rclpy class ``msg_type``) that sends rosbags messages as
    CDR bytes.

    ``shares``: each message published is also what this process's subscriptions of the
    topic decode from its bytes (:meth:`SharedDecoder.keep`): a node that publishes and one
    that subscribes in the same process skip a decode. The caller then hands a new message
    to every ``publish`` and leaves it unchanged (its readers hold it), and the type must
    decode exactly (:func:`decodes_exactly`).
    """

    def __init__(self, publisher, msg_type, shares: bool = False) -> None:
        self.publisher = publisher
        self.topic_name = publisher.topic_name
        self.encode = encoder(msg_type)
        self.shared: SharedDecoder | None = None
        if shares:
            name = type_name(msg_type)
            if not decodes_exactly(name):
                raise ValueError(f"{name}: a float32 field decodes rounded, its messages "
                                 "cannot stand for their bytes")
            self.shared = shared_decode(name)

    def publish(self, msg) -> None:
        """Serialize the rosbags message ``msg`` and publish the bytes."""
        data = self.encode(msg)
        if self.shared is not None:
            self.shared.keep(data, msg)
        self.publisher.publish(data)

    def get_subscription_count(self) -> int:
        """The subscriptions matched (as rclpy's ``Publisher.get_subscription_count``)."""
        return self.publisher.get_subscription_count()


def new(msg_type, **fields):
    """A new rosbags message of the rclpy class ``msg_type``: ``fields`` as given, every
    other field as in rclpy's ``msg_type()`` (zero, empty, a Quaternion's w = 1)."""
    return _class_maker(msg_type)(fields)


# by class, so that new() skips type_name; _maker's cache by name serves nested types
@functools.cache
def _class_maker(msg_type) -> Callable[[dict], object]:
    return _maker(type_name(msg_type))


@functools.cache
def _maker(name: str) -> Callable[[dict], object]:
    """Makes messages of the rosbags type ``name`` from the fields given (see :func:`new`).

    Defaults worked out once per type: a constant per base field, a factory per field that
    needs a fresh object, so a message costs little more than the dataclass ``__init__``.
    """
    msgdef = typestore().get_msgdef(name)
    pkg, _, cls_name = name.split("/")
    example = getattr(importlib.import_module(f"{pkg}.msg"), cls_name)()  # rclpy's defaults
    names = [field for field, _ in msgdef.fields]
    template: list = []  # the constant defaults; None where a factory fills in
    factories: list[tuple[int, str, Callable[[], object]]] = []
    for i, (field, desc) in enumerate(msgdef.fields):
        value, factory = _default(desc, getattr(example, field))
        template.append(value)
        if factory is not None:
            factories.append((i, field, factory))
    index = {field: i for i, field in enumerate(names)}
    slots = [(i, factory) for i, _, factory in factories]
    cls = msgdef.cls

    def make(fields: dict):
        args = template.copy()
        if not fields:  # new(T): the common case, and every nested default
            for i, factory in slots:
                args[i] = factory()
            return cls(*args)
        for i, field, factory in factories:
            if field not in fields:
                args[i] = factory()
        for field, value in fields.items():
            try:
                args[index[field]] = value
            except KeyError:
                raise TypeError(f"{name} has no field {field!r}") from None
        return cls(*args)

    return make


def _default(desc, example) -> tuple[object, Callable[[], object] | None]:
    """A field's default from its rosbags description and rclpy's default ``example``:
    (value, None) for a base type, else (None, a factory)."""
    from rosbags.interfaces import Nodetype

    kind, rest = desc
    if kind == Nodetype.NAME:
        return None, functools.partial(_maker(rest), {})
    if kind == Nodetype.BASE:
        if isinstance(example, bytes):  # rclpy's byte fields; rosbags' are int
            example = int.from_bytes(example, "little")
        return example, None
    if rest[0][0] == Nodetype.BASE and rest[0][1][0] not in ("string", "wstring"):
        array = np.array(example, dtype=_DTYPES.get(rest[0][1][0], rest[0][1][0]))
        return None, array.copy  # numeric arrays and sequences: numpy arrays, as rosbags decodes
    (sub_kind, sub), length = rest  # of strings or messages: a list (a sequence: empty)
    if sub_kind == Nodetype.BASE:
        return None, functools.partial(list, example)
    item, count = _maker(sub), length if kind == Nodetype.ARRAY else 0
    return None, lambda: [item({}) for _ in range(count)]


def stamp_seconds(stamp: TimeMsg) -> float:
    """builtin_interfaces/Time to seconds."""
    return stamp.sec + stamp.nanosec * 1e-9


def time_msg(t: float) -> TimeMsg:
    """Seconds to builtin_interfaces/Time (the nearest nanosecond)."""
    return ns_msg(int(round(t * 1e9)))


def ns_msg(ns: int) -> TimeMsg:
    """Nanoseconds to builtin_interfaces/Time."""
    sec, nanosec = divmod(ns, 1_000_000_000)
    return new(Time, sec=sec, nanosec=nanosec)


def set_stamp(stamp: TimeMsg, t: float) -> None:
    """Write ``t`` seconds (the nearest nanosecond) into a builtin_interfaces/Time."""
    stamp.sec, stamp.nanosec = divmod(int(round(t * 1e9)), 1_000_000_000)


def fill_odometry(msg: OdometryMsg, t: float, frame: str, child: str, pos: Sequence[float],
                  quat: Sequence[float], vel: Sequence[float]) -> OdometryMsg:
    """Write pose and twist (world frame velocity) into an Odometry message."""
    set_stamp(msg.header.stamp, t)
    msg.header.frame_id = frame
    msg.child_frame_id = child
    pp, qq, vv = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist.linear
    pp.x, pp.y, pp.z = float(pos[0]), float(pos[1]), float(pos[2])
    qq.x, qq.y, qq.z, qq.w = float(quat[0]), float(quat[1]), float(quat[2]), float(quat[3])
    vv.x, vv.y, vv.z = float(vel[0]), float(vel[1]), float(vel[2])
    return msg


def reference_pose(setpoint: Sequence[float], dheading: float) -> tuple[float, ...]:
    """The pose of a reference: (x, y, z, qx, qy, qz, qw), the relative setpoint [m] and
    the heading change [rad] as a quaternion about z."""
    x, y, z = (float(c) for c in setpoint)
    return (x, y, z, *quat_from_euler(0.0, 0.0, dheading))


def reference_msg(t: float, frame: str, setpoint: Sequence[float], dheading: float,
                  into: PoseStampedMsg | None = None) -> PoseStampedMsg:
    """The relative setpoint as a PoseStamped (position = offset, yaw = heading change),
    written into ``into`` when given (a publisher's message, reused)."""
    msg = new(PoseStamped) if into is None else into
    set_stamp(msg.header.stamp, t)
    msg.header.frame_id = frame
    p, o = msg.pose.position, msg.pose.orientation
    p.x, p.y, p.z, o.x, o.y, o.z, o.w = reference_pose(setpoint, dheading)
    return msg


def trajectory_msg(t: float, frame: str, setpoint: Sequence[float], dheading: float,
                   velocity: Sequence[float], acceleration: Sequence[float], lead: float,
                   into: MultiDOFJointTrajectoryMsg | None = None
                   ) -> MultiDOFJointTrajectoryMsg:
    """The setpoint with its motion as one MultiDOFJointTrajectory point (frame ``frame``,
    world axes): translation = offset [m], rotation = heading change, velocity [m/s] and
    acceleration [m/s^2] (world), meant ``time_from_start = lead`` [s] after arrival;
    written into ``into`` (one of these, reused) when given."""
    if into is None:
        point = new(MultiDOFJointTrajectoryPoint, transforms=[new(Transform)],
                    velocities=[new(Twist)], accelerations=[new(Twist)])
        into = new(MultiDOFJointTrajectory, joint_names=["base_link"], points=[point])
    pt = into.points[0]
    tf, vel, acc = pt.transforms[0], pt.velocities[0].linear, pt.accelerations[0].linear
    p, q = tf.translation, tf.rotation
    p.x, p.y, p.z, q.x, q.y, q.z, q.w = reference_pose(setpoint, dheading)
    vel.x, vel.y = float(velocity[0]), float(velocity[1])
    acc.x, acc.y = float(acceleration[0]), float(acceleration[1])
    set_stamp(pt.time_from_start, lead)  # a Duration: the same two fields
    set_stamp(into.header.stamp, t)
    into.header.frame_id = frame
    return into


def trajectory_point(msg: MultiDOFJointTrajectoryMsg
                     ) -> tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...],
                                float] | None:
    """(pose (x, y, z, qx, qy, qz, qw), velocity, acceleration (x, y, z), lead [s]) of the
    first point of a MultiDOFJointTrajectory; None without a transform and a velocity."""
    if not msg.points or not msg.points[0].transforms or not msg.points[0].velocities:
        return None
    pt = msg.points[0]
    tr, q, v = pt.transforms[0].translation, pt.transforms[0].rotation, pt.velocities[0].linear
    a = pt.accelerations[0].linear if pt.accelerations else None
    lead = pt.time_from_start.sec + pt.time_from_start.nanosec * 1e-9
    return ((tr.x, tr.y, tr.z, q.x, q.y, q.z, q.w), (v.x, v.y, v.z),
            (0.0, 0.0, 0.0) if a is None else (a.x, a.y, a.z), lead)


def estimate_msg(e: TargetEstimate, frame: str, child: str,
                 into: OdometryMsg | None = None) -> OdometryMsg:
    """A target estimate as an Odometry (frame ``frame``, stamped with its image): position
    [m] and velocity [m/s] with their per-axis variances on the covariance diagonals; the
    orientation is unused (identity). Written into ``into`` (one of these) when given."""
    msg = fill_odometry(new(Odometry) if into is None else into, e.stamp, frame, child,
                        e.position, (0.0, 0.0, 0.0, 1.0), e.velocity)
    for k in (0, 7, 14):
        msg.pose.covariance[k] = e.position_var
        msg.twist.covariance[k] = e.velocity_var
    return msg


def estimate_of(msg: OdometryMsg
                ) -> tuple[float, tuple[float, ...], tuple[float, ...], float, float]:
    """(stamp [s], position [m], velocity [m/s], its variances) of an estimate's Odometry
    (the largest of each diagonal)."""
    p, v = msg.pose.pose.position, msg.twist.twist.linear
    pc, tc = msg.pose.covariance, msg.twist.covariance
    return (stamp_seconds(msg.header.stamp), (p.x, p.y, p.z), (v.x, v.y, v.z),
            float(max(pc[0], pc[7], pc[14])), float(max(tc[0], tc[7], tc[14])))


def point_msg(t: float, frame: str, p: Sequence[float],
              into: PointStampedMsg | None = None) -> PointStampedMsg:
    """A PointStamped of ``p`` (x, y, z; the unit is the topic's: pixels or metres), written
    into ``into`` when given."""
    msg = new(PointStamped) if into is None else into
    set_stamp(msg.header.stamp, t)
    msg.header.frame_id = frame
    msg.point.x, msg.point.y, msg.point.z = (float(c) for c in p)
    return msg


def velocity_msg(t: float, frame: str, v: Sequence[float],
                 into: TwistStampedMsg | None = None) -> TwistStampedMsg:
    """A shared predicted velocity (world frame) as a TwistStamped, written into ``into``
    when given."""
    msg = new(TwistStamped) if into is None else into
    set_stamp(msg.header.stamp, t)
    msg.header.frame_id = frame
    msg.twist.linear.x, msg.twist.linear.y = float(v[0]), float(v[1])
    return msg


class CameraInfoReader:
    """Turns camera_info messages into CameraIntrinsics, once per distinct calibration; an
    unusable one goes to ``rejects(kind, why)``."""

    def __init__(self, rejects: Callable[[str, str], None]) -> None:
        self.rejects = rejects
        self.key = None

    def __call__(self, msg: CameraInfoMsg) -> CameraIntrinsics | None:
        """The intrinsics of ``msg`` when they are new and valid, else None."""
        key = (msg.width, msg.height, tuple(msg.k), tuple(msg.d))
        if key == self.key:
            return None
        try:
            intr = CameraIntrinsics.from_camera_info(msg.width, msg.height, list(msg.k),
                                                     list(msg.d))
        except ValueError as e:
            self.rejects("camera_info", str(e))
            return None
        self.key = key
        return intr
