"""The bearing-gap metric against hand-computed rings."""
import math

import numpy as np

from formation_follower.sim.analysis.bearings import bearing_gap_max, bearing_gaps, bearings


def ring(n, radius=5.0, phase=0.0, centre=(2.0, -1.0)):
    a = phase + 2 * math.pi * np.arange(n) / n
    return np.stack([centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a),
                     np.full(n, 7.0)], axis=1)


def test_even_ring_has_360_over_n():
    for n in (3, 6, 12):
        pos = ring(n, phase=0.3)[None]
        gap = bearing_gaps(pos, np.ones((1, n), bool), np.array([[2.0, -1.0, 3.0]]))
        assert abs(gap[0] - 360.0 / n) < 1e-9


def test_folded_ring_and_dead_uavs():
    # three UAVs at bearings 0, 30, 60 degrees: the largest gap is 300 degrees
    b = np.radians([0.0, 30.0, 60.0])
    pos = np.stack([np.cos(b), np.sin(b), np.zeros(3)], axis=1)[None] * 4.0
    tgt = np.zeros((1, 3))
    assert abs(bearing_gaps(pos, np.ones((1, 3), bool), tgt)[0] - 300.0) < 1e-9
    # the middle one dead: 0 and 60 remain, gap 300 again; one live only: 360
    assert abs(bearing_gaps(pos, np.array([[True, False, True]]), tgt)[0] - 300.0) < 1e-9
    assert bearing_gaps(pos, np.array([[False, False, True]]), tgt)[0] == 360.0
    assert abs(bearings(pos, tgt)[0, 1] - 30.0) < 1e-9


def test_mean_over_the_last_window():
    t = np.arange(0, 30, 0.04)
    n = 4
    pos = np.repeat(ring(n)[None], t.size, axis=0)
    alive = np.ones((t.size, n), bool)
    alive[t >= 15.0, 0] = False  # one UAV lost at 15 s: gaps 180 afterwards
    tgt = np.repeat(np.array([[2.0, -1.0, 0.0]]), t.size, axis=0)
    assert abs(bearing_gap_max(t, pos, alive, tgt, window=10.0) - 180.0) < 1e-9
    sel = t >= t[-1] - 20.0
    expect = np.mean(np.where(t[sel] >= 15.0, 180.0, 90.0))
    assert abs(bearing_gap_max(t, pos, alive, tgt) - expect) < 1e-9
    assert bearing_gap_max(np.zeros(0), pos[:0], alive[:0], tgt[:0]) is None
