"""The ring members' odometry handed on when a follower reads (runners/ring_odometry.py)
gives the run of delivering every sample to every watcher when it is sent (the nodes'
way), number for number: with a liar's jumps, a kill and a watcher that rejects some."""

from __future__ import annotations

import pytest
from lockstep_fixtures import assert_same_runs

from formation_follower.paths import config_dir
from formation_follower.runners.lockstep import LockstepSim
from formation_follower.runners.ring_odometry import OdometryNetwork
from formation_follower.sim.scenario.load import load_scenario
from formation_follower.sim.scenario.world import build_world


class EagerOdometry(OdometryNetwork):
    """Each sample to each watcher at once."""

    def deliver(self, name, sample, t, bad):
        for b in self.watchers[name]:
            if not (self.lossy and b.link_loss.lost()):
                b.inputs.put_neighbour_odometry(name, sample, t, bad)

    def sync(self, b):
        pass


def _sim(eager: bool, drop_rate: float) -> LockstepSim:
    sim = LockstepSim(build_world(load_scenario(config_dir() / "scenarios" / "default.yaml", [
        "formation.size=5", "duration=12", f"faults.drop_rate={drop_rate}",
        "faults.liar=[{uav: 2, at: 3, offset: [-6, 0], until: 8}]",
        "faults.kill=[{uav: 4, at: 6.0}]"])))
    # uav3 ages its inputs out at once: it rejects the samples its clock reads as later
    sim.agents[2].inputs.delay_threshold = 0.0
    net = (EagerOdometry if eager else OdometryNetwork)(sim.agents, drop_rate > 0.0)
    sim.odometry_net = net
    for port in sim.ports.values():
        port.odometry_net = net
    return sim


def _state(sim: LockstepSim) -> list:
    for a in sim.agents:
        sim.odometry_net.sync(a)  # the runs not read yet, as a tick would
    return [(dict(a.inputs.rejected), a.inputs.odom, a.core.members.last,
             a.core.members.evidence, a.core.members.news) for a in sim.agents]


@pytest.mark.parametrize("drop_rate", [0.0, 0.2])
def test_handed_on_when_read_is_delivered_when_sent(drop_rate):
    lazy, eager = _sim(False, drop_rate), _sim(True, drop_rate)
    assert_same_runs(lazy, eager)
    assert _state(lazy) == _state(eager)
    rejected = [a.inputs.rejected for a in lazy.agents]
    assert rejected[2]["neighbour_odometry"] > 0  # the watcher that rejects some did
    assert all(r["member_implausible"] > 0 for k, r in enumerate(rejected) if k != 1)
