"""The injected faults of a run and every decision taken on them.

One model for every runner and node: :class:`FaultSpec` (the scenario's ``faults``
block) answers whether the camera is dark at ``t``, when a UAV dies and how long a
message is held; :class:`MessageLoss` whether one received message is lost;
:meth:`FaultSpec.corrupt_detection` whether a detection is lost or replaced by an
outlier; :class:`DelayLine` holds the delayed messages. The generators are seeded here
from the scenario's seed (:func:`camera_seed`, :func:`link_seed`, ...), so the lockstep
simulator and the ROS nodes draw the same numbers in the same order.

Units: seconds (latency, blackout start and duration, kill time), fractions in [0, 1]
(drop and outlier rates), pixels; UAVs are numbered 1..N.
"""

from __future__ import annotations

import math
import random
from collections import deque
from dataclasses import dataclass, field
from typing import Generic, TypeVar

import numpy as np

#: The peer states' loss generator of uav<i> is seeded ``link_seed + this``: apart from
#: the neighbour messages' generator, whose draws stay those of a run without avoidance.
PEER_SEED_OFFSET = 1 << 20

#: ... and that of the shared target estimates (feed-forward) ``link_seed + this``.
ESTIMATE_SEED_OFFSET = 1 << 21

#: A held message is due when the clock is within this of its due time [s] (the clocks
#: count integer nanoseconds).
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
    """A member that lies about its position: UAV ``uav`` reports itself ``offset`` (x, y,
    metres, world frame) from where it is, from ``at`` until ``until`` seconds."""

    uav: int
    at: float
    offset: tuple[float, float]
    until: float = math.inf


@dataclass(frozen=True)
class IntruderSpec:
    """A foreign node (not a member) publishing on ``topic`` from ``at`` until ``until``
    seconds: plausible messages, ``offset`` from the truth (pixels for detections, metres
    or m/s for the rest; ``nodes/intruder_node.py``). ``node``: its fully qualified name."""

    topic: str
    at: float
    until: float
    offset: tuple[float, float] = (200.0, 0.0)
    node: str = "/intruder"


@dataclass(frozen=True)
class FaultSpec:
    """Injected faults.

    Attributes
    ----------
    drop_rate : float
        Fraction of detection and neighbour messages lost, in [0, 1].
    latency : float
        Delay added to every detection and peer state, seconds, >= 0.
    outlier_rate : float
        Fraction of detections replaced by a random pixel, in [0, 1].
    kill : list of (int, float)
        ``(uav, at)``: UAV ``uav`` (1..N) stops publishing at time ``at`` seconds.
    blackout : list of (float, float)
        ``(start, duration)``: no camera sees the target from ``start`` for
        ``duration`` seconds.
    liar : list of LieSpec
        Members that report a false position (simulated by the lockstep runners).
    intruder : list of IntruderSpec
        Foreign publishers (need DDS: started by the multi-process runner).
    """

    drop_rate: float = 0.0
    latency: float = 0.0
    outlier_rate: float = 0.0
    kill: list[tuple[int, float]] = field(default_factory=list)
    blackout: list[tuple[float, float]] = field(default_factory=list)
    liar: list[LieSpec] = field(default_factory=list)
    intruder: list[IntruderSpec] = field(default_factory=list)

    def lie(self, uav: int, t: float) -> tuple[float, float] | None:
        """The offset (x, y, metres) UAV ``uav`` adds to the position it reports at ``t``
        [s], or None while it tells the truth."""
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
        """The fault of one detection: ``(True, None)`` lost, ``(True, pixel)`` an outlier
        (uniform over the ``width`` x ``height`` image), ``(False, None)`` none.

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
    """The simulated loss of one receiver's messages: one draw per message.

    Parameters
    ----------
    rate : float
        Fraction lost, in [0, 1]; 0 draws nothing.
    seed : int
        Seed of its own generator (:func:`link_seed`, :func:`peer_link_seed`).
    """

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
