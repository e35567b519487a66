"""A held peer passed to the side with feed-forward (``heldSweepTime``; core/avoidance/avoid.py
``swept_plane``, docs/avoidance.md).

By hand: the disc of a held peer, fixed in the world, swept through the target's frame from
``q`` to ``q - v_T heldSweepTime``, and the half-plane at the sweep's point nearest the UAV.
In closed loop: exact.yaml's ring of six on the square with stops at 4 m/s, the speed sweep's
faults, uav2 killed at 20 s (docs/research/speed.md, "Faults at speed").
"""

from __future__ import annotations

import math
from dataclasses import replace

import pytest
from follower_fixtures import CONFIG, SWEEPS

from formation_follower.core.avoidance.avoid import AvoidanceSettings, cell_of, swept_plane
from formation_follower.core.avoidance.voronoi import PeerState
from formation_follower.core.params.files import load_params_file
from formation_follower.runners.lockstep import LockstepSim
from formation_follower.sim.analysis.metrics import compute_metrics
from formation_follower.sim.scenario.load import load_scenario
from formation_follower.sim.scenario.world import build_world

P = AvoidanceSettings(collisionRadius=2.0, avoidanceMargin=0.0, peerTimeout=0.5,
                      peerMaxSpeed=4.0, peerMaxAccel=2.0, peerMarginMax=1.0,
                      avoidanceRightShift=0.0, avoidanceHorizon=0.25, peerForgetTime=0.0,
                      avoidanceHeldShift=0.0, avoidanceSideHold=1.0)


@pytest.mark.parametrize(("q", "plane"), [
    # the sweep (6, 1) -> (0, 1) passes 1 m north of the UAV: out of it by 1 - 3 m
    ((6.0, 1.0), (0.0, 1.0, -2.0)),
    # (3, 2) -> (-3, 2): nearest at (0, 2)
    ((3.0, 2.0), (0.0, 1.0, -1.0)),
    # behind the UAV, swept away from it: the disc itself, 5 m off (a 3-4-5)
    ((-3.0, -4.0), (-0.6, -0.8, 2.0)),
    # swept over the UAV: its own side of the disc where it is now, the whole radius
    ((3.0, 0.0), (1.0, 0.0, -3.0)),
])
def test_the_plane_of_a_swept_disc_by_hand(q, plane):
    # the frame moves east at 6 m/s, heldSweepTime 1 s: S = (6, 0); r = 3 m
    assert swept_plane((0.0, 0.0), q, 3.0, (6.0, 0.0)) == pytest.approx(plane)
    # the own position does not matter, only the relative geometry
    moved = swept_plane((10.0, -5.0), (q[0] + 10.0, q[1] - 5.0), 3.0, (6.0, 0.0))
    assert moved == pytest.approx(plane)


def test_a_held_peer_is_swept_with_the_sweep_time_and_lead_shifted_without():
    # a peer silent for 2 s (held: margin min(4 x 2, 1) = 1 m, radius 2 r + e = 3 m, the
    # UAV keeps the whole distance), at (6, 1), 6.08 m away; the frame moves east at
    # 6 m/s with the lead L = (6, 0) m
    peer = PeerState(2, 8.0, (6.0, 1.0), (0.0, 0.0))
    frame = ((6.0, 0.0), (6.0, 0.0))
    d = math.hypot(6.0, 1.0)
    (ax, ay, b), = cell_of((peer,), (0.0, 0.0), 1, 10.0, P, frame)[0]
    # heldSweepTime 0: a . (x + L) <= d - 3, the own position out of it (stop before it)
    assert (ax, ay) == pytest.approx((6.0 / d, 1.0 / d))
    assert b == pytest.approx(d - 3.0 - 6.0 * 6.0 / d)
    assert b < 0.0
    # 1 s: the sweep (6, 1) -> (0, 1), passed 3 m to the south of its line
    planes, held = cell_of((peer,), (0.0, 0.0), 1, 10.0, replace(P, heldSweepTime=1.0), frame)
    assert planes == [pytest.approx((0.0, 1.0, -2.0))] and held == (2,)
    # no frame (no feed-forward): the disc where it was heard either way
    for keys in (P, replace(P, heldSweepTime=1.0)):
        (ax, ay, b), = cell_of((peer,), (0.0, 0.0), 1, 10.0, keys, None)[0]
        assert (ax, ay, b) == pytest.approx((6.0 / d, 1.0 / d, d - 3.0))


def _six_lose_one(*sets: str) -> dict:
    sc = load_scenario(SWEEPS / "speed.yaml", (
        "formation={size: 6, side: 6.0, altitude: 7.93}", "follower.file=exact.yaml",
        "tracker={constraints: fast}", "seed=2",
        "faults={drop_rate: 0.05, latency: 0.03, outlier_rate: 0.0, kill: [{uav: 2, at: 20.0}]}",
        "target.path={type: waypoints, points: [[0.0, 0.0], [30.0, 0.0], [30.0, 30.0], "
        "[0.0, 30.0], [0.0, 0.0]], speed: 4.0, pauses: [[7.5, 3.0], [18.0, 3.0], [28.5, 3.0]], "
        "max_accel: 2.0}") + sets)
    return compute_metrics(LockstepSim(build_world(sc)).run())


def test_a_ring_of_six_passes_the_disc_of_the_lost_uav():
    # stopping before the disc, the neighbour of the hole east of it stands in the world
    # while the ring turns west at the corner and falls 11.6 m behind (0.83)
    m = _six_lose_one()
    assert m["target_visible_all"] >= 0.95 and m["min_separation"] >= 2.0, m
    off = _six_lose_one("follower.overrides.heldSweepTime=0.0")
    assert off["target_visible_all"] < 0.9, off


def test_the_sweep_is_on_in_exact_and_original_only():
    for name, t_s in (("exact", 1.0), ("original", 1.0), ("mixing", 1.0)):
        assert load_params_file(CONFIG / f"{name}.yaml").heldSweepTime == t_s, name
        assert load_params_file(CONFIG / f"thesis_{name}.yaml").heldSweepTime == 0.0, name
