"""Target-motion feed-forward in FollowerCore.step (core/laws/feed_forward.py) by hand.

A mixing-law UAV with no neighbours and no detection of its own sits exactly at its ideal
position relative to the fused estimate of its peers (the formation centre, the
circumradius straight ahead), so the law's relative part is zero and the setpoint is the
lead alone, (FF1): on a line ``v T_L``; on a circle ``v T_L + a_T T_L^2 / 2`` with ``a_T``
the centripetal acceleration through the low-pass of (FF4), whose steady state is worked
out here from its frequency response (a second method beside the code's recursion).
"""

from __future__ import annotations

import cmath
import math

import pytest
from follower_fixtures import CONFIG, H_TGT, H_UAV

from formation_follower.core.estimation.fusion import TargetEstimate
from formation_follower.core.follower import FollowerCore
from formation_follower.core.follower_io import FollowerInputs
from formation_follower.core.params.files import load_params_file

DT, T_L, TAU = 0.04, 1.0, 0.5


def core() -> FollowerCore:
    p = load_params_file(CONFIG / "mixing.yaml", overrides={
        "formationSize": 3, "maxTargetSpeed": 12.0,
        "feed_forward": {"enabled": True, "lead_time": T_L, "accel_time": TAU}})
    c = FollowerCore(p)
    c.uav = 1
    return c


def fly(c: FollowerCore, target, ticks: int):
    """Each tick the UAV at the ideal offset (R = a / sqrt(3) ahead, facing +x) from the
    target ``target(t) -> (position, velocity)``, which a peer reports exactly."""
    radius = 6.0 / math.sqrt(3.0)
    out = None
    for k in range(1, ticks + 1):
        t = k * DT
        (x, y), (vx, vy) = target(t)
        peer = TargetEstimate(2, t, (x, y, H_TGT), (vx, vy, 0.0), 1e-4, 1e-4)
        out = c.step(FollowerInputs(t=t, position=(x - radius, y, H_UAV), height=H_UAV,
                                    velocity=(vx, vy), target_estimates=(peer,)))
    return out


def test_on_a_line_the_setpoint_leads_by_the_motion():
    out = fly(core(), lambda t: ((5.0 * t, 0.0), (5.0, 0.0)), 50)
    assert out.setpoint == pytest.approx((5.0 * T_L, 0.0, 0.0), abs=1e-9)
    assert out.reference_velocity == pytest.approx((5.0, 0.0), abs=1e-9)
    assert out.reference_acceleration == pytest.approx((0.0, 0.0), abs=1e-9)
    assert out.lead == T_L and out.mode == "mixing" and out.magnitude == pytest.approx(0.0)


def test_on_a_circle_the_lead_bends_inwards():
    r, v = 25.0, 6.0
    w = v / r  # the turn rate, rad/s

    def target(t):
        a = w * t
        return (r * math.sin(a), r - r * math.cos(a)), (v * math.cos(a), v * math.sin(a))

    ticks = 500  # 20 s: the low-pass has settled
    out = fly(core(), target, ticks)
    # (FF4) by its frequency response: the difference quotient of v (rotating at w) is
    # the centripetal acceleration times 2 sin(w dt / 2) / (w dt) e^{-i w dt / 2}; the
    # low-pass a[k] = (1 - k) a[k-1] + k u[k] passes k / (1 - (1 - k) e^{-i w dt})
    kk = DT / TAU
    gain = (2 * math.sin(w * DT / 2) / (w * DT) * cmath.exp(-0.5j * w * DT)
            * kk / (1 - (1 - kk) * cmath.exp(-1j * w * DT)))
    t = ticks * DT
    centripetal = (v * v / r) * cmath.exp(1j * (w * t + math.pi / 2))  # towards the centre
    a_t = centripetal * gain
    assert out.reference_acceleration == pytest.approx((a_t.real, a_t.imag), abs=1e-6)
    assert abs(a_t) == pytest.approx(1.44 / math.sqrt(1 + (w * TAU) ** 2), rel=1e-3)
    (_, _), (vx, vy) = target(t)
    lead = (vx * T_L + a_t.real * T_L ** 2 / 2, vy * T_L + a_t.imag * T_L ** 2 / 2)
    assert out.setpoint[:2] == pytest.approx(lead, abs=1e-6)
    assert out.reference_velocity == pytest.approx(
        (vx + a_t.real * T_L, vy + a_t.imag * T_L), abs=1e-6)


def test_off_it_is_the_law_alone():
    p = load_params_file(CONFIG / "mixing.yaml", overrides={
        "formationSize": 3, "feed_forward": {"enabled": False}})
    out = fly(FollowerCore(p), lambda t: ((5.0 * t, 0.0), (5.0, 0.0)), 10)
    assert out.setpoint == (0.0, 0.0, 0.0) and out.reference_velocity is None
    assert out.mode == "hold" and out.own_estimate is None
