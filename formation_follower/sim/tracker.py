"""One UAV's tracker loop (the ``mpc_tracker`` node's tick), ROS-free.

The node and the lockstep simulator both drive this object, so they integrate the
same way: at each tick the point mass is integrated from the previous tick to now
under the goal of the previous tick, then the newest relative reference (thesis
2.2.3, option 3) becomes the goal, "its position now plus the offset".
"""

from __future__ import annotations

import math

import numpy as np

from ..core.geometry import TWO_PI, wrap_angle
from .terrain import FlatTerrain, Terrain
from .uav_model import (
    PointMassUAV,
    RelativeReferenceTracker,
    UAVState,
    _finite as _finite_float,
    _vector3,
    attitude_quaternion,
    attitude_quaternion_of,
)


class TrackerLoop:
    """The point mass, its MPC and the relative reference of one UAV.

    Parameters
    ----------
    model : PointMassUAV
        The MPC-driven point mass (constraints).
    start : (float, float, float, float)
        x, y, z (metres, world) and yaw (radians) at the start.
    terrain : Terrain
        The ground under the UAV (it keeps ``altitude`` above it).
    altitude : float
        Height kept above the terrain, metres.
    timeout : float
        A reference older than this means hover, seconds.
    period : float
        The loop's nominal period, seconds: the MPC plans with it, whatever the jitter.
    """

    def __init__(self, model: PointMassUAV, start, terrain: Terrain, altitude: float,
                 timeout: float = 0.5, period: float = 0.01) -> None:
        self.model = model
        self.period = period
        self.state = UAVState.at_rest(start[:3], start[3])
        self.terrain = terrain
        self.altitude = altitude
        self.reference = RelativeReferenceTracker(timeout)
        self.pending: tuple | None = None
        self.state_time: float | None = None

    def receive(self, stamp: float, offset: tuple, dheading: float) -> None:
        """A relative reference arrived (it is taken at the next tick)."""
        self.pending = (stamp, offset, dheading)

    def tick(self, t: float) -> tuple[np.ndarray, tuple, np.ndarray]:
        """Advance to time ``t`` (seconds); return position, quaternion and velocity (world)."""
        if self.state_time is None or t < self.state_time:
            self.state_time = t  # first tick, or the clock jumped back: restart time here
        dt = t - self.state_time
        s = self.state
        if dt > 0.0:
            goal, heading = self.reference.goal(s, self.state_time)
            ground = self.terrain.height(float(s.position[0]), float(s.position[1]))
            self.state = self.model.step(s, goal, heading, dt, ground_height=ground,
                                         altitude=self.altitude, plan_dt=self.period)
        self.state_time = t
        if self.pending is not None:
            stamp, offset, dpsi = self.pending
            self.reference.set_reference(offset, dpsi, stamp, self.state)
            self.pending = None
        s = self.state
        return s.position, attitude_quaternion(s), s.velocity


