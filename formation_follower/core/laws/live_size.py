"""The live formation size N_live and the ring's sides and radius after a loss
(``liveFormationSize``, ``liveRingSpacing``, ``liveRingRadius``). Seconds, metres."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

from ..avoidance.voronoi import PeerState
from .formation import circumradius

Vec2 = tuple[float, float]

__all__ = ["RingSize", "centre_distance", "formation_size", "live_size", "on_ring", "ring_radius",
           "ring_sides"]


@dataclass(frozen=True, slots=True)
class RingSize:
    """The follower parameters of this module (``FollowerParams.subset(RingSize)``)."""

    formationSize: int
    defaultDistance: float
    leftDistance: float
    rightDistance: float
    liveFormationSize: bool
    liveRingSpacing: bool
    liveRingRadius: bool
    delayThreshold: float


def live_size(size: int, own: int, peers: Iterable[PeerState], now: float,
              timeout: float) -> int:
    """N_live in [1, size]: ``size`` less the peers whose newest state is ``timeout`` s old."""
    lost = sum(1 for s in peers
               if s.uav != own and 1 <= s.uav <= size and now - s.stamp > timeout)
    return max(1, size - lost)


def formation_size(params: RingSize, own: int, peers: Iterable[PeerState], now: float) -> int:
    """N_live when ``liveFormationSize`` or ``liveRingSpacing`` needs it, else N."""
    if not (params.liveFormationSize or params.liveRingSpacing or params.liveRingRadius):
        return params.formationSize
    return live_size(params.formationSize, own, peers, now, params.delayThreshold)


def centre_distance(n: int, side: float, live: bool) -> float:
    """Distance (m) to the formation centre: the circumradius for n >= 3 (n = 2 if ``live``)."""
    if n >= 3 or (live and n == 2):
        return circumradius(n, side)
    return side


def ring_sides(params: RingSize, n_live: int) -> tuple[float, float]:
    """d_L, d_R of (15)-(19) this tick, metres: with ``liveRingSpacing``, N >= 3 and
    2 <= N_live < N both 2 R_N sin(pi / N_live); else as given (0: ``defaultDistance``)."""
    n = params.formationSize
    if not params.liveRingSpacing or n < 3 or not 2 <= n_live < n:
        return (params.leftDistance or params.defaultDistance,
                params.rightDistance or params.defaultDistance)
    side = 2.0 * circumradius(n, params.defaultDistance) * math.sin(math.pi / n_live)
    return side, side


def ring_radius(params: RingSize, n_live: int) -> float | None:
    """R_N (m), the radius the survivors of a loss re-form on with ``liveRingRadius``, N >= 3
    and 2 <= N_live < N; else None."""
    n = params.formationSize
    if not params.liveRingRadius or n < 3 or not 2 <= n_live < n:
        return None
    return circumradius(n, params.defaultDistance)


def on_ring(point: Vec2, target: Vec2, radius: float) -> Vec2:
    """``point`` moved along the ray from ``target`` onto the circle of ``radius`` about it
    (relative, m); ``point`` itself when it is at the target."""
    dx, dy = point[0] - target[0], point[1] - target[1]
    d = math.hypot(dx, dy)
    if d == 0.0:
        return point
    k = radius / d
    return target[0] + k * dx, target[1] + k * dy
