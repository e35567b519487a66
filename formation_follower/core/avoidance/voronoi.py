"""Collision avoidance between every pair of UAVs: buffered Voronoi cells.

Each UAV keeps its goal (own position + relative setpoint) inside its *buffered
Voronoi cell* (Zhou, Wang, Bandyopadhyay, Schwager, RA-L 2017; the Crazyflie
firmware's avoidance): for every peer ``j`` with predicted position ``q_j`` the
half-plane

    (g - (p_i + q_j) / 2) . n_ij <= -r_ij,     n_ij = (q_j - p_i) / |q_j - p_i|,

``r_ij = collisionRadius / 2 + avoidanceMargin + e_j(age)``. In the UAV's relative
frame (origin at ``p_i``, world axes) this reads ``x . n_ij <= d_ij / 2 - r_ij``. Two
UAVs that both keep their goals in their cells stay ``2 r`` apart along the line of
centres (the cells are disjoint); each UAV yields only half the radius, so the rule
is symmetric and needs no priorities. The goal is replaced by its exact Euclidean
projection onto the intersection of the half-planes (:func:`project_halfplanes`), then
shifted along the binding boundary to the right (the *right-hand rule*): two UAVs
sent head-on both turn right and pass; the tie-break needs no communication and is
deterministic (a peer at exactly the own position: the lower UAV index goes west). A
held (stale) peer is gone round on the goal's side instead, at the speed the setpoint
asks, the side kept for a dwell time (:func:`right_hand`, :class:`HeldSides`).

Receding horizon (as Zhou et al. constrain the MPC trajectory over its horizon, not a
far goal): only the segment of the setpoint the UAV flies before it can stop
(:func:`horizon_segment`) is kept in the cell; a setpoint whose segment is inside is
left unchanged, else it becomes the segment's projection. The cell is convex and holds
the own position, and it is recomputed every tick, so the stopping point stays in it.

Peers are what the UAV heard: each peer's last :class:`PeerState` (position and
velocity, stamped), predicted to the current time with its velocity (bounded by
``peerMaxSpeed``) while younger than ``peerTimeout``, with a margin ``e_j`` for the
prediction error (``peerMaxAccel / 2 * age^2``); an older one is kept clear of at its
last known position with a margin growing with the age (``peerMaxSpeed * age``); both
capped at ``peerMarginMax``. A peer never heard again (a killed UAV) stays an obstacle
where it was last heard, unless ``peerForgetTime`` > 0: a peer silent for longer than that
is left out (as the MRS tracker ignores a trajectory older than its timeout). A stale
peer may not be yielding (it may be dead, or deaf), so the UAV takes the whole distance
itself: ``x . n_ij <= d_ij - (2 r_ij + e_j)`` with ``r_ij`` without the margin (the
half-plane tangent to the disc kept clear around the peer's last position), instead of
the reciprocal half ``d_ij / 2 - r_ij``.

Frames and units: ENU world frame, horizontal plane only; metres, seconds, m/s.
Plain floats (this runs every tick of every UAV); no rclpy.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from math import hypot

Vec2 = tuple[float, float]
HalfPlane = tuple[float, float, float]  # (a_x, a_y, b): a . x <= b, |a| = 1

FEASIBLE_TOL = 1e-9  # m: a point this far outside a half-plane still counts as inside


@dataclass(frozen=True, slots=True)
class PeerState:
    """The last state one peer shared (``formation/peer_state``).

    Attributes
    ----------
    uav : int
        The peer's index i of ``uav<i>`` (the deterministic tie-break).
    stamp : float
        Time of the state (its odometry's stamp), seconds.
    position : (float, float)
        Horizontal position, world frame (ENU), metres.
    velocity : (float, float)
        Horizontal velocity, world frame, m/s.
    suspect : bool
        Its reports are implausible (``core.security.members``): avoided as a worst case.
    """

    uav: int
    stamp: float
    position: Vec2
    velocity: Vec2
    suspect: bool = False


@dataclass(slots=True)
class HeldSides:
    """The side each held peer is passed on, kept for a while once chosen (a dwell time).

    The side of a held peer (the goal's) is otherwise decided afresh each tick: with the
    goal almost straight behind the peer's disc, a setpoint that swings by a few degrees
    flips it from tick to tick and the UAV stays pinned against the disc
    (docs/avoidance.md). A side, once chosen, is kept for ``hold`` seconds
    (``avoidanceSideHold``) and then chosen afresh: long enough to get round the disc,
    short enough not to go on round it once the goal has moved to the other side.

    Attributes
    ----------
    sides : dict of int to (int, float)
        Peer index -> (side: +1 right, -1 left; the time it was chosen, seconds).
    """

    sides: dict[int, tuple[int, float]] = field(default_factory=dict)

    def keep(self, uav: int, t: float, proposed: int, hold: float) -> int:
        """The side to pass peer ``uav`` on at time ``t`` (s): the one chosen within the
        last ``hold`` seconds, else ``proposed`` (+1 right, -1 left), chosen now."""
        kept = self.sides.get(uav)
        if kept is not None and 0.0 <= t - kept[1] <= hold:
            return kept[0]
        self.sides[uav] = (proposed, t)
        return proposed


def peer_margin(age: float, timeout: float, max_speed: float, max_accel: float,
                cap: float) -> float:
    """The margin added to a peer's radius for the age of its state, metres.

    Parameters
    ----------
    age : float
        Time since the state's stamp, seconds (negative ages count as 0).
    timeout : float
        peerTimeout, seconds: up to it the peer is predicted with its velocity (the
        margin covers an acceleration of at most ``max_accel``), after it the peer is
        held at its last position (the margin covers a speed of at most ``max_speed``).
    max_speed, max_accel : float
        Bounds on a peer's speed (m/s) and acceleration (m/s^2).
    cap : float
        The largest margin, metres.

    Returns
    -------
    float
        Non-decreasing in ``age``: the held disc contains every predicted one.
    """
    age = max(0.0, age)
    grown = 0.5 * max_accel * age * age if age <= timeout else max_speed * age
    return min(grown, cap)


def predict_peer(peer: PeerState, t: float, timeout: float, max_speed: float,
                 frame: Vec2 | None = None) -> Vec2:
    """A peer's expected horizontal position at time ``t``, world frame, metres.

    Its position moved on by its velocity (scaled down to at most ``max_speed``, m/s)
    for the age of the state while the age is at most ``timeout`` (s); the last known
    position once it is older. With ``frame`` (the velocity of a moving frame, m/s, world)
    the bound applies to the velocity relative to that frame, which moves on unbounded.
    """
    age = t - peer.stamp
    (x, y), (vx, vy) = peer.position, peer.velocity
    if not 0.0 < age <= timeout:
        return x, y
    if frame is not None:
        x, y = x + age * frame[0], y + age * frame[1]
        vx, vy = vx - frame[0], vy - frame[1]
    speed = hypot(vx, vy)
    k = age if speed <= max_speed else age * max_speed / speed
    return x + k * vx, y + k * vy


def cell_halfplanes(own: Vec2, own_uav: int, peers: list[tuple[int, Vec2, float, float]],
                    ) -> list[HalfPlane]:
    """The buffered Voronoi cell of the UAV as half-planes in its relative frame.

    Parameters
    ----------
    own : (float, float)
        Own horizontal position, world frame, metres.
    own_uav : int
        Own index (the tie-break of a peer at exactly the own position).
    peers : list of (int, (float, float), float, float)
        (index, predicted position (world, metres), radius r_ij (metres), share s) per
        peer: s = 1/2 for a peer that yields too (the buffered bisector), 1 for one that
        may not (the UAV keeps the whole distance ``r_ij``).

    Returns
    -------
    list of (a_x, a_y, b)
        ``a . x <= b`` for the relative goal x (metres, world axes): ``a = n_ij`` and
        ``b = s d_ij - r_ij`` (negative when the peer is within ``r_ij / s``: the cell
        then lies away from it).
    """
    out = []
    for uav, (qx, qy), r, share in peers:
        dx, dy = qx - own[0], qy - own[1]
        d = hypot(dx, dy)
        if d > 1e-9:
            ax, ay = dx / d, dy / d
        else:  # the same spot: the lower index keeps the peer to its east, so goes west
            ax, ay = (1.0, 0.0) if own_uav < uav else (-1.0, 0.0)
        out.append((ax, ay, share * d - r))
    return out


def _feasible(x: float, y: float, planes: list[HalfPlane]) -> bool:
    for ax, ay, b in planes:
        if ax * x + ay * y > b + FEASIBLE_TOL:
            return False
    return True


def project_halfplanes(g: Vec2, planes: list[HalfPlane]) -> Vec2 | None:
    """The point of the intersection of half-planes nearest to ``g`` (exact, 2-D).

    The minimiser of ``|x - g|`` over ``{x : a_k . x <= b_k}`` is ``g`` itself, the
    projection of ``g`` onto one boundary line, or a vertex where two lines cross: the
    candidates are taken nearest first (ties by x, then y) and the first that lies in
    the intersection is the answer. The projection onto the most violated line comes
    first when it lies inside: no point of the intersection is nearer.
    O(m^2 log m) to list and sort, O(m) per candidate checked, for m half-planes; m is
    the number of peers near enough to matter (see :func:`avoid`).

    Parameters
    ----------
    g : (float, float)
        The point, metres.
    planes : list of (a_x, a_y, b)
        Unit normals and offsets, ``a . x <= b``.

    Returns
    -------
    (float, float) or None
        The projection; None when the intersection is empty.
    """
    gx, gy = g
    if _feasible(gx, gy, planes):
        return g
    candidates = []  # (distance from g, x, y)
    for ax, ay, b in planes:  # onto one line
        s = ax * gx + ay * gy - b
        if s > 0.0:
            candidates.append((s, gx - s * ax, gy - s * ay))
    # every point of the intersection is at least the largest violation away from g: the
    # projection onto the most violated line is the answer when it is inside (most often)
    deepest = max(candidates)
    if _feasible(deepest[1], deepest[2], planes):
        return deepest[1], deepest[2]
    m = len(planes)
    for k in range(m):  # onto a vertex
        a1, b1, c1 = planes[k]
        for j in range(k + 1, m):
            a2, b2, c2 = planes[j]
            det = a1 * b2 - a2 * b1
            if abs(det) < 1e-12:
                continue
            x = (c1 * b2 - c2 * b1) / det
            y = (a1 * c2 - a2 * c1) / det
            candidates.append((hypot(x - gx, y - gy), x, y))
    candidates.sort()
    for _, x, y in candidates:
        if _feasible(x, y, planes):
            return x, y
    return None


def right_hand(g: Vec2, x: Vec2, planes: list[HalfPlane], shift: float,
               held: tuple[int | None, ...] = (), *, held_shift: float | None = None,
               sides: HeldSides | None = None, t: float = 0.0, hold: float = 0.0) -> Vec2:
    """The right-hand rule: slide the projected goal ``x`` to the right along its boundary.

    The binding half-plane is the one ``g`` violates most (the earliest on a tie); the
    slide is ``shift * |g - x|`` (metres) along ``(a_y, -a_x)``, the boundary's direction
    to the right of a UAV facing that peer; the slid point is projected onto the cell
    again, so it stays inside. Deterministic: the same inputs give the same side.

    ``held[k]`` is the peer's index where plane k belongs to a *held* peer (stale: kept
    clear of at its last position, not yielding), None for a live one. Going right breaks
    the symmetry of two UAVs that both yield; a held peer does not move, so there is none
    to break, and the slide goes to the side of ``g`` instead (the shorter way round;
    right when ``g`` is straight behind it), by ``held_shift * |g - x|`` (None: ``shift``):
    a disc that does not move is gone round at the speed the setpoint asks. With the
    slide always to the right, a UAV whose goal passes a lost UAV's last position on the
    left stayed pinned against its disc (docs/avoidance.md). ``sides`` (optional) keeps
    the side chosen for a held peer for ``hold`` seconds (:class:`HeldSides`, ``t`` the
    time in seconds), so that a goal swinging about the line to the peer does not flip
    it every tick.
    """
    gx, gy = g
    worst, w_ax, w_ay, w_held = 0.0, 0.0, 0.0, None
    for k, (ax, ay, b) in enumerate(planes):
        v = ax * gx + ay * gy - b
        if v > worst:
            worst, w_ax, w_ay, w_held = v, ax, ay, held[k] if held else None
    if w_held is not None and held_shift is not None:
        shift = held_shift
    step = shift * hypot(gx - x[0], gy - x[1])
    if worst <= 0.0 or step <= 0.0:
        return x
    if w_held is not None:
        side = -1 if gx * w_ay - gy * w_ax < 0.0 else 1  # g left of the boundary: left
        step *= side if sides is None else sides.keep(w_held, t, side, hold)
    moved = (x[0] + step * w_ay, x[1] - step * w_ax)
    return project_halfplanes(moved, planes) or x
