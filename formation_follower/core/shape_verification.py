"""Formation shape verification (16)-(19), (29)-(30), (34) and its hysteresis.

Thesis 2.2.5 and 2.2.6, with DESIGN.md section 5: the signed distance errors zeta_L,
zeta_R of a UAV to its ring neighbours (metres, positive: too far), the decision whether
the shape is bad (the ``'original'`` rule (18)/(19) or the ``'naive'`` rule (34), Table 4
key intersectionRule), and ``ShapeHysteresis``, which keeps following the intersection
point for distanceTimeout seconds after the last bad tick.

Every 2-D point is an ``(x, y)`` tuple of floats in metres, all in one common frame:
either the world frame (ENU) or a UAV's relative frame ``r`` (origin at the UAV, world
axes). Times are seconds.

These functions run on the 25 Hz control path: plain floats and tuples, no numpy.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from .points import _point, _positive

RULE_ORIGINAL = "original"
RULE_NAIVE = "naive"
SHAPE_RULES = (RULE_ORIGINAL, RULE_NAIVE)

__all__ = [
    "RULE_NAIVE",
    "RULE_ORIGINAL",
    "SHAPE_RULES",
    "ShapeHysteresis",
    "shape_errors",
    "shape_is_bad",
]


def shape_errors(
    x_i: Sequence[float],
    x_L: Sequence[float] | None,
    x_R: Sequence[float] | None,
    d_L: float | None,
    d_R: float | None,
) -> tuple[float | None, float | None]:
    """Distance errors zeta_L, zeta_R of the formation shape, (16)-(17) / (29)-(30).

    Parameters
    ----------
    x_i : (float, float)
        The UAV's (candidate or, with (28), current) position, metres.
    x_L, x_R : (float, float) or None
        The neighbours' positions, metres, same frame; ``None`` when unknown.
    d_L, d_R : float or None
        Initial distances to the neighbours, metres, > 0 when the neighbour is known.

    Returns
    -------
    (zeta_L, zeta_R) : (float or None, float or None)
        Signed errors, metres (positive: too far); ``None`` for a missing neighbour.
    """
    xi, yi = _point("own position x_i", x_i)
    zeta_L = zeta_R = None
    if x_L is not None:
        lx, ly = _point("left neighbour x_L", x_L)
        # (16)/(29) zeta_L = ||x_i - x_L|| - d_L,init
        zeta_L = math.hypot(xi - lx, yi - ly) - _positive("left distance d_L", d_L)
    if x_R is not None:
        rx, ry = _point("right neighbour x_R", x_R)
        # (17)/(30) zeta_R = ||x_i - x_R|| - d_R,init
        zeta_R = math.hypot(xi - rx, yi - ry) - _positive("right distance d_R", d_R)
    return zeta_L, zeta_R


def shape_is_bad(
    zeta_L: float | None, zeta_R: float | None, epsilon: float, rule: str = RULE_ORIGINAL
) -> bool:
    """Formation shape verification: True when the shape is bad (follow the intersection).

    Parameters
    ----------
    zeta_L, zeta_R : float or None
        Distance errors of `shape_errors`, metres; a ``None`` term (missing
        neighbour) is ignored; with both ``None`` the shape is never bad.
    epsilon : float
        Distance threshold epsilon (distanceThreshold), metres, >= 0.
    rule : {'original', 'naive'}
        ``'original'``: bad = not (zeta_L < eps and zeta_R < eps), (18)/(19);
        only too-far neighbours count. ``'naive'`` (2.2.6, small formations):
        bad = |zeta_L| > eps or |zeta_R| > eps, (34). Table 4 key intersectionRule.

    Returns
    -------
    bool
    """
    eps = float(epsilon)
    if not (math.isfinite(eps) and eps >= 0.0):
        raise ValueError(f"distance threshold epsilon {epsilon!r}: must be finite and >= 0")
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
    """Hysteresis of the follow-the-intersection decision (2.2.5).

    The UAV follows the intersection point while a bad shape is detected and for
    ``timeout`` seconds (distanceTimeout) after the last bad tick.

    Parameters
    ----------
    timeout : float
        distanceTimeout, seconds, >= 0 (0: only while bad).
    """

    __slots__ = ("timeout", "_t_bad", "_t_last")

    def __init__(self, timeout: float) -> None:
        t = float(timeout)
        if not (math.isfinite(t) and t >= 0.0):
            raise ValueError(f"distanceTimeout {timeout!r}: must be finite and >= 0")
        self.timeout = t
        self._t_bad: float | None = None
        self._t_last: float | None = None

    def update(self, bad: bool, t: float) -> bool:
        """Record one tick and return the follow-the-intersection flag.

        Parameters
        ----------
        bad : bool
            Result of `shape_is_bad` at this tick.
        t : float
            Time of the tick, seconds (any clock, non-decreasing; after a clock
            jump backwards call `reset`).

        Returns
        -------
        bool
            True while bad and while ``t - t_last_bad <= timeout``.
        """
        t = float(t)
        if not math.isfinite(t):
            raise ValueError(f"hysteresis time t {t!r}: not finite")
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
