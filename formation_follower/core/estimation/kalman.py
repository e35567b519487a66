"""Constant-velocity Kalman filter with an innovation gate (Bar-Shalom's white-noise
acceleration); decoupled axes share one 2 x 2 covariance block, kept as three floats."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..checks import nonneg, positive
from ..geometry import FloatArray

__all__ = ["CHI2_999", "ConstantVelocityKF", "KalmanSettings"]

# chi-square 99.9 % quantiles by degrees of freedom (gate thresholds)
CHI2_999 = {1: 10.828, 2: 13.816, 3: 16.266}


@dataclass(frozen=True, slots=True)
class KalmanSettings:
    """The settings of a ``ConstantVelocityKF``, validated; standard deviations."""

    dim: int = 3
    accel_std: float = 1.0  # m/s^2, the white acceleration
    meas_std: float = 0.1  # m
    init_pos_std: float | None = None  # m; None: the first measurement's
    init_vel_std: float = 10.0  # m/s, prior mean 0

    def __post_init__(self) -> None:
        dim = self.dim
        if isinstance(dim, bool) or not isinstance(dim, int) or dim < 1:
            raise ValueError(f"Kalman filter dim {dim!r}: must be an integer >= 1")
        pos = self.init_pos_std
        checked = {
            "accel_std": nonneg("Kalman accel_std", self.accel_std),
            "meas_std": positive("Kalman meas_std", self.meas_std),
            "init_pos_std": None if pos is None else positive("Kalman init_pos_std", pos),
            "init_vel_std": positive("Kalman init_vel_std", self.init_vel_std),
        }
        for name, value in checked.items():
            object.__setattr__(self, name, value)


class ConstantVelocityKF:
    """Constant-velocity filter; the first `update` sets p = z, v = 0 (diffuse prior)."""

    __slots__ = ("settings", "dim", "_p", "_v", "_Ppp", "_Ppv", "_Pvv", "initialised")

    def __init__(self, settings: KalmanSettings) -> None:
        self.settings = settings
        self.dim = settings.dim
        self.reset()

    def reset(self) -> None:
        """Forget everything: the next `update` initialises."""
        self._p = [0.0] * self.dim
        self._v = [0.0] * self.dim
        self._Ppp = 0.0
        self._Ppv = 0.0
        self._Pvv = 0.0
        self.initialised = False

    @property
    def position(self) -> tuple[float, ...]:
        """Estimated position, ``dim`` floats, metres (zeros before initialisation)."""
        return tuple(self._p)

    @property
    def velocity(self) -> tuple[float, ...]:
        """Estimated velocity, ``dim`` floats, m/s."""
        return tuple(self._v)

    @property
    def position_variance(self) -> float:
        """Variance of each position component, m^2 (Ppp)."""
        return self._Ppp

    @property
    def covariance(self) -> FloatArray:
        """Full covariance (2 dim, 2 dim) of [p, v] (diagnostics)."""
        return np.kron(np.array([[self._Ppp, self._Ppv], [self._Ppv, self._Pvv]]), np.eye(self.dim))

    def predicted_position(self, dt: float) -> tuple[float, ...]:
        """Position extrapolated by ``dt`` seconds, p + v dt, without changing the state."""
        dt = nonneg("Kalman prediction dt", dt)
        return tuple(p + v * dt for p, v in zip(self._p, self._v, strict=True))

    def predict(self, dt: float) -> None:
        """Propagate the state by ``dt`` >= 0 seconds (no-op before initialisation)."""
        dt = nonneg("Kalman predict dt", dt)
        if not self.initialised or dt == 0.0:
            return
        self._p = [p + v * dt for p, v in zip(self._p, self._v, strict=True)]
        q = self.settings.accel_std * self.settings.accel_std
        Ppp, Ppv, Pvv = self._Ppp, self._Ppv, self._Pvv
        # P = F P F^T + Q, F = [[1, dt], [0, 1]], Q = q [[dt^4/4, dt^3/2], [dt^3/2, dt^2]]
        self._Ppp = Ppp + 2.0 * dt * Ppv + dt * dt * Pvv + q * dt**4 / 4.0
        self._Ppv = Ppv + dt * Pvv + q * dt**3 / 2.0
        self._Pvv = Pvv + q * dt * dt

    def _innovation(self, z: Sequence[float]) -> list[float]:
        if len(z) != self.dim:
            raise ValueError(f"Kalman measurement {tuple(z)!r}: expected {self.dim} components")
        nu = []
        for zj, pj in zip(z, self._p, strict=True):
            zj = float(zj)
            if not math.isfinite(zj):
                raise ValueError(f"Kalman measurement {tuple(z)!r}: not finite")
            nu.append(zj - pj)
        return nu

    def _meas_var(self, meas_std: float | None) -> float:
        s = self.settings.meas_std if meas_std is None else positive("Kalman meas_std", meas_std)
        return s * s

    def nis(self, z: Sequence[float], meas_std: float | None = None) -> float:
        """NIS ``nu^T S^-1 nu`` of ``z`` (m) without updating; 0.0 before initialisation."""
        nu = self._innovation(z)
        r = self._meas_var(meas_std)
        if not self.initialised:
            return 0.0
        S = self._Ppp + r
        return sum(n * n for n in nu) / S

    def gate(self, z: Sequence[float], threshold: float, meas_std: float | None = None) -> bool:
        """True when NIS(z) <= ``threshold`` (chi-square, e.g. ``CHI2_999[3]``)."""
        threshold = positive("Kalman gate threshold", threshold)
        return self.nis(z, meas_std) <= threshold

    def update(self, z: Sequence[float], meas_std: float | None = None) -> float:
        """Correct with a position ``z`` (m; std ``meas_std``, m); returns its NIS (0.0 first)."""
        nu = self._innovation(z)
        r = self._meas_var(meas_std)
        if not self.initialised:
            self._p = [float(zj) for zj in z]
            self._v = [0.0] * self.dim
            init_pos_std = self.settings.init_pos_std
            self._Ppp = r if init_pos_std is None else init_pos_std**2
            self._Ppv = 0.0
            self._Pvv = self.settings.init_vel_std**2
            self.initialised = True
            return 0.0
        Ppp, Ppv, Pvv = self._Ppp, self._Ppv, self._Pvv
        S = Ppp + r  # innovation variance per axis, H P H^T + R
        Kp = Ppp / S  # gain K = P H^T S^-1
        Kv = Ppv / S
        self._p = [p + Kp * n for p, n in zip(self._p, nu, strict=True)]
        self._v = [v + Kv * n for v, n in zip(self._v, nu, strict=True)]
        # P = (I - K H) P, written without cancellation in Ppp, Ppv
        self._Ppp = Ppp * r / S
        self._Ppv = Ppv * r / S
        self._Pvv = Pvv - Ppv * Ppv / S
        return sum(n * n for n in nu) / S
