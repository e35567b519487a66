"""What a follower remembers of the target: the jump gate (a single bad pixel must not become
a setpoint), the optional Kalman filter, the last estimate. World frame (ENU), metres, s."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from math import hypot

from .kalman import ConstantVelocityKF, KalmanSettings

Vec3 = tuple[float, float, float]
TARGET_KF = KalmanSettings(dim=3, accel_std=1.0, meas_std=0.2)  # world frame, metres


@dataclass(frozen=True, slots=True)
class TargetGate:
    """The follower parameters the target memory uses; ``FollowerParams.subset(TargetGate)``."""

    targetGate: float
    maxTargetSpeed: float
    maxOutlierRun: int
    useTargetKalman: bool


class TargetMemory:
    """The target estimates of one UAV over time; gated ones are counted as ``'outlier'``."""

    __slots__ = ("rejected", "last", "last_t", "outlier_run", "kf", "kf_t")

    def __init__(self, rejected: Counter[str]) -> None:
        self.rejected = rejected
        self.last: Vec3 | None = None
        self.last_t: float | None = None
        self.outlier_run = 0
        self.kf: ConstantVelocityKF | None = None
        self.kf_t: float | None = None

    def accept(self, estimate: Vec3, t: float, p: TargetGate) -> Vec3 | None:
        """The estimate to use at time ``t`` (filtered), or None when it is gated out."""
        if self._is_outlier(estimate, t, p):
            return None
        if p.useTargetKalman:
            estimate = self._filter(estimate, t)
        self.last = estimate
        return estimate

    def _is_outlier(self, estimate: Vec3, t: float, p: TargetGate) -> bool:
        """Farther than targetGate + maxTargetSpeed (t - t_last) from the last; taken after
        ``maxOutlierRun`` in a row (the target did move, or the last was wrong)."""
        last, t_last = self.last, self.last_t
        if last is not None and t_last is not None and self.outlier_run < p.maxOutlierRun:
            radius = p.targetGate + p.maxTargetSpeed * max(0.0, t - t_last)
            if hypot(estimate[0] - last[0], estimate[1] - last[1]) > radius:
                self.outlier_run += 1
                self.rejected["outlier"] += 1
                return True
        self.outlier_run = 0
        self.last_t = t
        return False

    def _filter(self, z: Vec3, t: float) -> Vec3:
        """The estimate smoothed by the constant-velocity filter, metres."""
        kf = self.kf
        if kf is None:
            kf = self.kf = ConstantVelocityKF(TARGET_KF)
        if kf.initialised and self.kf_t is not None:
            kf.predict(max(0.0, t - self.kf_t))
        self.kf_t = t
        kf.update(z)
        x, y, z_up = kf.position
        return x, y, z_up
