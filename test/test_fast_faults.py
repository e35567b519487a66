"""Fast targets with faults, lockstep, simulated time (docs/research/speed.md, "Faults at
speed"); the base scenario is the speed sweep's (research/sweeps/speed.yaml):

- the exact law's triangle on the 25 m circle at 6 m/s with 30 ms of detection latency keeps
  the target in every camera: its heading follows the target estimate moved on to now,
  not the image's;
- the original law's triangle on the square with its stops keeps the target in every
  camera: it heads to the target while it or the target moves (``targetYawSpeed``);
- a ring of six that loses a UAV re-forms on its circle (``liveRingRadius``) and keeps the
  target in every camera; without it the neighbours of the empty place cut inwards.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from follower_fixtures import CONFIG, SWEEPS

from formation_follower.core.laws.live_size import RingSize, on_ring, ring_radius
from formation_follower.core.params.files import load_params_file
from formation_follower.core.params.follower_params import make_params
from formation_follower.runners.lockstep import LockstepSim
from formation_follower.sim.analysis.metrics import compute_metrics
from formation_follower.sim.scenario.load import load_scenario
from formation_follower.sim.scenario.world import build_world

SWEEP = SWEEPS / "speed.yaml"
NO_FAULTS = "faults={drop_rate: 0.0, latency: 0.0, outlier_rate: 0.0, kill: []}"


def run(*sets: str):
    """The lockstep log of the sweep's base scenario with ``sets``, without noise."""
    return LockstepSim(build_world(load_scenario(SWEEP, (
        "camera.noise_px=0.0", NO_FAULTS, "tracker.constraints=fast") + sets))).run()


def test_the_exact_triangle_keeps_a_6_m_s_circle_with_30_ms_latency():
    log = run("follower.file=exact.yaml", "duration=25.0", "faults.latency=0.03",
              "target.path={type: circle, center: [-25.0, 0.0], radius: 25.0, speed: 6.0, "
              "max_accel: 2.0}")
    m = compute_metrics(log)
    # heading at the image's estimate (30-70 ms behind at 6 m/s): 0.78, the ring's centre
    # 5.4 m off the target after 25 s
    assert m["target_visible_all"] >= 0.9, m
    late = log.t >= 5.0
    centre = log.positions[late, :, :2].mean(axis=1) - log.target[late, :2]
    assert np.hypot(centre[:, 0], centre[:, 1]).max() < 1.5


def test_the_original_triangle_keeps_a_target_that_stops_and_starts():
    # the square with three 3 s stops at 4 m/s, the sweep's faults (seed 0): the triangle
    # facing its centre overshoots each stop and trails each start by more than its
    # inradius and loses the target under one camera (0.898); heading to the target while
    # it or the target moves (targetYawSpeed) keeps it
    def visible(*sets: str) -> float:
        log = LockstepSim(build_world(load_scenario(SWEEP, (
            "formation={size: 3, side: 6.0, altitude: 5.79}", "follower.file=original.yaml",
            "tracker.constraints=fast", "target.path={type: waypoints, points: [[0.0, 0.0], "
            "[30.0, 0.0], [30.0, 30.0], [0.0, 30.0], [0.0, 0.0]], speed: 4.0, pauses: "
            "[[7.5, 3.0], [18.0, 3.0], [28.5, 3.0]], max_accel: 2.0}") + sets))).run()
        m = compute_metrics(log)
        assert m["min_separation"] >= 2.0, m
        return float(m["target_visible_all"])

    assert visible() >= 0.95
    assert visible("follower.overrides.targetYawMaxSize=0") < 0.9


def _six_lose_one(ring_radius_on: bool):
    """exact.yaml's ring of six on the random path at 1 m/s (medium set), uav2 killed at 5 s."""
    log = run("formation={size: 6, side: 6.0, altitude: 7.93}", "follower.file=exact.yaml",
              "tracker.constraints=medium", "duration=20.0", "faults.kill=[{uav: 2, at: 5.0}]",
              "target.path={type: random, speed: 1.0, area: [80.0, 80.0], max_accel: 2.0}",
              f"follower.overrides.liveRingRadius={str(ring_radius_on).lower()}")
    return compute_metrics(log), log


def test_a_ring_of_six_that_loses_one_re_forms_on_its_circle():
    m, log = _six_lose_one(True)
    assert m["target_visible_all"] >= 0.9 and m["min_separation"] >= 2.0, m
    assert m["bearing_gap_max"] <= 1.5 * 360.0 / 5
    rel = log.positions[-1, log.alive[-1], :2] - log.target[-1, :2]
    # none inside the ring of N (R = a = 6 m) by more than the shape test's 2 m (5.3-8.0 m)
    assert np.hypot(rel[:, 0], rel[:, 1]).min() > 4.0
    off, log_off = _six_lose_one(False)
    # without it the hole's neighbours cut inwards, one under its own camera (0.39)
    assert off["target_visible_all"] < 0.6, off
    rel = log_off.positions[-1, log_off.alive[-1], :2] - log_off.target[-1, :2]
    assert np.hypot(rel[:, 0], rel[:, 1]).min() < 3.0


def test_on_ring_and_ring_radius_by_hand():
    # the ray from the target (1, 1) through (4, 5) (3-4-5) meets the circle of 10 at (7, 9)
    assert on_ring((4.0, 5.0), (1.0, 1.0), 10.0) == pytest.approx((7.0, 9.0))
    assert on_ring((1.0, 1.0), (1.0, 1.0), 10.0) == (1.0, 1.0)
    keys = make_params({"formationSize": 6, "liveRingRadius": True}).subset(RingSize)
    assert ring_radius(keys, 5) == pytest.approx(6.0)  # the hexagon's: a
    assert ring_radius(keys, 6) is None and ring_radius(keys, 1) is None
    eight = make_params({"formationSize": 8, "liveRingRadius": True}).subset(RingSize)
    assert ring_radius(eight, 7) == pytest.approx(6.0 / (2.0 * math.sin(math.pi / 8)))
    off = make_params({"formationSize": 6}).subset(RingSize)
    assert ring_radius(off, 5) is None


def test_live_ring_radius_is_on_in_exact_and_original_only():
    for name, on in (("exact", True), ("original", True), ("mixing", False)):
        assert load_params_file(CONFIG / f"{name}.yaml").liveRingRadius is on, name
        assert not load_params_file(CONFIG / f"thesis_{name}.yaml").liveRingRadius, name
