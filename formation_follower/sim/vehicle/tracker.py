"""The tracker loop (the ``mpc_tracker`` node's tick) and its batch for lockstep, ROS-free.

A tick integrates under the previous goal, then takes the newest reference. The batch is
the simulator's one kept fast twin: bitwise the loop's states (test/test_tracker_batch.py).
"""

from __future__ import annotations

import math

import numpy as np

from ...core.checks import finite
from ...core.geometry import TWO_PI, wrap_angle
from ..world.terrain import FlatTerrain, Terrain
from .reference import Reference, RelativeReferenceTracker, moved, newer
from .uav_model import (
    LazyQuaternion,
    PointMassUAV,
    UAVState,
    attitude_quaternion,
    vector3,
)


class TrackerLoop:
    """One UAV's point mass, MPC and reference; ``start`` x, y, z m and yaw rad, ENU.

    ``altitude`` m above ``terrain``; ``timeout`` s; ``period`` s the MPC plans with,
    whatever the jitter.
    """

    def __init__(self, model: PointMassUAV, start, terrain: Terrain, altitude: float,
                 timeout: float = 0.5, period: float = 0.01) -> None:
        self.model = model
        self.period = period
        self.state = UAVState.at_rest(start[:3], start[3])
        self.terrain = terrain
        self.altitude = altitude
        self.reference = RelativeReferenceTracker(timeout)
        self.pending: Reference | None = None
        self.state_time: float | None = None

    def receive(self, stamp: float, offset: tuple, dheading: float,
                velocity: tuple | None = None, lead: float = 0.0,
                acceleration: tuple = (0.0, 0.0, 0.0)) -> None:
        """A reference arrived (taken at the next tick); arguments as :class:`Reference`."""
        ref = Reference(stamp, offset, dheading, velocity, lead, acceleration)
        if newer(self.pending, ref):
            self.pending = ref

    def tick(self, t: float) -> tuple[np.ndarray, tuple, np.ndarray]:
        """Advance to ``t`` s; return position, quaternion and velocity, ENU."""
        if self.state_time is None or t < self.state_time:
            self.state_time = t  # first tick, or the clock jumped back: restart time here
        dt = t - self.state_time
        s = self.state
        if dt > 0.0:
            goal, heading, motion = self.reference.target(s, self.state_time)
            ground = self.terrain.height(float(s.position[0]), float(s.position[1]))
            self.state = self.model.step(s, goal, heading, dt, ground_height=ground,
                                         altitude=self.altitude, plan_dt=self.period,
                                         motion=motion)
        self.state_time = t
        ref = self.pending
        if ref is not None:
            self.reference.set_reference(ref.offset, ref.dheading, ref.stamp, self.state,
                                         ref.velocity, ref.lead, t, ref.acceleration)
            self.pending = None
        s = self.state
        return s.position, attitude_quaternion(s), s.velocity


