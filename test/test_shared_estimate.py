"""The formation-shared target estimate (core/estimation/fusion.py, shared_target.py,
estimate_buffer.py, accel_kalman.py) against hand computations and a second method:

- two estimates of different times, predicted to a common one and fused by inverse
  variance, as computed by hand; a stale one and an implausible one left out and counted
  once each;
- the estimates a peer sends checked on arrival (bad numbers, variances, order, age);
- the constant-acceleration filter equals a textbook matrix Kalman filter, and its
  velocity follows a steadily accelerating target without lag.
"""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from formation_follower.core.estimation.accel_kalman import ConstantAccelerationKF
from formation_follower.core.estimation.estimate_buffer import EstimateBuffer
from formation_follower.core.estimation.fusion import (
    FusionLimits,
    Predictions,
    TargetEstimate,
    TargetFusion,
    combine,
    information,
    off_reference,
    predict,
)

LIMITS = FusionLimits(max_age=1.0, accel_std=2.0, gate=1.5, max_speed=12.0)


def test_two_estimates_fused_by_hand():
    # uav2 at t = 10.0: p = (4, 1, 3), v = (2, 0, 0), P = 0.04, V = 0.01
    # uav3 at t = 9.9:  p = (3.9, 1.2, 3), v = (1.5, 0.5, 0), P = 0.09, V = 0.04
    a = TargetEstimate(2, 10.0, (4.0, 1.0, 3.0), (2.0, 0.0, 0.0), 0.04, 0.01)
    b = TargetEstimate(3, 9.9, (3.9, 1.2, 3.0), (1.5, 0.5, 0.0), 0.09, 0.04)
    fused = TargetFusion(Counter())(a, [b], 10.1, LIMITS, 2)
    # predicted to 10.1 (F1), q = 4: a dt = 0.1, b dt = 0.2
    pa, Pa, Va = (4.2, 1.0, 3.0), 0.04 + 0.01 * 0.01 + 4 * 0.1 ** 4 / 4, 0.01 + 4 * 0.01
    pb, Pb, Vb = (4.2, 1.3, 3.0), 0.09 + 0.04 * 0.04 + 4 * 0.2 ** 4 / 4, 0.04 + 4 * 0.04
    assert (Pa, Va, Pb, Vb) == pytest.approx((0.0402, 0.05, 0.0932, 0.2))
    w = (1 / Pa) / (1 / Pa + 1 / Pb)  # (F2): the weight of a's position
    assert fused.position == pytest.approx(
        tuple(w * x + (1 - w) * y for x, y in zip(pa, pb, strict=True)))
    assert fused.position[1] == pytest.approx(1.0 + 0.3 * 0.0402 / (0.0402 + 0.0932))
    wv = (1 / Va) / (1 / Va + 1 / Vb)
    assert fused.velocity == pytest.approx((wv * 2.0 + (1 - wv) * 1.5, (1 - wv) * 0.5, 0.0))
    assert fused.velocity[0] == pytest.approx(2.0 - 0.5 * 0.05 / 0.25)
    assert fused.position_var == pytest.approx(Pa * Pb / (Pa + Pb))
    assert fused.velocity_var == pytest.approx(Va * Vb / (Va + Vb))
    assert fused.stamp == 10.1 and fused.source == 2


def test_a_stale_peer_is_ignored_and_counted_once():
    rejected: Counter[str] = Counter()
    fuse = TargetFusion(rejected)
    own = TargetEstimate(1, 5.0, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), 0.04, 0.01)
    old = TargetEstimate(2, 3.5, (9.0, 9.0, 0.0), (0.0, 3.0, 0.0), 0.01, 0.01)  # 1.5 s old
    for t in (5.0, 5.04):
        fused = fuse(own, [old], t, LIMITS, 1)
        assert fused.position == pytest.approx(predict(own, t, 2.0).position)
        assert fused.velocity == own.velocity and fused.position_var == pytest.approx(
            predict(own, t, 2.0).position_var)
    assert rejected == Counter({"target_estimate_stale": 1})
    assert "uav2" in fuse.why and "old" in fuse.why


