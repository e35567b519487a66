"""A dense Goldfarb-Idnani dual active-set solver for small strictly convex QPs.

Units are the problem's (for ``PointMassMPC``: accelerations and their bounds, m/s^2, m/s).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["ActiveSetQP"]


class ActiveSetQP:
    """Strictly convex QP ``min 0.5 x'Hx + f'x  s.t.  C x <= d`` (Goldfarb-Idnani).

    Adds the most violated constraint (scaled by its row's ``H^-1`` norm) until none is;
    ``H`` and ``C`` are fixed and the active block's inverse is updated rank-one in
    preallocated buffers, so one object solves one problem at a time.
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
        self.CHC = self.G @ C.T
        diag = np.diag(self.CHC)
        if not (diag > 0).all():
            raise ValueError("ActiveSetQP.C: has a zero row")
        self._scale = 1.0 / np.sqrt(diag)
        self.tol = tol
        n = H.shape[0]
        self.max_iterations = 10 * (C.shape[0] + n)
        self._act = np.zeros(n + 1, dtype=np.intp)
        self._lam = np.zeros(n + 1)
        self._GA = np.zeros((n + 1, n))
        self._Minv = np.zeros((n + 1, n + 1))  # inverse of CHC[act][:, act]
        self._cache_key: tuple[int, ...] = ()  # the last active set and its inverse
        self._cache_Minv = np.zeros((0, 0))
        self._cache_rows: tuple | None = None

    def copy(self) -> ActiveSetQP:
        """A solver of the same problem with its own buffers and cache (matrices shared)."""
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
            Minv[k, :q] = Minv[last, :q]
            Minv[:last, k] = Minv[:last, last]
            self._act[k] = self._act[last]
            self._lam[k] = self._lam[last]
            self._GA[k] = self._GA[last]
        return last

    def solve(
        self, x_unc: np.ndarray, d: np.ndarray, warm: tuple[int, ...] = ()
    ) -> tuple[np.ndarray, list[int], np.ndarray, int]:
        """(x, active, multipliers, iterations) for bounds ``d`` (m,), ``x_unc = -H^-1 f``."""
        if warm and warm == self._cache_key:
            cached = self._cached_optimum(x_unc, d, warm)
            if cached is not None:
                return cached
        C, tol, scale = self.C, self.tol, self._scale
        act, lam, Minv = self._act, self._lam, self._Minv
        x, q = self._warm_start(x_unc, d, warm)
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
            x, q, iterations = self._activate(x, d, p, q, iterations)

    def _cached_optimum(self, x_unc: np.ndarray, d: np.ndarray, warm: tuple[int, ...]
                        ) -> tuple[np.ndarray, list[int], np.ndarray, int] | None:
        """The optimum if the warm set is the last one and still optimal, else None (the
        general path's operations, so the result does not depend on the shortcut)."""
        C = self.C
        rows = self._cache_rows
        if rows is None:
            idx = np.asarray(warm, dtype=np.intp)
            rows = self._cache_rows = (C[idx], idx, self.G[idx])
        C_act, idx, G_act = rows
        lam_q = self._cache_Minv @ (C_act @ x_unc - d[idx])
        if lam_q.min() >= 0.0:
            x = x_unc - lam_q @ G_act
            s = C @ x
            s -= d
            if s[(s * self._scale).argmax()] <= self.tol:
                return x, list(warm), lam_q, 0
        return None

    def _warm_start(self, x_unc: np.ndarray, d: np.ndarray, warm: tuple[int, ...]
                    ) -> tuple[np.ndarray, int]:
        """(x, q): the optimum on the guessed set, its negative multipliers dropped."""
        C, G, CHC = self.C, self.G, self.CHC
        act, lam, GA, Minv = self._act, self._lam, self._GA, self._Minv
        x = x_unc
        q = len(warm) if len(warm) < act.size else 0
        if q:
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
        return x, q

    def _activate(self, x: np.ndarray, d: np.ndarray, p: int, q: int,
                  iterations: int) -> tuple[np.ndarray, int, int]:
        """Step along violated ``p``'s dual ray until active, dropping multipliers that hit 0."""
        C, G, CHC = self.C, self.G, self.CHC
        act, lam, GA, Minv = self._act, self._lam, self._GA, self._Minv
        lam_p = 0.0
        c_pp = CHC[p, p]
        while True:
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
                return x, q + 1, iterations
            if not dependent:  # partial step: constraint k leaves
                x = x + t1 * z
            lam[:q] -= t1 * r
            lam_p += t1
            q = self._drop(q, k)
