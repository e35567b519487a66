"""Tests of core.estimation.kalman against least squares and a full-matrix filter."""

from __future__ import annotations

import math

import numpy as np
import pytest

from formation_follower.core.estimation.kalman import CHI2_999, ConstantVelocityKF, KalmanSettings


def dwna_q(dt: float, q: float, dim: int) -> np.ndarray:
    """Discrete white-noise acceleration Q, state ordered [p (dim), v (dim)]."""
    return np.kron(q * np.array([[dt**4 / 4, dt**3 / 2], [dt**3 / 2, dt**2]]), np.eye(dim))


class FullKF:
    """Textbook full-matrix filter (second method): x = [p, v], Joseph update."""

    def __init__(self, dim, accel_std, x0, P0):
        self.dim = dim
        self.q = accel_std**2
        self.x = np.array(x0, float)
        self.P = np.array(P0, float)
        self.H = np.hstack([np.eye(dim), np.zeros((dim, dim))])

    def predict(self, dt):
        F = np.kron(np.array([[1.0, dt], [0.0, 1.0]]), np.eye(self.dim))
        self.x = F @ self.x
        self.P = F @ self.P @ F.T + dwna_q(dt, self.q, self.dim)

    def update(self, z, r):
        R = r * np.eye(self.dim)
        nu = np.asarray(z) - self.H @ self.x
        S = self.H @ self.P @ self.H.T + R
        K = self.P @ self.H.T @ np.linalg.inv(S)
        self.x = self.x + K @ nu
        IKH = np.eye(2 * self.dim) - K @ self.H
        self.P = IKH @ self.P @ IKH.T + K @ R @ K.T
        return float(nu @ np.linalg.solve(S, nu))


@pytest.mark.parametrize("noisy", [False, True])
@pytest.mark.parametrize("k", [2, 3, 7, 25])
def test_matches_batch_least_squares(noisy, k):
    # zero process noise + diffuse velocity prior: the filter is the LS line fit
    rng = np.random.default_rng(11 + k)
    dim, dt, sigma = 3, 0.04, 0.05
    p0 = np.array([1.0, -2.0, 3.0])
    v = np.array([0.8, 0.3, -0.2])
    t = dt * np.arange(k)
    Z = p0 + np.outer(t, v)
    if noisy:
        Z = Z + rng.normal(0.0, sigma, Z.shape)
    kf = ConstantVelocityKF(KalmanSettings(dim, accel_std=0.0, meas_std=sigma, init_vel_std=1e4))
    for j in range(k):
        if j:
            kf.predict(dt)
        kf.update(Z[j])
    A = np.column_stack([np.ones(k), t - t[-1]])  # line parametrised at the last time
    coef, *_ = np.linalg.lstsq(A, Z, rcond=None)
    assert np.allclose(kf.position, coef[0], atol=1e-6, rtol=0)
    assert np.allclose(kf.velocity, coef[1], atol=1e-6, rtol=0)
    # covariance of the LS estimate: sigma^2 (A^T A)^-1
    C = sigma**2 * np.linalg.inv(A.T @ A)
    assert kf.position_variance == pytest.approx(C[0, 0], rel=1e-6)
    if not noisy:
        assert np.allclose(kf.position, p0 + v * t[-1], atol=1e-6, rtol=0)


def test_matches_full_matrix_filter():
    rng = np.random.default_rng(5)
    dim = 3
    kf = ConstantVelocityKF(KalmanSettings(dim, accel_std=0.7, meas_std=0.2, init_pos_std=0.5,
                                           init_vel_std=3.0))
    z0 = rng.normal(size=dim)
    kf.update(z0)
    full = FullKF(dim, 0.7, np.r_[z0, np.zeros(dim)], np.diag([0.25] * dim + [9.0] * dim))
    for _ in range(200):
        dt = float(rng.uniform(0.0, 0.2))
        kf.predict(dt)
        full.predict(dt)
        z = rng.normal(size=dim) * 3.0
        std = float(rng.uniform(0.05, 0.5))
        nis = kf.update(z, meas_std=std)
        assert nis == pytest.approx(full.update(z, std**2), rel=1e-9)
        assert np.allclose(kf.position + kf.velocity, full.x, rtol=0, atol=1e-9)
        assert np.allclose(kf.covariance, full.P, rtol=1e-9, atol=1e-12)


def simulate(rng, steps, dt, accel_std, meas_std, dim=3):
    """A DWNA truth track and its measurements."""
    p = rng.normal(0.0, 5.0, dim)
    v = rng.normal(0.0, 1.0, dim)
    for _ in range(steps):
        a = rng.normal(0.0, accel_std, dim)
        p = p + v * dt + 0.5 * a * dt * dt
        v = v + a * dt
        yield p, v, p + rng.normal(0.0, meas_std, dim)


def test_converges_on_noisy_track():
    rng = np.random.default_rng(2024)
    dt, sigma, runs, steps = 0.04, 0.3, 200, 120
    checkpoints = (3, 10, 40, 119)
    pos_err = {c: [] for c in checkpoints}
    vel_err = {c: [] for c in checkpoints}
    var = {}
    for _ in range(runs):
        # the prior matches the truth (v ~ N(0, 1)): the filter is the exact posterior
        kf = ConstantVelocityKF(KalmanSettings(3, accel_std=0.0, meas_std=sigma, init_vel_std=1.0))
        for j, (p, v, z) in enumerate(simulate(rng, steps, dt, 0.0, sigma)):
            if j:
                kf.predict(dt)
            kf.update(z)
            if j in checkpoints:
                pos_err[j].append(np.sum((np.array(kf.position) - p) ** 2))
                vel_err[j].append(np.sum((np.array(kf.velocity) - v) ** 2))
                var[j] = kf.position_variance
    pos_rms = [math.sqrt(np.mean(pos_err[c]) / 3) for c in checkpoints]
    vel_rms = [math.sqrt(np.mean(vel_err[c]) / 3) for c in checkpoints]
    assert all(a > b for a, b in zip(pos_rms, pos_rms[1:], strict=False))
    assert all(a > b for a, b in zip(vel_rms, vel_rms[1:], strict=False))
    assert pos_rms[-1] < 0.3 * sigma
    # the filter's variance is consistent with the actual error (600 samples: +-10 %)
    for c, rms in zip(checkpoints, pos_rms, strict=True):
        assert rms == pytest.approx(math.sqrt(var[c]), rel=0.1)


