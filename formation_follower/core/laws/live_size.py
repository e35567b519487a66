"""The live formation size: an extension of the printed laws for a ring that lost UAVs.

The follower's size-dependent terms (the formation centre's distance of
``idealTarget: formation_centre`` and of the original law's ``pixelTarget:
formation_centre``, the ``ringSpacingMinSize`` gate) use N = ``formationSize``. When a
UAV is lost the survivors close the ring (``core.inputs``: a neighbour unheard for
``delayThreshold`` is skipped), so N - 1 UAVs kept a apart by the formation term are
asked to stand at the circumradius of N: the ring cannot be even (at N = 3 the two
survivors stand 120 degrees apart seen from the target instead of 180).

With ``liveFormationSize`` (default off: the laws as printed) those terms use N_live,
counted by each follower from what it receives: the peer states of collision avoidance
(``formation/peer_state``, every peer at ``peerStateRate``; ``core.avoidance.peers``). A peer is
lost once it was heard and then stays unheard for ``delayThreshold`` (the age after which
the input buffer skips a ring neighbour, so the size shrinks when the ring closes); a
peer never heard counts as live (a start-up, or a UAV this one does not avoid: then
N_live is ``formationSize`` as before); the UAV itself counts. So without peers
(``avoidancePeers`` empty of them, nothing received yet) N_live = ``formationSize``.

The centre's distance for N_live: the circumradius a / (2 sin(pi / N)) for N >= 3; for
two UAVs a apart, a / 2 (the middle of the segment, each facing the other across the
target); for one, ``defaultDistance`` (as ``formation.regular_polygon`` places a lone
UAV). Without the extension N < 3 keeps ``defaultDistance`` (the behaviour as built).

With ``liveRingSpacing`` (default off) a lost UAV changes the neighbour distances
instead: the d_L, d_R of (15)-(19) become 2 R_N sin(pi / N_live), the side of the
N_live-gon on the circle of radius R_N = a / (2 sin(pi / N)) on which the ring of N stood,
so the survivors spread evenly at the radius the altitude was chosen for (liveFormationSize
draws them inward instead: its cost in docs/design.md section 7). Without a loss the sides
are d_L, d_R as given.

Units: seconds, metres. Plain ints and floats (the 25 Hz control path), no rclpy.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

from ..avoidance.voronoi import PeerState
from .formation import circumradius

__all__ = ["RingSize", "centre_distance", "formation_size", "live_size", "ring_sides"]


@dataclass(frozen=True, slots=True)
class RingSize:
    """The follower parameters of the live size and the ring's sides (thesis-style names).

    Metres (the distances) and seconds (``delayThreshold``); meaning: ``FollowerParams``.
    Build it with ``FollowerParams.subset(RingSize)``.
    """

    formationSize: int
    defaultDistance: float
    leftDistance: float
    rightDistance: float
    liveFormationSize: bool
    liveRingSpacing: bool
    delayThreshold: float


def live_size(size: int, own: int, peers: Iterable[PeerState], now: float,
              timeout: float) -> int:
    """N_live: ``size`` less the formation's peers heard and then silent for ``timeout``.

    Parameters
    ----------
    size : int
        N, formationSize.
    own : int
        This UAV's index i of ``uav<i>`` (never counted as lost).
    peers : iterable of PeerState
        The newest state heard of each peer (``PeerBuffer.states``).
    now : float
        The tick's time, seconds.
    timeout : float
        A peer whose newest state is older than this is lost, seconds (delayThreshold).

    Returns
    -------
    int
        In [1, size]; peers outside uav1..uav<size> are ignored.
    """
    lost = sum(1 for s in peers
               if s.uav != own and 1 <= s.uav <= size and now - s.stamp > timeout)
    return max(1, size - lost)


def formation_size(params: RingSize, own: int, peers: Iterable[PeerState], now: float) -> int:
    """N_live when ``liveFormationSize`` or ``liveRingSpacing`` needs it, else N (one count a tick).

    The other arguments as in :func:`live_size`.
    """
    if not (params.liveFormationSize or params.liveRingSpacing):
        return params.formationSize
    return live_size(params.formationSize, own, peers, now, params.delayThreshold)


def centre_distance(n: int, side: float, live: bool) -> float:
    """Horizontal distance from a ring UAV to the formation's centre, metres.

    Parameters
    ----------
    n : int
        Number of UAVs, >= 1.
    side : float
        a, defaultDistance, metres.
    live : bool
        liveFormationSize: two UAVs stand a / 2 from the centre (else ``side``, as built).

    Returns
    -------
    float
        a / (2 sin(pi / n)) for n >= 3 (and n = 2 when ``live``), else ``side``.
    """
    if n >= 3 or (live and n == 2):
        return circumradius(n, side)
    return side


def ring_sides(params: RingSize, n_live: int) -> tuple[float, float]:
    """d_L, d_R of (15)-(19) for this tick, metres.

    ``n_live`` is the live count of :func:`formation_size`'s kind (:func:`live_size`).
    With ``liveRingSpacing``, N >= 3 and 2 <= N_live < N: both are 2 R_N sin(pi / N_live)
    (R_N the circumradius of N at ``defaultDistance``); else d_L, d_R as given (0:
    ``defaultDistance``).
    """
    n = params.formationSize
    if not params.liveRingSpacing or n < 3 or not 2 <= n_live < n:
        return (params.leftDistance or params.defaultDistance,
                params.rightDistance or params.defaultDistance)
    side = 2.0 * circumradius(n, params.defaultDistance) * math.sin(math.pi / n_live)
    return side, side
