"""Fast targets in lockstep, simulated time (the feed-forward, core/laws/feed_forward.py):

- a target that speeds up from 0 to 5 m/s is tracked: every camera keeps it, the ring
  ends up moving at its speed, close round it;
- a 5 m/s circle (25 m) passes with the feed-forward and fails without it;
- a UAV blinded for 5 s at 5 m/s keeps its place on the formation's fused estimate, and
  loses it on its own camera's alone.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from formation_follower.paths import config_dir
from formation_follower.runners.lockstep import LockstepSim
from formation_follower.sim.analysis.metrics import compute_metrics
from formation_follower.sim.scenario.load import load_scenario
from formation_follower.sim.scenario.world import build_world

SCENARIO = config_dir() / "scenarios" / "default.yaml"
FAST = ("tracker.constraints=fast", "target.path.pauses=[]")


def run(*sets: str, blind: tuple[int, float, float] | None = None):
    """The lockstep log of ``default.yaml`` with ``sets``; ``blind``: (uav, start, seconds)
    that one UAV's camera sees nothing."""
    sim = LockstepSim(build_world(load_scenario(SCENARIO, FAST + sets)))
    if blind is not None:
        cam = sim.agents[blind[0] - 1].camera
        cam.faults = dataclasses.replace(cam.faults, blackout=[blind[1:]])
    return sim.run()


def ring_offsets(log) -> np.ndarray:
    """Each UAV's horizontal position relative to the target, (T, N, 2), metres."""
    return log.positions[:, :, :2] - log.target[:, None, :2]


def test_a_target_speeding_up_to_5_m_s_is_tracked():
    # 0 -> 5 m/s at 0.5 m/s^2 (10 s), then 10 s at 5 m/s
    log = run("formation.size=3", "duration=20", "target.path.max_accel=0.5",
              "target.path.points=[[0.0, 0.0], [200.0, 0.0]]", "target.path.speed=5.0")
    m = compute_metrics(log)
    assert m["target_speed_max"] == pytest.approx(5.0, abs=0.01)
    assert m["target_visible_all"] >= 0.99 and m["min_separation"] >= 4.0, m
    end = log.t >= 17.0
    centre = log.positions[end, :, :2].mean(axis=1) - log.target[end, :2]
    assert np.abs(centre).max() < 1.0  # the ring round the target, not behind it
    speed = np.gradient(log.positions[end, 0, 0], log.t[end])
    assert speed.mean() == pytest.approx(5.0, abs=0.05)


@pytest.mark.parametrize("law", ["exact", "mixing"])
def test_a_5_m_s_circle_passes_with_the_feed_forward_and_fails_without(law):
    sets = ("formation.size=3", "duration=30", f"follower.file={law}.yaml",
            "target.path.type=circle",
            "target.path.circle={center: [-25.0, 0.0], radius: 25.0, speed: 5.0}")
    on = compute_metrics(run(*sets))
    off = compute_metrics(run(*sets, "follower.overrides.feed_forward={enabled: false}"))
    assert on["target_speed_max"] == pytest.approx(5.0, abs=0.01)
    assert on["target_visible_all"] >= 0.9 and on["min_separation"] >= 2.0, on
    assert on["bearing_gap_max"] <= 1.5 * 120.0, on
    assert off["target_visible_all"] < 0.5, off  # the ring trails the target


def test_a_blinded_uav_keeps_its_place_on_the_fused_estimate():
    sets = ("formation.size=4", "formation.altitude=7.0", "duration=22",
            "target.path.points=[[0.0, 0.0], [200.0, 0.0]]", "target.path.speed=5.0")
    span = (2, 12.0, 5.0)  # uav2 sees nothing from 12 s to 17 s
    shared = run(*sets, blind=span)
    alone = run(*sets, "follower.overrides.feed_forward={shared: false}", blind=span)
    k0, k1 = np.searchsorted(shared.t, [11.9, 17.0])
    for log in (shared, alone):
        assert not log.detected[k0 + 5:k1, 1].any()  # blind indeed
    drift = np.linalg.norm(ring_offsets(shared)[k0:k1, 1] - ring_offsets(shared)[k0, 1], axis=1)
    assert drift.max() < 1.0
    assert compute_metrics(shared)["min_separation"] >= 2.0
    lost = np.linalg.norm(ring_offsets(alone)[k0:k1, 1] - ring_offsets(alone)[k0, 1], axis=1)
    assert lost.max() > 3.0  # without the peers' estimate it drops its lead