def test_nis_is_chi_square_on_average():
    rng = np.random.default_rng(7)
    dt, q, sigma, dim = 0.04, 2.0, 0.1, 3
    kf = ConstantVelocityKF(KalmanSettings(dim, accel_std=q, meas_std=sigma, init_vel_std=2.0))
    nis = []
    for j, (_, _, z) in enumerate(simulate(rng, 4000, dt, q, sigma, dim)):
        if j:
            kf.predict(dt)
        before = kf.nis(z)
        got = kf.update(z)
        assert got == pytest.approx(before, rel=1e-12)  # nis() = update()'s NIS
        if j >= 50:
            nis.append(got)
    mean = float(np.mean(nis))
    # chi2(3): mean 3, variance 6; the std of the mean of 3950 samples is 0.04
    assert 2.7 < mean < 3.3
    # about 0.1 % exceed the 99.9 % gate
    assert np.mean(np.array(nis) > CHI2_999[3]) < 0.005


def test_gate_rejects_jump_accepts_normal():
    rng = np.random.default_rng(3)
    dt, q, sigma = 0.04, 1.0, 0.1
    kf = ConstantVelocityKF(KalmanSettings(3, accel_std=q, meas_std=sigma))
    assert kf.gate((100.0, 0.0, 0.0), 16.266)  # before initialisation: accept
    accepted = 0
    n = 0
    for j, (_, _, z) in enumerate(simulate(rng, 600, dt, q, sigma)):
        if j:
            kf.predict(dt)
        if j > 20:
            n += 1
            accepted += kf.gate(z, CHI2_999[3])
        kf.update(z)
    assert accepted >= n - 3
    kf.predict(dt)
    S = kf.position_variance + sigma**2  # innovation variance per axis
    pred = kf.position
    one_sigma = (pred[0] + math.sqrt(S), pred[1], pred[2])
    ten_sigma = (pred[0], pred[1] - 10.0 * math.sqrt(S), pred[2])
    assert kf.nis(one_sigma) == pytest.approx(1.0, rel=1e-12)
    assert kf.nis(ten_sigma) == pytest.approx(100.0, rel=1e-12)
    assert kf.gate(one_sigma, CHI2_999[3]) is True
    assert kf.gate(ten_sigma, CHI2_999[3]) is False
    # a larger per-measurement std widens the gate: 10 sigma of the default ...
    assert kf.gate(ten_sigma, CHI2_999[3], meas_std=1.0) is True


def test_predicted_position_and_first_update():
    kf = ConstantVelocityKF(KalmanSettings(2, accel_std=0.5, meas_std=0.2, init_vel_std=4.0))
    assert not kf.initialised
    kf.predict(1.0)  # no-op before initialisation
    assert kf.update((1.0, 2.0)) == 0.0
    assert kf.initialised and kf.position == (1.0, 2.0) and kf.velocity == (0.0, 0.0)
    assert np.allclose(kf.covariance, np.diag([0.04, 0.04, 16.0, 16.0]), atol=1e-15)
    kf.predict(0.1)
    kf.update((1.1, 1.9))
    p, v = kf.position, kf.velocity
    for dt in (0.0, 0.04, 1.5):
        pp = kf.predicted_position(dt)
        assert pp == pytest.approx((p[0] + v[0] * dt, p[1] + v[1] * dt), abs=1e-12)
    assert kf.position == p  # predicted_position does not change the state
    kf.predict(0.5)
    assert kf.position == pytest.approx((p[0] + v[0] * 0.5, p[1] + v[1] * 0.5), abs=1e-12)
    kf.reset()
    assert not kf.initialised
    kf2 = ConstantVelocityKF(KalmanSettings(3, meas_std=0.2, init_pos_std=1.5))
    kf2.update((0.0, 0.0, 0.0))
    assert kf2.position_variance == pytest.approx(2.25, abs=1e-15)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"dim": 0}, "dim"),
        ({"accel_std": -1.0}, "accel_std"),
        ({"meas_std": 0.0}, "meas_std"),
        ({"init_pos_std": -1.0}, "init_pos_std"),
        ({"init_vel_std": math.inf}, "init_vel_std"),
    ],
)
def test_rejects_bad_parameters(kwargs, match):
    with pytest.raises(ValueError, match=match):
        KalmanSettings(**kwargs)


def test_rejects_bad_input():
    kf = ConstantVelocityKF(KalmanSettings(3))
    with pytest.raises(ValueError, match="expected 3"):
        kf.update((1.0, 2.0))
    with pytest.raises(ValueError, match="not finite"):
        kf.update((1.0, math.nan, 0.0))
    with pytest.raises(ValueError, match="dt"):
        kf.predict(-0.1)
    with pytest.raises(ValueError, match="threshold"):
        kf.gate((0.0, 0.0, 0.0), 0.0)
