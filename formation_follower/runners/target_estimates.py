"""``formation/target_estimate`` in the lockstep simulator: who hears whose estimate, and how.

The lockstep simulator's stand-in for what the follower node does with the shared target
estimates (feed-forward): each live UAV whose camera updated its own estimate at a tick
publishes it; each UAV of ``avoidancePeers`` of the same formation with
``feed_forward.enabled`` receives it
into its :class:`~formation_follower.core.estimation.estimate_buffer.EstimateBuffer`,
subject to the faults: lost with ``drop_rate`` (one draw per message and receiver, from a
generator of the receiver's own, seeded as the node's:
``sim.world.faults.estimate_link_seed``), held for ``latency`` seconds.
"""

from __future__ import annotations

from typing import Any

from ..core.estimation.estimate_buffer import EstimateBuffer
from ..core.estimation.fusion import TargetEstimate
from ..sim.world.faults import FaultSpec, MessageLoss, estimate_link_seed, link_seed


class EstimateNetwork:
    """Every feed-forward UAV's estimate buffer, its loss generator and who hears whom.

    Parameters
    ----------
    agents : list of lockstep ``Agent``
        The simulated UAVs (``name``, ``index``, ``core``).
    faults : FaultSpec
        Their loss (drop_rate) and delay (latency).
    seed : int
        The scenario's seed.
    """

    def __init__(self, agents: list[Any], faults: FaultSpec, seed: int) -> None:
        self.buffers: dict[str, EstimateBuffer] = {}
        self.loss: dict[str, MessageLoss] = {}
        for a in agents:
            p = a.core.params
            if not p.feed_forward.enabled:
                continue
            # the peers it avoids of its own formation: the others film another target
            self.buffers[a.name] = EstimateBuffer(
                {n: i for n, i in a.peers.items() if n in a.mates}, p.delayThreshold,
                faults.latency, rejected=a.core.rejected, members=a.core.members)
            self.loss[a.name] = MessageLoss(faults.drop_rate,
                                            estimate_link_seed(link_seed(seed, a.index)))
        self.receivers = {a.name: [n for n, b in self.buffers.items() if a.name in b.index]
                          for a in agents}

    def deliver(self, sender: str, e: TargetEstimate, t: float) -> None:
        """One published estimate of ``sender`` to each of its receivers, at time ``t`` (s)."""
        for name in self.receivers[sender]:
            if not self.loss[name].lost():
                self.buffers[name].add(sender, e.stamp, t, e.position, e.velocity,
                                       e.position_var, e.velocity_var)

    def estimates(self, name: str, t: float) -> tuple[TargetEstimate, ...]:
        """What UAV ``name`` has heard of its peers' estimates, visible at ``t`` (s)."""
        buffer = self.buffers.get(name)
        return () if buffer is None else buffer.estimates(t)
