"""One UAV's view of the target's motion for the feed-forward: the own filter fused with the
peers' (F1)-(F2), the acceleration (FF4) (docs/laws.md). World frame (ENU), metres, seconds."""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

from .accel_kalman import ConstantAccelerationKF
from .fusion import FusionLimits, Predictions, TargetEstimate, TargetFusion

Vec2 = tuple[float, float]
Vec3 = tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class SharedTargetSettings:
    """What the shared estimate uses (the ``feed_forward`` block and the target gate)."""

    jerk_std: float  # m/s^2.5
    measurement_std: float  # m
    limits: FusionLimits
    accel_time: float  # tau of (FF4), s (0: no acceleration)
    max_accel: float  # m/s^2
    shared: bool  # fuse the peers' estimates (else the own alone)


class TargetMotion(NamedTuple):
    """The motion at one tick: the fused estimate, horizontal ``v_T`` (m/s), ``a_T`` (m/s^2)."""

    fused: TargetEstimate
    velocity: Vec2
    accel: Vec2


class SharedTarget:
    """The own filter, the fusion and the acceleration of one UAV, tick by tick."""

    def __init__(self, rejected: Counter[str]) -> None:
        self.fusion = TargetFusion(rejected)
        self.kf: ConstantAccelerationKF | None = None
        self.stamp: float | None = None
        self.updated = False  # the last image was new: the own estimate to share
        self._own: TargetEstimate | None = None  # own()'s, until the filter changes
        self.v: Vec2 | None = None  # (FF4): the last fused velocity, m/s, and its time, s
        self.t = 0.0
        self.a: Vec2 = (0.0, 0.0)

    def observe(self, estimate: Vec3, stamp: float, keys: SharedTargetSettings) -> None:
        """An accepted own estimate (metres, world) of the image stamped ``stamp`` (s)."""
        kf = self.kf
        if kf is None or (kf.q, kf.r) != (keys.jerk_std ** 2, keys.measurement_std ** 2):
            kf = self.kf = ConstantAccelerationKF(3, keys.jerk_std, keys.measurement_std)
            self.stamp = None
        self.updated = self.stamp is None or stamp > self.stamp
        if not self.updated:
            return  # that image was taken already
        self._own = None
        if self.stamp is not None:
            kf.predict(stamp - self.stamp)
        self.stamp = stamp
        kf.update(estimate)

    def own(self, source: int) -> TargetEstimate | None:
        """The own filter's estimate, stamped with its last image; None before the first."""
        kf, t, e = self.kf, self.stamp, self._own
        if kf is None or t is None:
            return None
        if e is None or e.source != source:
            p, v = kf.position, kf.velocity
            e = self._own = TargetEstimate(source, t, (p[0], p[1], p[2]), (v[0], v[1], v[2]),
                                           kf.position_variance, kf.velocity_variance)
        return e

    def motion(self, peers: Sequence[TargetEstimate], t: float, keys: SharedTargetSettings,
               source: int, predictions: Predictions | None = None) -> TargetMotion | None:
        """The target's motion at ``t`` (s), (F1)-(F2) and (FF4); None when nothing is usable
        (``predictions``: see :class:`TargetFusion`)."""
        own = self.own(source)
        if own is not None and t - own.stamp > keys.limits.max_age:
            own = None
        fused = self.fusion(own, peers if keys.shared else (), t, keys.limits, source, predictions)
        if fused is None:
            self.v, self.a = None, (0.0, 0.0)
            return None
        v_t = (fused.velocity[0], fused.velocity[1])
        return TargetMotion(fused, v_t, self._accel(v_t, t, keys.accel_time, keys.max_accel))

    def _accel(self, v_t: Vec2, t: float, tau: float, a_max: float) -> Vec2:
        """(FF4): ``a_T`` (m/s^2) after the fused velocity ``v_t`` (m/s) at ``t`` (s)."""
        dt = t - self.t
        if tau <= 0.0:
            self.a = (0.0, 0.0)
        elif self.v is not None and dt > 0.0:
            k = min(1.0, dt / tau)
            ax = self.a[0] + k * ((v_t[0] - self.v[0]) / dt - self.a[0])  # (FF4)
            ay = self.a[1] + k * ((v_t[1] - self.v[1]) / dt - self.a[1])  # (FF4)
            n = math.hypot(ax, ay)
            self.a = (ax, ay) if n <= a_max else (ax * a_max / n, ay * a_max / n)
        self.v, self.t = v_t, t
        return self.a
