"""``formation/target_estimate`` in the lockstep simulator: who hears whose estimate, and how.

A fresh own estimate goes to each feed-forward UAV of the sender's formation that avoids it,
lost with ``drop_rate`` (a draw per message and receiver, seeded as the node's) and held
``latency`` seconds.
"""

from __future__ import annotations

from typing import Any

from ..core.estimation.estimate_buffer import EstimateBuffer, check_estimate_values
from ..core.estimation.fusion import Predictions, TargetEstimate
from ..core.inputs import check_stamp
from ..sim.world.faults import FaultSpec, MessageLoss, estimate_link_seed, link_seed


class EstimateNetwork:
    """Every feed-forward UAV's estimate buffer, its loss generator and who hears whom
    (``agents``: the lockstep ``Agent`` objects)."""

    def __init__(self, agents: list[Any], faults: FaultSpec, seed: int) -> None:
        self.buffers: dict[str, EstimateBuffer] = {}
        self.loss: dict[str, MessageLoss] = {}
        predictions: dict[int, Predictions] = {}
        for a in agents:
            p = a.core.params
            if not p.feed_forward.enabled:
                continue
            # a formation's UAVs tick together and hear the same estimate objects
            a.core.predictions = predictions.setdefault(a.group, Predictions())
            # the peers it avoids of its own formation: the others film another target
            self.buffers[a.name] = EstimateBuffer(
                {n: i for n, i in a.peers.items() if n in a.mates}, p.delayThreshold,
                faults.latency, rejected=a.core.rejected, members=a.core.members)
            self.loss[a.name] = MessageLoss(faults.drop_rate,
                                            estimate_link_seed(link_seed(seed, a.index)))
        self.lossy = faults.drop_rate > 0.0
        self.receivers = {a.name: [(self.buffers[n], self.loss[n]) for n, b in self.buffers.items()
                                   if a.name in b.index] for a in agents}
        # a stamp fresh for the strictest receiver is fresh for all
        self.limit = {n: min((b.delay_threshold for b, _ in rs), default=0.0)
                      for n, rs in self.receivers.items()}
        # per sender: the stamp of its last estimate, when every receiver took it (else None)
        self.agreed: dict[str, float | None] = dict.fromkeys(self.receivers)

    def deliver(self, sender: str, e: TargetEstimate, t: float) -> None:
        """One published estimate of ``sender`` to each of its receivers, at time ``t`` (s)."""
        # the numbers checked once, the one estimate shared by every receiver
        bad = check_estimate_values((*e.position, *e.velocity), (e.position_var, e.velocity_var))
        receivers = self.receivers[sender]
        if self.lossy:
            for buffer, loss in receivers:
                if not loss.lost():
                    buffer.put(sender, e, t, bad)
            return
        # without loss every receiver took the same ones: its stamp checked once for all
        last = self.agreed[sender]
        if bad is None and last is not None and check_stamp(e.stamp, t, last,
                                                             self.limit[sender]) is None:
            for buffer, _ in receivers:
                buffer.take(sender, e, t)
            self.agreed[sender] = e.stamp
            return
        taken = [buffer.put(sender, e, t, bad) is None for buffer, _ in receivers]
        self.agreed[sender] = e.stamp if all(taken) else None

    def estimates(self, name: str, t: float) -> tuple[TargetEstimate, ...]:
        """What UAV ``name`` has heard of its peers' estimates, visible at ``t`` (s)."""
        buffer = self.buffers.get(name)
        return () if buffer is None else buffer.estimates(t)
