"""A peer heard only out of range is parked, and kept at any distance once it falls silent
(core/avoidance/peers.py ``PeerBuffer.park``): a UAV lost far from a receiver is still an
obstacle when the formation comes round to where it was.

By hand: the buffer's states before and after ``silence``. In closed loop: mixing.yaml's
ring of twelve on the 25 m circle at 2 m/s with the speed sweep's faults, uav2 killed at
20 s; uav8, on the far side of the ring then, passes its last position 12 s later. The
nearest live UAV to that position is measured from the logged positions, and every
receiver's held state of uav2 is checked against the lost UAV's last logged position.
"""

from __future__ import annotations

import os

import numpy as np
import pytest
from follower_fixtures import SWEEPS

from formation_follower.core.avoidance.peers import PeerBuffer, PeerRange
from formation_follower.core.params.follower_params import make_params
from formation_follower.runners.lockstep import LockstepSim
from formation_follower.sim.scenario.load import load_scenario
from formation_follower.sim.scenario.world import build_world

P = make_params({})
LIM = PeerRange.of(P)
OWN = (0.0, 0.0)


def _buffer() -> PeerBuffer:
    return PeerBuffer({"uav2": 2, "uav3": 3}, 0.8, limits=LIM, silence=0.5)


def test_a_peer_in_the_band_is_kept_once_silent_not_before():
    buf = _buffer()
    band = (LIM.keep + 1.0, 0.0)  # heard, not kept: alive and away
    assert buf.add("uav2", 1.0, 1.0, band, (1.0, 0.0), OWN) is None
    assert buf.states(1.0) == () and buf.states(1.5) == ()  # 0.5 s: not yet silent
    (s,) = buf.states(1.5 + 1e-6)
    assert (s.uav, s.stamp, s.position, s.velocity) == (2, 1.0, band, (1.0, 0.0))
    # heard again in the band: forgotten again, parked again
    assert buf.add("uav2", 2.0, 2.0, band, (0.0, 0.0), OWN) is None
    assert buf.states(2.0) == ()


def test_a_peer_beyond_hearing_is_parked_and_a_live_one_never_kept():
    buf = _buffer()
    far = (LIM.hear + 10.0, 0.0)
    assert not buf.hears("uav3", far, OWN)
    for t in (1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6):  # a far peer still talking
        buf.park("uav3", t, far, (0.0, 0.0))
        assert buf.states(t + 0.05) == ()
    buf.park("uav3", 1.2, (0.0, 0.0), (0.0, 0.0))  # older than the one set aside
    (s,) = buf.states(1.6 + 0.5 + 1e-6)  # then it falls silent
    assert (s.uav, s.stamp, s.position) == (3, 1.6, far)
    assert buf.stamps["uav3"] == 1.6  # a replay of an older state is out of order
    assert "out of order" in buf.add("uav3", 1.5, 3.0, (1.0, 0.0), (0.0, 0.0), OWN)


def test_a_kept_state_unparks_and_bad_or_unknown_ones_are_ignored():
    buf = _buffer()
    buf.park("uav2", 1.0, (500.0, 0.0), (0.0, 0.0))
    assert buf.add("uav2", 1.1, 1.1, (5.0, 0.0), (0.0, 0.0), OWN) is None  # near: kept
    assert [s.position for s in buf.states(3.0)] == [(5.0, 0.0)]  # not the parked one
    buf.park("uav3", 1.0, (float("nan"), 0.0), (0.0, 0.0))
    buf.park("uav9", 1.0, (500.0, 0.0), (0.0, 0.0))  # not an avoided peer
    assert not buf.parked and [s.uav for s in buf.states(9.0)] == [2]


def _ring(*sets: str) -> tuple[float, LockstepSim, int, np.ndarray]:
    sc = load_scenario(SWEEPS / "speed.yaml", (
        "formation={size: 12, side: 6.0, altitude: 12.64}", "follower.file=mixing.yaml",
        "tracker={constraints: fast}", "seed=2",
        "faults={drop_rate: 0.05, latency: 0.03, outlier_rate: 0.0, kill: [{uav: 2, at: 20.0}]}",
        "target.path={type: circle, center: [-25.0, 0.0], radius: 25.0, speed: 2.0, "
        "max_accel: 2.0}") + sets)
    sim = LockstepSim(build_world(sc))
    log = sim.run()
    lost = int(np.flatnonzero(~log.alive[-1])[0])
    k = int(np.argmax(~log.alive[:, lost])) - 1  # its last live tick
    rel = log.positions[k + 1:, :, :2] - log.positions[k, lost, :2]
    dist = np.where(log.alive[k + 1:], np.hypot(rel[..., 0], rel[..., 1]), np.inf)
    return float(dist.min()), sim, lost, log.positions[k, lost, :2]


def test_a_ring_coming_round_keeps_2_m_from_a_uav_lost_on_its_far_side(monkeypatch):
    near, sim, lost, last = _ring()
    assert near >= 2.0, near
    name = f"uav{lost + 1}"
    held = [buf.latest[name].position for r, buf in sim.peer_net.buffers.items() if r != name]
    assert len(held) == 11  # every live UAV, the far side too, holds it ...
    for q in held:  # ... where it was lost (its last state: under 0.1 s, 2 m/s, before)
        assert np.hypot(q[0] - last[0], q[1] - last[1]) < 0.3, (q, last)
    # without the parking the far side never hears of it, and uav8 flies into it
    monkeypatch.setattr(PeerBuffer, "park", lambda self, *a: None)
    blind, sim_b, _, _ = _ring()
    assert blind < 2.0, blind
    assert sum(name in buf.latest for buf in sim_b.peer_net.buffers.values()) < 11


def test_the_follower_node_parks_a_far_state_and_keeps_it_when_silent():
    import rclpy
    from rclpy.context import Context

    from formation_follower.tools.bad_inputs import NOW, odometry, sim_time_follower

    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    try:
        node = sim_time_follower(ctx)
        node._on_odometry(odometry(NOW - 0.6))  # own, at the origin
        node._on_peer_state("uav3", odometry(NOW - 0.1, 19.2))  # beyond hearing
        assert node.peers.states(NOW) == () and "uav3" not in node.peers.stamps
        (s,) = node.peers.states(NOW + 0.5)  # silent for 0.6 s: kept where it was
        assert s.uav == 3 and s.position[0] == pytest.approx(19.2)
        node.destroy_node()
    finally:
        rclpy.shutdown(context=ctx)
