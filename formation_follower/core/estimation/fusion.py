"""The formation's shared target estimate: a UAV's own fused with its peers' (F1)-(F2),
taken as independent (each from its own camera; docs/laws.md). Metres, seconds, m/s."""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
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


# An estimate in the information form of (F2): its stamp (s), 1 / P (1/m^2), the position
# over P (1/m), 1 / V (s^2/m^2), the velocity over V (s/m)
Information = tuple[float, float, float, float, float, float, float, float, float]


def information(e: TargetEstimate) -> Information:
    """``e`` in the information form of (F2): the inverse variances, the means weighted by them."""
    wp, wv = 1.0 / e.position_var, 1.0 / e.velocity_var
    (x, y, z), (u, v, w) = e.position, e.velocity
    return e.stamp, wp, wp * x, wp * y, wp * z, wv, wv * u, wv * v, wv * w  # (F2)


def combine_information(infos: Sequence[Information], source: int) -> TargetEstimate:
    """The inverse-variance combination (F2) of estimates of one time in information form
    (:func:`information`), summed in their order, stamped as the first."""
    sp = px = py = pz = sv = vx = vy = vz = 0.0
    for _, wp, wx, wy, wz, wv, wu, wvv, ww in infos:  # (F2), one sum at a time
        sp += wp
        px += wx
        py += wy
        pz += wz
        sv += wv
        vx += wu
        vy += wvv
        vz += ww
    return TargetEstimate(source, infos[0][0], (px / sp, py / sp, pz / sp),
                          (vx / sv, vy / sv, vz / sv), 1.0 / sp, 1.0 / sv)  # (F2)


def combine(estimates: Sequence[TargetEstimate], source: int) -> TargetEstimate:
    """The inverse-variance combination (F2) of estimates of one time, stamped as the first."""
    return combine_information([information(e) for e in estimates], source)


@dataclass(frozen=True, slots=True)
class FusionLimits:
    """Stale after ``max_age`` (s); sigma_a (m/s^2) of (F1); plausible within ``gate`` (m) of
    the reference and up to ``max_speed`` (m/s)."""

    max_age: float
    accel_std: float
    gate: float
    max_speed: float


# an estimate predicted to the time of a fusion, why it is too fast (or ''), its information
Predicted = tuple[TargetEstimate, str, Information]
EMPTY_BOX = (math.inf, -math.inf, math.inf, -math.inf)  # x min, x max, y min, y max (m)


class Predictions:
    """Estimates moved on to one time (:func:`predict`) with :func:`too_fast`'s verdict and
    their :func:`information`, made once for every fusion at that time: a lockstep formation
    ticks together and hears the same estimate objects (its peers a UAV's last published one,
    the UAV its newer own: both kept). Whether they all lie within the gate of each other
    (:meth:`close`) follows from the box around all made at that time."""

    def __init__(self) -> None:
        self.t, self.limits = math.nan, FusionLimits(math.nan, math.nan, math.nan, math.nan)
        # (source, stamp) -> (the estimate heard, (it predicted, why too fast, its information))
        self.made: dict[tuple[int, float], tuple[TargetEstimate, Predicted]] = {}
        self._box = EMPTY_BOX

    def __call__(self, estimates: Sequence[TargetEstimate], t: float,
                 lim: FusionLimits) -> tuple[list[Predicted], list[TargetEstimate]]:
        """Each of ``estimates`` predicted to ``t`` (s), why it is too fast (or ''), and its
        information form; apart, those older than ``lim.max_age`` (stale: not predicted)."""
        # the fusions of one formation hold one limits object each, equal ones
        if t != self.t or (lim is not self.limits and lim != self.limits):
            self.t, self.limits = t, lim
            self.made.clear()
            self._box = EMPTY_BOX
        made, out, stale, max_age = self.made, [], [], lim.max_age
        for e in estimates:
            if t - e.stamp > max_age:
                stale.append(e)
                continue
            key = e.source, e.stamp
            hit = made.get(key)
            # the very object made from: an equal one may differ in the sign of a zero
            if hit is None or hit[0] is not e:
                p = predict(e, t, lim.accel_std)
                hit = made[key] = e, (p, too_fast(p, lim), information(p))
                x, y = p.position[0], p.position[1]
                x0, x1, y0, y1 = self._box  # a NaN compares False: left out
                self._box = (x if x < x0 else x0, x if x > x1 else x1,
                             y if y < y0 else y0, y if y > y1 else y1)
            out.append(hit[1])
        return out, stale

    def close(self) -> bool:
        """Whether every two estimates made for this time are within the gate of each other
        (horizontally): then :func:`off_reference` finds none off, whichever is the reference."""
        x0, x1, y0, y1 = self._box
        # the box's diagonal bounds each pair's distance (the box of all made at this time,
        # replaced ones too); the margin covers hypot's rounding; a NaN, left out of the box,
        # is off no reference either
        return math.hypot(x1 - x0, y1 - y0) <= self.limits.gate * (1.0 - 1e-9)


