"""Point-mass stand-in for the MRS MPC tracker: the condensed QP of a double integrator.

The MRS UAV system flies a multirotor through an MPC tracker that takes a single setpoint
(thesis 2.2.3; the follower uses option 3, a setpoint relative to the UAV). This module
is an honest model of that tracker for a point mass: every call solves a quadratic
programme over a short horizon and applies its first acceleration.

Model, per world axis (ENU, metres, seconds), a double integrator with the acceleration
held constant over step k of length ``dt_k`` (``dt_0 = dt_first``, the 0.01 s of the
100 Hz loop, then ``horizon`` steps of ``dt_step`` = 0.2 s)::

    v_{k+1} = v_k + a_k dt_k,    p_{k+1} = p_k + v_k dt_k + a_k dt_k^2 / 2

so the predicted velocities and positions are linear in the accelerations
``a = (a_0 .. a_{n-1})``, ``n = horizon + 1``: ``v = v_0 + S_v a``,
``p - g = e_0 + v_0 t + S_p a`` with ``e_0 = p_0 - g``.

Cost (a Riemann sum of the continuous cost: the stage terms are weighted by the step
duration, otherwise the 0.01 s first step would count like a 0.2 s one and its
acceleration would come out twenty times too small)::

    J = sum_k dt_k [q_pos (p_{k+1} - g)^2 + q_vel v_{k+1}^2 + r_acc a_k^2]
        + q_terminal (p_n - g)^2 + q_terminal_vel v_n^2

A moving reference (the follower's velocity reference): with a goal velocity ``v_r`` and
acceleration ``a_r`` the errors are those to the reference ``r(t) = g + v_r t + a_r t^2 /
2``, ``q_pos (p - r)^2 + q_vel (v - v_r - a_r t)^2``, and ``r_acc`` weighs ``(a - a_r)^2``.
In the coordinates ``e = p - r``, ``w = v - v_r - a_r t``, ``u = a - a_r`` the double
integrator is the same, so the unconstrained plan is ``a = a_r + K [e_0, w_0]``; the
limits stay on ``a`` and ``v``.

Constraints: vertical boxes ``|a_z,k| <= a_z``, ``|v_z,k| <= v_z``; horizontal limits on
the magnitude of the vector, as the inscribed regular polygon with ``polygon_sides``
sides of each circle (vertices on the circle, one on the +x axis), so the horizontal
speed and acceleration magnitudes never exceed ``v_h`` and ``a_h`` and reach at least
``cos(pi / polygon_sides)`` of them (98.1 % for 16 sides). The horizontal problem couples
x and y through the polygon; the vertical one is separate.

Solution: the Hessian, its inverse and the unconstrained gain are computed once per
problem (constraints and weights; further MPCs of the same problem share these
read-only matrices). Each solve computes the unconstrained optimum (one (n, 2) @ (2, 3)
product), checks every constraint, and only when one is violated runs a
Goldfarb-Idnani dual active-set solver, warm-started from the previous active set
(when that set is still optimal, one check with its cached inverse confirms it). Both
paths return the exact QP optimum.

If the current velocity is already outside the limits (a start state or a changed
constraint set), the velocity bounds are relaxed to what a straight deceleration at the
acceleration limit can reach, so the QP stays feasible.

Default weights (``MPCWeights``), measured with ``PointMassUAV`` at 100 Hz: a 10 m step
overshoots by less than 0.05 % (4 mm) with every constraint set, along an axis, a
diagonal or in 3-D, and a 0.2 m step (no limit active) by 0.08 %; with ``q_vel = 0.5``,
``r_acc = 0.25`` the fast set overshot a 10 m step by 12 cm. In the linear range the
closed loop is about critically damped: a small step is at 50 % after 0.86 s, 90 % after
1.87 s, 98 % after 2.62 s.

Its cost per solve: ``benchmarks/bench_mpc.py``.

Layout: the constraint sets, ``Constraints`` and ``MPCWeights`` are in
``sim.vehicle.mpc_settings``, the active-set solver ``ActiveSetQP`` in
``sim.vehicle.qp``; this module
holds the prediction matrices and ``PointMassMPC``.
"""

from __future__ import annotations

import math

import numpy as np

from .mpc_settings import Constraints, MPCWeights
from .qp import ActiveSetQP

# the reductions without the Python wrappers of ndarray.sum / ndarray.max (same results)
_add, _max = np.add.reduce, np.maximum.reduce

__all__ = ["PointMassMPC", "double_integrator_matrices"]


