"""The injected faults of a run and every decision on them, one model for runners and nodes.

Seeds derive from the scenario's seed here, so lockstep and ROS nodes draw alike.
Seconds, fractions in [0, 1], pixels; UAVs 1..N.
"""

from __future__ import annotations

import math
import random
from collections import deque
from dataclasses import dataclass, field
from typing import Generic, TypeVar

import numpy as np

#: Peer-state loss seed offset: keeps the neighbour messages' draws those of a run
#: without avoidance.
PEER_SEED_OFFSET = 1 << 20
#: Target-estimate (feed-forward) loss seed offset.
ESTIMATE_SEED_OFFSET = 1 << 21
#: A held message is due within this of its due time [s] (clocks count integer ns).
DUE_TOLERANCE = 1e-9

T = TypeVar("T")


def camera_seed(seed: int, index: int) -> int:
    """Seed of uav<index>'s camera generator (pixel noise, detection faults)."""
    return seed * 1000 + index


def render_seed(camera: int) -> int:
    """Seed of the image renderer's noise, from the camera's seed."""
    return camera + 1


def link_seed(seed: int, index: int) -> int:
    """Seed of the loss of the neighbour messages uav<index> receives."""
    return seed + index


def peer_link_seed(link: int) -> int:
    """Seed of the loss of the peer states a UAV receives, from its :func:`link_seed`."""
    return link + PEER_SEED_OFFSET


def estimate_link_seed(link: int) -> int:
    """Seed of the loss of the target estimates a UAV receives, from its :func:`link_seed`."""
    return link + ESTIMATE_SEED_OFFSET


#: The topics (after ``/uav<i>/``) a scenario's intruder can publish on.
INTRUDER_TOPICS = ("target_detection", "odometry", "formation/peer_state",
                   "formation/predicted_velocity", "formation/target_estimate", "reference")


@dataclass(frozen=True)
class LieSpec:
    """UAV ``uav`` reports itself ``offset`` (x, y m, ENU) off from ``at`` to ``until`` s."""

    uav: int
    at: float
    offset: tuple[float, float]
    until: float = math.inf


@dataclass(frozen=True)
class IntruderSpec:
    """A foreign node publishing on ``topic`` from ``at`` to ``until`` s, ``offset`` off the
    truth (pixels for detections, else m or m/s); ``node``: its fully qualified name."""

    topic: str
    at: float
    until: float
    offset: tuple[float, float] = (200.0, 0.0)
    node: str = "/intruder"


@dataclass(frozen=True)
class FaultSpec:
    """Injected faults (the scenario's ``faults`` block).

    ``latency`` s (detections and peer states); ``kill`` ``(uav, at s)``; ``blackout``
    ``(start, duration)`` s; ``liar`` lockstep only; ``intruder`` multi-process only.
    """

    drop_rate: float = 0.0
    latency: float = 0.0
    outlier_rate: float = 0.0
    kill: list[tuple[int, float]] = field(default_factory=list)
    blackout: list[tuple[float, float]] = field(default_factory=list)
    liar: list[LieSpec] = field(default_factory=list)
    intruder: list[IntruderSpec] = field(default_factory=list)

    def lie(self, uav: int, t: float) -> tuple[float, float] | None:
        """The (x, y) m offset UAV ``uav`` reports at ``t`` s; None while truthful."""
        for s in self.liar:
            if s.uav == uav and s.at <= t < s.until:
                return s.offset
        return None

    def dark(self, t: float) -> bool:
        """True while a blackout span hides the target at time ``t`` [s]."""
        return bool(self.blackout) and any(a <= t < a + d for a, d in self.blackout)

    def kill_time(self, uav: int) -> float:
        """When UAV ``uav`` dies [s]; inf when never (its first kill when listed twice)."""
        return min((at for u, at in self.kill if u == uav), default=math.inf)

    def kill_schedule(self) -> list[tuple[float, int]]:
        """Every kill as ``(at, uav)``, earliest first."""
        return sorted((at, u) for u, at in self.kill)

    def killed(self) -> set[int]:
        """The UAVs that die during the run."""
        return {u for u, _ in self.kill}

    @property
    def corrupts_detections(self) -> bool:
        """True when detections can be lost or replaced by outliers."""
        return bool(self.drop_rate or self.outlier_rate)

    def corrupt_detection(self, rng: np.random.Generator, width: int, height: int
                          ) -> tuple[bool, tuple[float, float] | None]:
        """``(True, None)`` lost, ``(True, pixel)`` an outlier, ``(False, None)`` none.

        Draws four numbers every call, so a fault rate does not shift the other draws.
        """
        drop, outlier = rng.random(2)
        rand_px = rng.random(2)
        if drop < self.drop_rate:
            return True, None
        if outlier < self.outlier_rate:
            return True, (float(rand_px[0] * (width - 1)), float(rand_px[1] * (height - 1)))
        return False, None


class MessageLoss:
    """One receiver's message loss: one draw per message (none at ``rate`` 0)."""

    def __init__(self, rate: float, seed: int) -> None:
        self.rate = rate
        self.rng = random.Random(seed)

    def lost(self) -> bool:
        """Whether the message just received is lost."""
        return self.rate > 0.0 and self.rng.random() < self.rate


class DelayLine(Generic[T]):
    """Messages held for ``delay`` seconds, released in the order they came."""

    def __init__(self, delay: float) -> None:
        self.delay = delay
        self.held: deque[tuple[float, T]] = deque()

    def hold(self, t: float, item: T) -> None:
        """Hold ``item``, received at ``t`` [s], until ``t + delay``."""
        self.held.append((t + self.delay, item))

    def release(self, t: float) -> list[T]:
        """The items due at ``t`` [s], taken off the line."""
        out = []
        held = self.held
        while held and held[0][0] <= t + DUE_TOLERANCE:
            out.append(held.popleft()[1])
        return out
