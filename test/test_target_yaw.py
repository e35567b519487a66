"""A small ring heads to the target (``targetYawMaxSize``; core/follower.py _heading_change).

By hand: the thesis geometry of test/follower_fixtures.py (the UAV at the origin, h = 4 m
above the target plane, the ideal triangle's neighbours, the formation centre straight
ahead), a target seen at (6, 2) on the plane. The formation-centre rule asks for no turn; a
formation of at most ``targetYawMaxSize`` UAVs turns by gamma atan2(2, 6) towards the
target.

In closed loop: the shipped ``exact.yaml`` triangle (N = 3 at its ring altitude, 5.79 m) on
the figure-8. Facing the formation centre the ring lags the turns until the target leaves
the triangle (its inradius a / (2 sqrt 3) = 1.73 m) behind two of the cameras; heading to
the target it stays inside (docs/research/extensions.md).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from follower_fixtures import H_TGT, ideal_neighbours, inputs, pixel_of

from formation_follower.core.avoidance.voronoi import PeerState
from formation_follower.core.follower import FollowerCore
from formation_follower.core.params.files import load_params_file
from formation_follower.runners.lockstep import LockstepSim
from formation_follower.sim.scenario.load import load_scenario
from formation_follower.sim.scenario.world import build_world

CONFIG = Path(__file__).resolve().parents[1] / "config"
GAMMA = 0.5
TARGET = (6.0, 2.0, H_TGT)


def _turn(size: int, max_size: int, peers=(), vel=None, **over) -> float:
    p = load_params_file(CONFIG / "thesis_exact.yaml", overrides={
        "formationSize": size, "targetYawMaxSize": max_size, "yawRule": "formation_centre",
        "yawDifferenceConstant": GAMMA, **over})
    core = FollowerCore(p)
    core.uav = 1
    inp = inputs(t=10.0, pixel=pixel_of(core, TARGET), nb=ideal_neighbours(), vel=vel)
    inp.peers = list(peers)
    return core.step(inp).heading_change


@pytest.mark.parametrize(("size", "max_size", "expected"), [
    (3, 0, 0.0),  # as printed: the rule (the centre is straight ahead)
    (3, 2, 0.0),  # the ring is larger than the bound
    (3, 3, GAMMA * math.atan2(TARGET[1], TARGET[0])),
    (4, 3, 0.0),
    (4, 4, GAMMA * math.atan2(TARGET[1], TARGET[0])),
])
def test_a_ring_up_to_the_bound_turns_to_the_target(size, max_size, expected):
    assert _turn(size, max_size) == pytest.approx(expected, abs=1e-6)


@pytest.mark.parametrize(("vel", "w"), [
    (None, 0.0),  # no speed known (no odometry, no feed-forward): the rule
    ((0.0, 0.0), 0.0),  # at rest: the rule
    ((1.2, -1.6), 2.0 / 3.0),  # 2 m/s of targetYawSpeed 3: two thirds of the way
    ((3.0, 4.0), 1.0),  # 5 m/s, beyond it: the bearing
])
def test_the_turn_to_the_target_is_blended_in_with_speed(vel, w):
    # the rule asks for psi = 0, the target's bearing is atan2(2, 6): psi = w atan2(2, 6)
    turn = _turn(3, 3, vel=vel, targetYawSpeed=3.0)
    assert turn == pytest.approx(GAMMA * w * math.atan2(TARGET[1], TARGET[0]), abs=1e-6)
    assert _turn(4, 3, vel=vel, targetYawSpeed=3.0) == pytest.approx(0.0, abs=1e-6)


def test_the_bound_is_on_formation_size_not_the_live_count():
    # four UAVs, uav4 heard at t = 0 and silent since (10 s > delayThreshold): three live,
    # counted (liveRingSpacing), yet the formation of four keeps its rule (measured: the
    # exact law's N = 4 runs with a kill lost 2 of 8 gap runs heading to the target)
    lost = [PeerState(4, 0.0, (20.0, 0.0), (0.0, 0.0)), PeerState(2, 10.0, (5.2, 3.0), (0.0, 0.0))]
    assert _turn(4, 3, lost, liveRingSpacing=True) == pytest.approx(0.0, abs=1e-6)
    assert _turn(3, 3, lost[1:], liveRingSpacing=True) == pytest.approx(
        GAMMA * math.atan2(TARGET[1], TARGET[0]), abs=1e-6)


def _centre_offset(max_size: int) -> np.ndarray:
    """|formation centre - target| over a 20 s figure-8, metres (after the first 5 s)."""
    sc = load_scenario(CONFIG / "scenarios" / "default.yaml", (
        "formation={size: 3, side: 6.0, altitude: 5.79}", "duration=20.0",
        "follower.file=exact.yaml", f"follower.overrides.targetYawMaxSize={max_size}",
        "target.path={type: figure8, center: [0.0, 0.0], size: 15.0, speed: 0.8, max_accel: .inf}",
        "follower.overrides.feed_forward={enabled: false}"))  # the law that lags the target
    log = LockstepSim(build_world(sc)).run()
    off = log.positions[:, :, :2].mean(axis=1) - log.target[:, :2]
    return np.hypot(off[:, 0], off[:, 1])[log.t > 5.0]


def test_the_triangle_keeps_the_target_inside_when_it_heads_to_it():
    inradius = 6.0 / (2.0 * math.sqrt(3.0))
    centre_rule, to_target = _centre_offset(0), _centre_offset(3)
    # measured: 1.95 m at the most (mean 1.08) facing the centre, 1.27 (0.43) to the target
    assert centre_rule.max() > inradius, centre_rule.max()
    assert to_target.max() < inradius - 0.3, to_target.max()
    assert to_target.mean() < 0.6 * centre_rule.mean(), (to_target.mean(), centre_rule.mean())
