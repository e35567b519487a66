"""A small CDR reader for the stamped geometry messages the nodes take most often.

rclpy turns every received message into Python objects; for ``nav_msgs/Odometry``
that is 13 nested message objects and two 36-element covariance arrays, the largest
share of a node's time per message (about 30 us of a 100 Hz stream). A subscription
created with ``raw=True`` hands over the serialized bytes instead, and the functions
here read only the fields a node uses, straight from the CDR buffer.

Layout (OMG XTypes 1.3, 7.4.3; ROS 2 messages are final structures): a 4-byte
encapsulation header (representation id, big-endian, then 2 option bytes), then the
fields in order, each aligned to its size relative to the end of that header: to 8
for ``float64`` in plain CDR (XCDR1, ids 0x0000 BE / 0x0001 LE, what Fast DDS uses),
to 4 in plain XCDR2 (ids 0x0006 BE / 0x0007 LE). A string is a ``uint32`` length that
counts its terminating NUL, then the bytes. ``std_msgs/Header`` is ``int32 sec,
uint32 nanosec, string frame_id``.

Any other representation raises :class:`CdrError`; :func:`odometry_fields` then falls
back to ``rclpy.serialization.deserialize_message``. The tests compare every reader
with ``rclpy.serialization`` round trips.
"""

from __future__ import annotations

import struct

_LE = {"head": struct.Struct("<iiI"), "u32": struct.Struct("<I")}
_BE = {"head": struct.Struct(">iiI"), "u32": struct.Struct(">I")}
#: representation id -> (byte order tables, struct prefix, alignment of 8-byte types)
_KINDS = {0x0000: (_BE, ">", 8), 0x0001: (_LE, "<", 8),
          0x0006: (_BE, ">", 4), 0x0007: (_LE, "<", 4)}
_DOUBLES: dict[tuple[str, int], struct.Struct] = {}

#: A stamped message as plain values: (stamp seconds, frame_id, the float64 fields read).
Stamped = tuple[float, str, tuple[float, ...]]


class CdrError(ValueError):
    """A buffer this reader does not handle (representation, truncation, encoding)."""


def _doubles(prefix: str, n: int) -> struct.Struct:
    s = _DOUBLES.get((prefix, n))
    if s is None:
        s = _DOUBLES[(prefix, n)] = struct.Struct(f"{prefix}{n}d")
    return s


def read_stamped(buf, runs: tuple[tuple[int, int], ...],
                 strings_after_header: int = 0) -> Stamped:
    """Header stamp, frame_id and float64 fields of a serialized stamped message.

    Parameters
    ----------
    buf : bytes-like
        The serialized message (encapsulation header first), as a ``raw=True``
        subscription delivers it.
    runs : ((first, count), ...)
        Which of the float64 values that follow the header (and the strings) to read:
        ``count`` values from index ``first`` of that float64 sequence, for each run
        (Odometry: ``((0, 7), (43, 3))``, the pose and the linear velocity, jumping over
        the pose covariance).
    strings_after_header : int
        Strings between the header and the first float64 (Odometry: child_frame_id).

    Returns
    -------
    (stamp, frame_id, values)
        ``stamp`` in seconds (``sec + nanosec * 1e-9``, as ``common.stamp_seconds``),
        ``values`` the floats of every run, in order.

    Raises
    ------
    CdrError
        An unknown representation, a truncated buffer or a frame_id that is not UTF-8.
    """
    try:
        kind = _KINDS[(buf[0] << 8) | buf[1]]
    except (KeyError, IndexError, TypeError):
        raise CdrError(f"CDR representation {bytes(buf[:2]).hex()!r} not handled") from None
    tables, prefix, align8 = kind
    try:
        sec, nanosec, length = tables["head"].unpack_from(buf, 4)
        # offsets are absolute; alignment is relative to the data start (offset 4)
        off = 16 + length
        frame = bytes(buf[16:off - 1]).decode("utf-8") if length else ""
        u32 = tables["u32"]
        for _ in range(strings_after_header):
            off = 4 + ((off - 4 + 3) & ~3)
            (length,) = u32.unpack_from(buf, off)
            off += 4 + length
        off = 4 + ((off - 4 + align8 - 1) & ~(align8 - 1))
        if len(runs) == 1:
            first, count = runs[0]
            values = _doubles(prefix, count).unpack_from(buf, off + 8 * first)
        else:
            values = ()
            for first, count in runs:
                values += _doubles(prefix, count).unpack_from(buf, off + 8 * first)
    except struct.error as e:
        raise CdrError(f"truncated CDR buffer of {len(buf)} bytes ({e})") from None
    except UnicodeDecodeError:
        raise CdrError("frame_id is not UTF-8") from None
    return sec + nanosec * 1e-9, frame, values


# Odometry's float64 sequence: pose.position (0-2), pose.orientation (3-6),
# pose.covariance (7-42), twist.linear (43-45), twist.angular (46-48), twist.covariance.
ODOMETRY_RUNS = ((0, 7), (43, 3))


def odometry_fields(msg) -> tuple[float, str, tuple[float, float, float],
                                  tuple[float, float, float, float],
                                  tuple[float, float, float]]:
    """(stamp seconds, frame_id, position, quaternion xyzw, linear velocity) of an
    Odometry: a ``nav_msgs/Odometry`` object or its serialized bytes (``raw=True``)."""
    if isinstance(msg, (bytes, bytearray, memoryview)):
        try:
            stamp, frame, v = read_stamped(msg, ODOMETRY_RUNS, 1)
        except CdrError:
            from nav_msgs.msg import Odometry
            from rclpy.serialization import deserialize_message

            return odometry_fields(deserialize_message(bytes(msg), Odometry))
        return stamp, frame, (v[0], v[1], v[2]), (v[3], v[4], v[5], v[6]), (v[7], v[8], v[9])
    h, p = msg.header, msg.pose.pose
    pp, q, lv = p.position, p.orientation, msg.twist.twist.linear
    return (h.stamp.sec + h.stamp.nanosec * 1e-9, h.frame_id, (pp.x, pp.y, pp.z),
            (q.x, q.y, q.z, q.w), (lv.x, lv.y, lv.z))
