"""The nodes' messages: rosbags' typestore, the decoder and encoder of the two seams
(``FFNode.subscribe``, ``FFNode.publisher``), and the builders of what the nodes publish.

No algorithm lives here: floats and tuples become messages, and back (camera_info becomes
CameraIntrinsics in :class:`CameraInfoReader`). Every message object the nodes handle is
one of ``rosbags`` (made by :func:`new`, or decoded): the same field names as rclpy's;
fixed-size and numeric variable-size arrays are numpy arrays, sequences of messages lists
(docs/design.md section 2).
"""

from __future__ import annotations

import functools
import importlib
from collections.abc import Callable, Sequence

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PointStamped, PoseStamped, TwistStamped

from ..core.camera_intrinsics import CameraIntrinsics
from ..core.geometry import quat_from_euler

#: numpy dtypes of the ROS base types whose names are not numpy's
_DTYPES = {"byte": "uint8", "char": "uint8", "bool": "bool"}


@functools.cache
def typestore():
    """The process's rosbags typestore of the ROS 2 Jazzy messages, made on first use
    (importing it takes about half a second of CPU)."""
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


def type_name(msg_type) -> str:
    """The ROS name of an rclpy message class: ``nav_msgs/msg/Odometry`` of
    ``nav_msgs.msg.Odometry``."""
    return f"{msg_type.__module__.partition('.')[0]}/msg/{msg_type.__name__}"


def decoder(msg_type, callback: Callable) -> Callable[[bytes], None]:
    """A callback of serialized ``msg_type`` messages: each is decoded with rosbags'
    :func:`typestore`, then passed to ``callback`` (see ``FFNode.subscribe``)."""
    store, name = typestore(), type_name(msg_type)
    store.get_msgdef(name)  # generates the type's decoder now, not at the first message
    decode = store.deserialize_cdr

    def on_raw(data: bytes) -> None:
        callback(decode(data, name))

    return on_raw


def encoder(msg_type) -> Callable[[object], bytes]:
    """The serializer of ``msg_type`` messages made by :func:`new`: a message to its CDR
    bytes, as rclpy serializes it (see ``FFNode.publisher``)."""
    store, name = typestore(), type_name(msg_type)
    store.get_msgdef(name)  # generates the type's encoder now
    serialize = store.serialize_cdr

    def encode(msg) -> bytes:
        return bytes(serialize(msg, name))

    return encode


def new(msg_type, **fields):
    """A new rosbags message of the rclpy class ``msg_type``: ``fields`` as given, every
    other field as in rclpy's ``msg_type()`` (zero, empty, a Quaternion's w = 1)."""
    return _maker(type_name(msg_type))(fields)


@functools.cache
def _maker(name: str) -> Callable[[dict], object]:
    """Makes messages of the rosbags type ``name`` from the fields given (see :func:`new`)."""
    msgdef = typestore().get_msgdef(name)
    pkg, _, cls_name = name.split("/")
    example = getattr(importlib.import_module(f"{pkg}.msg"), cls_name)()  # rclpy's defaults
    makers = [_default(desc, getattr(example, field)) for field, desc in msgdef.fields]
    names = [field for field, _ in msgdef.fields]
    cls = msgdef.cls

    def make(fields: dict):
        return cls(*[fields[f] if f in fields else m() for f, m in zip(names, makers, strict=True)])

    return make


def _default(desc, example) -> Callable[[], object]:
    """The maker of a field's new value, from its rosbags description and its value in
    rclpy's default message (``example``)."""
    from rosbags.interfaces import Nodetype

    kind, rest = desc
    if kind == Nodetype.NAME:
        nested = _maker(rest)
        return lambda: nested({})
    if kind == Nodetype.BASE:
        if isinstance(example, bytes):  # rclpy's byte fields; rosbags' are int
            example = int.from_bytes(example, "little")
        return lambda: example
    if rest[0][0] == Nodetype.BASE and rest[0][1][0] not in ("string", "wstring"):
        array = np.array(example, dtype=_DTYPES.get(rest[0][1][0], rest[0][1][0]))
        return array.copy  # numeric arrays and sequences: numpy arrays, as rosbags decodes
    (sub_kind, sub), length = rest  # of strings or messages: a list (a sequence: empty)
    if sub_kind == Nodetype.BASE:
        return lambda: list(example)
    item, count = _maker(sub), length if kind == Nodetype.ARRAY else 0
    return lambda: [item({}) for _ in range(count)]


def stamp_seconds(stamp) -> float:
    """builtin_interfaces/Time to seconds."""
    return stamp.sec + stamp.nanosec * 1e-9


def time_msg(t: float):
    """Seconds to builtin_interfaces/Time (the nearest nanosecond)."""
    return ns_msg(int(round(t * 1e9)))


def ns_msg(ns: int):
    """Nanoseconds to builtin_interfaces/Time."""
    sec, nanosec = divmod(ns, 1_000_000_000)
    return new(Time, sec=sec, nanosec=nanosec)


def fill_odometry(msg, t: float, frame: str, child: str, pos: Sequence[float],
                  quat: Sequence[float], vel: Sequence[float]):
    """Write pose and twist (world frame velocity) into an Odometry message."""
    msg.header.stamp = time_msg(t)
    msg.header.frame_id = frame
    msg.child_frame_id = child
    pp, qq, vv = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist.linear
    pp.x, pp.y, pp.z = (float(c) for c in pos)
    qq.x, qq.y, qq.z, qq.w = (float(c) for c in quat)
    vv.x, vv.y, vv.z = (float(c) for c in vel)
    return msg


def reference_pose(setpoint: Sequence[float], dheading: float) -> tuple[float, ...]:
    """The pose of a reference: (x, y, z, qx, qy, qz, qw), the relative setpoint [m] and
    the heading change [rad] as a quaternion about z."""
    x, y, z = (float(c) for c in setpoint)
    return (x, y, z, *quat_from_euler(0.0, 0.0, dheading))


def reference_msg(t: float, frame: str, setpoint: Sequence[float], dheading: float):
    """The relative setpoint as a PoseStamped (position = offset, yaw = heading change)."""
    msg = new(PoseStamped)
    msg.header.stamp = time_msg(t)
    msg.header.frame_id = frame
    p, o = msg.pose.position, msg.pose.orientation
    p.x, p.y, p.z, o.x, o.y, o.z, o.w = reference_pose(setpoint, dheading)
    return msg


def point_msg(t: float, frame: str, p: Sequence[float]):
    """A PointStamped of ``p`` (x, y, z; the unit is the topic's: pixels or metres)."""
    msg = new(PointStamped)
    msg.header.stamp = time_msg(t)
    msg.header.frame_id = frame
    msg.point.x, msg.point.y, msg.point.z = (float(c) for c in p)
    return msg


def velocity_msg(t: float, frame: str, v: Sequence[float]):
    """A shared predicted velocity (world frame) as a TwistStamped."""
    msg = new(TwistStamped)
    msg.header.stamp = time_msg(t)
    msg.header.frame_id = frame
    msg.twist.linear.x, msg.twist.linear.y = float(v[0]), float(v[1])
    return msg


class CameraInfoReader:
    """Turns camera_info messages into CameraIntrinsics, once per distinct calibration.

    Parameters
    ----------
    rejects : common.Rejects
        Counts and warns about an unusable camera_info (e.g. a zero focal length):
        ``rejects(kind, why)``.
    """

    def __init__(self, rejects: Callable[[str, str], None]) -> None:
        self.rejects = rejects
        self.key = None

    def __call__(self, msg) -> CameraIntrinsics | None:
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
