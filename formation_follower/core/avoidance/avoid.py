"""One tick of collision avoidance: the peers predicted, the horizon's segment kept in
the cell. ENU world frame, horizontal plane; metres, seconds, m/s."""

from __future__ import annotations

from dataclasses import dataclass
from math import hypot
from operator import attrgetter

from .voronoi import (
    HalfPlane,
    HeldSides,
    PeerState,
    Vec2,
    cell_halfplanes,
    peer_margin,
    predict_peer,
    project_halfplanes,
    right_hand,
)

# 1/s: the tracker's steady speed per metre of setpoint (0.997 for the MPC stand-in)
TRACKER_GAIN = 1.0

_BY_UAV = attrgetter("uav")

# (peer index, predicted position (world, metres), radius r_ij (metres), share s)
PredictedPeer = tuple[int, Vec2, float, float]


@dataclass(frozen=True, slots=True)
class AvoidanceSettings:
    """The follower parameters avoidance uses (units: ``FollowerParams``); build it with
    ``FollowerParams.subset(AvoidanceSettings)``."""

    collisionRadius: float
    avoidanceMargin: float
    peerTimeout: float
    peerMaxSpeed: float
    peerMaxAccel: float
    peerMarginMax: float
    peerForgetTime: float
    avoidanceHorizon: float
    avoidanceRightShift: float
    avoidanceHeldShift: float
    avoidanceSideHold: float
    heldSweepTime: float = 0.0
    heldBrakeAccel: float = 0.0
    liveBrakeAccel: float = 0.0


def avoid(x: Vec2, own: Vec2, own_uav: int, peers: tuple[PeerState, ...], t: float,
          keys: AvoidanceSettings, speed: float | None = None,
          sides: HeldSides | None = None,
          frame: tuple[Vec2, Vec2] | None = None,
          carried: frozenset[int] | None = None,
          velocity: Vec2 | None = None) -> tuple[Vec2, bool]:
    """Keep the horizon's segment of the relative setpoint ``x`` (m, world axes) in the
    buffered Voronoi cell; returns the setpoint and whether it changed. ``own`` (m, world),
    ``t`` (s), ``speed`` (m/s); ``frame``: the target frame's velocity (m/s) and lead (m);
    ``carried``: the peers that move with that frame, the formation's own (None: all);
    ``velocity``: the UAV's own (m/s, world), for the braking planes (H1)-(H2)."""
    x_h = horizon_segment(x, keys, speed)
    reach = 2.0 * hypot(x_h[0], x_h[1])
    near = binding_peers(peers, own, t, keys, reach, frame, carried, velocity)
    planes, held = cell_of(near, own, own_uav, t, keys, frame, carried, velocity)
    if len(near) < len(peers) and any(b < 0.0 for _, _, b in planes):
        planes, held = cell_of(peers, own, own_uav, t, keys, frame, carried, velocity)
    planes, held = binding_candidates(planes, held, x_h)
    if not planes:
        return x, False
    inside = project_halfplanes(x_h, planes)
    if inside is None:
        out = push_away(planes)
    elif inside is x_h:
        return x, False  # the part flown within the horizon is in the cell: unchanged
    else:
        out = right_hand(x, inside, planes, keys.avoidanceRightShift, held,
                         held_shift=keys.avoidanceHeldShift, sides=sides, t=t,
                         hold=keys.avoidanceSideHold)
    return out, hypot(out[0] - x[0], out[1] - x[1]) > 1e-12