class TrackerBatch:
    """Several ``TrackerLoop``s ticked together: the lockstep simulator's 100 Hz step.

    The states live in arrays (one row per loop) and the MPC of every loop of a tick is
    one numpy pass: the unconstrained plans are one stacked matrix product, the
    fast-path check is vectorised, and only the UAVs whose plan violates a constraint
    run the active-set QP, on their own loop's MPC (so its warm start is kept). Every
    operation is the one ``TrackerLoop.tick`` does, elementwise or per stacked item, so
    the states are bitwise those of ticking each loop on its own (checked by
    test/test_mpc.py); the ROS tracker node ticks a ``TrackerLoop`` and gets the same
    numbers.

    The loops must share constraints, weights, period and reference timeout (as the
    lockstep's do); otherwise the batch ticks each loop on its own. While the batch runs
    it owns the states: the loops' ``state`` and reference are written back by
    :meth:`sync`. ``PointMassMPC.constrained`` / ``iterations`` are only updated for the
    UAVs that needed the QP; :attr:`constrained` counts those solves.

    Parameters
    ----------
    loops : sequence of TrackerLoop
        The loops, in row order.
    """

    def __init__(self, loops) -> None:
        self.loops = list(loops)
        if not self.loops:
            raise ValueError("TrackerBatch: no loops")
        self.size = len(self.loops)
        self.mpcs = [lp.model.mpc_for(lp.period) for lp in self.loops]
        self.uniform = self._uniform()
        self.constrained = 0  # QP solves run (UAVs whose unconstrained plan failed a check)
        self.solves = 0
        self._load()
        # the goal's height: ground + altitude, a constant on flat ground
        self.altitude = [lp.altitude for lp in self.loops]
        flat = all(isinstance(lp.terrain, FlatTerrain) for lp in self.loops)
        self.goal_z = (np.array([float(lp.terrain.z0) + float(lp.altitude)
                                 for lp in self.loops]) if flat else None)
        m = self.mpcs[0]
        self._KV, self._N = m._KV, m._N
        self._limits_h, self._limits_z = m._limits_h, m._limits_z
        self._v_in, self._v_z, self._tol, self._n = m._v_in, m.constraints.v_z, m._qp_h.tol, m.n
        # math.hypot(vx, vy) <= v_in decided from vx^2 + vy^2 away from the boundary
        self._v2_lo = m._v_in * m._v_in * (1.0 - 1e-9)
        self._v2_hi = m._v_in * m._v_in * (1.0 + 1e-9)
        self._heading_rate = self.loops[0].model.constraints.heading_rate

    def _uniform(self) -> bool:
        """Whether every loop plans with the same MPC matrices, limits and period."""
        m0, lp0 = self.mpcs[0], self.loops[0]
        for lp, m in zip(self.loops, self.mpcs, strict=True):
            if (lp.period != lp0.period or lp.model.constraints != lp0.model.constraints
                    or m.weights != m0.weights or not np.array_equal(m._KV, m0._KV)
                    or not np.array_equal(m._N, m0._N) or m._v_in != m0._v_in
                    or not np.array_equal(m._limits_h, m0._limits_h)
                    or not np.array_equal(m._limits_z, m0._limits_z)):
                return False
        return True

    # -- input ---------------------------------------------------------------------
    def receive(self, j: int, stamp: float, offset: tuple, dheading: float) -> None:
        """A relative reference for loop ``j`` arrived (taken at its next tick)."""
        self.pending[j] = (stamp, offset, dheading)

    # -- the tick -----------------------------------------------------------------
    def tick(self, t: float, rows: list[int] | None = None) -> None:
        """Advance loops ``rows`` (all by default; ascending) to time ``t`` (seconds).

        The arrays ``P``, ``V``, ``A``, ``H`` are replaced by new ones (earlier arrays
        stay valid snapshots of the previous tick).
        """
        if not self.uniform:
            self._tick_each(t, rows)
            return
        sel = slice(None) if rows is None or len(rows) == self.size else np.asarray(rows)
        st = self.ST[sel]
        restart = np.isnan(st) | (t < st)  # first tick, or the clock jumped back
        if restart.any():
            st = np.where(restart, t, st)
        dt = t - st
        step = dt > 0.0
        if step.all():
            self._step(sel, st, dt)
        elif step.any():
            idx = np.arange(self.size)[sel][step]
            self._step(idx, st[step], dt[step])
        self.ST[sel] = t
        if self.pending:
            chosen = range(self.size) if rows is None else rows
            for j in [j for j in chosen if j in self.pending]:
                stamp, offset, dpsi = self.pending.pop(j)
                self._set_reference(j, offset, dpsi, stamp)

    def _step(self, sel, st: np.ndarray, dt: np.ndarray) -> None:
        """``PointMassUAV.step`` towards the reference goal for the rows ``sel``."""
        P, V, H = self.P[sel], self.V[sel], self.H[sel]
        k = P.shape[0]
        # RelativeReferenceTracker.goal at the previous tick time: fresh, or hover
        fresh = self.has_goal[sel] & (st - self.STAMP[sel] <= self.timeout[sel])
        if not fresh.all():
            rows = np.arange(self.size)[sel]
            for jl in np.flatnonzero(~fresh):
                j = int(rows[jl])
                if not self.has_hover[j]:
                    self.HP[j] = P[jl]
                    self.HH[j] = H[jl]
                    self.has_hover[j] = True
            goal = np.where(fresh[:, None], self.G[sel], self.HP[sel])
            goal_h = np.where(fresh, self.GH[sel], self.HH[sel])
        else:
            goal = self.G[sel].copy()
            goal_h = self.GH[sel]
        if self.goal_z is not None:
            goal[:, 2] = self.goal_z[sel]
        else:
            rows = np.arange(self.size)[sel]
            for jl in range(k):
                j = int(rows[jl])
                lp = self.loops[j]
                ground = lp.terrain.height(float(P[jl, 0]), float(P[jl, 1]))
                goal[jl, 2] = _finite_float("ground_height", ground) + _finite_float(
                    "altitude", lp.altitude)
        # PointMassMPC.solve for every row: E = [p - g, v], AV = KV E
        E = np.empty((k, 2, 3))
        np.subtract(P, goal, out=E[:, 0])
        E[:, 1] = V
        if not math.isfinite(E.sum()):
            for jl in range(k):
                if not math.isfinite(E[jl].sum()):
                    raise ValueError(
                        f"MPC input position={P[jl]!r}, velocity={V[jl]!r}, goal={goal[jl]!r}: "
                        "not finite")
        AV = self._KV @ E  # (k, 2n, 3)
        vx, vy = V[:, 0], V[:, 1]
        v2 = vx * vx + vy * vy
        speed_ok = v2 <= self._v2_lo
        edge = ~speed_ok & (v2 <= self._v2_hi)
        if edge.any():
            for jl in np.flatnonzero(edge):
                speed_ok[jl] = math.hypot(V[jl, 0], V[jl, 1]) <= self._v_in
        tol = self._tol
        facets = self._N @ AV[:, :, :2].transpose(0, 2, 1)  # (k, M, 2n), as solve's product
        ok_h = speed_ok & ((facets - self._limits_h).max(axis=(1, 2)) <= tol)
        ok = ok_h & (np.abs(V[:, 2]) <= self._v_z) & (
            (np.abs(AV[:, :, 2]) - self._limits_z).max(axis=1) <= tol)
        self.solves += k
        if not ok.all():
            rows = np.arange(self.size)[sel]
            n = self._n
            ok_z = (np.abs(V[:, 2]) <= self._v_z) & (
                (np.abs(AV[:, :, 2]) - self._limits_z).max(axis=1) <= tol)
            for jl in np.flatnonzero(~ok):
                self.mpcs[int(rows[jl])]._constrained(AV[jl, :n], V[jl], bool(ok_h[jl]),
                                                      bool(ok_z[jl]))
                self.constrained += 1
        a = AV[:, 0, :]
        dtc = dt[:, None]
        P_new = P + V * dtc + 0.5 * dtc * dtc * a
        V_new = V + dtc * a
        turn = (goal_h - H + math.pi) % TWO_PI - math.pi
        limit = self._heading_rate * dt
        H_new = (H + np.minimum(limit, np.maximum(-limit, turn)) + math.pi) % TWO_PI - math.pi
        T_new = self.T[sel] + dt
        if isinstance(sel, slice):
            self.P, self.V, self.A, self.H, self.T = P_new, V_new, a.copy(), H_new, T_new
        else:
            self.P, self.V, self.A = self.P.copy(), self.V.copy(), self.A.copy()
            self.H, self.T = self.H.copy(), self.T.copy()
            self.P[sel], self.V[sel], self.A[sel], self.H[sel], self.T[sel] = (
                P_new, V_new, a, H_new, T_new)

    def _set_reference(self, j: int, offset, dheading: float, stamp: float) -> None:
        """``RelativeReferenceTracker.set_reference`` with loop ``j``'s state now."""
        off = _vector3("reference offset", offset)
        dheading = _finite_float("reference dheading", dheading)
        self.STAMP[j] = _finite_float("reference time", stamp)
        self.G[j] = self.P[j] + off  # 2.2.3 option 3: never last goal + offset
        self.GH[j] = wrap_angle(float(self.H[j]) + dheading)
        self.has_goal[j] = True
        self.has_hover[j] = False

    def _tick_each(self, t: float, rows: list[int] | None) -> None:
        """Loops that cannot share a pass: tick each one (and mirror its state)."""
        self.sync()
        chosen = range(self.size) if rows is None else rows
        for j in chosen:
            lp = self.loops[j]
            if j in self.pending:
                lp.pending = self.pending.pop(j)
            lp.tick(t)
        self._load()

    def _load(self) -> None:
        """Read the loops' states, references and pending references into the arrays."""
        states = [lp.state for lp in self.loops]
        self.P = np.array([s.position for s in states], dtype=float).reshape(self.size, 3)
        self.V = np.array([s.velocity for s in states], dtype=float).reshape(self.size, 3)
        self.A = np.array([s.acceleration for s in states], dtype=float).reshape(self.size, 3)
        self.H = np.array([s.heading for s in states], dtype=float)
        self.T = np.array([s.time for s in states], dtype=float)
        self.ST = np.array([math.nan if lp.state_time is None else lp.state_time
                            for lp in self.loops], dtype=float)
        refs = [lp.reference for lp in self.loops]
        self.timeout = np.array([r.timeout for r in refs], dtype=float)
        self.G = np.array([r._goal if r._goal is not None else np.zeros(3) for r in refs],
                          dtype=float).reshape(self.size, 3)
        self.GH = np.array([r._goal_heading for r in refs], dtype=float)
        self.STAMP = np.array([r._stamp for r in refs], dtype=float)
        self.has_goal = np.array([r._goal is not None for r in refs], dtype=bool)
        self.HP = np.array([r._hover[0] if r._hover is not None else np.zeros(3) for r in refs],
                           dtype=float).reshape(self.size, 3)
        self.HH = np.array([r._hover[1] if r._hover is not None else 0.0 for r in refs],
                           dtype=float)
        self.has_hover = np.array([r._hover is not None for r in refs], dtype=bool)
        self.pending: dict[int, tuple] = {j: lp.pending for j, lp in enumerate(self.loops)
                                          if lp.pending is not None}

    # -- output ------------------------------------------------------------------
    def odometry(self, j: int) -> tuple[tuple, tuple, tuple]:
        """Loop ``j``'s position, attitude quaternion and velocity (world), as ``tick`` returns."""
        ax, ay, az = self.A[j].tolist()
        return (tuple(self.P[j].tolist()), attitude_quaternion_of(ax, ay, az, float(self.H[j])),
                tuple(self.V[j].tolist()))

    def sync(self) -> None:
        """Write the states, references and pending references back into the loops."""
        for j, lp in enumerate(self.loops):
            lp.state = UAVState._trusted(self.P[j].copy(), self.V[j].copy(), self.A[j].copy(),
                                         float(self.H[j]), float(self.T[j]))
            lp.state_time = None if math.isnan(self.ST[j]) else float(self.ST[j])
            r = lp.reference
            r._goal = self.G[j].copy() if self.has_goal[j] else None
            r._goal_heading = float(self.GH[j])
            r._stamp = float(self.STAMP[j])
            r._hover = (self.HP[j].copy(), float(self.HH[j])) if self.has_hover[j] else None
            lp.pending = self.pending.get(j)
