"""The MRS constraint sets and the MPC weights (hashable: equal settings share matrices)."""

from __future__ import annotations

import numbers
from dataclasses import dataclass, fields

from ...core.checks import nonneg, positive

__all__ = ["CONSTRAINT_SETS", "HEADING_RATES", "Constraints", "MPCWeights"]

#: MRS constraint sets: horizontal speed m/s, horizontal acceleration m/s^2,
#: vertical speed m/s, vertical acceleration m/s^2.
CONSTRAINT_SETS: dict[str, tuple[float, float, float, float]] = {
    "slow": (1.0, 1.0, 1.0, 1.0),
    "medium": (4.0, 2.0, 2.0, 1.0),
    "fast": (8.0, 4.0, 4.0, 2.0),
}

#: Heading rate limit (rad/s) of each constraint set (chosen here, not MRS numbers).
HEADING_RATES: dict[str, float] = {"slow": 0.5, "medium": 1.0, "fast": 2.0}


@dataclass(frozen=True)
class Constraints:
    """Limits of the tracker, m/s, m/s^2, rad/s; horizontal ones on the (x, y) magnitude."""

    v_h: float
    a_h: float
    v_z: float
    a_z: float
    heading_rate: float

    def __post_init__(self) -> None:
        for fld in fields(self):
            positive(f"Constraints.{fld.name}", getattr(self, fld.name))

    @classmethod
    def named(cls, name: str) -> Constraints:
        """The constraint set ``name`` of ``CONSTRAINT_SETS`` ('slow', 'medium', 'fast')."""
        if name not in CONSTRAINT_SETS:
            raise ValueError(
                f"constraint set {name!r}: unknown, expected one of {sorted(CONSTRAINT_SETS)}"
            )
        v_h, a_h, v_z, a_z = CONSTRAINT_SETS[name]
        return cls(v_h, a_h, v_z, a_z, HEADING_RATES[name])


@dataclass(frozen=True)
class MPCWeights:
    """Weights and horizon of the MPC; only the weights' ratios matter.

    Squared errors (m, m/s, m/s^2) weighted per second of horizon; ``r_acc`` > 0 keeps the
    QP strictly convex. ``horizon``: ``dt_step`` steps after the first (``dt_first``, s);
    ``polygon_sides``: of the polygon standing for the horizontal magnitude limits.
    """

    q_pos: float = 1.0
    q_vel: float = 1.0
    r_acc: float = 0.1
    q_terminal: float = 1.0
    q_terminal_vel: float = 2.0
    horizon: int = 8
    dt_first: float = 0.01
    dt_step: float = 0.2
    polygon_sides: int = 16

    def __post_init__(self) -> None:
        for name in ("q_pos", "q_vel", "q_terminal", "q_terminal_vel"):
            nonneg(f"MPCWeights.{name}", getattr(self, name))
        for name in ("r_acc", "dt_first", "dt_step"):
            positive(f"MPCWeights.{name}", getattr(self, name))
        if not (isinstance(self.horizon, numbers.Integral) and self.horizon >= 1):
            raise ValueError(f"MPCWeights.horizon={self.horizon!r}: must be an integer >= 1")
        if not (isinstance(self.polygon_sides, numbers.Integral) and self.polygon_sides >= 4):
            raise ValueError(
                f"MPCWeights.polygon_sides={self.polygon_sides!r}: must be an integer >= 4"
            )
