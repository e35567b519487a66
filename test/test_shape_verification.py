"""The shape verification (formation_follower.core.laws.shape_verification): the shape errors
zeta by hand, the original rule (18) and the naive rule (34) on figure 7 and on a grid
against the annuli, missing neighbours and boundaries, the hysteresis' timing.
"""

from __future__ import annotations

import numpy as np
import pytest
from formation_fixtures import SQ3, TOL, dist

from formation_follower.core.laws import shape_verification as sv

# Figure 7: N = 3, a = 6, eps = 1, neighbours of the UAV at (-3, 0) and (3, 0)
FIG7_L, FIG7_R = (-3.0, 0.0), (3.0, 0.0)


def test_shape_errors_by_hand():
    zL, zR = sv.shape_errors((0.0, 4.0), FIG7_L, FIG7_R, 6.0, 6.0)  # 3-4-5
    assert zL == pytest.approx(-1.0, abs=TOL) and zR == pytest.approx(-1.0, abs=TOL)
    zL, zR = sv.shape_errors((3.0, 12.0), (-2.0, 0.0), (3.0, 8.0), 6.0, 5.0)  # 5-12-13 and 4
    assert zL == pytest.approx(7.0, abs=TOL) and zR == pytest.approx(-1.0, abs=TOL)
    assert sv.shape_errors((0.0, 4.0), None, FIG7_R, None, 6.0) == (None, pytest.approx(-1.0))
    assert sv.shape_errors((0.0, 4.0), None, None, None, None) == (None, None)


@pytest.mark.parametrize(
    "uav, original_bad, naive_bad",
    [
        ((0.0, 3.0 * SQ3), False, False),  # the ideal vertex: zeta = 0, 0
        ((0.0, 4.0), False, False),  # 3-4-5: zeta = -1, -1 (naive boundary, not > eps)
        ((0.0, 0.5), False, True),  # in the corridor next to the chord: zeta ~ -2.96
        ((0.0, -3.0 * SQ3), False, False),  # mirrored vertex: good for both (distances ok)
        ((0.0, 8.0), True, True),  # too far: zeta = sqrt(73) - 6 = 2.54
        ((1.5, 3.0 * SQ3), False, False),  # slid towards R: zeta_L = 0.874, zeta_R = -0.592
        ((2.0, 3.0), False, True),  # zeta_L = sqrt(34) - 6 = -0.17, zeta_R = sqrt(10) - 6 = -2.84
        ((-6.0, 0.0), True, True),  # zeta_L = -3, zeta_R = +3
    ],
)
def test_shape_rules_figure7(uav, original_bad, naive_bad):
    zL, zR = sv.shape_errors(uav, FIG7_L, FIG7_R, 6.0, 6.0)
    assert sv.shape_is_bad(zL, zR, 1.0, "original") is original_bad
    assert sv.shape_is_bad(zL, zR, 1.0, "naive") is naive_bad


def test_shape_rules_grid_vs_annuli():
    # (34) false <=> the UAV in both annuli 5 <= |x - L| <= 7, 5 <= |x - R| <= 7 (figure 7)
    # (18) true  <=> |x - L| < 7 and |x - R| < 7
    for x in np.linspace(-10.0, 10.0, 41):
        for y in np.linspace(-10.0, 10.0, 41):
            u = (float(x), float(y))
            dL, dR = dist(u, FIG7_L), dist(u, FIG7_R)
            if min(abs(dL - 5), abs(dL - 7), abs(dR - 5), abs(dR - 7)) < 1e-9:
                continue  # skip exact boundaries (rounding)
            zL, zR = sv.shape_errors(u, FIG7_L, FIG7_R, 6.0, 6.0)
            naive_good = 5.0 <= dL <= 7.0 and 5.0 <= dR <= 7.0
            orig_good = dL < 7.0 and dR < 7.0
            assert sv.shape_is_bad(zL, zR, 1.0, "naive") is (not naive_good)
            assert sv.shape_is_bad(zL, zR, 1.0, "original") is (not orig_good)


def test_shape_rules_missing_and_boundaries():
    # (18) is strict: zeta == eps is bad; (34) is strict the other way: |zeta| == eps is good
    assert sv.shape_is_bad(1.0, 0.0, 1.0, "original") is True
    assert sv.shape_is_bad(1.0, 0.0, 1.0, "naive") is False
    assert sv.shape_is_bad(-1.0, -1.0, 1.0, "naive") is False
    # a missing neighbour's term is ignored
    assert sv.shape_is_bad(None, 0.5, 1.0, "original") is False
    assert sv.shape_is_bad(None, 1.5, 1.0, "original") is True
    assert sv.shape_is_bad(-2.0, None, 1.0, "naive") is True
    assert sv.shape_is_bad(-2.0, None, 1.0, "original") is False
    assert sv.shape_is_bad(None, None, 1.0, "naive") is False
    assert sv.shape_is_bad(None, None, 1.0, "original") is False
    with pytest.raises(ValueError, match="intersectionRule"):
        sv.shape_is_bad(0.0, 0.0, 1.0, "exact")


def test_hysteresis_timing():
    h = sv.ShapeHysteresis(0.3)
    dt = 0.04  # 25 Hz
    pattern = [False, True, True] + [False] * 12 + [True] + [False] * 10
    flags = [h.update(b, k * dt) for k, b in enumerate(pattern)]
    # bad at ticks 1, 2 (t = 0.08) -> follow until t <= 0.38: ticks 3..9 (0.12 .. 0.36)
    expected = [False, True, True] + [True] * 7 + [False] * 5 + [True] + [True] * 7 + [False] * 3
    assert flags == expected
    h.reset()
    assert h.update(False, 0.0) is False
    # boundary: exactly timeout after the last bad tick still follows
    h2 = sv.ShapeHysteresis(0.5)
    assert h2.update(True, 1.0) is True
    assert h2.update(False, 1.5) is True
    assert h2.update(False, 1.5000001) is False
    # timeout 0: only while bad
    h0 = sv.ShapeHysteresis(0.0)
    assert [h0.update(b, t) for t, b in enumerate([True, False, True])] == [True, False, True]
    with pytest.raises(ValueError, match="earlier"):
        h0.update(False, 0.5)
    with pytest.raises(ValueError, match="distanceTimeout"):
        sv.ShapeHysteresis(-1.0)
