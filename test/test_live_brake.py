"""Two live UAVs that can no longer stop apart: each sets its goal back by its half
(``liveBrakeAccel``; core/avoidance/avoid.py ``live_braking_plane``, docs/avoidance.md (H2)).

By hand: the ground the pair closes before both have stopped relative to each other,
``g_rel = v_c T + v_c^2 / (4 a)``, against the cell's room ``b = d / 2 - r``. In closed
loop: mixing.yaml's ring of six on the speed sweep's random path at 6 m/s, fast tracker,
its faults, uav2 killed at 20 s; the closest pair of live UAVs is measured from the
logged positions by ``compute_metrics`` (``min_separation``).
"""

from __future__ import annotations

from dataclasses import replace

import pytest
from follower_fixtures import CONFIG, SWEEPS
from test_avoidance import P as CELL

from formation_follower.core.avoidance.avoid import avoid, cell_of, live_braking_plane
from formation_follower.core.avoidance.voronoi import PeerState
from formation_follower.core.params.files import load_params_file
from formation_follower.runners.lockstep import LockstepSim
from formation_follower.sim.analysis.metrics import compute_metrics
from formation_follower.sim.scenario.load import load_scenario
from formation_follower.sim.scenario.world import build_world

P = replace(CELL, liveBrakeAccel=2.0)  # r = 1 m (no margin), T = 0.25 s


@pytest.mark.parametrize(("plane", "v", "v_peer", "out"), [
    # head on, 3 and 1 m/s: v_c = 4, g_rel = 1 + 16 / 8 = 3 m, a half of 1.5 m of the 0.5
    # m left: the goal 1 m behind the UAV
    ((1.0, 0.0, 0.5), (3.0, 0.0), (-1.0, 0.0), (1.0, 0.0, -1.0)),
    # a 3-4-5 at 5 m/s east to a still peer: v_c = 3, g_rel = 0.75 + 1.125 = 1.875 m
    ((0.6, 0.8, 0.5), (5.0, 0.0), (0.0, 0.0), (0.6, 0.8, -0.4375)),
    # the same with 1 m of room: its half, 0.9375 m, fits
    ((0.6, 0.8, 1.0), (5.0, 0.0), (0.0, 0.0), (0.6, 0.8, 1.0)),
    # both at 6 m/s east (carried by the same frame): no closing speed
    ((1.0, 0.0, 0.2), (6.0, 0.0), (6.0, 0.0), (1.0, 0.0, 0.2)),
    # the peer faster away, and the UAV leaving: none either
    ((1.0, 0.0, 0.2), (4.0, 0.0), (5.0, 0.0), (1.0, 0.0, 0.2)),
    ((1.0, 0.0, 0.2), (-2.0, 0.0), (0.0, 0.0), (1.0, 0.0, 0.2)),
])
def test_the_live_braking_plane_by_hand(plane, v, v_peer, out):
    assert live_braking_plane(plane, v, v_peer, P) == pytest.approx(out)
    # only the relative velocity matters: the target's frame carries both alike
    moved = live_braking_plane(plane, (v[0] - 6.0, v[1] + 2.0), (v_peer[0] - 6.0,
                                                                 v_peer[1] + 2.0), P)
    assert moved == pytest.approx(out)


def test_a_live_peer_is_braked_for_only_with_the_velocity_and_the_key():
    # heard now at (4, 0) closing at 4 m/s: b = 4 / 2 - 1 = 1 m, half of g_rel = 3 m: 1.5 m
    peer = PeerState(2, 10.0, (4.0, 0.0), (-1.0, 0.0))
    planes, held = cell_of((peer,), (0.0, 0.0), 1, 10.0, P, None, None, (3.0, 0.0))
    assert planes == [pytest.approx((1.0, 0.0, -0.5))] and held == (None,)
    for keys, vel in ((P, None), (replace(P, liveBrakeAccel=0.0), (3.0, 0.0))):
        planes, _ = cell_of((peer,), (0.0, 0.0), 1, 10.0, keys, None, None, vel)
        assert planes == [pytest.approx((1.0, 0.0, 1.0))]
    # with feed-forward (the frame at 6 m/s east, no lead) another formation's UAV is not
    # braked for: its plane keeps the UAV's whole motion off (FF3)
    frame = ((6.0, 0.0), (0.0, 0.0))
    for mates, b in ((frozenset({1, 2}), -0.5), (frozenset({1}), 1.0)):
        planes, _ = cell_of((peer,), (0.0, 0.0), 1, 10.0, P, frame, mates, (3.0, 0.0))
        assert planes == [pytest.approx((1.0, 0.0, b))], mates
    # a held peer (silent for 2 s) keeps its own rules: no live braking plane
    old = PeerState(2, 8.0, (6.0, 0.0), (-1.0, 0.0))
    planes, _ = cell_of((old,), (0.0, 0.0), 1, 10.0, P, None, None, (3.0, 0.0))
    assert planes == [pytest.approx((1.0, 0.0, 3.0))]


def test_a_far_peer_closing_fast_is_not_left_out_of_the_cell():
    # 10 m away, both at 6 m/s head on: the cell's plane (b = 4 m) cannot bind a goal 0.5 m
    # out, but v_c = 12 m/s, g_rel = 3 + 18 = 21 m: b = 4 - 10.5 = -6.5, the goal set back
    peer = PeerState(2, 10.0, (10.0, 0.0), (-6.0, 0.0))
    x, changed = avoid((0.5, 0.0), (0.0, 0.0), 1, (peer,), 10.0, P, 6.0,
                       velocity=(6.0, 0.0))
    assert changed and x == pytest.approx((-6.5, 0.0))
    assert avoid((0.5, 0.0), (0.0, 0.0), 1, (peer,), 10.0, P, 6.0) == ((0.5, 0.0), False)


def _mixing_ring(*sets: str) -> dict:
    sc = load_scenario(SWEEPS / "speed.yaml", (
        "formation={size: 6, side: 6.0, altitude: 7.93}", "follower.file=mixing.yaml",
        "tracker={constraints: fast}", "seed=2",
        "faults={drop_rate: 0.05, latency: 0.03, outlier_rate: 0.0, kill: [{uav: 2, at: 20.0}]}",
        "target.path={type: random, speed: 6.0, area: [80.0, 80.0], max_accel: 2.0}") + sets)
    return compute_metrics(LockstepSim(build_world(sc)).run())


def test_a_mixing_ring_at_6_m_s_keeps_its_live_uavs_2_m_apart():
    # with the held disc stopped before and no braking, uav3 stops short of uav2's disc and
    # uav4, carried by the target's velocity, closes on it to 0.59 m
    m = _mixing_ring()
    assert m["min_separation"] >= 2.0 and m["target_visible_all"] >= 0.9, m
    off = _mixing_ring("follower.overrides={heldSweepTime: 0.0, heldBrakeAccel: 0.0, "
                       "liveBrakeAccel: 0.0}")
    assert off["min_separation"] < 2.0, off


def test_the_live_brake_is_on_in_mixing_only():
    for name, a in (("exact", 0.0), ("original", 0.0), ("mixing", 0.5)):
        assert load_params_file(CONFIG / f"{name}.yaml").liveBrakeAccel == a, name
        assert load_params_file(CONFIG / f"thesis_{name}.yaml").liveBrakeAccel == 0.0, name
