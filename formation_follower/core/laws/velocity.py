"""Individual velocity setting and formation velocity agreement (thesis 2.1.4, 2.1.5, 2.2.5).

All velocities are horizontal (x, y) tuples in the world frame, m/s.
"""

from __future__ import annotations

import math
from collections import deque


class ThrustHistory:
    """The last ``tau_a`` + 1 world-frame thrusts, for the derivative of (8)-(9).

    Parameters
    ----------
    tau_a : int
        tau_a of (8)-(9), samples (>= 1).
    """

    def __init__(self, tau_a: int) -> None:
        if tau_a < 1:
            raise ValueError(f"tau_a = {tau_a}: must be >= 1")
        self.tau_a = tau_a
        self._abs: deque[tuple[float, float]] = deque(maxlen=tau_a + 1)

    def push(self, ax_w: float, ay_w: float) -> tuple[float, float]:
        """Store a^W[k] and return the derivative (a_dot_x, a_dot_y) of (8)-(9).

        Before tau_a samples exist the missing a^W[k - tau_a] counts as zero.
        """
        self._abs.append((abs(ax_w), abs(ay_w)))
        old = self._abs[0] if len(self._abs) == self.tau_a + 1 else (0.0, 0.0)
        # (8) a_dot_x = |a_x^W(k)| - |a_x^W(k - tau_a)| ; (9) the same for y
        return self._abs[-1][0] - old[0], self._abs[-1][1] - old[1]

    def reset(self) -> None:
        """Forget the history."""
        self._abs.clear()


def candidate_velocity(a_w: tuple[float, float], a_dot: tuple[float, float],
                       v_prev: tuple[float, float], alpha: float) -> tuple[float, float]:
    """Candidate velocity v' of (10)-(11).

    Parameters
    ----------
    a_w : (float, float)
        Thrust a^W[k], world frame, in [-1, 1] per axis.
    a_dot : (float, float)
        Its derivative of (8)-(9).
    v_prev : (float, float)
        v^W[k-1], the agreed velocity of the previous tick, m/s.
    alpha : float
        alpha, m/s per unit of thrust.
    """
    # (10) v'_x = alpha a_x^W + v_x[k-1] if a_dot_x > 0, else v_x[k-1]
    vx = alpha * a_w[0] + v_prev[0] if a_dot[0] > 0.0 else v_prev[0]
    # (11) the same for y
    vy = alpha * a_w[1] + v_prev[1] if a_dot[1] > 0.0 else v_prev[1]
    return vx, vy


def relaxed_velocity(v_cand: tuple[float, float], a_w: tuple[float, float],
                     a_dot: tuple[float, float], alpha: float, rate: float,
                     dt: float) -> tuple[float, float]:
    """Extension of (10)-(11), not in the thesis: the held velocity relaxes to alpha a.

    Where (10)-(11) hold v (a_dot <= 0 on that axis) the candidate moves the fraction
    ``min(1, rate dt)`` of the way from ``v_cand`` to ``alpha a^W``: v_x' = v_x +
    min(1, rate dt) (alpha a_x^W - v_x). As printed the velocity wound up while the thrust
    grew is held for as long as the thrust shrinks or stays constant, so a ring flies on
    past a target that stops, and a thrust that stays large (the target near the image
    edge) never moves it (docs/design.md section 7); relaxed, v tends to what the current
    thrust asks (zero at zero error). Axes whose thrust grows (a_dot > 0) keep (10)-(11).

    Parameters
    ----------
    v_cand : (float, float)
        v' of :func:`candidate_velocity`, world frame, m/s.
    a_w, a_dot : (float, float)
        The thrust a^W[k] (world frame, per axis in [-1, 1]) and its derivative (8)-(9).
    alpha : float
        alpha of (10)-(11), m/s per unit of thrust.
    rate : float
        ``velocityRelaxation``, 1/s; 0 returns ``v_cand`` unchanged (the law as printed).
    dt : float
        Delta_k, seconds.
    """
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
    """Velocity agreement (12)-(13) with the self-only case described under (13).

    Parameters
    ----------
    v_left, v_right : (float, float) or None
        The neighbours' shared predicted velocities v'_L, v'_R; None when not usable
        (stale, missing, or the neighbour does not see the target).
    v_own : (float, float) or None
        This UAV's candidate v' when it sees the target, else None.

    Returns
    -------
    (float, float) or None
        v^W[k]; None when nobody sees the target (the intersection rule then decides).
    """
    if v_left is not None and v_right is not None:
        # (12) v = (v'_L + v'_R) / 2
        return 0.5 * (v_left[0] + v_right[0]), 0.5 * (v_left[1] + v_right[1])
    if v_left is not None:
        return v_left  # (13)
    if v_right is not None:
        return v_right  # (13)
    return v_own  # under (13): only this UAV sees the target


def candidate_point(v: tuple[float, float] | None, dt: float) -> tuple[float, float]:
    """The candidate point x_g^c of (14)/(23), relative to the UAV, metres, world axes.

    ``v`` is the agreed velocity v^W[k] (m/s), ``dt`` Delta_k (s); with no agreed
    velocity (nobody sees the target) the UAV itself: (0, 0).
    """
    if v is None:
        return 0.0, 0.0
    # (14)/(23) x_g^c = x + v^W[k] Delta_k, relative to the UAV
    return v[0] * dt, v[1] * dt
