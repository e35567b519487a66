"""Readers of serialized stamped messages, as ``raw=True`` subscriptions deliver them.

rclpy turns every received message into Python objects; for ``nav_msgs/Odometry``
that is 13 nested message objects and two 36-element covariance arrays, the largest
share of a node's time per message (a take costs 8-33 us deserialized, 1.4 us raw:
``scripts/bench_ros_floor.py``). The readers here take the message object or its
bytes, and read only the fields a node uses, straight from the CDR buffer
(:mod:`.cdr_layout`). A buffer they do not handle (another representation, a
truncated one) goes to ``rclpy.serialization.deserialize_message``, which reads it or
raises. The tests compare every reader with ``rclpy.serialization`` round trips.
"""

from __future__ import annotations

import importlib
import struct
from collections.abc import Callable

from .cdr_layout import (
    ODOMETRY,
    ODOMETRY_RUNS,
    POINT_STAMPED,
    POSE_STAMPED,
    RANGE,
    REPRESENTATIONS,
    TWIST_STAMPED,
    CdrError,
    Layout,
    Runs,
)

#: A stamped message as plain values: (stamp seconds, frame_id, the fields read).
Stamped = tuple[float, str, tuple[float, ...]]
#: what a raw subscription may hand over
SERIALIZED = (bytes, bytearray, memoryview)
_U32 = {"<": struct.Struct("<I"), ">": struct.Struct(">I")}
_STAMP = {"<": struct.Struct("<iI"), ">": struct.Struct(">iI")}
_CACHE_MAX = 64  # compiled structs per reader (string lengths seen); a bound for garbage


def _order(buf) -> tuple[int, str, int]:
    """(representation id, struct byte order, 8-byte alignment) of a CDR buffer."""
    try:
        rep = (buf[0] << 8) | buf[1]
        return (rep, *REPRESENTATIONS[rep])
    except (KeyError, IndexError, TypeError):
        raise CdrError(f"CDR representation {bytes(buf[:2]).hex()!r} not handled") from None


class StampedReader:
    """Reads stamp, frame_id and some fields of one layout from CDR bytes.

    Parameters
    ----------
    layout : Layout
        The message's layout.
    select : Runs
        The fields to read, ``(first, count)`` runs in ascending order.

    Notes
    -----
    One ``struct.Struct`` per (representation, string lengths) reads the whole
    message with one ``unpack_from``; the lengths are read first (a uint32 each).
    """

    def __init__(self, layout: Layout, select: Runs) -> None:
        self.layout, self.select = layout, select
        layout.format((1,) * (1 + layout.strings), select)  # a bad selection fails here
        self._skip = 2 + 2 * (1 + layout.strings)  # sec, nanosec, (length, bytes) per string
        self._more = range(layout.strings)
        self._structs: dict[tuple[int, tuple[int, ...]], struct.Struct] = {}

    def __call__(self, buf) -> Stamped:
        """(stamp, frame_id, selected values) of a serialized message.

        Parameters
        ----------
        buf : bytes-like
            The serialized message, encapsulation header first.

        Returns
        -------
        Stamped
            ``stamp`` in seconds (``sec + nanosec * 1e-9``, as ``common.stamp_seconds``),
            ``frame_id``, the selected fields in field order (float32 fields widened to
            float, exactly as rclpy's deserializer does; uint8 as int).

        Raises
        ------
        CdrError
            An unknown representation, a truncated buffer or a frame_id not UTF-8.
        """
        try:
            rep = (buf[0] << 8) | buf[1]
            order, align8 = REPRESENTATIONS[rep]
        except (KeyError, IndexError, TypeError):
            rep, order, align8 = _order(buf)  # raises the CdrError
        try:
            u32 = _U32[order]
            (n,) = u32.unpack_from(buf, 12)
            lengths = (n,)
            off = 16 + n  # offsets are absolute; alignment is relative to offset 4
            for _ in self._more:  # the other strings' lengths
                off += -(off - 4) % 4
                (m,) = u32.unpack_from(buf, off)
                lengths += (m,)
                off += 4 + m
            if off > len(buf):
                raise struct.error(f"strings end at {off}")
            key = (rep, lengths)
            s = self._structs.get(key)
            if s is None:
                s = self._compile(rep, lengths, order, align8)
            values = s.unpack_from(buf, 4)
        except struct.error as e:
            raise CdrError(f"truncated CDR buffer of {len(buf)} bytes ({e})") from None
        try:
            frame = values[3][:-1].decode()
        except UnicodeDecodeError:
            raise CdrError("frame_id is not UTF-8") from None
        return values[0] + values[1] * 1e-9, frame, values[self._skip:]

    def _compile(self, rep: int, lengths: tuple[int, ...], order: str,
                 align8: int) -> struct.Struct:
        if len(self._structs) >= _CACHE_MAX:
            self._structs.clear()
        s = self._structs[(rep, lengths)] = struct.Struct(
            order + self.layout.format(lengths, self.select, align8, tail=False))
        return s


