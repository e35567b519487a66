"""The point-mass MPC stand-in's limits and solver (formation_follower.sim.vehicle.mpc,
sim.mpc_settings, sim.qp): the named constraint sets and the weights' validation; the QP
solutions against the independent model of test/mpc_fixtures.py (least squares without
limits, KKT checks with active limits, brute force over active sets).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from mpc_fixtures import assert_kkt, brute_force_qp, reference_qp, stacked_system

from formation_follower.sim.vehicle.mpc import PointMassMPC
from formation_follower.sim.vehicle.mpc_settings import CONSTRAINT_SETS, Constraints, MPCWeights
from formation_follower.sim.vehicle.qp import ActiveSetQP

FAR = Constraints(1e6, 1e6, 1e6, 1e6, 1.0)


# ---------------------------------------------------------------- parameters
def test_constraint_sets_and_named():
    assert CONSTRAINT_SETS["medium"] == (4.0, 2.0, 2.0, 1.0)
    c = Constraints.named("fast")
    assert (c.v_h, c.a_h, c.v_z, c.a_z) == (8.0, 4.0, 4.0, 2.0)
    assert c.heading_rate > 0
    with pytest.raises(ValueError, match="'warp'.*unknown"):
        Constraints.named("warp")
    with pytest.raises(ValueError, match="a_h"):
        Constraints(1.0, -1.0, 1.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="v_z"):
        Constraints(1.0, 1.0, float("nan"), 1.0, 1.0)


def test_weights_validation():
    with pytest.raises(ValueError, match="horizon"):
        MPCWeights(horizon=0)
    with pytest.raises(ValueError, match="r_acc"):
        MPCWeights(r_acc=0.0)
    with pytest.raises(ValueError, match="q_vel"):
        MPCWeights(q_vel=-1.0)


# ---------------------------------------------------------------- the QP
@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.floats(-30, 30), min_size=3, max_size=3),
    st.lists(st.floats(-5, 5), min_size=3, max_size=3),
    st.lists(st.floats(-30, 30), min_size=3, max_size=3),
)
def test_unconstrained_equals_least_squares(p, v, g):
    w = MPCWeights()
    A = PointMassMPC(FAR, w).solve(np.array(p), np.array(v), np.array(g))
    for i in range(3):
        J, r0 = stacked_system(w, p[i] - g[i], v[i])
        a_ls, *_ = np.linalg.lstsq(J, -r0, rcond=None)
        np.testing.assert_allclose(A[:, i], a_ls, atol=1e-6 * (1 + np.abs(a_ls).max()))


@pytest.mark.parametrize("name", ["medium", "fast"])
def test_active_limits_satisfy_kkt(name):
    c, w = Constraints.named(name), MPCWeights()
    rng = np.random.default_rng(1)
    cases = [
        ((0, 0, 5), (0, 0, 0), (10, 0, 5)),  # acceleration limit from rest
        ((0, 0, 5), (c.v_h * 0.97, 0, 0), (30, 0, 5)),  # cruising at the speed limit
        ((0, 0, 5), (0, 0.9 * c.v_h, 0), (10, 10, 8)),  # turning, climbing
        ((0, 0, 5), (c.v_h * 0.9, 0, 0), (2, 0, 5)),  # braking hard
        ((0, 0, 5), (0, 0, 0.9 * c.v_z), (0, 0, 25)),  # vertical speed limit
    ]
    for _ in range(20):
        speed = rng.uniform(0, 0.95) * c.v_h
        ang = rng.uniform(-math.pi, math.pi)
        v = (speed * math.cos(ang), speed * math.sin(ang), rng.uniform(-0.9, 0.9) * c.v_z)
        cases.append(((0, 0, 5), v, tuple(rng.uniform(-20, 20, 3))))
    mpc = PointMassMPC(c, w)
    n_active = 0
    for p, v, g in cases:
        A = mpc.solve(np.array(p, float), np.array(v, float), np.array(g, float))
        n_active += mpc.constrained
        (H_h, f_h, C_h, d_h), (H_z, f_z, C_z, d_z) = reference_qp(w, c, p, v, g)
        assert_kkt(H_h, f_h, C_h, d_h, A[:, :2].T.ravel())
        assert_kkt(H_z, f_z, C_z, d_z, A[:, 2])
    assert n_active >= 15  # the cases do exercise the constrained solver


def test_small_horizon_matches_brute_force():
    w = MPCWeights(horizon=1, dt_first=0.1, polygon_sides=4)
    c = Constraints(1.0, 1.0, 0.5, 0.5, 1.0)
    rng = np.random.default_rng(7)
    mpc = PointMassMPC(c, w)
    n_active = 0
    for _ in range(16):
        p = rng.uniform(-1, 1, 3)
        v = rng.uniform(-0.6, 0.6, 3) * np.array([1.0, 1.0, 0.8])
        g = rng.uniform(-6, 6, 3)
        A = mpc.solve(p, v, g)
        n_active += mpc.constrained
        solutions = (A[:, :2].T.ravel(), A[:, 2])
        for (H, f, C, d), x in zip(reference_qp(w, c, p, v, g), solutions, strict=True):
            best, x_bf = brute_force_qp(H, f, C, d, H.shape[0])
            np.testing.assert_allclose(x, x_bf, atol=1e-7)
            assert 0.5 * x @ H @ x + f @ x == pytest.approx(best, abs=1e-9)
    assert n_active >= 10


def test_active_set_qp_random_against_brute_force():
    rng = np.random.default_rng(3)
    for trial in range(40):
        n, m = 3, 7
        R = rng.normal(size=(n, n))
        H = R @ R.T + 0.1 * np.eye(n)
        f = rng.normal(size=n) * 3
        C = rng.normal(size=(m, n))
        d = rng.uniform(0.1, 1.0, m)  # x = 0 is feasible
        qp = ActiveSetQP(H, C)
        warm = tuple(rng.choice(m, size=rng.integers(0, 3), replace=False).tolist())
        x, active, lam, _ = qp.solve(-np.linalg.solve(H, f), d, warm)
        best, x_bf = brute_force_qp(H, f, C, d, n)
        np.testing.assert_allclose(x, x_bf, atol=1e-7, err_msg=f"trial {trial}")
        if active:  # returned multipliers satisfy stationarity and sign
            np.testing.assert_allclose(H @ x + f + C[active].T @ lam, 0.0, atol=1e-8)
            assert lam.min() >= -1e-10
