"""The fault layer (sim/world/faults.py) against draws and times worked out here."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest

from formation_follower.paths import config_dir
from formation_follower.sim.scenario.load import load_scenario
from formation_follower.sim.scenario.world import build_world, node_parameters
from formation_follower.sim.world.faults import (
    PEER_SEED_OFFSET,
    DelayLine,
    FaultSpec,
    MessageLoss,
    camera_seed,
    link_seed,
    peer_link_seed,
)


def test_message_loss_is_one_draw_per_message_of_its_own_generator():
    loss = MessageLoss(0.3, 17)
    got = [loss.lost() for _ in range(200)]
    ref = random.Random(17)
    assert got == [ref.random() < 0.3 for _ in range(200)]
    assert 30 < sum(got) < 90


def test_no_loss_draws_nothing():
    loss = MessageLoss(0.0, 5)
    before = loss.rng.getstate()
    assert not any(loss.lost() for _ in range(50))
    assert loss.rng.getstate() == before


def test_delay_line_releases_in_order_when_due():
    line: DelayLine[str] = DelayLine(0.05)
    line.hold(0.00, "a")
    line.hold(0.01, "b")
    assert line.release(0.04) == []
    assert line.release(0.05 - 5e-10) == ["a"]  # within a nanosecond of the due time
    assert line.release(0.059) == []
    assert line.release(0.07) == ["b"]
    assert line.release(1.0) == []


def test_blackout_kill_and_schedule():
    f = FaultSpec(kill=[(3, 12.5), (1, 0.0), (3, 4.0)], blackout=[(20.0, 5.0), (40.0, 1.0)])
    assert [f.dark(t) for t in (19.99, 20.0, 24.99, 25.0, 40.5, 41.0)] == [
        False, True, True, False, True, False]
    assert not FaultSpec().dark(20.0)
    assert (f.kill_time(3), f.kill_time(1), f.kill_time(2)) == (4.0, 0.0, math.inf)
    assert f.kill_schedule() == [(0.0, 1), (4.0, 3), (12.5, 3)]
    assert f.killed() == {1, 3}


@pytest.mark.parametrize("drop,outlier", [(0.0, 0.0), (0.4, 0.0), (0.0, 0.4), (0.3, 0.3)])
def test_a_detection_fault_draws_four_numbers_whatever_it_decides(drop, outlier):
    f = FaultSpec(drop_rate=drop, outlier_rate=outlier)
    rng, ref = np.random.default_rng(3), np.random.default_rng(3)
    for _ in range(100):
        d, o = ref.random(2)
        px = ref.random(2)
        if d < drop:
            want = (True, None)
        elif o < outlier:
            want = (True, (px[0] * 1279, px[1] * 719))
        else:
            want = (False, None)
        assert f.corrupt_detection(rng, 1280, 720) == want


def test_the_nodes_get_the_lockstep_seeds():
    sc = load_scenario(config_dir() / "scenarios" / "default.yaml",
                       ["formation.size=3", "seed=7", "faults.drop_rate=0.1"])
    world = build_world(sc)
    p = node_parameters(world, 2)
    assert p["follower"]["fault_seed"] == link_seed(7, 2) == 9
    assert p["camera_simulator"]["seed"] == camera_seed(7, 2) == 7002
    assert peer_link_seed(9) == 9 + PEER_SEED_OFFSET
    assert p["follower"]["fault_drop_rate"] == p["camera_simulator"]["drop_rate"] == 0.1
