"""``formation/peer_state`` in the lockstep simulator: who hears whom, and how.

The lockstep simulator's stand-in for what the follower node does with peer states: each
live UAV publishes its newest own odometry (stamp, position, velocity; world frame,
metres, m/s) at ``peerStateRate``; each UAV that avoids it (``avoidancePeers``) receives
it into its :class:`~formation_follower.core.avoidance.peers.PeerBuffer`, subject to the
faults: lost with ``drop_rate`` (one draw per message and receiver, from a generator of
the receiver's own, seeded as the node's: ``sim.world.faults.peer_link_seed``), held for
``latency`` seconds; a killed UAV publishes nothing more.
"""

from __future__ import annotations

from typing import Any

from ..core.avoidance.peers import PeerBuffer
from ..core.avoidance.voronoi import PeerState
from ..core.laws.formation import peer_names
from ..sim.world.faults import FaultSpec, MessageLoss, link_seed, peer_link_seed


class PeerNetwork:
    """Every UAV's peer buffer, its loss generator and the receivers of each UAV's state.

    Parameters
    ----------
    agents : list of lockstep ``Agent``
        The simulated UAVs (``name``, ``index``, ``core``, ``inputs``);
        each core is told its UAV index (the avoidance's tie-break).
    faults : FaultSpec
        Their loss (drop_rate) and delay (latency).
    seed : int
        The scenario's seed.
    """

    def __init__(self, agents: list[Any], faults: FaultSpec, seed: int) -> None:
        self.faults = faults
        index = {a.name: a.index for a in agents}
        self.buffers: dict[str, PeerBuffer] = {}
        self.loss: dict[str, MessageLoss] = {}
        for a in agents:
            p = a.core.params
            a.core.uav = a.index
            names = peer_names(p.avoidancePeers, a.index, p.formationSize)
            self.buffers[a.name] = PeerBuffer({n: index[n] for n in names if n in index},
                                              p.delayThreshold, faults.latency,
                                              rejected=a.core.rejected,
                                              members=a.core.members)
            self.loss[a.name] = MessageLoss(faults.drop_rate,
                                            peer_link_seed(link_seed(seed, a.index)))
        self.receivers = {a.name: [b.name for b in agents if a.name in self.buffers[b.name].index]
                          for a in agents}

    def publish(self, a: Any, t: float, out: list) -> None:
        """UAV ``a``'s timer: the newest own odometry its input buffer accepted, unless
        stale, as a ``"peer"`` item ``("peer", a, stamp, (x, y), (vx, vy))`` of ``out``
        (what the follower node publishes; a liar's position shifted, ``faults.liar``)."""
        own = a.inputs.own
        if own is not None and t - own.stamp <= a.inputs.delay_threshold:
            pos, _, vel = own.value
            lie = self.faults.lie(a.index, t) if self.faults.liar else None
            x, y = (pos[0], pos[1]) if lie is None else (pos[0] + lie[0], pos[1] + lie[1])
            out.append(("peer", a, own.stamp, (x, y), (vel[0], vel[1])))

    def deliver(self, sender: str, stamp: float, position: tuple, velocity: tuple,
                t: float) -> None:
        """One published state of ``sender`` to each of its receivers, at time ``t``."""
        for name in self.receivers[sender]:
            if not self.loss[name].lost():
                self.buffers[name].add(sender, stamp, t, position, velocity)

    def states(self, name: str, t: float) -> tuple[PeerState, ...]:
        """What UAV ``name`` has heard of its peers, visible at ``t`` (seconds)."""
        return self.buffers[name].states(t)
