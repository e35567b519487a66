"""The independent model of the MPC's quadratic programs, shared by the MPC tests
(test_mpc_solver, test_uav_model); not a test module.

The prediction matrices by simulating unit acceleration impulses, the cost as the squared
norm of stacked residuals (the unconstrained optimum by least squares), the horizontal and
vertical QPs with their polygon and box limits, a KKT check and a brute-force solver that
enumerates active sets.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from formation_follower.sim.vehicle.mpc_settings import Constraints, MPCWeights


def impulse_responses(w: MPCWeights) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Step lengths and (S_p, S_v) by simulating a unit acceleration in each step."""
    dts = np.array([w.dt_first] + [w.dt_step] * w.horizon)
    n = dts.size
    S_p, S_v = np.zeros((n, n)), np.zeros((n, n))
    for j in range(n):
        p = v = 0.0
        for k in range(n):
            a = 1.0 if k == j else 0.0
            p += v * dts[k] + 0.5 * a * dts[k] ** 2
            v += a * dts[k]
            S_p[k, j], S_v[k, j] = p, v
    return dts, S_p, S_v


def stacked_system(w: MPCWeights, e0: float, v0: float) -> tuple[np.ndarray, np.ndarray]:
    """One axis: residuals ``J a + r0`` whose squared norm is the MPC cost."""
    dts, S_p, S_v = impulse_responses(w)
    t = np.cumsum(dts)
    w_p = w.q_pos * dts
    w_p[-1] += w.q_terminal
    w_v = w.q_vel * dts
    w_v[-1] += w.q_terminal_vel
    J = np.vstack(
        (np.sqrt(w_p)[:, None] * S_p, np.sqrt(w_v)[:, None] * S_v, np.diag(np.sqrt(w.r_acc * dts)))
    )
    r0 = np.concatenate((np.sqrt(w_p) * (e0 + v0 * t), np.sqrt(w_v) * v0, np.zeros(dts.size)))
    return J, r0


def reference_qp(w: MPCWeights, c: Constraints, p, v, g):
    """Independent QP of the horizontal (4 a's per step pair) and vertical problems.

    Returns a list of (H, f, C, d) with variables [a_x; a_y] and a_z.
    """
    _, _, S_v = impulse_responses(w)
    n = S_v.shape[0]
    M = w.polygon_sides
    shrink = math.cos(math.pi / M)
    normals = [
        (math.cos((2 * j + 1) * math.pi / M), math.sin((2 * j + 1) * math.pi / M))
        for j in range(M)
    ]
    Js = [stacked_system(w, p[i] - g[i], v[i]) for i in range(3)]
    Hx, fx = Js[0][0].T @ Js[0][0], Js[0][0].T @ Js[0][1]
    Hy, fy = Js[1][0].T @ Js[1][0], Js[1][0].T @ Js[1][1]
    H_h = np.block([[Hx, np.zeros((n, n))], [np.zeros((n, n)), Hy]])
    f_h = np.concatenate((fx, fy))
    rows, d = [], []
    for k in range(n):
        for nx, ny in normals:
            row = np.zeros(2 * n)
            row[k], row[n + k] = nx, ny
            rows.append(row)
            d.append(c.a_h * shrink)
    for k in range(n):
        for nx, ny in normals:
            rows.append(np.concatenate((nx * S_v[k], ny * S_v[k])))
            d.append(c.v_h * shrink - nx * v[0] - ny * v[1])
    H_z, f_z = Js[2][0].T @ Js[2][0], Js[2][0].T @ Js[2][1]
    eye = np.eye(n)
    C_z = np.vstack((eye, -eye, S_v, -S_v))
    d_z = np.concatenate(
        (np.full(2 * n, c.a_z), np.full(n, c.v_z - v[2]), np.full(n, c.v_z + v[2]))
    )
    return [(H_h, f_h, np.array(rows), np.array(d)), (H_z, f_z, C_z, d_z)]


def assert_kkt(H, f, C, d, x, tol=1e-6):
    """x satisfies the KKT conditions of min 0.5 x'Hx + f'x, C x <= d."""
    s = C @ x - d
    assert s.max() <= tol, f"primal violation {s.max()}"
    grad = H @ x + f
    act = np.flatnonzero(s > -tol)
    if act.size == 0:
        assert np.abs(grad).max() <= tol * (1 + np.abs(f).max())
        return
    lam, *_ = np.linalg.lstsq(C[act].T, -grad, rcond=None)
    resid = C[act].T @ lam + grad
    assert np.abs(resid).max() <= tol * (1 + np.abs(f).max()), f"stationarity {resid}"
    assert lam.min() >= -tol, f"negative multiplier {lam.min()}"


def brute_force_qp(H, f, C, d, max_active):
    """Minimum over all active sets of size <= max_active of the equality-constrained QP."""
    n = H.shape[0]
    best, best_x = math.inf, None
    for q in range(max_active + 1):
        for act in itertools.combinations(range(C.shape[0]), q):
            A = C[list(act)]
            K = np.block([[H, A.T], [A, np.zeros((q, q))]])
            rhs = np.concatenate((-f, d[list(act)]))
            try:
                sol = np.linalg.solve(K, rhs)
            except np.linalg.LinAlgError:
                continue
            x = sol[:n]
            if (C @ x - d).max() <= 1e-9:
                cost = 0.5 * x @ H @ x + f @ x
                if cost < best - 1e-12:
                    best, best_x = cost, x
    return best, best_x
