"""``formation/peer_state`` in the lockstep simulator: who hears whom, and how.

Each live UAV's newest odometry (world, m, m/s) at ``peerStateRate`` goes to each UAV that
avoids it within hearing range (a uniform grid, not every pair), lost with ``drop_rate`` (a
draw per message and receiver, seeded as the node's) and held ``latency`` seconds.
"""

from __future__ import annotations

import math
from typing import Any

from ..core.avoidance.grid import UniformGrid
from ..core.avoidance.peers import PeerBuffer, PeerRange
from ..core.avoidance.voronoi import PeerState
from ..core.inputs import check_values
from ..sim.world.faults import FaultSpec, MessageLoss, link_seed, peer_link_seed


def _first(pair: tuple) -> Any:
    return pair[0]


class PeerNetwork:
    """Every UAV's peer buffer, its loss generator and who may hear whom (``agents``: the
    lockstep ``Agent`` objects; each core is told its UAV index, the tie-break)."""

    def __init__(self, agents: list[Any], faults: FaultSpec, seed: int) -> None:
        self.agents = agents
        self.faults = faults
        self.buffers: dict[str, PeerBuffer] = {}
        self.loss: dict[str, MessageLoss] = {}
        for a in agents:
            p = a.core.params
            a.core.uav = a.index
            a.core.mates = frozenset(a.mates.values())
            self.buffers[a.name] = PeerBuffer(a.peers, p.delayThreshold, faults.latency,
                                              rejected=a.core.rejected,
                                              limits=PeerRange.of(p), scope=a.peer_scope,
                                              members=a.core.members,
                                              silence=p.peerTimeout)
            self.loss[a.name] = MessageLoss(faults.drop_rate,
                                            peer_link_seed(link_seed(seed, a.index)))
        self.lossy = faults.drop_rate > 0.0
        hear = max(b.limits.hear for b in self.buffers.values()) if agents else math.inf
        self.cell = hear if math.isfinite(hear) else math.inf
        # each sender's newest good state, until it falls silent: then it is parked with
        # every receiver (the node parks what it hears out of range as it comes)
        self.last: dict[str, PeerState] = {}
        self.silence = min((b.silence for b in self.buffers.values()), default=math.inf)

    def publish(self, a: Any, t: float, out: list) -> None:
        """UAV ``a``'s timer: its newest fresh odometry as ``("peer", a, PeerState, bad)`` into
        ``out`` (a liar's position shifted; ``bad``: why unusable, or None)."""
        own = a.inputs.own
        if own is not None and t - own.stamp <= a.inputs.delay_threshold:
            pos, _, vel = own.value
            lie = self.faults.lie(a.index, t) if self.faults.liar else None
            x, y = (pos[0], pos[1]) if lie is None else (pos[0] + lie[0], pos[1] + lie[1])
            values = (x, y, vel[0], vel[1])
            out.append(("peer", a, PeerState(a.index, own.stamp, values[:2], values[2:]),
                        check_values(values)))

    def deliver(self, items: list[tuple], t: float) -> None:
        """The ``"peer"`` items published at ``t`` (s), to every receiver in range, in
        publish order (its loss generator's draws)."""
        if math.isfinite(self.cell):
            self._park_silent(items, t)
        if not items:
            return
        groups: dict[float, UniformGrid[int]] = {}
        keys: dict[str, int] = {}
        senders: list[tuple[str, tuple[float, float]]] = []  # item k's sender and position
        for k, (_, a, state, _) in enumerate(items):
            grid = groups.get(state.stamp)
            if grid is None:
                grid = groups[state.stamp] = UniformGrid(self.cell)
            grid.insert(k, *state.position)
            keys[a.name] = k
            senders.append((a.name, state.position))
        for b in self.agents:
            self._receive(b, items, senders, groups, keys, t)

    def _park_silent(self, items: list[tuple], t: float) -> None:
        """Note each sender's newest good state; one silent for longer than ``silence`` (s)
        at ``t`` is parked with each receiver that holds nothing of it (out of range, it
        heard the sender in the band or not at all; the node parks those as they come)."""
        last = self.last
        for _, a, state, bad in items:
            if bad is None:
                last[a.name] = state
        for name in [n for n, st in last.items() if t - st.stamp > self.silence]:
            state = last.pop(name)
            for buf in self.buffers.values():
                if name not in buf.latest:
                    buf.park(name, state.stamp, state.position, state.velocity)

    def _receive(self, b: Any, items: list[tuple], senders: list[tuple[str, tuple[float, float]]],
                 groups: dict[float, UniformGrid[int]], keys: dict[str, int], t: float) -> None:
        buf, name = self.buffers[b.name], b.name
        hears, index = buf.hears, buf.index
        heard: list[tuple[int, tuple[float, float] | None]] = []
        for stamp, grid in groups.items():
            own = b.inputs.position_at(stamp)  # where b was at the states' stamp
            if own is None:
                heard.extend((k, None) for cell in grid.cells.values() for k in cell)
                continue
            for k in grid.near(*own):
                # its own state and those of UAVs it does not avoid are never put (below)
                sender, position = senders[k]
                if sender != name and sender in index and hears(sender, position, own):
                    heard.append((k, own))
        if buf.scope:  # heard at any distance, the grid's cells or not
            found = {k for k, _ in heard}
            heard.extend((k, b.inputs.position_at(items[k][2].stamp))
                         for k in (keys.get(n) for n in buf.scope)
                         if k is not None and k not in found)
        if len(groups) > 1 or len(heard) > 1:
            heard.sort(key=_first)
        loss = self.loss[name]
        for k, own in heard:
            _, a, state, bad = items[k]
            if a.name != name and a.name in buf.index and not (self.lossy and loss.lost()):
                buf.put(a.name, state, t, own, bad)

    def states(self, name: str, t: float) -> tuple[PeerState, ...]:
        """What UAV ``name`` has heard of its peers, visible at ``t`` (seconds)."""
        return self.buffers[name].states(t)