def message_reader(layout: Layout, select: Runs, values: Callable[[object], tuple],
                   doc: str) -> Callable[[object], Stamped]:
    """A reader ``msg -> (stamp, frame_id, values)`` of a message object or its bytes.

    Parameters
    ----------
    layout, select
        What :class:`StampedReader` reads from bytes.
    values : callable
        The same values from a message object (``msg -> tuple``).
    doc : str
        The reader's docstring.

    Returns
    -------
    callable
        Bytes are read by a :class:`StampedReader`; a buffer it does not handle is
        deserialized by rclpy and read as an object; a buffer neither can read raises
        :class:`CdrError` (a raw subscription of an ``FFNode`` drops and counts it).
    """
    read = StampedReader(layout, select)
    module, _, name = layout.typename.partition("/msg/")

    def fields(msg) -> Stamped:
        if isinstance(msg, SERIALIZED):
            try:
                return read(msg)
            except CdrError:  # another representation: rclpy's deserializer
                from rclpy.serialization import deserialize_message

                cls = getattr(importlib.import_module(f"{module}.msg"), name)
                try:
                    msg = deserialize_message(bytes(msg), cls)
                except Exception as e:  # rclpy's RMWError and friends: not readable
                    raise CdrError(f"{layout.typename}: {len(msg)} bytes not readable "
                                   f"({type(e).__name__}: {e})") from None
        h = msg.header
        return h.stamp.sec + h.stamp.nanosec * 1e-9, h.frame_id, values(msg)

    fields.__doc__ = doc
    fields.__name__ = fields.__qualname__ = f"{name.lower()}_fields"
    return fields


def _odometry_values(m) -> tuple[float, ...]:
    p = m.pose.pose
    pp, q, v = p.position, p.orientation, m.twist.twist.linear
    return pp.x, pp.y, pp.z, q.x, q.y, q.z, q.w, v.x, v.y, v.z


def _position_values(m) -> tuple[float, ...]:
    p = m.pose.pose.position
    return p.x, p.y, p.z


def _point_values(m) -> tuple[float, ...]:
    p = m.point
    return p.x, p.y, p.z


def _pose_values(m) -> tuple[float, ...]:
    p, q = m.pose.position, m.pose.orientation
    return p.x, p.y, p.z, q.x, q.y, q.z, q.w


def _twist_values(m) -> tuple[float, ...]:
    v, w = m.twist.linear, m.twist.angular
    return v.x, v.y, v.z, w.x, w.y, w.z


def _range_values(m) -> tuple[float, ...]:
    return m.radiation_type, m.field_of_view, m.min_range, m.max_range, m.range, m.variance


_odometry = message_reader(ODOMETRY, ODOMETRY_RUNS, _odometry_values,
                           "(stamp, frame_id, pose and linear velocity) of an Odometry.")
odometry_position = message_reader(ODOMETRY, ((0, 3),), _position_values, """\
(stamp s, frame_id, (x, y, z)) of a ``nav_msgs/Odometry`` object or its bytes: only
pose.position [m] (what a neighbour's odometry is read for).""")
point_fields = message_reader(POINT_STAMPED, ((0, 3),), _point_values, """\
(stamp s, frame_id, (x, y, z)) of a ``geometry_msgs/PointStamped`` object or its bytes.""")
pose_fields = message_reader(POSE_STAMPED, ((0, 7),), _pose_values, """\
(stamp s, frame_id, (x, y, z, qx, qy, qz, qw)) of a ``geometry_msgs/PoseStamped`` object
or its bytes: position [m], orientation quaternion xyzw.""")
twist_fields = message_reader(TWIST_STAMPED, ((0, 6),), _twist_values, """\
(stamp s, frame_id, (vx, vy, vz, wx, wy, wz)) of a ``geometry_msgs/TwistStamped`` object
or its bytes: linear [m/s], angular [rad/s] velocity.""")
range_fields = message_reader(RANGE, ((0, 6),), _range_values, """\
(stamp s, frame_id, (radiation_type, field_of_view, min_range, max_range, range,
variance)) of a ``sensor_msgs/Range`` object or its bytes ([rad], [m], [m^2]; read from
bytes, the float32 fields are exactly the deserialized message's).""")


def odometry_fields(msg) -> tuple[float, str, tuple[float, float, float],
                                  tuple[float, float, float, float],
                                  tuple[float, float, float]]:
    """Stamp and pose of a ``nav_msgs/Odometry`` object or its bytes (``raw=True``).

    Returns
    -------
    (stamp, frame_id, position, quaternion, velocity)
        Stamp [s], header frame, pose.position [m], pose.orientation (xyzw),
        twist.linear [m/s] (the frames are the message's).
    """
    stamp, frame, v = _odometry(msg)
    return stamp, frame, v[0:3], v[3:7], v[7:10]


_FLOAT64_READERS: dict[tuple[Runs, int], StampedReader] = {}


def read_stamped(buf, runs: Runs, strings_after_header: int = 0) -> Stamped:
    """Header stamp, frame_id and float64 fields of any serialized stamped message whose
    fields after the header (and strings) start with float64s.

    Parameters
    ----------
    buf : bytes-like
        The serialized message (encapsulation header first).
    runs : ((first, count), ...)
        Which of the float64 values that follow the header (and the strings) to read,
        ascending (Odometry: ``((0, 7), (43, 3))``, the pose and the linear velocity,
        jumping over the pose covariance).
    strings_after_header : int
        Strings between the header and the first float64 (Odometry: child_frame_id).

    Returns
    -------
    Stamped
        As :meth:`StampedReader.__call__`.

    Raises
    ------
    CdrError
        An unknown representation, a truncated buffer or a frame_id that is not UTF-8.
    """
    key = (runs, strings_after_header)
    read = _FLOAT64_READERS.get(key)
    if read is None:
        n = max(first + count for first, count in runs)
        read = _FLOAT64_READERS[key] = StampedReader(
            Layout("float64 fields", "d" * n, strings_after_header), runs)
    return read(buf)


def header_stamp(msg) -> tuple[int, int]:
    """(sec, nanosec) of the header stamp of a message object or its bytes."""
    if isinstance(msg, SERIALIZED):
        _, order, _ = _order(msg)
        try:
            return _STAMP[order].unpack_from(msg, 4)
        except struct.error as e:
            raise CdrError(f"truncated CDR buffer of {len(msg)} bytes ({e})") from None
    return msg.header.stamp.sec, msg.header.stamp.nanosec
