"""Point-mass stand-in for the MRS MPC tracker: constraints, weights and the condensed QP.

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

Cost (``scripts/bench_mpc.py``, medians on a shared 2-core machine, microseconds):
fast path about 9 per solve; constrained and warm-started (consecutive 100 Hz ticks)
about 22; a cold constrained solve 0.5 to 1.9 ms (20 to 40 active-set steps); over a
whole 10 m step the constrained ticks take 20 to 35. ``PointMassUAV.step`` about 15;
the lockstep's ``TrackerBatch`` about 2.5 per UAV for 12 UAVs, 0.8 for 96.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, fields

import numpy as np

#: MRS constraint sets: horizontal speed m/s, horizontal acceleration m/s^2,
#: vertical speed m/s, vertical acceleration m/s^2.
CONSTRAINT_SETS: dict[str, tuple[float, float, float, float]] = {
    "slow": (1.0, 1.0, 1.0, 1.0),
    "medium": (4.0, 2.0, 2.0, 1.0),
    "fast": (8.0, 4.0, 4.0, 2.0),
}

#: Heading rate limit (rad/s) of each constraint set (chosen here, not MRS numbers).
HEADING_RATES: dict[str, float] = {"slow": 0.5, "medium": 1.0, "fast": 2.0}


def _number(value: object) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _positive(owner: str, name: str, value: float) -> None:
    if not (_number(value) and math.isfinite(value) and value > 0):
        raise ValueError(f"{owner}.{name}={value!r}: must be a finite number > 0")


@dataclass(frozen=True)
class Constraints:
    """Limits of the tracker.

    Attributes
    ----------
    v_h : float
        Horizontal speed limit, m/s (magnitude of the (x, y) vector).
    a_h : float
        Horizontal acceleration limit, m/s^2 (magnitude of the (x, y) vector).
    v_z : float
        Vertical speed limit, m/s.
    a_z : float
        Vertical acceleration limit, m/s^2.
    heading_rate : float
        Heading rate limit, rad/s.
    """

    v_h: float
    a_h: float
    v_z: float
    a_z: float
    heading_rate: float

    def __post_init__(self) -> None:
        for fld in fields(self):
            _positive("Constraints", fld.name, getattr(self, fld.name))

    @classmethod
    def named(cls, name: str) -> Constraints:
        """The constraint set ``name`` of ``CONSTRAINT_SETS`` ('slow', 'medium', 'fast')."""
        if name not in CONSTRAINT_SETS:
            raise ValueError(
                f"constraint set {name!r}: unknown, expected one of {sorted(CONSTRAINT_SETS)}"
            )
        v_h, a_h, v_z, a_z = CONSTRAINT_SETS[name]
        return cls(v_h, a_h, v_z, a_z, HEADING_RATES[name])


@dataclass(frozen=True)
class MPCWeights:
    """Weights and horizon of the MPC.

    Attributes
    ----------
    q_pos : float
        Weight of the squared position error (m^2), per second of horizon.
    q_vel : float
        Weight of the squared velocity ((m/s)^2), per second of horizon.
    r_acc : float
        Weight of the squared acceleration ((m/s^2)^2), per second of horizon
        (> 0: keeps the QP strictly convex). Only the ratios of the weights matter.
    q_terminal : float
        Weight of the squared position error at the end of the horizon.
    q_terminal_vel : float
        Weight of the squared velocity at the end of the horizon.
    horizon : int
        Number of ``dt_step`` steps after the first one (the QP has ``horizon + 1``
        accelerations per axis).
    dt_first : float
        Length of the first step, s (the 100 Hz loop).
    dt_step : float
        Length of the other steps, s.
    polygon_sides : int
        Sides of the polygon that stands for the horizontal magnitude limits (>= 4).
    """

    q_pos: float = 1.0
    q_vel: float = 1.0
    r_acc: float = 0.1
    q_terminal: float = 1.0
    q_terminal_vel: float = 2.0
    horizon: int = 8
    dt_first: float = 0.01
    dt_step: float = 0.2
    polygon_sides: int = 16

    def __post_init__(self) -> None:
        for name in ("q_pos", "q_vel", "q_terminal", "q_terminal_vel"):
            value = getattr(self, name)
            if not (_number(value) and math.isfinite(value) and value >= 0):
                raise ValueError(f"MPCWeights.{name}={value!r}: must be a finite number >= 0")
        for name in ("r_acc", "dt_first", "dt_step"):
            _positive("MPCWeights", name, getattr(self, name))
        if not (isinstance(self.horizon, numbers.Integral) and self.horizon >= 1):
            raise ValueError(f"MPCWeights.horizon={self.horizon!r}: must be an integer >= 1")
        if not (isinstance(self.polygon_sides, numbers.Integral) and self.polygon_sides >= 4):
            raise ValueError(
                f"MPCWeights.polygon_sides={self.polygon_sides!r}: must be an integer >= 4"
            )


class ActiveSetQP:
    """Strictly convex QP ``min 0.5 x'Hx + f'x  s.t.  C x <= d`` (Goldfarb-Idnani).

    The dual active-set method starts from a dual-feasible point (the unconstrained
    optimum, or the optimum on a warm-start active set with non-negative multipliers) and
    adds the most violated constraint (violation scaled by the row's norm in the ``H^-1``
    metric) until none is violated, dropping constraints whose multipliers would turn
    negative; the active rows stay linearly independent. ``H`` and ``C`` are fixed at
    construction; ``H^-1``, ``H^-1 C'`` and ``C H^-1 C'`` are precomputed, and the inverse
    of the active block of ``C H^-1 C'`` is updated by rank-one formulas in preallocated
    buffers as constraints enter and leave (so one object solves one problem at a time).

    Parameters
    ----------
    H : numpy.ndarray, shape (n, n)
        Symmetric positive definite Hessian.
    C : numpy.ndarray, shape (m, n)
        Constraint matrix (no zero rows).
    tol : float
        Feasibility tolerance on ``C x - d`` (units of ``d``).
    """

    def __init__(self, H: np.ndarray, C: np.ndarray, tol: float = 1e-9) -> None:
        H = np.asarray(H, dtype=float)
        C = np.asarray(C, dtype=float)
        try:
            L = np.linalg.cholesky(H)
        except np.linalg.LinAlgError:
            raise ValueError("ActiveSetQP.H: not symmetric positive definite") from None
        Linv = np.linalg.inv(L)
        self.H = H
        self.C = C
        self.Hinv = Linv.T @ Linv
        self.G = C @ self.Hinv  # (m, n): row i is H^-1 c_i
        self.CHC = self.G @ C.T  # (m, m)
        diag = np.diag(self.CHC)
        if not (diag > 0).all():
            raise ValueError("ActiveSetQP.C: has a zero row")
        self._scale = 1.0 / np.sqrt(diag)
        self.tol = tol
        n = H.shape[0]
        self.max_iterations = 10 * (C.shape[0] + n)
        # Active-set buffers, the first q entries in use (at most n independent rows).
        self._act = np.zeros(n + 1, dtype=np.intp)
        self._lam = np.zeros(n + 1)
        self._GA = np.zeros((n + 1, n))  # rows G[act]
        self._Minv = np.zeros((n + 1, n + 1))  # inverse of CHC[act][:, act]
        self._cache_key: tuple[int, ...] = ()  # the last active set and its inverse
        self._cache_Minv = np.zeros((0, 0))
        self._cache_rows: tuple | None = None  # (C[key], key as an index array, G[key])

    def copy(self) -> ActiveSetQP:
        """A solver of the same problem with its own buffers and warm-start cache.

        The precomputed matrices are shared (read only), so a copy costs microseconds
        where a construction costs milliseconds.
        """
        qp = object.__new__(ActiveSetQP)
        qp.__dict__.update(self.__dict__)
        n = self.H.shape[0]
        qp._act = np.zeros(n + 1, dtype=np.intp)
        qp._lam = np.zeros(n + 1)
        qp._GA = np.zeros((n + 1, n))
        qp._Minv = np.zeros((n + 1, n + 1))
        qp._cache_key = ()
        qp._cache_Minv = np.zeros((0, 0))
        qp._cache_rows = None
        return qp

    def _drop(self, q: int, k: int) -> int:
        """Remove entry ``k`` of the ``q`` active ones (the last takes its slot)."""
        Minv, last = self._Minv, q - 1
        col = Minv[:q, k].copy()
        Minv[:q, :q] -= col[:, None] * col / col[k]  # row and column k become zero
        if k != last:
            Minv[k, :q] = Minv[last, :q]  # includes Minv[k, last] = Minv[last, last]
            Minv[:last, k] = Minv[:last, last]
            self._act[k] = self._act[last]
            self._lam[k] = self._lam[last]
            self._GA[k] = self._GA[last]
        return last

    def solve(
        self, x_unc: np.ndarray, d: np.ndarray, warm: tuple[int, ...] = ()
    ) -> tuple[np.ndarray, list[int], np.ndarray, int]:
        """Solve for the bounds ``d`` given the unconstrained optimum ``x_unc = -H^-1 f``.

        Parameters
        ----------
        x_unc : numpy.ndarray, shape (n,)
            Unconstrained minimiser ``-H^-1 f``.
        d : numpy.ndarray, shape (m,)
            Right-hand side of ``C x <= d``.
        warm : tuple of int
            Indices of the constraints guessed active (the previous solution's).

        Returns
        -------
        x : numpy.ndarray, shape (n,)
            Minimiser.
        active : list of int
            Active constraints.
        multipliers : numpy.ndarray, shape (len(active),)
            Their Lagrange multipliers (>= 0): ``H x + f + C[active]' multipliers = 0``.
        iterations : int
            Number of steps after the warm start.
        """
        C, G, CHC, tol, scale = self.C, self.G, self.CHC, self.tol, self._scale
        if warm and warm == self._cache_key:
            # The warm set is the last solution's: its multipliers from the cached inverse;
            # when they are >= 0 and no constraint is violated that is the optimum. The
            # same operations on the same values as the general path below (which runs
            # when this check fails), so the result does not depend on the shortcut.
            rows = self._cache_rows
            if rows is None:
                idx = np.asarray(warm, dtype=np.intp)
                rows = self._cache_rows = (C[idx], idx, G[idx])
            C_act, idx, G_act = rows
            lam_q = self._cache_Minv @ (C_act @ x_unc - d[idx])
            if lam_q.min() >= 0.0:
                x = x_unc - lam_q @ G_act
                s = C @ x
                s -= d
                if s[(s * scale).argmax()] <= tol:
                    return x, list(warm), lam_q, 0
        act, lam, GA, Minv = self._act, self._lam, self._GA, self._Minv
        x = x_unc
        q = len(warm) if len(warm) < act.size else 0
        if q:  # warm start: optimum on the guessed set, drop negative multipliers
            act[:q] = warm
            if self._cache_key == tuple(warm):
                Minv[:q, :q] = self._cache_Minv
            else:
                try:
                    Minv[:q, :q] = np.linalg.inv(CHC[np.ix_(act[:q], act[:q])])
                except np.linalg.LinAlgError:
                    q = 0
            GA[:q] = G[act[:q]]
        while q:
            lam[:q] = Minv[:q, :q] @ (C[act[:q]] @ x_unc - d[act[:q]])
            j = int(lam[:q].argmin())
            if lam[j] >= 0.0:
                x = x_unc - lam[:q] @ GA[:q]
                break
            q = self._drop(q, j)
        iterations = 0
        while True:
            s = C @ x
            s -= d
            p = int((s * scale).argmax())
            if s[p] <= tol:
                key = tuple(act[:q].tolist())
                if key != self._cache_key:
                    self._cache_key, self._cache_rows = key, None
                self._cache_Minv = Minv[:q, :q].copy()
                return x, list(key), lam[:q].copy(), iterations
            lam_p = 0.0
            c_pp = CHC[p, p]
            while True:  # move along the dual ray of p until p is active
                iterations += 1
                if iterations > self.max_iterations:
                    raise RuntimeError(
                        f"ActiveSetQP: no convergence after {iterations} iterations"
                    )
                t1, k = math.inf, -1
                if q:
                    b = CHC[act[:q], p]
                    r = Minv[:q, :q] @ b  # the active multipliers fall by t r
                    z = r @ GA[:q] - G[p]  # primal direction
                    curvature = c_pp - b @ r  # -c_p . z
                    positive = r > 1e-12
                    if positive.any():
                        ratios = np.full(q, math.inf)
                        np.divide(lam[:q], r, out=ratios, where=positive)
                        k = int(ratios.argmin())
                        t1 = float(ratios[k])
                else:
                    z = -G[p]
                    curvature = c_pp
                dependent = curvature <= 1e-10 * c_pp
                t2 = math.inf if dependent else float(C[p] @ x - d[p]) / curvature
                if math.isinf(t1) and math.isinf(t2):
                    raise RuntimeError(f"ActiveSetQP: constraint {p} cannot be met (infeasible)")
                if t2 <= t1:  # full step: p becomes active
                    x = x + t2 * z
                    if q:
                        lam[:q] -= t2 * r
                        Minv[:q, :q] += r[:, None] * r / curvature
                        Minv[:q, q] = Minv[q, :q] = -r / curvature
                    Minv[q, q] = 1.0 / curvature
                    lam[q] = lam_p + t2
                    act[q] = p
                    GA[q] = G[p]
                    q += 1
                    break
                if not dependent:  # partial step: constraint k leaves
                    x = x + t1 * z
                lam[:q] -= t1 * r
                lam_p += t1
                q = self._drop(q, k)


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
        for a in (self._t, self._S_v, self.H, self.F, self.K, self._KV, self._N,
                  self._limits_h, self._limits_z):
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
        self._KV = np.vstack((self.K, S_v @ self.K + np.array([0.0, 1.0])))

        M = weights.polygon_sides
        phi = (2.0 * np.arange(M) + 1.0) * math.pi / M  # facet normals; vertex at angle 0
        self._N = np.column_stack((np.cos(phi), np.sin(phi)))  # (M, 2)
        shrink = math.cos(math.pi / M)
        self._a_in = constraints.a_h * shrink  # inradius of the acceleration polygon
        self._v_in = constraints.v_h * shrink
        eye = np.eye(n)
        rows = []
        for B in (eye, S_v):  # rows k*M + j: N_j . (a_k or v_{k+1}) <= bound
            rows.append(np.hstack((np.kron(B, self._N[:, :1]), np.kron(B, self._N[:, 1:]))))
        self._qp_h = ActiveSetQP(np.kron(np.eye(2), H), np.vstack(rows))
        self._qp_z = ActiveSetQP(H, np.vstack((eye, -eye, S_v, -S_v)))
        self._d_h = np.full(2 * n * M, self._a_in)  # buffers of _bounds; acceleration rows fixed
        self._d_z = np.full(4 * n, constraints.a_z)
        self._d_vel_h = self._d_h[n * M :].reshape(n, M)  # a view: the velocity rows
        self._limits_h = np.concatenate((np.full(n, self._a_in), np.full(n, self._v_in)))
        self._limits_z = np.concatenate((np.full(n, constraints.a_z), np.full(n, constraints.v_z)))
        self._warm_h: tuple[int, ...] = ()
        self._warm_z: tuple[int, ...] = ()
        self.constrained = False
        self.iterations = 0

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
        v_in = self._v_in
        nv0 = self._N @ velocity[:2]  # (M,)
        d_vel_h = self._d_vel_h
        if nv0.max() > v_in:  # outside the polygon already: reachable bounds
            speed = math.hypot(velocity[0], velocity[1])
            d_vel_h[:] = np.maximum(v_in, np.outer(self._decel_scale(speed, self._a_in), nv0))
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

    def solve(self, position: np.ndarray, velocity: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """Optimal accelerations of the horizon.

        Parameters
        ----------
        position, velocity, goal : numpy.ndarray, shape (3,)
            Current position (m), velocity (m/s) and goal position (m), world frame.

        Returns
        -------
        numpy.ndarray, shape (n, 3)
            Accelerations ``a_k`` (m/s^2, world frame) of the horizon; row 0 is applied.
        """
        velocity = np.asarray(velocity, dtype=float)
        E = np.array([np.subtract(position, goal, dtype=float), velocity])  # (2, 3)
        if not math.isfinite(E.sum()):
            raise ValueError(
                f"MPC input position={position!r}, velocity={velocity!r}, goal={goal!r}: "
                "not finite"
            )
        AV = self._KV @ E  # (2n, 3): unconstrained a_0..a_{n-1}, then v_1..v_n
        A = AV[: self.n]
        tol = self._qp_h.tol
        # Fast path: the unconstrained optimum is the QP optimum when it meets every row
        # (the rows of C a <= d written on a and v; no relaxation when v_0 is inside).
        ok_h = (
            math.hypot(velocity[0], velocity[1]) <= self._v_in
            and (self._N @ AV[:, :2].T - self._limits_h).max() <= tol
        )
        ok_z = (
            abs(velocity[2]) <= self.constraints.v_z
            and (np.abs(AV[:, 2]) - self._limits_z).max() <= tol
        )
        self.constrained = False
        self.iterations = 0
        if ok_h and ok_z:
            return A
        return self._constrained(A, velocity, ok_h, ok_z)

    def _constrained(self, A: np.ndarray, velocity: np.ndarray, ok_h: bool,
                     ok_z: bool) -> np.ndarray:
        """The QP part of ``solve``: ``A`` (n, 3), the unconstrained plan, is overwritten.

        ``ok_h`` / ``ok_z``: whether the unconstrained horizontal / vertical plan already
        meets its constraints (that problem is then not solved). Sets ``constrained`` and
        ``iterations``. The batched tracker (``sim.tracker.TrackerBatch``) calls it for the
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


_UAV_MODEL_NAMES = (
    "UAVState",
    "PointMassUAV",
    "RelativeReferenceTracker",
    "attitude",
    "attitude_quaternion",
    "speed_per_metre",
)


def __getattr__(name: str):
    """Re-export the UAV model (``formation_follower.sim.uav_model``) from here, lazily."""
    if name in _UAV_MODEL_NAMES:
        from formation_follower.sim import uav_model

        return getattr(uav_model, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
