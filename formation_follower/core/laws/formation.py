"""Formation geometry: the regular polygon (2.1.1) and the ring (2.1.2).

Thesis sections 2.1.1-2.1.6 and 2.2.2-2.2.7, equations (15)-(22), (24), (28)-(30)
and (34), with the decisions of docs/design.md section 6.

Every 2-D point is an ``(x, y)`` tuple of floats in metres, all in one common
frame: either the world frame (ENU) or a UAV's relative frame ``r`` (origin at
the UAV, world axes). Headings are radians about z in the same frame.

Ring order (docs/architecture.md): UAVs 1..N sit counter-clockwise on the
regular N-gon, each facing the centre; uav i's left neighbour is i-1 and its
right neighbour i+1 (cyclic). Functions taking indices use 0-based indices.

These functions run on the 25 Hz control path: plain floats and tuples, no numpy.

Layout: this module holds the polygon (2.1.1) and ring (2.1.2) geometry and the UAVs'
names (the ring neighbours, the peers to avoid); the
intersection rule (15)/(24) and its fall-backs are in ``core.laws.intersection``, the shape
verification (16)-(19), (29)-(30), (34) and its hysteresis in ``core.laws.shape_verification``,
the yaw rules (20)-(22) and the heading change in ``core.laws.yaw_rules``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from ..checks import point, positive
from ..geometry import Pose2, wrap_angle

__all__ = ["circumradius", "peer_names", "polygon_side", "regular_polygon", "ring_names",
           "ring_neighbours"]


# ----------------------------------------------------------------------------- checks


def _count(n: int, minimum: int) -> int:
    """Return ``n``; ``ValueError`` unless an integer >= ``minimum``."""
    if isinstance(n, bool) or not isinstance(n, int) or n < minimum:
        raise ValueError(f"formation size n {n!r}: must be an integer >= {minimum}")
    return n


# ----------------------------------------------------------------------------- polygon


def circumradius(n: int, side: float) -> float:
    """Circumradius of the regular n-gon of side ``side``.

    Parameters
    ----------
    n : int
        Number of vertices (UAVs), >= 2 (n = 2: the two ends of a segment).
    side : float
        Side length a, metres, > 0.

    Returns
    -------
    float
        R = a / (2 sin(pi / n)), metres.
    """
    _count(n, 2)
    a = positive("polygon side", side)
    return a / (2.0 * math.sin(math.pi / n))


def polygon_side(n: int, radius: float) -> float:
    """Side of the regular n-gon of circumradius ``radius`` (inverse of `circumradius`).

    Parameters
    ----------
    n : int
        Number of vertices, >= 2.
    radius : float
        Circumradius R, metres, > 0.

    Returns
    -------
    float
        a = 2 R sin(pi / n), metres.
    """
    _count(n, 2)
    r = positive("polygon radius", radius)
    return 2.0 * r * math.sin(math.pi / n)


def regular_polygon(
    n: int, side: float, centre: Sequence[float] = (0.0, 0.0), phase: float = 0.0
) -> list[Pose2]:
    """Initial formation of thesis 2.1.1: a regular n-gon, every UAV facing the centre.

    UAVs 1..n (list indices 0..n-1) sit counter-clockwise on the circumcircle.
    ``phase`` is the yaw of UAV 1, so UAV 1 sits at ``centre - R (cos phase, sin phase)``
    and faces the centre along ``phase``; UAV k+1 sits 2 pi k / n further
    counter-clockwise. With phase 0 UAV 1 is behind a target moving along +x.

    Small formations (not polygons; documented choices):

    - n = 1: the single follower at distance ``side`` behind the centre
      (``centre - side (cos phase, sin phase)``), yaw ``phase`` (facing it).
    - n = 2: two UAVs on opposite sides of the centre at distance ``side / 2``
      (so ``side`` apart), each facing the centre; this is also what
      `circumradius` (2, side) gives.

    Parameters
    ----------
    n : int
        Number of UAVs, >= 1.
    side : float
        Side a of the polygon (distance between ring neighbours), metres, > 0.
    centre : (float, float)
        Centre of the polygon (the target's start), metres, in the output frame.
    phase : float
        Yaw of UAV 1, radians.

    Returns
    -------
    list of (x, y, yaw)
        One pose per UAV: position in metres and yaw in radians in [-pi, pi),
        in the frame of ``centre``.
    """
    _count(n, 1)
    a = positive("polygon side", side)
    cx, cy = point("polygon centre", centre)
    phase = float(phase)
    if not math.isfinite(phase):
        raise ValueError(f"polygon phase {phase!r}: not finite")
    radius = a if n == 1 else circumradius(n, a)
    poses: list[Pose2] = []
    for k in range(n):
        yaw = phase + 2.0 * math.pi * k / n  # the UAV faces the centre along its yaw
        poses.append((cx - radius * math.cos(yaw), cy - radius * math.sin(yaw), wrap_angle(yaw)))
    return poses


def ring_neighbours(i: int, alive: Sequence[bool]) -> tuple[int | None, int | None]:
    """Nearest live ring neighbours of UAV ``i`` (closes the ring when a UAV is lost).

    The left neighbour is the first live UAV among i-1, i-2, ... and the right
    one the first among i+1, i+2, ... (cyclic, 0-based), as in 2.1.2. UAV ``i``
    itself is never its own neighbour; its own ``alive`` entry is not consulted.
    With exactly one other live UAV j the answer is ``(j, j)`` (it is both the
    left and the right neighbour on a ring of two); `closer_intersection`
    treats the coincident circle centres as the single-neighbour case.

    Parameters
    ----------
    i : int
        Index of the UAV, 0 <= i < len(alive).
    alive : sequence of bool
        ``alive[j]`` is True while UAV j takes part in the formation.

    Returns
    -------
    (left, right) : (int or None, int or None)
        Indices of the neighbours, ``None`` when no other UAV is alive.
    """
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
    """Names of the ring members left (i-1, i-2, ...) and right (i+1, ...) of ``uav<index>``.

    Parameters
    ----------
    index : int
        i, 1-based.
    size : int
        N.
    reach : int
        How many members on each side (the next ones take over a lost neighbour).
    """
    if size < 2:
        return (), ()
    reach = min(reach, size - 1)
    left = tuple(f"uav{(index - 2 - k) % size + 1}" for k in range(reach))
    right = tuple(f"uav{(index + k) % size + 1}" for k in range(reach))
    return left, right


def peer_names(avoidance_peers: str, own_uav: int, size: int) -> tuple[str, ...]:
    """The names of the UAVs to avoid, from the parameter ``avoidancePeers``.

    Parameters
    ----------
    avoidance_peers : str
        Comma-separated names (``uav2``) or indices (``2``); empty: every UAV of the
        formation (``uav1`` .. ``uav<size>``).
    own_uav, size : int
        Own index (never its own peer) and N, formationSize.

    Raises
    ------
    ValueError
        An entry that is neither ``uav<i>`` nor ``<i>``; one line naming it.
    """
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