class TrackerBatch:
    """``TrackerLoop``s ticked as one numpy pass per tick (a row each), same operations.

    Only rows whose unconstrained plan fails a check run the QP, on their own MPC (its
    warm start kept). The loops share constraints, weights and period and have not ticked;
    the batch owns their states from then on.
    """

    def __init__(self, loops) -> None:
        self.loops = list(loops)
        if not self.loops:
            raise ValueError("TrackerBatch: no loops")
        self.size = len(self.loops)
        self.mpcs = [lp.model.mpc_for(lp.period) for lp in self.loops]
        if not self._uniform():
            raise ValueError("TrackerBatch: the loops differ in constraints, weights or period")
        if any(lp.state_time is not None or lp.pending is not None for lp in self.loops):
            raise ValueError("TrackerBatch: the loops have ticked or hold a reference already")
        self.constrained = 0  # QP solves run (UAVs whose unconstrained plan failed a check)
        self.solves = 0
        self._load()
        flat = all(isinstance(lp.terrain, FlatTerrain) for lp in self.loops)
        self.goal_z = (np.array([float(lp.terrain.z0) + float(lp.altitude)
                                 for lp in self.loops]) if flat else None)
        m = self.mpcs[0]
        self._KV, self._N, self._t_end = m.KV, m.facets, m.step_ends
        self._limits_h, self._limits_z = m.limits_h, m.limits_z
        self._v_in, self._v_z, self._tol, self._n = m.v_in, m.constraints.v_z, m.tol, m.n
        # math.hypot(vx, vy) <= v_in decided from vx^2 + vy^2 away from the boundary
        self._v2_lo = m.v_in * m.v_in * (1.0 - 1e-9)
        self._v2_hi = m.v_in * m.v_in * (1.0 + 1e-9)
        self._heading_rate = self.loops[0].model.constraints.heading_rate

    def _uniform(self) -> bool:
        m0, lp0 = self.mpcs[0], self.loops[0]
        for lp, m in zip(self.loops, self.mpcs, strict=True):
            if (lp.period != lp0.period or lp.model.constraints != lp0.model.constraints
                    or m.weights != m0.weights or not np.array_equal(m.KV, m0.KV)
                    or not np.array_equal(m.facets, m0.facets) or m.v_in != m0.v_in
                    or not np.array_equal(m.limits_h, m0.limits_h)
                    or not np.array_equal(m.limits_z, m0.limits_z)):
                return False
        return True

    def receive(self, j: int, stamp: float, offset: tuple, dheading: float,
                velocity: tuple | None = None, lead: float = 0.0,
                acceleration: tuple = (0.0, 0.0, 0.0)) -> None:
        """``TrackerLoop.receive`` for loop ``j``."""
        ref = Reference(stamp, offset, dheading, velocity, lead, acceleration)
        if newer(self.pending.get(j), ref):
            self.pending[j] = ref

    def tick(self, t: float, rows: list[int] | None = None) -> None:
        """Advance loops ``rows`` (default all; ascending) to ``t`` s; ``P``, ``V``, ``A``,
        ``H``, ``T`` are replaced (older arrays stay valid snapshots)."""
        if rows is not None and len(rows) == self.size:
            rows = None
        st = self._st_all if rows is None else None
        if st is not None:  # every loop at the same time (the lockstep's case): scalars
            if not t < st:
                dt = t - st
                if dt > 0.0:
                    self._step_all(st, dt)
            self.ST.fill(t)
            self._st_all = t
        else:
            sel = slice(None) if rows is None else np.asarray(rows, dtype=np.intp)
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
            self._st_all = t if bool((self.ST == t).all()) else None
        if self.pending:
            self._apply_pending(rows, t)

    def _goals(self, sel, st, P, H) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """``RelativeReferenceTracker.target`` of rows ``sel`` at ``st`` (motion None: fixed)."""
        if isinstance(st, float) and self._goal_all and st - self._stamp_min <= self._timeout:
            fresh = None  # every reference fresh (st - stamp is monotone in the stamp)
        else:
            fresh = self.has_goal[sel] & (st - self.STAMP[sel] <= self.timeout[sel])
            if fresh.all():
                fresh = None
        if fresh is None:
            goal = (self.G if isinstance(sel, slice) else self.G[sel]).copy()
            goal_h = self.GH[sel]
        else:
            rows = np.arange(self.size)[sel]
            for jl in np.flatnonzero(~fresh):
                j = int(rows[jl])
                if not self.has_hover[j]:  # stale: hover where it went stale
                    self.HP[j] = P[jl]
                    self.HH[j] = H[jl]
                    self.has_hover[j] = True
            goal = np.where(fresh[:, None], self.G[sel], self.HP[sel])
            goal_h = np.where(fresh, self.GH[sel], self.HH[sel])
        motion = None
        if self._any_moving:  # as RelativeReferenceTracker.target; zero where fixed
            m0 = self.M[sel] if fresh is None and self._all_moving else None
            if m0 is None:
                moving = self.moving[sel] if fresh is None else self.moving[sel] & fresh
                if moving.any():
                    m0 = np.where(moving[:, None, None], self.M[sel], 0.0)
            if m0 is not None:
                ds = (st - self.T0[sel])[:, None]
                goal = moved(goal, m0, ds)
                motion = np.empty_like(m0)  # (velocity + acceleration ds, acceleration)
                np.multiply(m0[:, 1], ds, out=motion[:, 0])
                motion[:, 0] += m0[:, 0]
                motion[:, 1] = m0[:, 1]
        if self.goal_z is not None:
            goal[:, 2] = self.goal_z[sel]
        else:
            rows = np.arange(self.size)[sel]
            for jl in range(goal.shape[0]):
                lp = self.loops[int(rows[jl])]
                ground = lp.terrain.height(float(P[jl, 0]), float(P[jl, 1]))
                goal[jl, 2] = finite("ground_height", ground) + finite(
                    "altitude", lp.altitude)
        return goal, goal_h, motion

    def _plan(self, sel, P: np.ndarray, V: np.ndarray, goal: np.ndarray,
              motion: np.ndarray | None) -> np.ndarray:
        """``PointMassMPC.solve`` of every row: the applied accelerations (k, 3)."""
        k = P.shape[0]
        E = np.empty((k, 2, 3))
        np.subtract(P, goal, out=E[:, 0])
        if motion is None:
            E[:, 1] = V
        else:
            np.subtract(V, motion[:, 0], out=E[:, 1])
        AV = self._KV @ E  # (k, 2n, 3): per row the product of solve
        if motion is not None:  # as PointMassMPC.solve
            a_r = motion[:, 1][:, None, :]
            AV[:, : self._n] += a_r
            AV[:, self._n :] += motion[:, 0][:, None, :] + self._t_end[None, :, None] * a_r
        self.solves += k
        tol = self._tol
        v2 = np.square(V[:, 0])  # vx^2 + vy^2 decides math.hypot(vx, vy) <= v_in with a margin
        v2 += np.square(V[:, 1])
        facets = self._N @ AV[:, :, :2].transpose(0, 2, 1)  # (k, M, 2n), as solve's product
        facets -= self._limits_h
        vz = np.abs(V[:, 2])
        excess_z = np.abs(AV[:, :, 2])
        excess_z -= self._limits_z
        if (v2.max() <= self._v2_lo and facets.max() <= tol and vz.max() <= self._v_z
                and excess_z.max() <= tol):
            return AV[:, 0, :].copy()  # the fast path for every row (NaN fails a test)
        if not math.isfinite(E.sum()):
            for jl in range(k):
                if not math.isfinite(E[jl].sum()):
                    raise ValueError(
                        f"MPC input position={P[jl]!r}, velocity={V[jl]!r}, goal={goal[jl]!r}: "
                        "not finite")
        f_max, z_max = facets.max(axis=(1, 2)), excess_z.max(axis=1)
        suspects = np.flatnonzero((v2 > self._v2_lo) | (f_max > tol) | (vz > self._v_z)
                                  | (z_max > tol))
        rows = None if isinstance(sel, slice) else np.arange(self.size)[sel]
        n = self._n
        for jl in suspects.tolist():  # solve's checks, row by row
            vx, vy = V[jl, 0], V[jl, 1]
            speed_ok = v2[jl] <= self._v2_lo or (
                v2[jl] <= self._v2_hi and math.hypot(vx, vy) <= self._v_in)
            ok_h = bool(speed_ok and f_max[jl] <= tol)
            ok_z = bool(vz[jl] <= self._v_z and z_max[jl] <= tol)
            if not (ok_h and ok_z):  # the active-set QP on that loop's own MPC
                j = jl if rows is None else int(rows[jl])
                self.mpcs[j].solve_constrained(AV[jl, :n], V[jl], ok_h, ok_z)
                self.constrained += 1
        return AV[:, 0, :].copy()

    def _step_all(self, st: float, dt: float) -> None:
        P, V, H = self.P, self.V, self.H
        goal, goal_h, motion = self._goals(slice(None), st, P, H)
        a = self._plan(slice(None), P, V, goal, motion)
        self.P = P + V * dt + 0.5 * dt * dt * a
        self.V = V + dt * a
        self.A = a
        turn = goal_h - H
        turn += math.pi
        turn %= TWO_PI
        turn -= math.pi
        limit = self._heading_rate * dt
        np.maximum(-limit, turn, out=turn)
        np.minimum(limit, turn, out=turn)
        turn += H
        turn += math.pi
        turn %= TWO_PI
        turn -= math.pi
        self.H = turn
        self.T = self.T + dt

    def _step(self, sel, st: np.ndarray, dt: np.ndarray) -> None:
        P, V, H = self.P[sel], self.V[sel], self.H[sel]
        goal, goal_h, motion = self._goals(sel, st, P, H)
        a = self._plan(sel, P, V, goal, motion)
        dtc = dt[:, None]
        P_new = P + V * dtc + 0.5 * dtc * dtc * a
        V_new = V + dtc * a
        turn = (goal_h - H + math.pi) % TWO_PI - math.pi
        limit = self._heading_rate * dt
        H_new = (H + np.minimum(limit, np.maximum(-limit, turn)) + math.pi) % TWO_PI - math.pi
        T_new = self.T[sel] + dt
        if isinstance(sel, slice):
            self.P, self.V, self.A, self.H, self.T = P_new, V_new, a, H_new, T_new
        else:
            self.P, self.V, self.A = self.P.copy(), self.V.copy(), self.A.copy()
            self.H, self.T = self.H.copy(), self.T.copy()
            self.P[sel], self.V[sel], self.A[sel], self.H[sel], self.T[sel] = (
                P_new, V_new, a, H_new, T_new)

    def _apply_pending(self, rows: list[int] | None, now: float) -> None:
        pending = self.pending
        if not (rows is None and len(pending) == self.size and self._apply_all(now)):
            for j in [j for j in (range(self.size) if rows is None else rows) if j in pending]:
                self._set_reference(j, pending.pop(j), now)
        self._goal_all = bool(self.has_goal.all())
        self._stamp_min = float(self.STAMP.min())
        self._any_moving = bool(self.moving.any())
        self._all_moving = bool(self.moving.all())

    def _apply_all(self, now: float) -> bool:
        """:meth:`_set_reference` of every loop at once; False (nothing done): one by one."""
        items = [self.pending[j] for j in range(self.size)]
        moving = items[0].velocity is not None
        if any((it.velocity is not None) != moving for it in items):
            return False
        try:
            off = np.array([it.offset for it in items], dtype=float)
            dpsi = np.array([float(it.dheading) for it in items])
            stamps = np.array([float(it.stamp) for it in items])
            motion = np.array([(it.velocity, it.acceleration) for it in items], dtype=float) \
                if moving else off.reshape(self.size, 1, 3)
            lead = np.array([float(it.lead) for it in items])
        except (TypeError, ValueError):
            return False
        if not (off.shape == motion[:, 0].shape == (self.size, 3) and math.isfinite(
                off.sum() + dpsi.sum() + stamps.sum() + motion.sum() + lead.sum())):
            return False
        if moving:
            motion[:, :, 2] = 0.0  # the height is the altitude rule's
            self.M, self.T0 = motion, now + lead
        elif (self.moving & (stamps == self.STAMP)).any():
            return False
        self.pending.clear()
        self.moving[:] = moving
        self.G = self.P + off  # never last goal + offset
        gh = self.H + dpsi
        gh += math.pi
        gh %= TWO_PI
        gh -= math.pi
        self.GH = gh
        self.STAMP = stamps
        self.has_goal[:] = True
        self.has_hover[:] = False
        return True

    def _set_reference(self, j: int, ref: Reference, now: float) -> None:
        """``RelativeReferenceTracker.set_reference`` with loop ``j``'s state now."""
        off = vector3("reference offset", ref.offset)
        dheading = finite("reference dheading", ref.dheading)
        stamp = finite("reference time", ref.stamp)
        if ref.velocity is None and stamp == self.STAMP[j] and self.moving[j]:
            return  # the pose of the trajectory point already taken
        if ref.velocity is not None:
            self.M[j] = (vector3("reference velocity", ref.velocity),
                         vector3("reference acceleration", ref.acceleration))
            self.M[j, :, 2] = 0.0  # the height is the altitude rule's
            self.T0[j] = now + finite("reference lead", ref.lead)
        self.moving[j] = ref.velocity is not None
        self.STAMP[j] = stamp
        self.G[j] = self.P[j] + off  # never last goal + offset
        self.GH[j] = wrap_angle(float(self.H[j]) + dheading)
        self.has_goal[j] = True
        self.has_hover[j] = False

    def _load(self) -> None:
        states = [lp.state for lp in self.loops]
        k = self.size
        self.P = np.array([s.position for s in states], dtype=float).reshape(k, 3)
        self.V = np.array([s.velocity for s in states], dtype=float).reshape(k, 3)
        self.A = np.array([s.acceleration for s in states], dtype=float).reshape(k, 3)
        self.H = np.array([s.heading for s in states], dtype=float)
        self.T = np.array([s.time for s in states], dtype=float)
        self.ST = np.full(k, math.nan)  # the time of each loop's last tick (none yet)
        self.timeout = np.array([lp.reference.timeout for lp in self.loops], dtype=float)
        self.G, self.GH = np.zeros((k, 3)), np.zeros(k)  # goal position, heading
        self.STAMP = np.full(k, -math.inf)  # the goal's reference stamp
        self.has_goal = np.zeros(k, dtype=bool)
        self.HP, self.HH = np.zeros((k, 3)), np.zeros(k)  # hover position, heading
        self.has_hover = np.zeros(k, dtype=bool)
        self.pending: dict[int, Reference] = {}
        self.M, self.T0 = np.zeros((k, 2, 3)), np.zeros(k)  # a moving goal's motion, clock
        self.moving = np.zeros(k, dtype=bool)
        self._any_moving = self._all_moving = False
        self._st_all: float | None = None
        self._goal_all = False
        self._stamp_min = -math.inf
        self._timeout = float(self.timeout[0]) if bool((self.timeout == self.timeout[0]).all()) \
            else -math.inf  # differing timeouts: the per-row check

    def odometry(self) -> list[tuple[tuple, LazyQuaternion, tuple]]:
        """Every loop's ``TrackerLoop.tick`` result, in row order (each quaternion computed
        when read)."""
        (x, y, z), (vx, vy, vz) = self.P.T.tolist(), self.V.T.tolist()  # columns: no row lists
        ax, ay, az = self.A.T.tolist()
        return list(zip(zip(x, y, z, strict=True),
                        map(LazyQuaternion, ax, ay, az, self.H.tolist()),
                        zip(vx, vy, vz, strict=True), strict=True))
