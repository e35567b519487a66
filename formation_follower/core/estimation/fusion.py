"""The formation's shared target estimate: a UAV's own fused with its peers' (F1)-(F2),
taken as independent (each from its own camera; docs/laws.md). Metres, seconds, m/s."""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from operator import mul
from typing import NamedTuple

from .kalman import CHI2_999

Vec3 = tuple[float, float, float]

# counter keys: dropped on arrival, too old at a tick, implausible at a tick
BAD, STALE, IMPLAUSIBLE = "target_estimate", "target_estimate_stale", "target_estimate_implausible"


class TargetEstimate(NamedTuple):
    """uav<``source``>'s estimate at ``stamp`` (s): m, m/s (world), variances per component."""

    source: int
    stamp: float
    position: Vec3
    velocity: Vec3
    position_var: float
    velocity_var: float


def predict(e: TargetEstimate, t: float, accel_std: float) -> TargetEstimate:
    """``e`` moved on to ``t`` (s), variances grown with ``accel_std`` (m/s^2) (F1); never back."""
    dt = t - e.stamp
    if dt <= 0.0:
        return e
    q = accel_std * accel_std
    (px, py, pz), (vx, vy, vz) = e.position, e.velocity
    return TargetEstimate(
        e.source, t, (px + vx * dt, py + vy * dt, pz + vz * dt), e.velocity,
        e.position_var + dt * dt * e.velocity_var + q * dt ** 4 / 4.0,  # (F1)
        e.velocity_var + q * dt * dt)  # (F1)


def combine(estimates: Sequence[TargetEstimate], source: int) -> TargetEstimate:
    """The inverse-variance combination (F2) of estimates of one time, stamped as the first."""
    wp = [1.0 / e.position_var for e in estimates]
    wv = [1.0 / e.velocity_var for e in estimates]
    sp, sv = sum(wp), sum(wv)
    # per axis, every estimate's component times its weight
    px, py, pz = (sum(map(mul, wp, c)) / sp
                  for c in zip(*[e.position for e in estimates], strict=True))  # (F2)
    vx, vy, vz = (sum(map(mul, wv, c)) / sv
                  for c in zip(*[e.velocity for e in estimates], strict=True))  # (F2)
    return TargetEstimate(source, estimates[0].stamp, (px, py, pz), (vx, vy, vz), 1.0 / sp,
                          1.0 / sv)  # (F2)


@dataclass(frozen=True, slots=True)
class FusionLimits:
    """Stale after ``max_age`` (s); sigma_a (m/s^2) of (F1); plausible within ``gate`` (m) of
    the reference and up to ``max_speed`` (m/s)."""

    max_age: float
    accel_std: float
    gate: float
    max_speed: float


class TargetFusion:
    """One UAV's fusion, tick by tick; each estimate left out is counted once."""

    def __init__(self, rejected: Counter[str]) -> None:
        self.rejected = rejected
        self.fused: TargetEstimate | None = None  # the reference while the own one is missing
        self.why = ""
        self.kind = ""  # the counter key of that estimate
        self._counted: dict[int, float] = {}  # source -> stamp of the last one counted

    def __call__(self, own: TargetEstimate | None, peers: Sequence[TargetEstimate], t: float,
                 lim: FusionLimits, source: int) -> TargetEstimate | None:
        """The fused estimate at ``t`` (s), stamped ``t``; None when no estimate is usable."""
        self.why = ""
        fresh = []
        for e in ((own,) if own is not None else ()) + tuple(peers):
            if t - e.stamp > lim.max_age:
                self._leave_out(e, STALE, f"{t - e.stamp:.2f} s old (max {lim.max_age:g} s)")
            else:
                fresh.append(predict(e, t, lim.accel_std))
        last = self.fused
        if fresh and own is not None and fresh[0].source == own.source:
            ref = fresh[0]
        elif last is not None and t - last.stamp <= lim.max_age:
            ref = predict(last, t, lim.accel_std)
        else:
            ref = None
        usable = []
        for e in fresh:
            why = implausible(e, None if e is ref else ref, lim)
            if why:
                self._leave_out(e, IMPLAUSIBLE, why)
            else:
                usable.append(e)
        self.fused = combine(usable, source) if usable else None
        return self.fused

    def _leave_out(self, e: TargetEstimate, key: str, why: str) -> None:
        self.why, self.kind = f"uav{e.source}'s target estimate: {why}", key
        if self._counted.get(e.source) != e.stamp:
            self._counted[e.source] = e.stamp
            self.rejected[key] += 1


def implausible(e: TargetEstimate, ref: TargetEstimate | None, lim: FusionLimits) -> str:
    """Why ``e`` is not a plausible estimate beside ``ref`` (same time), or ''."""
    speed = math.hypot(e.velocity[0], e.velocity[1])
    if speed > lim.max_speed:
        return f"speed {speed:.1f} m/s above maxTargetSpeed {lim.max_speed:g} m/s"
    if ref is None:
        return ""
    d = math.dist(e.position[:2], ref.position[:2])
    bound = lim.gate + math.sqrt(CHI2_999[2] * (e.position_var + ref.position_var))
    if d > bound:
        return f"{d:.1f} m from the reference estimate (gate {bound:.1f} m)"
    return ""
