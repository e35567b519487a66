"""How evenly the ring surrounds the target: the UAVs' bearings seen from the target.

An even ring of N live UAVs has every gap between consecutive bearings 360 / N degrees.
Positions (T, N, 3) of the UAVs and (T, 3) of the target in the world (ENU), metres.
"""

from __future__ import annotations

import numpy as np

__all__ = ["bearing_gap_max", "bearing_gaps", "bearings"]


def bearings(positions: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Bearing (T, N) of each UAV seen from the target, degrees counter-clockwise from east."""
    p = np.asarray(positions, dtype=float)
    g = np.asarray(target, dtype=float)
    d = p[:, :, :2] - g[:, None, :2]
    return np.degrees(np.arctan2(d[..., 1], d[..., 0])) % 360.0


def bearing_gaps(positions: np.ndarray, alive: np.ndarray, target: np.ndarray) -> np.ndarray:
    """The largest gap (T,) between consecutive bearings of the live UAVs, degrees.

    360 where fewer than two UAVs are live.
    """
    b = bearings(positions, target)
    live = np.asarray(alive, dtype=bool)
    out = np.full(b.shape[0], 360.0)
    for k in range(b.shape[0]):
        s = np.sort(b[k, live[k]])
        if s.size >= 2:
            out[k] = float(np.max(np.diff(np.append(s, s[0] + 360.0))))
    return out


def bearing_gap_max(t: np.ndarray, positions: np.ndarray, alive: np.ndarray,
                    target: np.ndarray, window: float = 20.0) -> float | None:
    """Mean over the last ``window`` seconds of the largest bearing gap, degrees.

    None for a run with no ticks.
    """
    t = np.asarray(t, dtype=float)
    if t.size == 0:
        return None
    sel = t >= t[-1] - window
    return float(np.mean(bearing_gaps(positions[sel], alive[sel], target[sel])))
