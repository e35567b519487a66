"""A held peer the UAV can no longer stop short of: the goal set back and slid round it
(``heldBrakeAccel``; core/avoidance/avoid.py ``braking_plane``, docs/avoidance.md (H1)).

By hand: the ground covered before stopping, ``g = v_c T + v_c^2 / (2 a)``, against the
room left before the held disc. In closed loop: original.yaml's ring of six on the
figure-8 at 6 m/s, the speed sweep's faults, uav2 killed at 20 s; the nearest live UAV to
the lost one's last position is measured from the logged positions (docs/research/speed.md,
"The lost UAV's last position").
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from follower_fixtures import CONFIG, SWEEPS

from formation_follower.core.avoidance.avoid import AvoidanceSettings, braking_plane, cell_of
from formation_follower.core.avoidance.voronoi import PeerState
from formation_follower.core.params.files import load_params_file
from formation_follower.runners.lockstep import LockstepSim
from formation_follower.sim.analysis.metrics import compute_metrics
from formation_follower.sim.scenario.load import load_scenario
from formation_follower.sim.scenario.world import build_world

P = AvoidanceSettings(collisionRadius=2.0, avoidanceMargin=0.0, peerTimeout=0.5,
                      peerMaxSpeed=4.0, peerMaxAccel=2.0, peerMarginMax=1.0,
                      avoidanceRightShift=0.0, avoidanceHorizon=0.25, peerForgetTime=0.0,
                      avoidanceHeldShift=0.0, avoidanceSideHold=1.0, heldBrakeAccel=2.0)


@pytest.mark.parametrize(("q", "v", "plane"), [
    # head on at 5 m/s, 6 m from the centre of a 3 m disc: g = 1.25 + 6.25 = 7.5 m of the
    # 3 m left, the goal 4.5 m behind the UAV
    ((6.0, 0.0), (5.0, 0.0), (1.0, 0.0, -4.5)),
    # a 3-4-5 at 5 m/s east: closing at 3 m/s, g = 0.75 + 2.25 = 3 m of the 2 m left
    ((3.0, 4.0), (5.0, 0.0), (0.6, 0.8, -1.0)),
    # closing at 1 m/s: g = 0.25 + 0.25 = 0.5 m of the 3 m left, it stops in time
    ((6.0, 0.0), (1.0, 0.0), None),
    # passing beside it, or leaving it: no closing speed
    ((6.0, 0.0), (0.0, 5.0), None),
    ((6.0, 0.0), (-5.0, 0.0), None),
])
def test_the_braking_plane_by_hand(q, v, plane):
    got = braking_plane((0.0, 0.0), q, 3.0, v, P)
    assert got == (None if plane is None else pytest.approx(plane))
    # only the relative geometry matters
    moved = braking_plane((10.0, -5.0), (q[0] + 10.0, q[1] - 5.0), 3.0, v, P)
    assert moved == (None if plane is None else pytest.approx(plane))


def test_a_held_peer_gets_a_braking_plane_only_with_the_velocity_and_the_key():
    # silent for 2 s: held, radius 2 r + e = 3 m; at (6, 0), the UAV closing at 5 m/s
    peer = PeerState(2, 8.0, (6.0, 0.0), (0.0, 0.0))
    planes, held = cell_of((peer,), (0.0, 0.0), 1, 10.0, P, None, None, (5.0, 0.0))
    assert planes == [pytest.approx((1.0, 0.0, 3.0)), pytest.approx((1.0, 0.0, -4.5))]
    assert held == (2, 2)  # passed to the goal's side as the held plane is
    for keys, vel in ((P, None), (replace(P, heldBrakeAccel=0.0), (5.0, 0.0))):
        planes, held = cell_of((peer,), (0.0, 0.0), 1, 10.0, keys, None, None, vel)
        assert planes == [pytest.approx((1.0, 0.0, 3.0))] and held == (2,)
    # a live peer (heard 0.1 s ago) is not braked for: it yields its half
    live = PeerState(2, 9.9, (6.0, 0.0), (0.0, 0.0))
    planes, _ = cell_of((live,), (0.0, 0.0), 1, 10.0, P, None, None, (5.0, 0.0))
    assert len(planes) == 1


def _nearest_to_the_lost(*sets: str) -> tuple[float, dict]:
    """The nearest live UAV to the killed one's last logged position (m), and the metrics."""
    sc = load_scenario(SWEEPS / "speed.yaml", (
        "formation={size: 6, side: 6.0, altitude: 7.93}", "follower.file=original.yaml",
        "tracker={constraints: fast}", "seed=2",
        "faults={drop_rate: 0.05, latency: 0.03, outlier_rate: 0.0, kill: [{uav: 2, at: 20.0}]}",
        "target.path={type: figure8, center: [0.0, 0.0], size: 60.0, speed: 6.0, "
        "max_accel: 2.0}") + sets)
    log = LockstepSim(build_world(sc)).run()
    lost = int(np.flatnonzero(~log.alive[-1])[0])
    k = int(np.argmax(~log.alive[:, lost])) - 1  # its last live tick
    rel = log.positions[k + 1:, :, :2] - log.positions[k, lost, :2]
    dist = np.where(log.alive[k + 1:], np.hypot(rel[..., 0], rel[..., 1]), np.inf)
    return float(dist.min()), compute_metrics(log)


def test_a_ring_at_6_m_s_keeps_2_m_from_the_lost_uavs_last_position():
    # without the rule the UAV behind it is carried 1.42 m from the disc's centre by the
    # tracker's lag (the goal was kept out of the disc, the UAV not)
    near, m = _nearest_to_the_lost()
    assert near >= 2.0 and m["min_separation"] >= 2.0, (near, m)
    assert m["target_visible_all"] >= 0.9, m
    off, _ = _nearest_to_the_lost("follower.overrides.heldBrakeAccel=0.0")
    assert off < 2.0, off


def test_the_brake_is_on_in_exact_and_original_only():
    for name, a in (("exact", 2.0), ("original", 2.0), ("mixing", 3.0)):
        assert load_params_file(CONFIG / f"{name}.yaml").heldBrakeAccel == a, name
        assert load_params_file(CONFIG / f"thesis_{name}.yaml").heldBrakeAccel == 0.0, name
