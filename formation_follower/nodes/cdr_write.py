"""Writers of the stamped messages the nodes publish, as rclpy serializes them.

``publisher.publish(bytes)`` sends pre-serialized CDR: about 2.4 us against 4.5-9 us
for ``publish(msg)`` plus 4-8 us to build and fill the message object
(``scripts/bench_ros_floor.py``). A :class:`StampedWriter` packs a message with one
precompiled ``struct.Struct``: little-endian plain CDR (encapsulation ``00 01 00 00``,
what rclpy writes), the frame ids fixed per writer (the nodes' are), the fields not
given zero. The bytes are ``rclpy.serialization.serialize_message``'s of the same
message but for the alignment padding, which rclpy leaves unset and which is zero here
(the tests compare them byte for byte with the padding masked).
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from functools import lru_cache

from .cdr_layout import (
    ENCAPSULATION,
    NS,
    ODOMETRY,
    ODOMETRY_RUNS,
    CdrError,
    Layout,
    Runs,
    stamp_parts,
)


@lru_cache(maxsize=256)
def _compiled(fmt: str) -> struct.Struct:
    return struct.Struct(fmt)


class StampedWriter:
    """Serializes one layout with fixed strings (little-endian plain CDR).

    Parameters
    ----------
    layout : Layout
        The message's layout (``cdr_layout.ODOMETRY``, ``POINT_STAMPED``, ...).
    written : Runs
        The fields each call gives, ``(first, count)`` runs in ascending order; the
        other fields are zero (+0.0, as a new rclpy message has them).
    *strings : str
        ``header.frame_id``, then the layout's other strings (Odometry:
        ``child_frame_id``).

    Examples
    --------
    >>> from formation_follower.nodes.cdr_layout import POINT_STAMPED
    >>> pack = StampedWriter(POINT_STAMPED, ((0, 2),), "uav1/camera")  # x, y; z = 0
    >>> len(pack(12.5, 412.5, 233.25))
    48
    """

    def __init__(self, layout: Layout, written: Runs, *strings: str) -> None:
        encoded = [s.encode("utf-8") + b"\x00" for s in strings]
        self.layout, self.written = layout, written
        self.count = sum(count for _, count in written)  # values per call
        self.struct = _compiled("<4s" + layout.format(tuple(len(e) for e in encoded),
                                                      written))
        self._strings = tuple(x for e in encoded for x in (len(e), e))

    def __call__(self, t: float, *values: float) -> bytes:
        """The serialized message stamped ``t`` (seconds, rounded to ns as
        ``common.time_msg``) with the written fields ``values``, in field order.

        Raises
        ------
        ValueError
            A negative or NaN stamp (as ``rclpy.time.Time``).
        CdrError
            As :meth:`at`.
        """
        ns = int(round(t * 1e9))  # cdr_layout.stamp_parts, inlined: a third of the call
        if ns < 0:
            stamp_parts(t)  # raises
        try:
            return self.struct.pack(ENCAPSULATION, ns // NS, ns % NS, *self._strings,
                                    *values)
        except (struct.error, OverflowError):
            return self.at(ns // NS, ns % NS, *values)  # raises the CdrError

    def at(self, sec: int, nanosec: int, *values: float) -> bytes:
        """The serialized message stamped (``sec``, ``nanosec``) with ``values``.

        Raises
        ------
        CdrError
            The wrong number of values, a value that does not fit its field (a stamp
            beyond int32 seconds, a float32 beyond its range, a uint8 beyond 255) or one
            that is not a number.
        """
        try:
            return self.struct.pack(ENCAPSULATION, sec, nanosec, *self._strings, *values)
        except (struct.error, OverflowError) as e:
            raise CdrError(f"{self.layout.typename}: cannot pack {len(values)} values "
                           f"(expected {self.count}): {e}") from None


@lru_cache(maxsize=64)
def _odometry_writer(frame: str, child: str) -> StampedWriter:
    return StampedWriter(ODOMETRY, ODOMETRY_RUNS, frame, child)


def odometry_cdr(t: float, frame: str, child: str, pos: Sequence[float],
                 quat: Sequence[float], vel: Sequence[float]) -> bytes:
    """The serialized ``nav_msgs/Odometry`` that ``common.fill_odometry`` fills.

    Parameters
    ----------
    t : float
        Stamp [s].
    frame, child : str
        ``header.frame_id`` (world) and ``child_frame_id`` (body).
    pos, quat, vel : sequence of float
        Position [m], orientation (xyzw) and linear velocity [m/s], in ``frame``;
        covariances and the angular velocity are zero.

    Returns
    -------
    bytes
        What ``serialize_message(fill_odometry(Odometry(), t, frame, child, pos, quat,
        vel))`` gives, but for the (here zero) alignment padding.
    """
    return _odometry_writer(frame, child)(t, *pos, *quat, *vel)
