"""The lockstep run collects garbage less often while it runs (runners/lockstep.py
fewer_collections), and leaves the collector's thresholds as it found them."""

from __future__ import annotations

import gc

import pytest

from formation_follower.paths import config_dir
from formation_follower.runners.lockstep import LockstepSim, fewer_collections
from formation_follower.sim.scenario.load import load_scenario
from formation_follower.sim.scenario.world import build_world


@pytest.fixture
def thresholds():
    saved = gc.get_threshold()
    yield
    gc.set_threshold(*saved)


def test_young_threshold_raised_inside_and_restored(thresholds):
    gc.set_threshold(700, 11, 12)
    with fewer_collections(5000):
        assert gc.get_threshold() == (5000, 11, 12)
    assert gc.get_threshold() == (700, 11, 12)
    with pytest.raises(RuntimeError), fewer_collections(5000):
        raise RuntimeError("a failing run")
    assert gc.get_threshold() == (700, 11, 12)
    gc.set_threshold(20_000, 10, 10)  # already rarer: kept
    with fewer_collections(5000):
        assert gc.get_threshold() == (20_000, 10, 10)
    gc.set_threshold(0, 10, 10)  # automatic collection off: left off
    with fewer_collections(5000):
        assert gc.get_threshold() == (0, 10, 10)


def test_run_collects_less_often_and_restores(thresholds):
    gc.set_threshold(700, 10, 10)
    sim = LockstepSim(build_world(load_scenario(config_dir() / "scenarios" / "default.yaml", [
        "formation.size=3", "duration=0.5"])))
    seen = []
    sim.run(on_tick=lambda t, s: seen.append(gc.get_threshold()))
    assert seen and all(th == (10_000, 10, 10) for th in seen)
    assert gc.get_threshold() == (700, 10, 10)
