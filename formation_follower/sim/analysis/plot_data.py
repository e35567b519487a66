"""The quantities the run plots draw, from a RunLog (numpy only).

World frame (ENU), metres, one row per tick; a UAV is NaN while not live.
"""

from __future__ import annotations

import numpy as np

from formation_follower.sim.analysis.metrics import RunLog

__all__ = ["formation_centre", "kill_times", "live_positions", "neighbour_distances"]


def live_positions(log: RunLog) -> np.ndarray:
    """UAV positions with NaN where the UAV is not live, shape (T, N, 3), metres."""
    return np.where(log.alive[..., None], log.positions, np.nan)


def formation_centre(log: RunLog) -> np.ndarray:
    """Centroid (T, 3) of the live UAVs with finite positions; NaN at ticks without one."""
    pos = live_positions(log)
    ok = np.isfinite(pos).all(axis=2)
    count = ok.sum(axis=1)
    total = np.where(ok[..., None], pos, 0.0).sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        centre = total / count[:, None]
    centre[count == 0] = np.nan
    return centre


def neighbour_distances(log: RunLog) -> dict[tuple[int, int], np.ndarray]:
    """3-D distance (m) of each pair of ring neighbours among the live UAVs, over time.

    Pairs as in ``formation_error_rms``, keyed (i, j) by 0-based index in ring order, in
    order of first appearance; each (T,) is NaN where the two are not neighbours.
    """
    T = log.ticks
    out: dict[tuple[int, int], np.ndarray] = {}
    for k in range(T):
        live = np.flatnonzero(log.alive[k])
        m = live.size
        if m < 2:
            continue
        pairs = [(int(live[0]), int(live[1]))] if m == 2 else [
            (int(live[q]), int(live[(q + 1) % m])) for q in range(m)
        ]
        for i, j in pairs:
            line = out.get((i, j))
            if line is None:
                line = out[(i, j)] = np.full(T, np.nan)
            line[k] = float(np.linalg.norm(log.positions[k, i] - log.positions[k, j]))
    return out


def kill_times(log: RunLog) -> list[tuple[int, float]]:
    """(0-based UAV index, time in s of its first non-live tick after a live one)."""
    out = []
    for i in range(log.size):
        a = log.alive[:, i]
        drops = np.flatnonzero(a[:-1] & ~a[1:])
        if drops.size:
            out.append((i, float(log.t[drops[0] + 1])))
    return out
