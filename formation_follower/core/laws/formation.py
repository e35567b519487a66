"""The formation polygon (thesis figure 1), the ring's neighbours and the UAVs' names.
Points (x, y) metres, headings radians; 0-based indices; ring order: docs/architecture.md."""

from __future__ import annotations

import math
from collections.abc import Sequence

from ..checks import point, positive
from ..geometry import Pose2, wrap_angle

__all__ = ["circumradius", "peer_names", "polygon_side", "regular_polygon", "ring_names",
           "ring_neighbours"]


def _count(n: int, minimum: int) -> int:
    """Return ``n``; ``ValueError`` unless an integer >= ``minimum``."""
    if isinstance(n, bool) or not isinstance(n, int) or n < minimum:
        raise ValueError(f"formation size n {n!r}: must be an integer >= {minimum}")
    return n


def circumradius(n: int, side: float) -> float:
    """The circumradius side / (2 sin(pi / n)) of the regular n-gon, n >= 2, metres."""
    _count(n, 2)
    a = positive("polygon side", side)
    return a / (2.0 * math.sin(math.pi / n))


def polygon_side(n: int, radius: float) -> float:
    """The side 2 radius sin(pi / n) of the regular n-gon, n >= 2, metres."""
    _count(n, 2)
    r = positive("polygon radius", radius)
    return 2.0 * r * math.sin(math.pi / n)


def regular_polygon(
    n: int, side: float, centre: Sequence[float] = (0.0, 0.0), phase: float = 0.0
) -> list[Pose2]:
    """Thesis figure 1's formation: (x, y, yaw) of UAVs 1..n ccw on the n-gon of ``side``
    around ``centre``, each facing it; UAV 1 at yaw ``phase`` (0: behind a target along +x)."""
    _count(n, 1)
    a = positive("polygon side", side)
    cx, cy = point("polygon centre", centre)
    phase = float(phase)
    if not math.isfinite(phase):
        raise ValueError(f"polygon phase {phase!r}: not finite")
    radius = a if n == 1 else circumradius(n, a)
    poses: list[Pose2] = []
    for k in range(n):
        yaw = phase + 2.0 * math.pi * k / n
        poses.append((cx - radius * math.cos(yaw), cy - radius * math.sin(yaw), wrap_angle(yaw)))
    return poses


def ring_neighbours(i: int, alive: Sequence[bool]) -> tuple[int | None, int | None]:
    """The nearest live UAVs among i-1, i-2, ... and i+1, i+2, ... (cyclic): the ring
    closes over a lost UAV. One other live UAV j gives (j, j); none, (None, None)."""
    n = len(alive)
    if isinstance(i, bool) or not isinstance(i, int) or not 0 <= i < n:
        raise ValueError(f"UAV index {i!r}: must be an integer in [0, {n})")
    left = right = None
    for step in range(1, n):
        j = (i - step) % n
        if alive[j]:
            left = j
            break
    for step in range(1, n):
        j = (i + step) % n
        if alive[j]:
            right = j
            break
    return left, right


def ring_names(index: int, size: int, reach: int = 2) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """Names of the ``reach`` ring members left and right of ``uav<index>`` (1-based)."""
    if size < 2:
        return (), ()
    reach = min(reach, size - 1)
    left = tuple(f"uav{(index - 2 - k) % size + 1}" for k in range(reach))
    right = tuple(f"uav{(index + k) % size + 1}" for k in range(reach))
    return left, right


def peer_names(avoidance_peers: str, own_uav: int, size: int) -> tuple[str, ...]:
    """The UAVs to avoid from ``avoidancePeers`` (comma-separated ``uav2`` or ``2``; empty:
    all of the formation), without ``own_uav``; ValueError naming a bad entry."""
    if not avoidance_peers.strip():
        return tuple(f"uav{i}" for i in range(1, size + 1) if i != own_uav)
    out = []
    for part in (s.strip() for s in avoidance_peers.split(",")):
        if not part:
            continue
        digits = part.removeprefix("uav")
        if not digits.isdigit():
            raise ValueError(f"avoidancePeers entry {part!r}: not uav<i> or <i>")
        if int(digits) != own_uav:
            out.append(f"uav{int(digits)}")
    return tuple(dict.fromkeys(out))
