"""The ring heading kept near the target (``yawTargetBand``, yaw_within_band).

By hand: the clamp itself (inside the band, either edge, across +-pi), then one tick of
the thesis geometry of test/follower_fixtures.py (the UAV at the origin facing the
formation centre straight ahead, a target seen at (6, 2) on the plane, bearing
atan2(2, 6) = 0.3218 rad): the formation-centre rule asks for no turn; a band narrower
than the bearing turns the camera by gamma (bearing - band), a wider one changes nothing.

In closed loop: the one run of the acceptance sweep that missed ``target_visible_any``
= 1.0 (docs/research/acceptance.md): the original law's ring of five on the figure-8 over
the 5 % slope, uav2 killed at 30 s, seed 2. With a lopsided ring of four (uav5 across the
target) every camera faces the neighbours' chord away from the target and loses it at the
side of the image; kept within 40 degrees of the target (the band of the shipped files)
they do not.
"""

from __future__ import annotations

import math

import pytest
from follower_fixtures import CONFIG, H_TGT, SWEEPS, ideal_neighbours, inputs, pixel_of

from formation_follower.core.follower import FollowerCore
from formation_follower.core.laws.yaw_rules import yaw_within_band
from formation_follower.core.params.files import load_params_file
from formation_follower.runners.lockstep import LockstepSim
from formation_follower.sim.analysis.metrics import compute_metrics
from formation_follower.sim.scenario.load import load_scenario
from formation_follower.sim.scenario.world import build_world

GAMMA = 0.5
TARGET = (6.0, 2.0, H_TGT)
BEARING = math.atan2(TARGET[1], TARGET[0])


@pytest.mark.parametrize(("psi", "bearing", "band", "expected"), [
    (0.2, 0.0, 0.3, 0.2),  # inside the band: the rule's heading
    (0.5, 0.0, 0.3, 0.3),  # beyond the upper edge
    (-1.0, 0.5, 0.3, 0.2),  # beyond the lower edge
    (3.0, -3.0, 0.1, -3.1),  # 0.283 rad apart across +-pi, not 6.0
    (1.0, 0.0, 0.0, 0.0),  # a band of 0 is the target's bearing
])
def test_the_heading_is_clamped_to_the_band_round_the_bearing(psi, bearing, band, expected):
    assert yaw_within_band(psi, bearing, band) == pytest.approx(expected, abs=1e-12)


def _turn(band: float, rule: str = "formation_centre") -> float:
    p = load_params_file(CONFIG / "thesis_exact.yaml", overrides={
        "yawRule": rule, "yawTargetBand": band, "yawDifferenceConstant": GAMMA})
    core = FollowerCore(p)
    core.uav = 1
    inp = inputs(t=10.0, pixel=pixel_of(core, TARGET), nb=ideal_neighbours())
    return core.step(inp).heading_change


@pytest.mark.parametrize(("band", "expected"), [
    (0.0, 0.0),  # off (as printed): the formation centre straight ahead
    (0.5, 0.0),  # the target 0.32 rad off is inside the band
    (0.2, GAMMA * (BEARING - 0.2)),
    (0.05, GAMMA * (BEARING - 0.05)),
])
def test_a_band_narrower_than_the_targets_bearing_turns_towards_it(band, expected):
    assert _turn(band) == pytest.approx(expected, abs=1e-6)


def test_the_printed_midpoint_rule_is_clamped_too():
    # the ideal triangle's neighbours' midpoint is straight ahead as well
    assert _turn(0.0, "neighbours_midpoint") == pytest.approx(0.0, abs=1e-6)
    assert _turn(0.1, "neighbours_midpoint") == pytest.approx(GAMMA * (BEARING - 0.1), abs=1e-6)


def test_the_lopsided_ring_of_four_keeps_the_target_in_a_camera():
    sets = ("formation={size: 5, side: 6.0, altitude: 7.17}", "follower.file=original.yaml",
            "target.path={type: figure8, center: [0.0, 0.0], size: 15.0, speed: 0.8, "
            "max_accel: .inf}",
            "terrain={type: plane, slope: [0.05, 0.0]}",
            "faults={drop_rate: 0.05, latency: 0.03, outlier_rate: 0.01, "
            "kill: [{uav: 2, at: 30.0}]}", "seed=2")
    sweep = SWEEPS / "acceptance.yaml"
    off = compute_metrics(LockstepSim(build_world(load_scenario(
        sweep, sets + ("follower.overrides.yawTargetBand=0.0",)))).run())
    on = compute_metrics(LockstepSim(build_world(load_scenario(sweep, sets))).run())
    # measured: no camera sees it for 33 ticks from 49 s off (target_visible_any 0.978,
    # _all 0.755); 1.0 and 0.759 with the band of original.yaml (40 degrees), which acts
    # only where a heading is more than 40 degrees off the target
    assert off["target_visible_any"] < 0.99, off
    assert on["target_visible_any"] == 1.0, on
    assert on["target_visible_all"] >= off["target_visible_all"] - 0.01, (on, off)
    assert on["min_separation"] >= 2.0 and on["radius_entries"] == 0, on
