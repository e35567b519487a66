"""Metrics over pairs of live UAVs: the ring's side error, the separation and collisions.

Positions (T, N, 3) in the world (ENU), metres; distances 3-D; ``alive`` (T, N) bool.
"""

from __future__ import annotations

import numpy as np

__all__ = ["avoided_ticks", "radius_entries", "ring_side_errors", "separation"]


def ring_side_errors(positions: np.ndarray, alive: np.ndarray, side: float,
                     ) -> list[np.ndarray]:
    """``| |p_i - p_j| - a |`` (m) of the ring neighbours at each tick with two live UAVs.

    Neighbours are consecutive live UAVs in ring order (the survivors' ring closes).
    """
    out: list[np.ndarray] = []
    for k in range(alive.shape[0]):
        p = positions[k, np.flatnonzero(alive[k])]
        m = len(p)
        if m < 2:
            continue
        nxt = np.array([1]) if m == 2 else (np.arange(m) + 1) % m
        first = np.array([0]) if m == 2 else np.arange(m)
        out.append(np.abs(np.linalg.norm(p[first] - p[nxt], axis=1) - side))
    return out


def _pair_distances(positions: np.ndarray, alive: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distances (T, P) of every pair i < j, m, and whether both are live (T, P); the pairs
    in ``np.triu_indices`` order.

    Each UAV's pairs with the UAVs after it are formed from slices, not through the pair
    indices, which would build the (T, P, 3) differences of the whole run at once (0.7 GB
    for 96 UAVs in a minute).
    """
    T, n = alive.shape
    d = np.empty((T, n * (n - 1) // 2))
    both = np.empty(d.shape, dtype=bool)
    col = 0
    for a in range(n - 1):
        pairs = slice(col, col + n - 1 - a)
        d[:, pairs] = np.linalg.norm(positions[:, a + 1:] - positions[:, a:a + 1], axis=2)
        both[:, pairs] = alive[:, a + 1:] & alive[:, a:a + 1]
        col = pairs.stop
    both &= np.isfinite(d)
    return d, both


def separation(positions: np.ndarray, alive: np.ndarray) -> float | None:
    """The smallest distance between two live UAVs over every tick, m; None without a pair."""
    d, both = _pair_distances(positions, alive)
    if not both.any():
        return None
    return float(np.min(d[both]))


def radius_entries(positions: np.ndarray, alive: np.ndarray, radius: float) -> int:
    """How many times a pair of live UAVs came within ``radius`` (m): staying close counts once."""
    d, both = _pair_distances(positions, alive)
    inside = both & (d < radius)
    before = np.zeros_like(inside)
    before[1:] = inside[:-1]
    return int(np.count_nonzero(inside & ~before))


def avoided_ticks(avoided: np.ndarray, alive: np.ndarray) -> float | None:
    """Fraction of ticks at which avoidance changed a live UAV's setpoint; None without ticks."""
    T = avoided.shape[0]
    if T == 0:
        return None
    return float(np.count_nonzero((avoided & alive).any(axis=1))) / T
