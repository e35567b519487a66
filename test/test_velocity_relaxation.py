"""The velocity-relaxation extension of (10)-(11) (core/laws/velocity.py ``relaxed_velocity``,
parameter ``velocityRelaxation``; docs/research/extensions.md).

Expected values are worked out by hand in the comments; the closed-loop case flies the
lockstep simulation in simulated time.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from formation_follower.core.follower import FollowerCore
from formation_follower.core.follower_io import FollowerInputs
from formation_follower.core.laws.velocity import candidate_velocity, relaxed_velocity
from formation_follower.core.params.files import load_params_file
from formation_follower.core.params.follower_params import make_params
from formation_follower.core.params.specs import ParameterError
from formation_follower.runners.lockstep import LockstepSim
from formation_follower.sim.scenario.load import load_scenario
from formation_follower.sim.scenario.world import build_world

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "config"
SWEEPS = ROOT / "research" / "sweeps"


def test_relaxation_by_hand():
    # rate 2 /s, dt 0.04 s: k = 0.08. x is held by (10) (a_dot 0): 30 + 0.08 (1.5 * 0.4 - 30)
    # = 30 - 2.352 = 27.648; y grows (a_dot > 0): (11) as printed, -2 stays
    v = relaxed_velocity((30.0, -2.0), (0.4, -0.2), (0.0, 0.1), 1.5, 2.0, 0.04)
    assert v == pytest.approx((27.648, -2.0), abs=1e-12)
    # a shrinking thrust (a_dot < 0) relaxes too: y -2 + 0.08 (1.5 * -0.2 + 2) = -1.864
    v = relaxed_velocity((30.0, -2.0), (0.4, -0.2), (-0.1, -0.3), 1.5, 2.0, 0.04)
    assert v == pytest.approx((27.648, -1.864), abs=1e-12)
    # rate dt >= 1: the whole way, v = alpha a = (0.6, -0.3)
    assert relaxed_velocity((30.0, -2.0), (0.4, -0.2), (0.0, 0.0), 1.5, 50.0,
                            0.04) == pytest.approx((0.6, -0.3), abs=1e-12)


def test_rate_zero_is_the_printed_law():
    v = candidate_velocity((0.4, -0.2), (0.0, 0.1), (30.0, -2.0), 1.5)
    assert v == (30.0, -2.0 + 1.5 * -0.2)  # (10) holds x, (11) adds alpha a_y
    assert relaxed_velocity(v, (0.4, -0.2), (0.0, 0.1), 1.5, 0.0, 0.04) is v


@pytest.mark.parametrize("value, reason", [(-0.5, ">= 0.0"), (2000.0, "<= 1000.0"),
                                           ("fast", "expected float")])
def test_rate_is_validated(value, reason):
    with pytest.raises(ParameterError) as e:
        make_params({"velocityRelaxation": value}, where="p.yaml")
    msg = str(e.value)
    assert "\n" not in msg and "velocityRelaxation" in msg and reason in msg, msg


def test_default_and_thesis_files_keep_the_printed_law():
    assert make_params({}).velocityRelaxation == 0.0
    for law in ("original", "exact", "mixing"):
        assert load_params_file(CONFIG / f"thesis_{law}.yaml").velocityRelaxation == 0.0
    assert load_params_file(CONFIG / "thesis_fig34.yaml").velocityRelaxation == 0.0


def _held_velocity(rate: float, ticks: int) -> tuple[float, float]:
    """One UAV, no neighbours, the printed original law at 25 Hz with a wound-up velocity
    (20, 0) m/s and the target 200 px right of the principal point for ``ticks`` ticks."""
    p = load_params_file(CONFIG / "thesis_original.yaml",
                         overrides={"velocityRelaxation": rate})
    core = FollowerCore(p)
    core.state.v_prev = (20.0, 0.0)
    K = core.camera.intrinsics
    out = None
    for k in range(ticks):
        out = core.step(FollowerInputs(t=k * p.dt, position=(0.0, 0.0, 7.0),
                                       pixel=(K.cx + 200.0, K.cy), height=7.0))
    return out.predicted_velocity


def test_constant_thrust_holds_the_printed_velocity_and_relaxes_the_extension():
    # the error (ex, ey) = (200, 0) px: m = 1 - exp(-0.5 * 200^2 / 80000) = 1 - exp(-0.25)
    # = 0.2211992; the target right of centre: a = (0, -m) (3)-(4), yaw 0 so a^W = a.
    # ticks 1-5: a_dot_y = m - 0 > 0 (no a[k - 5] yet), (11) adds alpha a_y each tick;
    # from tick 6 on a_dot = 0 and (10)-(11) hold v.
    m = 1.0 - math.exp(-0.25)
    vy5 = -5 * 1.5 * m
    printed = _held_velocity(0.0, 50)
    assert printed == pytest.approx((20.0, vy5), abs=1e-9)  # held for 45 ticks (1.8 s)
    # rate 1 /s: k = 0.04 per tick. x: a_x = 0, so a_dot_x = 0 from tick 1: held by (10)
    # for all 50 ticks, relaxed to 0: 20 * 0.96^50 = 2.5977; y: 45 held ticks from v5,
    # towards alpha a_y = -1.5 m: -1.5 m + (v5 + 1.5 m) 0.96^45
    ext = _held_velocity(1.0, 50)
    assert ext == pytest.approx((20.0 * 0.96 ** 50, -1.5 * m + (vy5 + 1.5 * m) * 0.96 ** 45),
                                abs=1e-9)
    assert ext[0] < 2.6  # 20 m/s down to 2.60


def _stop_run(rate: float, *sets: str) -> tuple[float, float]:
    """N = 3, original.yaml with figure 35's alpha (1.5; the file's 3.0 moves the numbers),
    the target 8 m east at 0.8 m/s, then still (from t = 10 s); 24 s. Returns the ring
    centre's mean distance from the target over t >= 14 s and how far the centre moved in
    that time (metres)."""
    sc = load_scenario(SWEEPS / "acceptance.yaml", [
        "formation={size: 3, side: 6.0, altitude: 5.79}", "follower.file=original.yaml",
        "target.path={type: waypoints, points: [[0.0, 0.0], [8.0, 0.0]], speed: 0.8}",
        "duration=24", "follower.overrides.alpha=1.5",
        f"follower.overrides.velocityRelaxation={rate}", *sets])
    log = LockstepSim(build_world(sc)).run()
    centre = log.positions[:, :, :2].mean(axis=1)
    late = log.t >= 14.0
    err = np.hypot(*(centre[late] - log.target[late, :2]).T)
    path = np.hypot(*np.diff(centre[late], axis=0).T).sum()
    return float(err.mean()), float(path)


def test_target_that_stops_the_printed_law_drifts_the_extension_closes():
    # the target stands still at (8, 0) from t = 10 s: a ring centred on it has error 0.
    # As printed the velocity wound up on the way is held and the ring overshoots and
    # wanders round it; relaxed at 1 /s it settles on it.
    err_p, path_p = _stop_run(0.0)
    err_x, path_x = _stop_run(1.0)
    assert err_p > 1.2 and path_p > 2.0, (err_p, path_p)
    assert err_x < 0.6 and path_x < 1.0, (err_x, path_x)


def test_a_triangle_at_rest_faces_its_centre_not_the_target():
    # original.yaml heads its triangle to the target only while it or the target moves
    # (targetYawSpeed): heading to a still target at any speed leaves the centre 1.60 m
    # off it, since the law's pixel target is the centre's pixel seen facing the centre
    err, _ = _stop_run(1.0, "follower.overrides.targetYawSpeed=0.0")
    assert err > 1.2, err


def test_shipped_files():
    # original.yaml relaxes at 0.5 /s (docs/research/extensions.md); exact and mixing as printed
    rates = {law: load_params_file(CONFIG / f"{law}.yaml").velocityRelaxation
             for law in ("original", "exact", "mixing")}
    assert rates == {"original": 0.5, "exact": 0.0, "mixing": 0.0}