def double_integrator_matrices(
    weights: MPCWeights,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Step lengths and the prediction matrices of one axis.

    Parameters
    ----------
    weights : MPCWeights
        Horizon and step lengths.

    Returns
    -------
    dts : numpy.ndarray, shape (n,)
        Step lengths, s (``n = horizon + 1``).
    t : numpy.ndarray, shape (n,)
        End time of each step, s.
    S_v : numpy.ndarray, shape (n, n)
        ``v_{k+1} = v_0 + (S_v a)_k``.
    S_p : numpy.ndarray, shape (n, n)
        ``p_{k+1} = p_0 + v_0 t_k + (S_p a)_k``.
    """
    dts = np.array([weights.dt_first] + [weights.dt_step] * weights.horizon)
    t = np.cumsum(dts)
    lower = np.tril(np.ones((dts.size, dts.size)))
    S_v = lower * dts[None, :]
    S_p = lower * (dts[None, :] * (t[:, None] - t[None, :]) + 0.5 * dts[None, :] ** 2)
    return dts, t, S_v, S_p


_TEMPLATES: dict[tuple[Constraints, MPCWeights], PointMassMPC] = {}  # built problems


class PointMassMPC:
    """The condensed MPC of one point mass (see the module docstring).

    Parameters
    ----------
    constraints : Constraints
        Speed and acceleration limits.
    weights : MPCWeights
        Cost weights, horizon, step lengths.

    Attributes
    ----------
    constrained : bool
        Whether a constraint is active in the last solution (either problem).
    iterations : int
        Active-set solver steps of the last solve (0 on the fast path).
    KV : numpy.ndarray, shape (2n, 2)
        The unconstrained plan: ``[a_0..a_{n-1}; v_1..v_n] = KV [e_0, v_0]`` per axis.
    facets : numpy.ndarray, shape (M, 2)
        Outward normals of the horizontal polygon's sides.
    limits_h, limits_z : numpy.ndarray, shape (2n,)
        Bounds of the unconstrained plan's rows (accelerations, then velocities):
        ``facets @ (a_k, v_k) <= limits_h``, ``|a_z,k|, |v_z,k| <= limits_z``.
    v_in : float
        The inradius of the horizontal speed polygon, m/s.
    tol : float
        Feasibility tolerance of the constraint checks.

    ``TrackerBatch`` reads these to plan many UAVs in one pass; every one is read only.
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
        """Build the matrices of the problem (see the class docstring)."""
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
        """Right-hand sides of the horizontal and vertical constraints ``C a <= d``.

        Parameters
        ----------
        velocity : numpy.ndarray, shape (3,)
            Current velocity, m/s, world frame.

        Returns
        -------
        d_h : numpy.ndarray, shape (2 n M,)
            Horizontal: acceleration rows then velocity rows, each ordered ``k * M + j``.
        d_z : numpy.ndarray, shape (4 n,)
            Vertical: ``a <= a_z``, ``-a <= a_z``, ``v <= v_z``, ``-v <= v_z`` (minus ``v_0``).
        """
        d_h, d_z = self._bounds(np.asarray(velocity, dtype=float))
        return d_h.copy(), d_z.copy()

    def _bounds(self, velocity: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``bounds`` written into buffers that the next call overwrites."""
        return self._bounds_h(velocity), self._bounds_z(velocity)

    def _bounds_h(self, velocity: np.ndarray) -> np.ndarray:
        """The horizontal half of ``_bounds`` (into its buffer)."""
        v_in = self.v_in
        nv0 = self.facets @ velocity[:2]  # (M,)
        d_vel_h = self._d_vel_h
        if nv0.max() > v_in:  # outside the polygon already: reachable bounds
            speed = math.hypot(velocity[0], velocity[1])
            d_vel_h[:] = np.maximum(v_in, np.outer(self._decel_scale(speed, self.a_in), nv0))
            d_vel_h -= nv0
        else:
            np.subtract(v_in, nv0, out=d_vel_h)  # broadcast over the n steps
        return self._d_h

    def _bounds_z(self, velocity: np.ndarray) -> np.ndarray:
        """The vertical half of ``_bounds`` (into its buffer)."""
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
        """Optimal accelerations of the horizon.

        Parameters
        ----------
        position, velocity, goal : numpy.ndarray, shape (3,)
            Current position (m), velocity (m/s) and goal position (m), world frame.
        motion : numpy.ndarray, shape (2, 3), optional
            The goal's velocity (m/s) and acceleration (m/s^2) now, world frame: the
            reference moves on with them over the horizon (a moving reference, see the
            module docstring); None: a fixed goal.

        Returns
        -------
        numpy.ndarray, shape (n, 3)
            Accelerations ``a_k`` (m/s^2, world frame) of the horizon; row 0 is applied.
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
        # Fast path: the unconstrained optimum is the QP optimum when it meets every row
        # (the rows of C a <= d written on a and v; no relaxation when v_0 is inside).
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
        """The QP part of ``solve``: ``A`` (n, 3), the unconstrained plan, is overwritten.

        ``ok_h`` / ``ok_z``: whether the unconstrained horizontal / vertical plan already
        meets its constraints (that problem is then not solved). Sets ``constrained`` and
        ``iterations``. The batched tracker (``sim.vehicle.tracker.TrackerBatch``) calls it for the
        UAVs whose fast-path check failed.
        """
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
