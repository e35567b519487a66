"""Point-mass stand-in for the MRS MPC tracker: the condensed QP of a double integrator.

Per world axis (ENU, m, s), ``a_k`` held over ``dt_k`` (``dt_first``, then ``horizon`` x
``dt_step``): ``v = v_0 + S_v a``, ``p - g = e_0 + v_0 t + S_p a``, ``n = horizon + 1``;
``J = sum_k dt_k [q_pos (p_{k+1} - g)^2 + q_vel v_{k+1}^2 + r_acc a_k^2] + q_terminal
(p_n - g)^2 + q_terminal_vel v_n^2``, weighed by ``dt_k`` or the short first step would
count as a long one. docs/nodes.md has the moving reference, the limits and the solver.
"""

from __future__ import annotations

import math

import numpy as np

from .mpc_settings import Constraints, MPCWeights
from .qp import ActiveSetQP

# ndarray.sum / .max without their Python wrappers (same results)
_add, _max = np.add.reduce, np.maximum.reduce

__all__ = ["PointMassMPC", "double_integrator_matrices"]


def double_integrator_matrices(
    weights: MPCWeights,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(dts, t, S_v, S_p)`` of one axis: step lengths and step ends (n,) s, and (n, n)
    with ``v_{k+1} = v_0 + (S_v a)_k``, ``p_{k+1} = p_0 + v_0 t_k + (S_p a)_k``."""
    dts = np.array([weights.dt_first] + [weights.dt_step] * weights.horizon)
    t = np.cumsum(dts)
    lower = np.tril(np.ones((dts.size, dts.size)))
    S_v = lower * dts[None, :]
    S_p = lower * (dts[None, :] * (t[:, None] - t[None, :]) + 0.5 * dts[None, :] ** 2)
    return dts, t, S_v, S_p


_TEMPLATES: dict[tuple[Constraints, MPCWeights], PointMassMPC] = {}  # built problems


class PointMassMPC:
    """The condensed MPC of one point mass.

    Read-only for ``TrackerBatch``: ``KV`` (2n, 2), ``[a; v_1..v_n] = KV [e_0, v_0]``;
    ``facets`` (M, 2) outward normals; ``limits_h``/``limits_z`` (2n,) bounds of those rows;
    ``v_in`` the speed polygon's inradius, m/s. ``iterations``: 0 on the fast path.
    """

    def __init__(self, constraints: Constraints, weights: MPCWeights | None = None) -> None:
        weights = MPCWeights() if weights is None else weights
        template = _TEMPLATES.get((constraints, weights))
        if template is not None:  # the same problem built before: share its matrices
            self.__dict__.update(template.__dict__)
            self._qp_h, self._qp_z = template._qp_h.copy(), template._qp_z.copy()
            self._d_h, self._d_z = template._d_h.copy(), template._d_z.copy()
            self._d_vel_h = self._d_h[self.n * weights.polygon_sides :].reshape(
                self.n, weights.polygon_sides)
            self.reset_warm_start()
            self.constrained = False
            self.iterations = 0
            return
        self._build(constraints, weights)
        for a in (self._t, self._S_v, self.H, self.F, self.K, self.KV, self.facets,
                  self.limits_h, self.limits_z):
            a.setflags(write=False)  # shared by every copy
        if len(_TEMPLATES) >= 64:
            _TEMPLATES.pop(next(iter(_TEMPLATES)))
        _TEMPLATES[(constraints, weights)] = self._template()

    def _template(self) -> PointMassMPC:
        """A pristine copy of this MPC, kept to build the next one of the same problem."""
        t = object.__new__(PointMassMPC)
        t.__dict__.update(self.__dict__)
        t._qp_h, t._qp_z = self._qp_h.copy(), self._qp_z.copy()
        t._d_h, t._d_z = self._d_h.copy(), self._d_z.copy()
        return t

    def _build(self, constraints: Constraints, weights: MPCWeights) -> None:
        self.constraints = constraints
        self.weights = weights
        dts, t, S_v, S_p = double_integrator_matrices(weights)
        n = dts.size
        self.n = n
        self._t = t
        self._S_v = S_v
        w_p = weights.q_pos * dts
        w_p[-1] += weights.q_terminal
        w_v = weights.q_vel * dts
        w_v[-1] += weights.q_terminal_vel
        H = S_p.T @ (w_p[:, None] * S_p) + S_v.T @ (w_v[:, None] * S_v)
        H += np.diag(weights.r_acc * dts)
        F = np.column_stack((S_p.T @ w_p, S_p.T @ (w_p * t) + S_v.T @ w_v))  # f = F [e0, v0]
        self.H = H
        self.F = F
        self.K = -np.linalg.solve(H, F)  # (n, 2): unconstrained a = K [e0, v0]
        # (2n, 2): [a; v_1..v_n] = KV [e0, v0] (v = v0 + S_v a, v0 = [0, 1] [e0, v0])
        self.KV = np.vstack((self.K, S_v @ self.K + np.array([0.0, 1.0])))

        M = weights.polygon_sides
        phi = (2.0 * np.arange(M) + 1.0) * math.pi / M  # facet normals; vertex at angle 0
        self.facets = np.column_stack((np.cos(phi), np.sin(phi)))  # (M, 2)
        shrink = math.cos(math.pi / M)
        self.a_in = constraints.a_h * shrink  # inradius of the acceleration polygon
        self.v_in = constraints.v_h * shrink
        eye = np.eye(n)
        rows = []
        for B in (eye, S_v):  # rows k*M + j: N_j . (a_k or v_{k+1}) <= bound
            rows.append(np.hstack((np.kron(B, self.facets[:, :1]), np.kron(B, self.facets[:, 1:]))))
        self._qp_h = ActiveSetQP(np.kron(np.eye(2), H), np.vstack(rows))
        self._qp_z = ActiveSetQP(H, np.vstack((eye, -eye, S_v, -S_v)))
        self._d_h = np.full(2 * n * M, self.a_in)  # buffers of _bounds; acceleration rows fixed
        self._d_z = np.full(4 * n, constraints.a_z)
        self._d_vel_h = self._d_h[n * M :].reshape(n, M)  # a view: the velocity rows
        self.limits_h = np.concatenate((np.full(n, self.a_in), np.full(n, self.v_in)))
        self.limits_z = np.concatenate((np.full(n, constraints.a_z), np.full(n, constraints.v_z)))
        self._warm_h: tuple[int, ...] = ()
        self._warm_z: tuple[int, ...] = ()
        self.constrained = False
        self.iterations = 0

    @property
    def step_ends(self) -> np.ndarray:
        """(n,) the end time of each step of the horizon, s (read only)."""
        return self._t

    @property
    def tol(self) -> float:
        """Feasibility tolerance of the constraint checks (the QP's)."""
        return self._qp_h.tol

    def _decel_scale(self, speed: float, a_max: float) -> np.ndarray:
        """(n,) fraction of ``speed`` left after braking at ``a_max`` until each step end."""
        return np.maximum(speed - a_max * self._t, 0.0) / speed

    def bounds(self, velocity: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(d_h (2nM,), d_z (4n,))`` of ``C a <= d`` at ``velocity`` (3,) m/s."""
        d_h, d_z = self._bounds(np.asarray(velocity, dtype=float))
        return d_h.copy(), d_z.copy()

    def _bounds(self, velocity: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``bounds`` written into buffers that the next call overwrites."""
        return self._bounds_h(velocity), self._bounds_z(velocity)

    def _bounds_h(self, velocity: np.ndarray) -> np.ndarray:
        v_in = self.v_in
        nv0 = self.facets @ velocity[:2]  # (M,)
        d_vel_h = self._d_vel_h
        if nv0.max() > v_in:  # outside the polygon already: reachable bounds
            speed = math.hypot(velocity[0], velocity[1])
            d_vel_h[:] = np.maximum(v_in, np.outer(self._decel_scale(speed, self.a_in), nv0))
            d_vel_h -= nv0
        else:
            np.subtract(v_in, nv0, out=d_vel_h)
        return self._d_h

    def _bounds_z(self, velocity: np.ndarray) -> np.ndarray:
        n = self.n
        vz = float(velocity[2])
        v_lim = self.constraints.v_z
        up, down = self._d_z[2 * n : 3 * n], self._d_z[3 * n :]
        if abs(vz) > v_lim:
            sigma_vz = self._decel_scale(abs(vz), self.constraints.a_z) * vz
            np.maximum(v_lim, sigma_vz, out=up)
            np.maximum(v_lim, -sigma_vz, out=down)
        else:
            up[:] = v_lim
            down[:] = v_lim
        up -= vz
        down += vz
        return self._d_z

    def solve(self, position: np.ndarray, velocity: np.ndarray, goal: np.ndarray,
              motion: np.ndarray | None = None) -> np.ndarray:
        """The horizon's accelerations (n, 3), m/s^2, ENU; row 0 is applied.

        ``position``, ``velocity``, ``goal`` (3,) m, m/s; ``motion`` (2, 3) the goal's
        velocity and acceleration (a moving reference), None: a fixed goal.
        """
        velocity = np.asarray(velocity, dtype=float)
        E = np.empty((2, 3))
        np.subtract(position, goal, out=E[0], dtype=float)
        if motion is None:
            E[1] = velocity
        else:
            np.subtract(velocity, motion[0], out=E[1], dtype=float)
        if not math.isfinite(_add(E, axis=None)):
            raise ValueError(
                f"MPC input position={position!r}, velocity={velocity!r}, goal={goal!r}, "
                f"goal motion={motion!r}: not finite"
            )
        AV = self.KV @ E  # (2n, 3): unconstrained a_0..a_{n-1}, then v_1..v_n
        if motion is not None:  # a = u + a_r, v_k = w_k + v_r + a_r t_k
            AV[: self.n] += motion[1]
            AV[self.n :] += motion[0] + np.outer(self._t, motion[1])
        A = AV[: self.n]
        tol = self.tol
        vx, vy, vz = velocity.tolist()
        # the unconstrained optimum is the QP's when it meets every row (v_0 inside)
        ok_h = (
            math.hypot(vx, vy) <= self.v_in
            and _max(self.facets @ AV[:, :2].T - self.limits_h, axis=None) <= tol
        )
        ok_z = (
            abs(vz) <= self.constraints.v_z
            and _max(np.abs(AV[:, 2]) - self.limits_z, axis=None) <= tol
        )
        self.constrained = False
        self.iterations = 0
        if ok_h and ok_z:
            return A
        return self.solve_constrained(A, velocity, ok_h, ok_z)

    def solve_constrained(self, A: np.ndarray, velocity: np.ndarray, ok_h: bool,
                          ok_z: bool) -> np.ndarray:
        """The QP part of ``solve``, overwriting the unconstrained plan ``A`` (n, 3);
        ``ok_h``/``ok_z``: that half already feasible (not solved)."""
        self.constrained = False
        self.iterations = 0
        if not ok_h:
            d_h = self._bounds_h(velocity)
            x_h, active, _, it = self._qp_h.solve(A[:, :2].T.ravel(), d_h, self._warm_h)
            self._warm_h = tuple(active)
            self.constrained = bool(active)
            self.iterations += it
            A[:, :2] = x_h.reshape(2, self.n).T
        if not ok_z:
            d_z = self._bounds_z(velocity)
            x_z, active, _, it = self._qp_z.solve(A[:, 2].copy(), d_z, self._warm_z)
            self._warm_z = tuple(active)
            self.constrained = self.constrained or bool(active)
            self.iterations += it
            A[:, 2] = x_z
        return A

    def reset_warm_start(self) -> None:
        """Forget the previous active sets (the next constrained solve starts cold)."""
        self._warm_h = ()
        self._warm_z = ()