def test_an_implausible_peer_is_left_out():
    rejected: Counter[str] = Counter()
    fuse = TargetFusion(rejected)
    own = TargetEstimate(1, 2.0, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), 0.04, 0.01)
    far = TargetEstimate(2, 2.0, (3.0, 0.0, 0.0), (1.0, 0.0, 0.0), 0.04, 0.01)  # 3 m off
    fast = TargetEstimate(3, 2.0, (0.1, 0.0, 0.0), (13.0, 0.0, 0.0), 0.04, 0.01)
    near = TargetEstimate(4, 2.0, (0.2, 0.0, 0.0), (1.0, 0.0, 0.0), 0.04, 0.01)
    fused = fuse(own, [far, fast, near], 2.0, LIMITS, 1)
    # gate: 1.5 + sqrt(13.816 * 0.08) = 2.55 m, so 3 m is out and 0.2 m in
    assert fused.position == pytest.approx(combine([own, near], 1).position)
    assert fused.position[0] == pytest.approx(0.1)
    assert rejected == Counter({"target_estimate_implausible": 2})
    # without an own estimate the last fused one is the reference
    assert fuse(None, [far], 2.04, LIMITS, 1) is None
    assert rejected["target_estimate_implausible"] == 3


def test_the_reference_gate_grows_with_the_variances():
    ref = TargetEstimate(1, 2.0, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), 0.04, 0.01)
    # gate 1.5 m + sqrt(13.816 * (0.04 + P)): 2.55 m at P = 0.04, 5.29 m at P = 1
    for d, var, out in ((1.4, 0.04, False), (2.5, 0.04, False), (2.6, 0.04, True),
                        (5.2, 1.0, False), (5.3, 1.0, True)):
        e = TargetEstimate(2, 2.0, (0.6 * d, -0.8 * d, 9.0), (1.0, 0.0, 0.0), var, 0.01)
        assert bool(off_reference(e, ref, LIMITS)) is out
        assert bool(off_reference(ref, e, LIMITS)) is out