def cell_of(peers: tuple[PeerState, ...], own: Vec2, own_uav: int, t: float,
            keys: AvoidanceSettings, frame: tuple[Vec2, Vec2] | None,
            carried: frozenset[int] | None = None, velocity: Vec2 | None = None,
            ) -> tuple[list[HalfPlane], tuple[int | None, ...]]:
    """The cell's half-planes of ``peers`` and which are held (``avoid``'s arguments)."""
    predicted = predicted_peers(peers, t, keys, None if frame is None else frame[0], carried)
    planes = cell_halfplanes(own, own_uav, predicted)
    held = tuple(uav if share == 1.0 else None  # stale: held, not yielding
                 for uav, _, _, share in predicted)
    if frame is not None:
        # a held peer, and one of another formation, does not move with this frame: the
        # UAV's whole motion, lead included, must keep out of its side (FF3); with
        # heldSweepTime a held one is swept through the frame and the UAV keeps off the sweep
        t_s = keys.heldSweepTime
        shifted = tuple((h is not None and t_s <= 0.0) or not moves_with_frame(uav, carried)
                        for (uav, _, _, _), h in zip(predicted, held, strict=True))
        if any(shifted):
            planes = lead_shifted(planes, shifted, frame[1])
        if t_s > 0.0 and any(h is not None for h in held):
            sweep = (frame[0][0] * t_s, frame[0][1] * t_s)
            planes = [swept_plane(own, q, r, sweep) if h is not None else plane
                      for (_, q, r, _), h, plane in zip(predicted, held, planes, strict=True)]
    if keys.liveBrakeAccel > 0.0 and velocity is not None:
        # (H2): a live peer the pair can no longer stop short of at their closing speed;
        # with feed-forward another formation's is kept off with the whole lead (FF3)
        v_peer = {peer.uav: peer.velocity for peer in peers}
        planes = [live_braking_plane(plane, velocity, v_peer[uav], keys)
                  if h is None and (frame is None or moves_with_frame(uav, carried)) else plane
                  for (uav, _, _, _), h, plane in zip(predicted, held, planes, strict=True)]
    if keys.heldBrakeAccel > 0.0 and velocity is not None:
        # (H1): a held peer the UAV can no longer stop short of at its closing speed
        brakes = [(plane, h) for (_, q, r, _), h in zip(predicted, held, strict=True)
                  if h is not None
                  and (plane := braking_plane(own, q, r, velocity, keys)) is not None]
        if brakes:
            planes = planes + [plane for plane, _ in brakes]
            held = held + tuple(h for _, h in brakes)
    return planes, held


def live_braking_plane(plane: HalfPlane, velocity: Vec2, peer_velocity: Vec2,
                       keys: AvoidanceSettings) -> HalfPlane:
    """(H2) A live peer's half-plane ``n . x <= b`` (m, world axes; ``b = d / 2 - r`` of the
    cell) as ``n . x <= b - g_rel / 2`` when the pair
    cannot stop 2 r apart, ``b < g_rel / 2``; unchanged otherwise. ``v_c = max(0, (v - v_j)
    . n)`` is the pair's closing speed (``velocity``, ``peer_velocity``: m/s, world: the
    target's frame carries both alike), ``g_rel = v_c T + v_c^2 / (4 liveBrakeAccel)`` the
    ground they close before both, braking at ``liveBrakeAccel``, have stopped relative to
    each other, ``T = avoidanceHorizon``; each UAV brakes for its half, as it yields half
    of the cell. The plane then excludes the own position: the goal is set back (the UAV
    brakes) and slid to the right as the cell's planes are, whichever of the two moves."""
    nx, ny, b = plane
    v_c = max(0.0, (velocity[0] - peer_velocity[0]) * nx + (velocity[1] - peer_velocity[1]) * ny)
    half_g = 0.5 * stopping_reach(v_c, keys.avoidanceHorizon, 2.0 * keys.liveBrakeAccel)
    return (nx, ny, b - half_g) if b < half_g else plane  # (H2)


def braking_plane(own: Vec2, q: Vec2, r: float, velocity: Vec2,
                  keys: AvoidanceSettings) -> HalfPlane | None:
    """(H1) The half-plane ``n . x <= d - r - g(v_c)`` (m, world axes) against a held disc
    of radius ``r`` at ``q`` when the UAV cannot stop before it, ``d - r < g(v_c)``; None
    otherwise. ``n``: the direction from ``own`` to ``q``, ``d`` its distance,
    ``v_c = max(0, v . n)`` the UAV's closing speed (``velocity``, m/s, world) and
    ``g = v_c T + v_c^2 / (2 heldBrakeAccel)`` the ground it covers before it has stopped,
    ``T = avoidanceHorizon`` (the tracker's lag). The plane excludes the own position: the
    goal is set back by the missing length (the UAV brakes) and slid round the disc as any
    held plane (it side-steps), whatever the lead and the velocity reference carry it to."""
    dx, dy = q[0] - own[0], q[1] - own[1]
    d = hypot(dx, dy)
    if d <= 1e-9:
        return None  # on the disc's centre: the held plane itself pushes the UAV off
    nx, ny = dx / d, dy / d
    v_c = max(0.0, velocity[0] * nx + velocity[1] * ny)
    b = d - r - stopping_reach(v_c, keys.avoidanceHorizon, keys.heldBrakeAccel)  # (H1)
    return (nx, ny, b) if b < 0.0 else None


