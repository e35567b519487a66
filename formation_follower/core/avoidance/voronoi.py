"""Buffered Voronoi cells (Zhou et al., RA-L 2017), their projection, the right-hand rule,
the peers' prediction. ENU world frame, horizontal plane; m, s, m/s (docs/avoidance.md)."""

from __future__ import annotations

from dataclasses import dataclass, field
from math import hypot

Vec2 = tuple[float, float]
HalfPlane = tuple[float, float, float]  # (a_x, a_y, b): a . x <= b, |a| = 1

FEASIBLE_TOL = 1e-9  # m: a point this far outside a half-plane still counts as inside


@dataclass(frozen=True, slots=True)
class PeerState:
    """One peer's last ``formation/peer_state``: s; horizontal m and m/s, world frame."""

    uav: int  # i of uav<i>: the tie-break
    stamp: float
    position: Vec2
    velocity: Vec2
    suspect: bool = False  # implausible reports: avoided as a worst case


@dataclass(slots=True)
class HeldSides:
    """The side each held peer is passed on, kept for ``avoidanceSideHold`` once chosen, so
    that a goal swinging about the line to the peer does not pin the UAV against its disc."""

    sides: dict[int, tuple[int, float]] = field(default_factory=dict)  # uav -> (+1 right, t)

    def keep(self, uav: int, t: float, proposed: int, hold: float) -> int:
        """The side chosen within the last ``hold`` s, else ``proposed``, chosen at ``t``."""
        kept = self.sides.get(uav)
        if kept is not None and 0.0 <= t - kept[1] <= hold:
            return kept[0]
        self.sides[uav] = (proposed, t)
        return proposed


def peer_margin(age: float, timeout: float, max_speed: float, max_accel: float,
                cap: float) -> float:
    """Margin (m) for a state's age (s); non-decreasing: a held disc holds each predicted one."""
    age = max(0.0, age)
    grown = 0.5 * max_accel * age * age if age <= timeout else max_speed * age
    return min(grown, cap)


def predict_peer(peer: PeerState, t: float, timeout: float, max_speed: float,
                 frame: Vec2 | None = None) -> Vec2:
    """A peer's expected horizontal position at ``t`` (world, m); held once older than
    ``timeout``. With ``frame`` (m/s) the speed bound applies relative to that frame."""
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
    """The UAV's buffered Voronoi cell, ``a . x <= b`` on the relative goal (m, world axes):
    ``a = n_ij``, ``b = s d_ij - r_ij``; share s = 1/2 for a yielding peer, 1 for a held one."""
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
    """The point of the half-planes' intersection nearest to ``g`` (exact, 2-D; metres);
    None when it is empty. Candidates: ``g``, its projection onto each line, each vertex."""
    gx, gy = g
    if _feasible(gx, gy, planes):
        return g
    candidates = []  # (distance from g, x, y)
    for ax, ay, b in planes:  # onto one line
        s = ax * gx + ay * gy - b
        if s > 0.0:
            candidates.append((s, gx - s * ax, gy - s * ay))
    # no point of the intersection is nearer than the largest violation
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
    """Slide the projected goal ``x`` by ``shift * |g - x|`` (m) to the right along the
    boundary ``g`` violates most, then project again. ``held[k]``: the peer index of a held
    plane (None: live); a held peer is passed on the goal's side by ``held_shift``."""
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
