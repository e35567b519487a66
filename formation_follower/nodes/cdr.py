"""CDR without rclpy's message objects, for the stamped messages the nodes take and
publish most often.

rclpy's conversions between messages and CDR are most of a node's cost per message
(``scripts/bench_ros_floor.py``). So the hot streams go serialized both ways:

- :mod:`.cdr_read`: subscriptions created with ``raw=True`` hand over the bytes; the
  readers (:func:`odometry_fields`, :func:`point_fields`, :func:`pose_fields`,
  :func:`twist_fields`, :func:`range_fields`) take them, or a message object, and
  read only the fields a node uses; a representation they do not handle falls back to
  ``rclpy.serialization.deserialize_message``.
- :mod:`.cdr_write`: :class:`StampedWriter` packs a message with the node's fixed
  frame ids as rclpy serializes it, and ``publish(bytes)`` sends it as it is.
- :mod:`.cdr_layout`: the layouts (header, strings, fixed-size fields) both use.

The tests compare every reader and writer with ``rclpy.serialization``.
"""

from __future__ import annotations

from .cdr_layout import (
    ENCAPSULATION,
    ODOMETRY,
    ODOMETRY_RUNS,
    POINT_STAMPED,
    POSE_STAMPED,
    RANGE,
    TWIST_STAMPED,
    CdrError,
    Layout,
    Runs,
    stamp_parts,
)
from .cdr_read import (
    SERIALIZED,
    Stamped,
    StampedReader,
    header_stamp,
    message_reader,
    odometry_fields,
    odometry_position,
    point_fields,
    pose_fields,
    range_fields,
    read_stamped,
    twist_fields,
)
from .cdr_write import StampedWriter, odometry_cdr

__all__ = [
    "ENCAPSULATION", "ODOMETRY", "ODOMETRY_RUNS", "POINT_STAMPED", "POSE_STAMPED", "RANGE",
    "SERIALIZED", "TWIST_STAMPED", "CdrError", "Layout", "Runs", "Stamped", "StampedReader",
    "StampedWriter", "header_stamp", "message_reader", "odometry_cdr", "odometry_fields",
    "odometry_position", "point_fields", "pose_fields", "range_fields", "read_stamped",
    "stamp_parts", "twist_fields",
]