def swept_plane(own: Vec2, q: Vec2, r: float, sweep: Vec2) -> HalfPlane:
    """(FF3) The half-plane ``a . x <= |c| - r`` (m, world axes) against a disc of radius
    ``r`` fixed at ``q`` in the world, which the frame's motion ``S = v_T heldSweepTime``
    sweeps from ``q`` to ``q - S``: ``c`` (relative to ``own``) is the point of that
    segment nearest to the UAV, ``a`` its direction. The own position is in it whenever
    the UAV is outside the swept disc, so the length bound cannot undo it."""
    dx, dy = q[0] - own[0], q[1] - own[1]
    lx, ly = sweep
    ll = lx * lx + ly * ly
    s = 0.0 if ll <= 0.0 else min(1.0, max(0.0, (dx * lx + dy * ly) / ll))
    cx, cy = dx - s * lx, dy - s * ly
    d = hypot(cx, cy)
    if d <= 1e-9:  # the sweep passes over the UAV: keep out of the disc's own side
        d0 = hypot(dx, dy)
        if d0 <= 1e-9:
            return (1.0, 0.0, -r)
        return (dx / d0, dy / d0, -r)
    return (cx / d, cy / d, d - r)


def binding_peers(peers: tuple[PeerState, ...], own: Vec2, t: float,
                  keys: AvoidanceSettings, reach: float,
                  frame: tuple[Vec2, Vec2] | None = None,
                  carried: frozenset[int] | None = None,
                  velocity: Vec2 | None = None) -> tuple[PeerState, ...]:
    """The peers whose half-plane may have ``b <= reach`` (m): the others surely not, by a
    bound from their last position and the largest prediction step and margin."""
    half = 0.5 * keys.collisionRadius + keys.avoidanceMargin
    v_frame = lead = held_lead = 0.0
    if frame is not None:
        v_frame, lead = hypot(*frame[0]), hypot(*frame[1])
        held_lead = max(lead, v_frame * keys.heldSweepTime)
    if keys.heldBrakeAccel > 0.0 and velocity is not None:  # (H1): g at the whole speed
        held_lead = max(held_lead, stopping_reach(
            hypot(velocity[0], velocity[1]), keys.avoidanceHorizon, keys.heldBrakeAccel))
    near = []
    for peer in peers:
        age = t - peer.stamp
        d = hypot(peer.position[0] - own[0], peer.position[1] - own[1])
        if age <= keys.peerTimeout and not peer.suspect:
            if moves_with_frame(peer.uav, carried):
                low = 0.5 * (d - (keys.peerMaxSpeed + v_frame) * max(age, 0.0)) - (
                    half + keys.peerMarginMax)
            else:  # predicted in the world frame, its plane lead-shifted
                low = 0.5 * (d - keys.peerMaxSpeed * max(age, 0.0)) - (
                    half + keys.peerMarginMax) - lead
            if keys.liveBrakeAccel > 0.0 and velocity is not None:  # (H2): v_c <= |v - v_j|
                low -= 0.5 * stopping_reach(
                    hypot(velocity[0] - peer.velocity[0], velocity[1] - peer.velocity[1]),
                    keys.avoidanceHorizon, 2.0 * keys.liveBrakeAccel)
        else:
            low = d - (2.0 * half + keys.peerMarginMax) - held_lead
        if not low > reach:
            near.append(peer)
    return tuple(near)


