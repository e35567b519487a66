"""Range-limited peers: only the peers that can bind the cell are kept, and the runs are
the runs with every peer. The radius and the edge cases are worked out by hand below."""

import math

import numpy as np
import pytest

from formation_follower.core.avoidance.avoid import AvoidanceSettings, avoid
from formation_follower.core.avoidance.grid import UniformGrid
from formation_follower.core.avoidance.peers import PeerBuffer, PeerRange, peer_range
from formation_follower.core.avoidance.voronoi import PeerState
from formation_follower.core.params.follower_params import make_params
from formation_follower.paths import config_dir
from formation_follower.runners.lockstep import LockstepSim
from formation_follower.sim.scenario.load import load_scenario
from formation_follower.sim.scenario.world import build_world

P = make_params({})  # radius 2, margin 0.25, peerMaxSpeed 4, peerMaxAccel 2, T 0.25, ...
KEYS = P.subset(AvoidanceSettings)
SCENARIOS = config_dir() / "scenarios"


def test_the_radius_by_hand():
    # stopping reach at 4 m/s: 4 x 0.25 + 16 / (2 x 2) = 5 m; r_max = 1 + 0.25 + 0.5;
    # both close 2 x 4 m/s for peerTimeout 0.5 s: 4 m
    assert peer_range(P) == pytest.approx(2.0 * (5.0 + 1.75) + 4.0)  # 17.5 m
    lim = PeerRange.of(P)
    assert (lim.keep, lim.hear) == pytest.approx((17.5, 17.5 + 4.0 * 4.0 / 10.0))
    assert PeerRange.of(make_params({"peerRangeLimit": False})) == PeerRange(math.inf, math.inf)


def test_a_peer_at_the_edge_cannot_bind_and_a_nearer_one_can():
    """The worst case of a peer at R at its stamp: both fly head-on at peerMaxSpeed for
    peerTimeout (the state's last use); the UAV's 5 m setpoint towards it is its whole
    horizon segment. At R the half-plane is 0.25 m beyond it; 0.6 m nearer it binds."""
    r = peer_range(P)
    t = 0.5  # the state is peerTimeout old: predicted 2 m towards the UAV, margin 0.25 m
    own = (2.0, 0.0)  # the UAV flew 2 m towards it since the stamp (it was at the origin)

    def setpoint_with_peer_at(d):
        peer = PeerState(2, 0.0, (d, 0.0), (-4.0, 0.0))
        return avoid((5.0, 0.0), own, 1, (peer,), t, KEYS, speed=4.0)

    # b = (R - 4) / 2 - (1.25 + 0.25) = 5.25 m > 5 m: unchanged
    assert setpoint_with_peer_at(r) == ((5.0, 0.0), False)
    out, changed = setpoint_with_peer_at(r - 0.6)  # b = 4.95 m: cut
    assert changed and out[0] < 5.0


def test_the_buffer_keeps_within_R_forgets_in_the_band_and_hears_nothing_beyond():
    lim = PeerRange.of(P)
    buf = PeerBuffer({"uav2": 2, "uav3": 3}, 0.8, limits=lim)
    own = (10.0, -3.0)
    edge = (own[0] + lim.keep, own[1])  # exactly at R: kept
    assert buf.hears("uav2", edge, own)
    assert buf.add("uav2", 1.0, 1.0, edge, (0.0, 0.0), own) is None
    assert [s.uav for s in buf.states(1.0)] == [2]
    # a hair beyond R, in the band: heard, and the peer is forgotten (alive and away)
    just_out = (own[0] + lim.keep + 1e-9, own[1])
    assert buf.hears("uav2", just_out, own)
    assert buf.add("uav2", 1.1, 1.1, just_out, (0.0, 0.0), own) is None
    assert buf.states(1.1) == ()
    # the band's edge is heard; beyond it nothing reaches the buffer
    assert buf.hears("uav3", (own[0], own[1] - lim.hear), own)
    assert not buf.hears("uav3", (own[0], own[1] - lim.hear - 1e-9), own)
    # an unknown own position (no odometry yet): heard and kept
    assert buf.hears("uav3", (1e5, 0.0), None)
    assert buf.add("uav3", 1.2, 1.2, (1e5, 0.0), (0.0, 0.0), None) is None
    # the order check still sees the forgotten peer's stamp
    assert "out of order" in buf.add("uav2", 1.05, 1.2, edge, (0.0, 0.0), own)


