"""How evenly the ring surrounds the target: the UAVs' bearings seen from the target.

An even ring of N live UAVs has every gap between consecutive bearings equal to 360 / N
degrees; a ring folded to one side of the target has one large gap.
"""

from __future__ import annotations

import numpy as np

__all__ = ["bearing_gap_max", "bearing_gaps", "bearings"]


def bearings(positions: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Bearing of each UAV seen from the target, degrees in [0, 360).

    Parameters
    ----------
    positions : numpy.ndarray, shape (T, N, 3) or (T, N, 2)
        UAV positions, metres, world frame (ENU).
    target : numpy.ndarray, shape (T, 3) or (T, 2)
        Target positions, metres, world frame.

    Returns
    -------
    numpy.ndarray, shape (T, N)
        ``atan2(y_i - y_t, x_i - x_t)`` in degrees, counter-clockwise from east.
    """
    p = np.asarray(positions, dtype=float)
    g = np.asarray(target, dtype=float)
    d = p[:, :, :2] - g[:, None, :2]
    return np.degrees(np.arctan2(d[..., 1], d[..., 0])) % 360.0


def bearing_gaps(positions: np.ndarray, alive: np.ndarray, target: np.ndarray) -> np.ndarray:
    """The largest angle between consecutive bearings of the live UAVs, per tick.

    Parameters
    ----------
    positions : numpy.ndarray, shape (T, N, 3)
        UAV positions, metres, world frame.
    alive : numpy.ndarray of bool, shape (T, N)
        True while the UAV is live.
    target : numpy.ndarray, shape (T, 3)
        Target positions, metres, world frame.

    Returns
    -------
    numpy.ndarray, shape (T,)
        Degrees in [0, 360]; 360 where fewer than two UAVs are live.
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
    """Mean over the last ``window`` seconds of the per-tick largest bearing gap, degrees.

    Parameters
    ----------
    t : numpy.ndarray, shape (T,)
        Tick times, seconds.
    positions, alive, target
        As in :func:`bearing_gaps`.
    window : float
        Length of the final span averaged, seconds (20 s: the ring's settled state).

    Returns
    -------
    float or None
        Degrees (an even ring of N has 360 / N); None for a run with no ticks.
    """
    t = np.asarray(t, dtype=float)
    if t.size == 0:
        return None
    sel = t >= t[-1] - window
    return float(np.mean(bearing_gaps(positions[sel], alive[sel], target[sel])))
