"""The peers' target estimates in the lockstep simulator (runners/target_estimates.py): a
stamp checked once for every receiver that took the same estimates before gives the run of
checking it at each receiver (the nodes' way), number for number: with a kill, message
loss and a receiver whose delayThreshold rejects some of what it hears."""

from __future__ import annotations

import dataclasses

import pytest
from lockstep_fixtures import assert_same_runs

from formation_follower.paths import config_dir
from formation_follower.runners.lockstep import LockstepSim
from formation_follower.runners.target_estimates import EstimateNetwork
from formation_follower.sim.scenario.load import load_scenario
from formation_follower.sim.scenario.world import build_world


class EagerEstimates(EstimateNetwork):
    """Each estimate checked by each receiver."""

    def deliver(self, sender, e, t):
        for buffer, loss in self.receivers[sender]:
            if not (self.lossy and loss.lost()):
                buffer.add(sender, e.stamp, t, e.position, e.velocity, e.position_var,
                           e.velocity_var)


def _sim(eager: bool, drop_rate: float) -> LockstepSim:
    sim = LockstepSim(build_world(load_scenario(config_dir() / "scenarios" / "default.yaml", [
        "formation.size=5", "duration=10", f"faults.drop_rate={drop_rate}",
        "faults.kill=[{uav: 4, at: 5.0}]"])))
    # uav3 hears estimates for 30 ms only: it rejects those of the older images
    a = sim.agents[2]
    a.core.params = dataclasses.replace(a.core.params, delayThreshold=0.03)
    w = sim.world
    net = (EagerEstimates if eager else EstimateNetwork)(sim.agents, w.faults, w.seed)
    sim.estimate_net = net
    for port in sim.ports.values():
        port.estimate_net = net
    return sim


def _state(sim: LockstepSim) -> list:
    return [(dict(a.core.rejected), b.latest, b.last_stamp)
            for a, b in zip(sim.agents, sim.estimate_net.buffers.values(), strict=True)]


@pytest.mark.parametrize("drop_rate", [0.0, 0.2])
def test_checked_once_is_checked_by_each_receiver(drop_rate):
    once, eager = _sim(False, drop_rate), _sim(True, drop_rate)
    assert_same_runs(once, eager)
    assert _state(once) == _state(eager)
    rejected = [a.core.rejected["target_estimate"] for a in once.agents]
    assert rejected[2] > 0 and rejected[0] == 0  # only the strict receiver rejects
    assert max(len(b.latest) for b in once.estimate_net.buffers.values()) == 4