def test_estimates_all_within_the_gate_of_each_other_are_all_fused():
    """The box of a tick's estimates within the gate (1.5 m): none off the reference, found
    once; one more outside it (but within gate + root of the variances) tested pair by pair."""
    shared = Predictions()
    # a 1 m x 1.1 m box (diagonal 1.487 m)
    near = [TargetEstimate(i, 5.0, (1.0 * (i % 2), 1.1 * (i // 2), 0.1 * i), (1.0, 0.0, 0.0),
                           0.04 * (i + 1), 0.01) for i in range(4)]
    fused = TargetFusion(Counter())(near[0], near[1:], 5.0, LIMITS, 0, shared)
    assert shared.close() and fused.position == pytest.approx(combine(near, 0).position)
    assert fused.position[1] == pytest.approx(1.1 * (1 / 0.12 + 1 / 0.16) / (
        1 / 0.04 + 1 / 0.08 + 1 / 0.12 + 1 / 0.16))
    wide = TargetEstimate(4, 5.0, (2.0, 1.1, 0.0), (1.0, 0.0, 0.0), 0.04, 0.01)  # 2.28 m from 0
    rejected: Counter[str] = Counter()
    fused = TargetFusion(rejected)(near[0], [*near[1:], wide], 5.0, LIMITS, 0, shared)
    assert not shared.close() and rejected == Counter()  # within 1.5 + sqrt(13.816 * 0.08)
    assert fused.position == pytest.approx(combine([*near, wide], 0).position)
    far = wide._replace(position=(2.4, 1.1, 0.0))  # 2.64 m from uav0's estimate
    fused = TargetFusion(rejected)(near[0], [*near[1:], far], 5.0, LIMITS, 0, shared)
    assert rejected == Counter({"target_estimate_implausible": 1})
    assert fused.position == pytest.approx(combine(near, 0).position)


def test_fusions_sharing_predictions_fuse_as_alone():
    """Three UAVs hearing the same objects, one shared Predictions: each fused estimate the one
    a fusion of its own makes, each heard estimate predicted once; a new object (a new stamp
    of a source) made anew, an equal one of another source never taken for it."""
    own = [TargetEstimate(i, 4.98 + 0.01 * i, (0.1 * i, 0.0, 0.0), (1.0, 0.2 * i, 0.0), 0.04,
                          0.01) for i in range(3)]
    fast = TargetEstimate(7, 4.99, (0.0, 0.0, 0.0), (13.0, 0.0, 0.0), 0.04, 0.01)
    shared, made = Predictions(), []
    for t in (5.0, 5.04):
        for i in range(3):
            peers = [e for e in own if e.source != i] + [fast]
            alone = TargetFusion(Counter())(own[i], peers, t, LIMITS, i)
            fused = TargetFusion(Counter())(own[i], peers, t, LIMITS, i, shared)
            assert fused == alone and fused.stamp == t
            made.append(dict(shared.made))
        # every fusion at t found the one prediction of each source made by the first
        assert all(m[s][1] is made[-1][s][1] for m in made[-2:] for s in m)
        p7 = predict(fast, t, 2.0)
        assert shared.made[7, 4.99][1] == (p7, shared.made[7, 4.99][1][1], information(p7))
        assert "speed 13.0 m/s" in shared.made[7, 4.99][1][1] and shared.made[0, 4.98][1][1] == ""
    newer = own[0]._replace(stamp=5.03)
    ((p, _, _),), stale = shared([newer, newer._replace(source=9, stamp=4.0)], 5.04, LIMITS)
    assert stale[0].source == 9 and (9, 4.0) not in shared.made  # 1.04 s old
    assert p == predict(newer, 5.04, 2.0) and shared.made[0, 5.03][0] is newer


def test_the_buffer_keeps_peers_in_index_order():
    buf = EstimateBuffer({"uav5": 5, "uav2": 2, "uav9": 9}, 0.8)
    ok = ((1.0, 2.0, 3.0), (0.5, 0.0, 0.0), 0.04, 0.01)
    for name, stamp in (("uav9", 1.0), ("uav5", 1.01), ("uav9", 1.02), ("uav2", 1.03)):
        assert buf.add(name, stamp, 1.05, *ok) is None
    assert [(e.source, e.stamp) for e in buf.estimates(1.05)] == [(2, 1.03), (5, 1.01),
                                                                   (9, 1.02)]


def test_the_buffer_checks_what_arrives():
    rejected: Counter[str] = Counter()
    buf = EstimateBuffer({"uav2": 2}, delay_threshold=0.8, rejected=rejected)
    ok = ((1.0, 2.0, 3.0), (0.5, 0.0, 0.0), 0.04, 0.01)
    assert buf.add("uav2", 1.0, 1.01, *ok) is None
    assert "not a peer" in buf.add("uav7", 1.0, 1.01, *ok)
    assert "NaN" in buf.add("uav2", 1.1, 1.11, (np.nan, 0.0, 0.0), *ok[1:])
    assert "not positive" in buf.add("uav2", 1.1, 1.11, ok[0], ok[1], 0.0, 0.01)
    assert "out of order" in buf.add("uav2", 0.9, 1.11, *ok)
    assert "older than delayThreshold" in buf.add("uav2", 1.2, 2.5, *ok)
    assert rejected == Counter({"target_estimate": 5})
    (e,) = buf.estimates(1.2)
    assert (e.source, e.stamp, e.position, e.velocity_var) == (2, 1.0, (1.0, 2.0, 3.0), 0.01)
    held = EstimateBuffer({"uav2": 2}, 0.8, hold=0.1)
    held.add("uav2", 1.0, 1.0, *ok)
    assert held.estimates(1.05) == () and len(held.estimates(1.1)) == 1



def test_one_shared_estimate_is_checked_per_receiver_only_for_its_stamp():
    """put: the numbers' verdict given once (check_estimate_values), the stamp and order
    checked against each receiver's own last one, the one object kept by each."""
    from formation_follower.core.estimation.estimate_buffer import check_estimate_values

    first, second = EstimateBuffer({"uav2": 2}, 0.8), EstimateBuffer({"uav2": 2}, 0.8)
    e = TargetEstimate(2, 1.0, (1.0, 2.0, 3.0), (0.5, 0.0, 0.0), 0.04, 0.01)
    assert check_estimate_values((*e.position, *e.velocity), (0.04, 0.01)) is None
    assert second.add("uav2", 1.05, 1.06, e.position, e.velocity, 0.04, 0.01) is None
    assert first.put("uav2", e, 1.01, None) is None
    assert "out of order" in second.put("uav2", e, 1.01, None)  # its last is 1.05 s
    assert first.estimates(1.01)[0] is e and second.estimates(1.06)[0].stamp == 1.05
    bad = check_estimate_values((np.inf, 0.0, 0.0, 0.0, 0.0, 0.0), (0.04, 0.01))
    later = TargetEstimate(2, 1.1, (np.inf, 0.0, 0.0), (0.0, 0.0, 0.0), 0.04, 0.01)
    assert "NaN or Inf" in bad and first.put("uav2", later, 1.11, bad) == bad
    assert first.rejected == Counter({"target_estimate": 1})
    assert "not positive" in check_estimate_values((0.0,) * 6, (0.04, -1.0))

def matrix_kf(q: float, r: float, zs: list[float], dts: list[float]) -> np.ndarray:
    """The textbook Kalman filter of one axis: x = F x, P = F P F' + Q, then the update."""
    x = np.array([zs[0], 0.0, 0.0])
    P = np.diag([r, 100.0, 9.0])
    H = np.array([[1.0, 0.0, 0.0]])
    for z, dt in zip(zs[1:], dts, strict=True):
        F = np.array([[1.0, dt, dt * dt / 2], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
        Q = q * np.array([[dt ** 5 / 20, dt ** 4 / 8, dt ** 3 / 6],
                          [dt ** 4 / 8, dt ** 3 / 3, dt ** 2 / 2],
                          [dt ** 3 / 6, dt ** 2 / 2, dt]])
        x, P = F @ x, F @ P @ F.T + Q
        K = P @ H.T / (H @ P @ H.T + r)
        x = x + (K * (z - H @ x)).ravel()
        P = (np.eye(3) - K @ H) @ P
    return np.concatenate((x, [P[0, 0], P[1, 1]]))


def test_the_constant_acceleration_filter_is_the_textbook_one():
    rng = np.random.default_rng(3)
    dts = list(rng.uniform(0.02, 0.05, size=60))
    t = np.concatenate(([0.0], np.cumsum(dts)))
    zs = list(0.5 * 1.2 * t * t + rng.normal(scale=0.05, size=t.size))
    kf = ConstantAccelerationKF(1, jerk_std=3.0, meas_std=0.2)
    kf.update((zs[0],))
    for z, dt in zip(zs[1:], dts, strict=True):
        kf.predict(dt)
        kf.update((z,))
    want = matrix_kf(9.0, 0.04, zs, dts)
    got = (*kf.position, *kf.velocity, *kf.acceleration, kf.position_variance,
           kf.velocity_variance)
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12)


def test_its_velocity_does_not_lag_a_ramp():
    kf = ConstantAccelerationKF(1, jerk_std=3.0, meas_std=0.2)
    for k in range(200):  # 8 s of a target speeding up at 1 m/s^2, 25 Hz, exact positions
        t = 0.04 * k
        kf.predict(0.04 if k else 0.0)
        kf.update((0.5 * t * t,))
    assert kf.velocity[0] == pytest.approx(0.04 * 199, abs=1e-3)
    assert kf.acceleration[0] == pytest.approx(1.0, abs=1e-3)