def test_a_scoped_peer_is_kept_at_any_distance():
    buf = PeerBuffer({"uav2": 2}, 0.8, limits=PeerRange(5.0, 6.0), scope=("uav2",))
    assert buf.hears("uav2", (100.0, 0.0), (0.0, 0.0))
    buf.add("uav2", 1.0, 1.0, (100.0, 0.0), (0.0, 0.0), (0.0, 0.0))
    assert buf.states(1.0)[0].position == (100.0, 0.0)


def test_the_grid_finds_every_point_within_a_cell_of_a_place():
    rng = np.random.default_rng(3)
    pts = rng.uniform(-50.0, 50.0, size=(300, 2))
    grid = UniformGrid(7.0)
    for k, (x, y) in enumerate(pts):
        grid.insert(k, x, y)
    for x, y in rng.uniform(-60.0, 60.0, size=(40, 2)):
        near = set(grid.near(x, y))
        inside = {k for k, (px, py) in enumerate(pts) if math.hypot(px - x, py - y) <= 7.0}
        assert inside <= near  # every one within the cell's side, by brute force
        assert len(near) < len(pts)
    with pytest.raises(ValueError, match="grid cell"):
        UniformGrid(0.0)


@pytest.mark.parametrize("sets, scoped", [
    (("formation.size=12", "duration=15", "faults.kill=[{uav: 3, at: 5.0}]",
      "camera.noise_px=1.0"), False),
    # liveRingSpacing counts the formation's lost UAVs: its peers are kept at any distance
    (("formation.size=12", "duration=15", "follower.file=exact.yaml",
      "faults.kill=[{uav: 3, at: 5.0}]"), True),
])
def test_range_limited_runs_equal_the_all_peer_runs(sets, scoped):
    """N = 12 (a ring 23 m across: the far side is beyond R) with and without the limit.

    (With ``faults.drop_rate`` each receiver draws once per state it hears: fewer states
    heard, another realisation of the same loss.)"""
    runs = []
    for limit in ("true", "false"):
        sc = load_scenario(SCENARIOS / "default.yaml",
                           (*sets, f"follower.overrides={{peerRangeLimit: {limit}}}"))
        sim = LockstepSim(build_world(sc))
        runs.append((sim.run(), sim))
    (a, sim_a), (b, sim_b) = runs
    for name in ("positions", "setpoint", "avoided", "alive", "detected"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert a.rejected == b.rejected
    held = [len(buf.latest) for buf in sim_a.peer_net.buffers.values()]
    # every peer heard without the limit; with it, some left out (unless scoped)
    assert all(len(buf.latest) == 11 for buf in sim_b.peer_net.buffers.values())
    assert (min(held) == 11) if scoped else (max(held) < 11)


def test_the_follower_node_drops_far_states_first_and_forgets_a_peer_in_the_band():
    import os

    import rclpy
    from rclpy.context import Context

    from formation_follower.tools.bad_inputs import NOW, odometry, sim_time_follower

    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    try:
        node = sim_time_follower(ctx)
        node._on_odometry(odometry(NOW - 0.6))  # own, at the origin, before the states
        node._on_peer_state("uav2", odometry(NOW - 0.6, 15.0))  # 15 m: kept
        assert [s.uav for s in node.peers.states(NOW)] == [2]
        node._on_peer_state("uav2", odometry(NOW - 0.1, 18.0))  # in the band: forgotten
        assert node.peers.states(NOW) == ()
        node._on_peer_state("uav3", odometry(NOW - 0.1, 19.2))  # beyond: not heard
        assert "uav3" not in node.peers.stamps and sum(node.rejected.values()) == 0
        node.destroy_node()
    finally:
        rclpy.shutdown(context=ctx)
