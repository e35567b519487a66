"""Velocity setting (8)-(11), (32), agreement (12)-(13), candidate point (14)/(23); world, m/s."""

from __future__ import annotations

import math
from collections import deque


class ThrustHistory:
    """The last ``tau_a`` + 1 world-frame thrusts (tau_a in samples), for (8)-(9)."""

    def __init__(self, tau_a: int) -> None:
        if tau_a < 1:
            raise ValueError(f"tau_a = {tau_a}: must be >= 1")
        self.tau_a = tau_a
        self._abs: deque[tuple[float, float]] = deque(maxlen=tau_a + 1)

    def push(self, ax_w: float, ay_w: float) -> tuple[float, float]:
        """Store a^W[k], return (a_dot_x, a_dot_y) of (8)-(9); a missing a^W[k - tau_a] is 0."""
        self._abs.append((abs(ax_w), abs(ay_w)))
        old = self._abs[0] if len(self._abs) == self.tau_a + 1 else (0.0, 0.0)
        # (8) a_dot_x = |a_x^W(k)| - |a_x^W(k - tau_a)| ; (9) the same for y
        return self._abs[-1][0] - old[0], self._abs[-1][1] - old[1]

    def reset(self) -> None:
        """Forget the history."""
        self._abs.clear()


def candidate_velocity(a_w: tuple[float, float], a_dot: tuple[float, float],
                       v_prev: tuple[float, float], alpha: float) -> tuple[float, float]:
    """Candidate velocity v' of (10)-(11); a^W[k] world, in [-1, 1]; alpha m/s per unit."""
    # (10)-(11) v'_x = alpha a_x^W + v_x[k-1] if a_dot_x > 0, else v_x[k-1]; the same for y
    vx = alpha * a_w[0] + v_prev[0] if a_dot[0] > 0.0 else v_prev[0]
    vy = alpha * a_w[1] + v_prev[1] if a_dot[1] > 0.0 else v_prev[1]
    return vx, vy


def relaxed_velocity(v_cand: tuple[float, float], a_w: tuple[float, float],
                     a_dot: tuple[float, float], alpha: float, rate: float,
                     dt: float) -> tuple[float, float]:
    """An extension of (10)-(11): a held v relaxes to ``alpha a^W`` at ``rate`` (1/s; 0: as
    printed), so that a ring brakes when the target stops (docs/laws.md)."""
    if rate <= 0.0:
        return v_cand
    k = min(1.0, rate * dt)
    vx = v_cand[0] + k * (alpha * a_w[0] - v_cand[0]) if a_dot[0] <= 0.0 else v_cand[0]
    vy = v_cand[1] + k * (alpha * a_w[1] - v_cand[1]) if a_dot[1] <= 0.0 else v_cand[1]
    return vx, vy


def limit_speed(v: tuple[float, float], v_max: float) -> tuple[float, float]:
    """Anti-windup (32), applied to the velocity's magnitude (not only to positive parts)."""
    s = math.hypot(v[0], v[1])
    if s <= v_max:
        return v
    # (32) v'' = v_max (along v) when |v'| >= v_max
    k = v_max / s
    return v[0] * k, v[1] * k


def agree_velocity(v_left: tuple[float, float] | None, v_right: tuple[float, float] | None,
                   v_own: tuple[float, float] | None) -> tuple[float, float] | None:
    """Velocity agreement (12)-(13) of v'_L, v'_R and the own v'; None: nobody sees the target."""
    if v_left is not None and v_right is not None:
        # (12) v = (v'_L + v'_R) / 2
        return 0.5 * (v_left[0] + v_right[0]), 0.5 * (v_left[1] + v_right[1])
    if v_left is not None:
        return v_left  # (13)
    if v_right is not None:
        return v_right  # (13)
    return v_own  # under (13): only this UAV sees the target


def candidate_point(v: tuple[float, float] | None, dt: float) -> tuple[float, float]:
    """The candidate point x_g^c of (14)/(23) (m, relative, world axes); (0, 0) without ``v``."""
    if v is None:
        return 0.0, 0.0
    # (14)/(23) x_g^c = x + v^W[k] Delta_k, relative to the UAV
    return v[0] * dt, v[1] * dt
