"""Shape verification (16)-(19), (29)-(30), (34), its hysteresis (distanceTimeout) and the goal
(19)/(26). Points (x, y) metres in one common frame, seconds."""

from __future__ import annotations

import math
from collections.abc import Sequence

from .shaping import mix

Vec2 = tuple[float, float]

RULE_ORIGINAL = "original"
RULE_NAIVE = "naive"
SHAPE_RULES = (RULE_ORIGINAL, RULE_NAIVE)

__all__ = [
    "RULE_NAIVE",
    "RULE_ORIGINAL",
    "SHAPE_RULES",
    "ShapeHysteresis",
    "formation_goal",
    "shape_errors",
    "shape_is_bad",
]


def shape_errors(
    x_i: Sequence[float],
    x_L: Sequence[float] | None,
    x_R: Sequence[float] | None,
    d_L: float,
    d_R: float,
) -> tuple[float | None, float | None]:
    """zeta_L, zeta_R of (16)-(17)/(29)-(30), m (positive: too far; None: neighbour unknown)."""
    xi, yi = x_i
    zeta_L = zeta_R = None
    if x_L is not None:
        zeta_L = math.hypot(xi - x_L[0], yi - x_L[1]) - d_L  # (16)/(29)
    if x_R is not None:
        zeta_R = math.hypot(xi - x_R[0], yi - x_R[1]) - d_R  # (17)/(30)
    return zeta_L, zeta_R


def shape_is_bad(
    zeta_L: float | None, zeta_R: float | None, epsilon: float, rule: str = RULE_ORIGINAL
) -> bool:
    """Whether the shape is bad, ``'original'`` (18: too far only) or ``'naive'`` (34); eps m."""
    eps = epsilon
    if rule == RULE_ORIGINAL:
        # (18) good = zeta_L < eps and zeta_R < eps
        good_L = zeta_L is None or zeta_L < eps
        good_R = zeta_R is None or zeta_R < eps
        return not (good_L and good_R)
    if rule == RULE_NAIVE:
        # (34) bad = |zeta_L| > eps or |zeta_R| > eps
        bad_L = zeta_L is not None and abs(zeta_L) > eps
        bad_R = zeta_R is not None and abs(zeta_R) > eps
        return bad_L or bad_R
    raise ValueError(f"intersectionRule {rule!r}: must be one of {', '.join(SHAPE_RULES)}")


class ShapeHysteresis:
    """Follow the intersection while the shape is bad and ``timeout`` s after (distanceTimeout)."""

    __slots__ = ("timeout", "_t_bad", "_t_last")

    def __init__(self, timeout: float) -> None:
        t = float(timeout)
        if not (math.isfinite(t) and t >= 0.0):
            raise ValueError(f"distanceTimeout {timeout!r}: must be finite and >= 0")
        self.timeout = t
        self._t_bad: float | None = None
        self._t_last: float | None = None

    def update(self, bad: bool, t: float) -> bool:
        """Record a tick at ``t`` s (non-decreasing); whether to follow the intersection."""
        if self._t_last is not None and t < self._t_last:
            raise ValueError(
                f"hysteresis time t {t!r}: earlier than the last tick {self._t_last!r}; reset()"
            )
        self._t_last = t
        if bad:
            self._t_bad = t
            return True
        return self._t_bad is not None and t - self._t_bad <= self.timeout

    def reset(self) -> None:
        """Forget the last bad tick and the last time."""
        self._t_bad = None
        self._t_last = None


def formation_goal(law: str, v: Vec2 | None, x_c: Vec2, p_c: Vec2 | None, follow_p: bool,
                   offset: Vec2 | None, w: float) -> tuple[Vec2, str]:
    """The relative goal x^r (m) and its mode: (19)/(26) between x_c and p_c, or the mixing
    (49) of ``offset`` and p_c; ``v`` (m/s) None when nobody sees the target."""
    if law == "mixing":
        x_r = mix(offset, p_c, w, 1.0)  # (49)-(51); beta is applied by the shaping stage
        return x_r, ("mixing" if (offset is not None or p_c is not None) else "hold")
    if v is not None and (not follow_p or p_c is None):
        return x_c, "target"  # (19)/(26), first case (no point: the target)
    if p_c is not None:
        return p_c, "intersection"  # (19)/(26), second case
    return (0.0, 0.0), "hold"  # no target velocity, no point: stay in place, as the thesis does