def moves_with_frame(uav: int, carried: frozenset[int] | None) -> bool:
    """Whether peer ``uav`` moves with the own target's frame: one of ``carried``, the
    formation's UAVs (None: every peer)."""
    return carried is None or uav in carried


def lead_shifted(planes: list[HalfPlane], shifted: tuple[bool, ...],
                 lead: Vec2) -> list[HalfPlane]:
    """(FF3): each ``shifted`` peer's half-plane ``a . (x + L) <= b`` as one on ``x``, metres."""
    lx, ly = lead
    return [(ax, ay, b - ax * lx - ay * ly) if k else (ax, ay, b)
            for (ax, ay, b), k in zip(planes, shifted, strict=True)]


def predicted_peers(peers: tuple[PeerState, ...], t: float, keys: AvoidanceSettings,
                    frame: Vec2 | None = None,
                    carried: frozenset[int] | None = None) -> list[PredictedPeer]:
    """Each peer not forgotten, predicted to ``t``, with its radius (m) and share, by index:
    live share 1/2; held (stale) and suspect ones twice the radius, share 1."""
    half = 0.5 * keys.collisionRadius + keys.avoidanceMargin
    timeout, v_max = keys.peerTimeout, keys.peerMaxSpeed
    a_max, cap = keys.peerMaxAccel, keys.peerMarginMax
    forget = keys.peerForgetTime
    predicted: list[PredictedPeer] = []
    for peer in sorted(peers, key=_BY_UAV):
        age = t - peer.stamp
        if 0.0 < forget < age:
            continue  # silent for longer than peerForgetTime: no longer avoided
        if peer.suspect:  # not predicted (its velocity is a claim too), not yielding
            predicted.append((peer.uav, peer.position, 2.0 * half + cap, 1.0))
            continue
        e = peer_margin(age, timeout, v_max, a_max, cap)
        q = predict_peer(peer, t, timeout, v_max,
                         frame if moves_with_frame(peer.uav, carried) else None)
        predicted.append((peer.uav, q, half + e, 0.5) if age <= timeout else
                         (peer.uav, q, 2.0 * half + e, 1.0))
    return predicted


def binding_candidates(planes: list[HalfPlane], held: tuple[int | None, ...],
                       x_h: Vec2) -> tuple[list[HalfPlane], tuple[int | None, ...]]:
    """The half-planes (and held flags) that can bind the projection of ``x_h``: with the
    own position in the cell, one with ``b > 2 |x_h|`` never does."""
    if not all(b >= 0.0 for _, _, b in planes):
        return planes, held
    reach = 2.0 * hypot(x_h[0], x_h[1])
    keep = [k for k, h in enumerate(planes) if h[2] <= reach]
    return [planes[k] for k in keep], tuple(held[k] for k in keep)


def push_away(planes: list[HalfPlane]) -> Vec2:
    """An empty cell: step away from each peer within its radius by the missing length."""
    x = y = 0.0
    for ax, ay, b in planes:
        if b < 0.0:
            x, y = x + b * ax, y + b * ay
    return x, y


def horizon_segment(x: Vec2, keys: AvoidanceSettings, speed: float | None = None) -> Vec2:
    """``x * min(1, L / |x|)`` (m): the part of ``x`` flown before the UAV can stop; the same
    object when ``|x| <= L`` (``avoid`` tests identity). ``speed``: own, m/s (None: commanded)."""
    length = hypot(x[0], x[1])
    t_h, a_max = keys.avoidanceHorizon, keys.peerMaxAccel
    if a_max <= 0.0:  # no braking bound: the whole setpoint
        return x
    now = TRACKER_GAIN * length if speed is None else speed
    reach = stopping_reach(min(now + a_max * t_h, keys.peerMaxSpeed), t_h, a_max)
    if length <= reach:
        return x
    k = reach / length
    return x[0] * k, x[1] * k


def stopping_reach(v: float, t_h: float, a_max: float) -> float:
    """``v T + v^2 / (2 a_max)`` (m): ``t_h`` s at ``v`` (m/s), then braking at ``a_max``."""
    return v * t_h + v * v / (2.0 * a_max)
