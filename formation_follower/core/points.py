"""2-D point and pose types of the formation modules, and their argument checks.

``Point`` is an ``(x, y)`` tuple of floats in metres and ``Pose2`` an ``(x, y, yaw)``
tuple (metres, radians about z), in one common frame: the world frame (ENU) or a UAV's
relative frame ``r`` (origin at the UAV, world axes). ``_point`` and ``_positive``
validate the arguments of ``core.formation``, ``core.intersection``,
``core.shape_verification`` and ``core.yaw_rules`` (``ValueError`` naming the argument).
Plain floats and tuples, no numpy: they run on the 25 Hz control path.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

__all__ = ["Point", "Pose2"]

Point = tuple[float, float]
Pose2 = tuple[float, float, float]


def _point(name: str, p: Sequence[float]) -> Point:
    """Return ``p`` as an ``(x, y)`` float tuple; ``ValueError`` if not two finite numbers."""
    try:
        x, y = p
        x = float(x)
        y = float(y)
    except (TypeError, ValueError):
        raise ValueError(f"{name} {p!r}: not a 2-D point (x, y)") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ValueError(f"{name} {p!r}: not finite")
    return x, y


def _positive(name: str, value: float) -> float:
    """Return ``value`` as a float; ``ValueError`` unless finite and > 0."""
    v = float(value)
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError(f"{name} {value!r}: must be finite and > 0")
    return v