class TargetFusion:
    """One UAV's fusion, tick by tick; each estimate left out is counted once."""

    def __init__(self, rejected: Counter[str]) -> None:
        self.rejected = rejected
        self.fused: TargetEstimate | None = None  # the reference while the own one is missing
        self.why = ""
        self.kind = ""  # the counter key of that estimate
        self._counted: dict[int, float] = {}  # source -> stamp of the last one counted
        self.predictions = Predictions()

    def __call__(self, own: TargetEstimate | None, peers: Sequence[TargetEstimate], t: float,
                 lim: FusionLimits, source: int,
                 predictions: Predictions | None = None) -> TargetEstimate | None:
        """The fused estimate at ``t`` (s), stamped ``t``; None when no estimate is usable.
        ``predictions``: shared with the fusions of other UAVs hearing the same estimates."""
        self.why = ""
        preds = predictions or self.predictions
        fresh, stale = preds((own, *peers) if own is not None else peers, t, lim)
        for e in stale:
            self._leave_out(e, STALE, f"{t - e.stamp:.2f} s old (max {lim.max_age:g} s)")
        last = self.fused
        gated = True  # whether any may be off the reference
        if fresh and own is not None and fresh[0][0].source == own.source:
            ref = fresh[0][0]
            gated = not preds.close()  # the reference one of them
        elif last is not None and t - last.stamp <= lim.max_age:
            ref = predict(last, t, lim.accel_std)
        else:
            ref = None
        usable = []
        for e, fast, info in fresh:
            why = fast or ("" if ref is None or e is ref or not gated
                           else off_reference(e, ref, lim))
            if why:
                self._leave_out(e, IMPLAUSIBLE, why)
            else:
                usable.append(info)
        self.fused = combine_information(usable, source) if usable else None
        return self.fused

    def _leave_out(self, e: TargetEstimate, key: str, why: str) -> None:
        self.why, self.kind = f"uav{e.source}'s target estimate: {why}", key
        if self._counted.get(e.source) != e.stamp:
            self._counted[e.source] = e.stamp
            self.rejected[key] += 1


def too_fast(e: TargetEstimate, lim: FusionLimits) -> str:
    """Why ``e``'s horizontal speed is not plausible, or ''."""
    speed = math.hypot(e.velocity[0], e.velocity[1])
    if speed > lim.max_speed:
        return f"speed {speed:.1f} m/s above maxTargetSpeed {lim.max_speed:g} m/s"
    return ""


def off_reference(e: TargetEstimate, ref: TargetEstimate, lim: FusionLimits) -> str:
    """Why ``e`` is not plausible beside the reference ``ref`` (same time), or ''."""
    d = math.hypot(e.position[0] - ref.position[0], e.position[1] - ref.position[1])
    if d <= lim.gate:  # within the gate whatever the variances
        return ""
    bound = lim.gate + math.sqrt(CHI2_999[2] * (e.position_var + ref.position_var))
    if d > bound:
        return f"{d:.1f} m from the reference estimate (gate {bound:.1f} m)"
    return ""
