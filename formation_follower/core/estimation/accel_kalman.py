"""Constant-acceleration Kalman filter (white jerk), the feed-forward's own estimate: its velocity
does not lag a steadily accelerating target. One 3 x 3 covariance block shared by the axes."""

from __future__ import annotations

import math
from collections.abc import Sequence
from operator import itemgetter

from ..checks import positive


class ConstantAccelerationKF:
    """Constant-acceleration filter; stds in m/s^2.5 (jerk), m, m/s, m/s^2 (prior mean 0)."""

    __slots__ = ("dim", "q", "r", "init", "x", "P", "initialised")

    def __init__(self, dim: int = 3, jerk_std: float = 2.0, meas_std: float = 0.2,
                 init_vel_std: float = 10.0, init_acc_std: float = 3.0) -> None:
        self.dim = dim
        self.q = positive("Kalman jerk_std", jerk_std) ** 2
        self.r = positive("Kalman meas_std", meas_std) ** 2
        self.init = (positive("Kalman init_vel_std", init_vel_std) ** 2,
                     positive("Kalman init_acc_std", init_acc_std) ** 2)
        self.x: list[list[float]] = []  # per axis [p, v, a]
        self.P = (0.0,) * 6  # (pp, pv, pa, vv, va, aa)
        self.initialised = False

    @property
    def position(self) -> tuple[float, ...]:
        """Estimated position, metres."""
        return tuple(map(itemgetter(0), self.x))

    @property
    def velocity(self) -> tuple[float, ...]:
        """Estimated velocity, m/s."""
        return tuple(map(itemgetter(1), self.x))

    @property
    def acceleration(self) -> tuple[float, ...]:
        """Estimated acceleration, m/s^2."""
        return tuple(map(itemgetter(2), self.x))

    @property
    def position_variance(self) -> float:
        """Variance of each position component, m^2."""
        return self.P[0]

    @property
    def velocity_variance(self) -> float:
        """Variance of each velocity component, (m/s)^2."""
        return self.P[3]

    def predict(self, dt: float) -> None:
        """Propagate by ``dt`` >= 0 seconds (no-op before the first measurement)."""
        if not self.initialised or dt <= 0.0:
            return
        h = 0.5 * dt * dt
        self.x = [[p + v * dt + a * h, v + a * dt, a] for p, v, a in self.x]
        pp, pv, pa, vv, va, aa = self.P
        # P = F P F^T + Q, F = [[1, dt, dt^2/2], [0, 1, dt], [0, 0, 1]]
        fpa, fva = pa + dt * va + h * aa, va + dt * aa
        fpv = pv + dt * vv + h * va
        fpp = pp + dt * pv + h * pa + dt * fpv + h * fpa
        fvv = vv + dt * va + dt * fva
        q = self.q
        # Q of the white jerk: q [[dt^5/20, dt^4/8, dt^3/6], [., dt^3/3, dt^2/2], [., ., dt]]
        self.P = (fpp + q * dt ** 5 / 20.0, fpv + dt * fpa + q * dt ** 4 / 8.0,
                  fpa + q * dt ** 3 / 6.0, fvv + q * dt ** 3 / 3.0, fva + q * dt * dt / 2.0,
                  aa + q * dt)

    def update(self, z: Sequence[float]) -> None:
        """Correct with a position measurement ``z`` (metres); the first one initialises."""
        if len(z) != self.dim or not all(map(math.isfinite, z)):
            raise ValueError(f"Kalman measurement {tuple(z)!r}: expected {self.dim} finite "
                             "numbers")
        if not self.initialised:
            self.x = [[float(c), 0.0, 0.0] for c in z]
            self.P = (self.r, 0.0, 0.0, self.init[0], 0.0, self.init[1])
            self.initialised = True
            return
        pp, pv, pa, vv, va, aa = self.P
        s = pp + self.r  # innovation variance per axis
        kp, kv, ka = pp / s, pv / s, pa / s
        for st, c in zip(self.x, z, strict=True):
            nu = c - st[0]
            st[0] += kp * nu
            st[1] += kv * nu
            st[2] += ka * nu
        # P = (I - K H) P
        self.P = (pp - kp * pp, pv - kp * pv, pa - kp * pa, vv - kv * pv, va - kv * pa,
                  aa - ka * pa)
