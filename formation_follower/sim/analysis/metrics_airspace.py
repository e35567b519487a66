"""Metrics of several formations in one airspace: each formation as a run of its own, the
pairs over the whole airspace, of each other key the worst formation's value.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .metrics import METRIC_KEYS, RunLog, compute_metrics

if TYPE_CHECKING:
    from ..scenario.world import World
    from ..vehicle.mpc_settings import Constraints

__all__ = ["airspace_metrics", "formation_log", "run_metrics", "with_groups"]

#: The keys whose worst value across formations is the smallest.
_WORST_IS_LOW = {"target_visible_any", "target_visible_all", "rho_min", "v_lim"}
#: The keys taken from the airspace as a whole (every UAV).
_WHOLE = {"min_separation", "radius_entries", "avoided_ticks", "rejected", "sim_time",
          "wall_time", "realtime_factor"}


def with_groups(log: RunLog, world: World) -> RunLog:
    """``log`` with the formations of ``world`` (nothing added for one formation)."""
    if len(world.groups) > 1:
        log.groups = np.array([u.group for u in world.uavs], dtype=int)
        log.sides = [g.side for g in world.groups]
    return log


def formation_log(log: RunLog, k: int) -> RunLog:
    """The part of ``log`` of formation ``k``: its UAVs' columns, its target and side."""
    if log.groups is None or log.targets is None or log.sides is None:
        raise ValueError("formation_log: the log holds one formation")
    cols = np.flatnonzero(log.groups == k)
    return RunLog(
        t=log.t, positions=log.positions[:, cols], alive=log.alive[:, cols],
        detected=log.detected[:, cols], pixel_error=log.pixel_error[:, cols],
        target=log.targets[k], target_estimate=log.target_estimate[:, cols],
        setpoint=log.setpoint[:, cols], side=log.sides[k], size=len(cols),
        rejected=log.rejected, sim_time=log.sim_time, wall_time=log.wall_time, dt=log.dt,
        avoided=log.avoided[:, cols])


def across_separation(log: RunLog) -> float | None:
    """The smallest distance between two live UAVs of different formations, metres."""
    groups = np.asarray(log.groups)
    best = None
    for k in np.unique(groups):
        mine, other = np.flatnonzero(groups == k), np.flatnonzero(groups > k)
        if not len(other):
            continue
        d = np.linalg.norm(log.positions[:, mine, None, :] - log.positions[:, None, other, :],
                           axis=3)
        both = log.alive[:, mine, None] & log.alive[:, None, other] & np.isfinite(d)
        if both.any():
            low = float(d[both].min())
            best = low if best is None else min(best, low)
    return best


def airspace_metrics(log: RunLog, names: list[str], constraints: Constraints | None = None,
                     radius: float | None = None) -> dict[str, Any]:
    """The metrics of a log of several formations, named ``names`` (their prefixes).

    Returns the keys of ``METRIC_KEYS`` (the airspace's: see the module), plus
    ``min_separation_across`` and ``formations`` (name -> that formation's metrics).
    """
    extra = {} if radius is None else {"radius": radius}
    each = {name: compute_metrics(formation_log(log, k), constraints=constraints, **extra)
            for k, name in enumerate(names)}
    out: dict[str, Any] = {}
    for key in METRIC_KEYS:
        values = [m[key] for m in each.values() if m[key] is not None]
        if key in _WHOLE or not values:
            out[key] = None
        elif key in _WORST_IS_LOW:
            out[key] = min(values)
        else:
            out[key] = max(values)
    whole = compute_metrics(log, constraints=constraints, **extra)
    for key in _WHOLE:
        out[key] = whole[key]
    out["min_separation_across"] = across_separation(log)
    out["formations"] = each
    return out


def run_metrics(log: RunLog, world: World) -> dict[str, Any]:
    """``compute_metrics`` of a run of ``world``, or :func:`airspace_metrics` when it has
    several formations (named by their prefixes)."""
    if len(world.groups) > 1:
        return airspace_metrics(log, [g.prefix for g in world.groups], world.constraints)
    return compute_metrics(log, constraints=world.constraints)
