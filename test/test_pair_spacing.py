"""A ring of two in closed loop: the pair guard of the ring-spacing term
(``ringSpacingPairAngle``, core/laws/ring_spacing.py: pair_spacing_offset).

Three UAVs follow a target on a circle (radius 10 m, 0.8 m/s) at the triangle's ring
altitude (5.79 m), without the feed-forward; uav2 is killed at 2 s. Without the guard the
two survivors drift together, seen from the target (the acceptance sweep's pairs: 45-90
degrees apart, its gap goal asks for more than 90); with it they stay near the guard's
100 degrees. The unit cases (the move by hand, the gate) are in test_ring_spacing.py.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from formation_follower.runners.lockstep import LockstepSim
from formation_follower.sim.scenario.load import load_scenario
from formation_follower.sim.scenario.world import build_world

CONFIG = Path(__file__).resolve().parents[1] / "config"
CIRCLE = "{type: circle, center: [-10.0, 0.0], radius: 10.0, speed: 0.8}"


def _pair_angles(law_file: str, angle: float, duration: float = 16.0,
                 extra: tuple[str, ...] = ()) -> np.ndarray:
    """The survivors' angle apart seen from the true target after 2.5 s, degrees."""
    sc = load_scenario(CONFIG / "scenarios" / "default.yaml", (
        "formation={size: 3, side: 6.0, altitude: 5.79}", f"duration={duration}",
        f"follower.file={law_file}", f"follower.overrides.ringSpacingPairAngle={angle!r}",
        f"target.path={CIRCLE}", "faults.kill=[{uav: 2, at: 2.0}]",
        "follower.overrides.feed_forward={enabled: false}") + extra)
    log = LockstepSim(build_world(sc)).run()
    live = log.alive[-1]
    assert live.sum() == 2
    rel = log.positions[:, live, :2] - log.target[:, None, :2]
    bearing = np.degrees(np.arctan2(rel[..., 1], rel[..., 0]))
    apart = np.abs((bearing[:, 0] - bearing[:, 1] + 180.0) % 360.0 - 180.0)
    return apart[log.t > 2.5]


@pytest.mark.parametrize(("law_file", "extra"), [
    ("mixing.yaml", ()),
    # figure 35's alpha: original.yaml's 3.0 keeps this pair 101-104 degrees apart unguarded
    ("original.yaml", ("follower.overrides.alpha=1.5",))])
def test_the_pair_guard_keeps_the_survivors_spread(law_file, extra):
    # measured: mixing 69.3 deg at the least without the guard (a guard of 1e-6 rad never
    # acts), 92.7 with it; original (alpha 1.5) 67.4 and 89.5
    without = _pair_angles(law_file, 1e-6, extra=extra)
    guarded = _pair_angles(law_file, math.radians(100.0), extra=extra)
    assert without[-25:].mean() < 75.0, without[-25:].mean()
    assert guarded.min() > 85.0, guarded.min()
    assert guarded[-25:].mean() > 88.0, guarded[-25:].mean()


def test_the_shipped_original_pair_stays_spread():
    # original.yaml (alpha 3.0, the level pixel): measured 92.1 deg at the least, 99.9 over
    # the last second; the same bounds as the guarded pairs above
    angles = _pair_angles("original.yaml", math.radians(100.0))
    assert angles.min() > 85.0, angles.min()
    assert angles[-25:].mean() > 95.0, angles[-25:].mean()
