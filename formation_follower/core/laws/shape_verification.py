"""Formation shape verification (16)-(19), (29)-(30), (34) and its hysteresis.

Thesis 2.2.5 and 2.2.6, with docs/design.md section 6: the signed distance errors zeta_L,
zeta_R of a UAV to its ring neighbours (metres, positive: too far), the decision whether
the shape is bad (the ``'original'`` rule (18)/(19) or the ``'naive'`` rule (34), Table 4
key intersectionRule), and ``ShapeHysteresis``, which keeps following the intersection
point for distanceTimeout seconds after the last bad tick, and ``formation_goal``, the
choice (19)/(26) between the candidate point and the intersection (or the mixing (49)).

Every 2-D point is an ``(x, y)`` tuple of floats in metres, all in one common frame:
either the world frame (ENU) or a UAV's relative frame ``r`` (origin at the UAV, world
axes). Times are seconds.

These functions run on the 25 Hz control path: plain floats and tuples, no numpy, and
no argument checks: the caller passes finite numbers, positive distances and a
non-negative threshold (checked once by ``core.params.follower_params`` and ``core.inputs``).
"""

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
    """Distance errors zeta_L, zeta_R of the formation shape, (16)-(17) / (29)-(30).

    Parameters
    ----------
    x_i : (float, float)
        The UAV's (candidate or, with (28), current) position, metres.
    x_L, x_R : (float, float) or None
        The neighbours' positions, metres, same frame; ``None`` when unknown.
    d_L, d_R : float
        Initial distances to the neighbours, metres, > 0 (unused for a missing neighbour).

    Returns
    -------
    (zeta_L, zeta_R) : (float or None, float or None)
        Signed errors, metres (positive: too far); ``None`` for a missing neighbour.
    """
    xi, yi = x_i
    zeta_L = zeta_R = None
    if x_L is not None:
        # (16)/(29) zeta_L = ||x_i - x_L|| - d_L,init
        zeta_L = math.hypot(xi - x_L[0], yi - x_L[1]) - d_L
    if x_R is not None:
        # (17)/(30) zeta_R = ||x_i - x_R|| - d_R,init
        zeta_R = math.hypot(xi - x_R[0], yi - x_R[1]) - d_R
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
    """The relative goal x^r before shaping and the mode: the choice (19)/(26) or the mixing.

    Parameters
    ----------
    law : str
        'original', 'exact' or 'mixing'.
    v : (float, float) or None
        Agreed velocity v^W[k], m/s (None: nobody sees the target).
    x_c : (float, float)
        Candidate point x_g^c of (23), metres, relative to the UAV.
    p_c : (float, float) or None
        Closer intersection of (24), metres, relative (None: no neighbour).
    follow_p : bool
        The shape verification (with its hysteresis) asks to follow the intersection.
    offset : (float, float) or None
        Mixing: the target's offset from its ideal relative position, metres, world axes
        (None: not seen).
    w : float
        formationShapeWeight of (49).
    """
    if law == "mixing":
        x_r = mix(offset, p_c, w, 1.0)  # (49)-(51); beta is applied by the shaping stage
        return x_r, ("mixing" if (offset is not None or p_c is not None) else "hold")
    if v is not None and (not follow_p or p_c is None):
        return x_c, "target"  # (19)/(26), first case (no point: the target)
    if p_c is not None:
        return p_c, "intersection"  # (19)/(26), second case
    return (0.0, 0.0), "hold"  # 2.2.7: stay in place
