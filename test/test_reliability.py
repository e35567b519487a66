"""Bad input, lost messages, a lost UAV, the target lost: the formation stays safe."""

import math

import numpy as np
import pytest

from formation_follower.core.avoidance.safety import geofence, keep_separation
from formation_follower.core.follower import FollowerCore
from formation_follower.core.follower_io import FollowerInputs, NeighbourInput
from formation_follower.core.params.files import load_params_file
from formation_follower.paths import config_dir
from formation_follower.runners.lockstep import LockstepSim
from formation_follower.sim.analysis.metrics import compute_metrics
from formation_follower.sim.scenario.load import load_scenario
from formation_follower.sim.scenario.world import build_world
from formation_follower.tools import formation_sim

CONFIG = config_dir()


# -- safety limits, by hand -------------------------------------------------------------
def test_separation_guard_shortens_to_the_safety_circle():
    # goal 4 m ahead, a neighbour 3 m ahead: the goal stops d_safe = 2 m short of it
    x = keep_separation((4.0, 0.0), [(3.0, 0.0)], 2.0)
    assert x == pytest.approx((1.0, 0.0), abs=1e-12)
    # a neighbour off the path: the segment enters its circle where |s x - c| = 2
    x = keep_separation((4.0, 0.0), [(3.0, 1.0)], 2.0)
    s = 3.0 - math.sqrt(3.0)  # (3 - 4s')^2 ... solved by hand for s x = (s_x, 0)
    assert x == pytest.approx((s, 0.0), abs=1e-12)
    assert math.dist(x, (3.0, 1.0)) == pytest.approx(2.0, abs=1e-12)
    # far neighbours change nothing; d_safe 0 disables
    assert keep_separation((4.0, 1.0), [(-5.0, 0.0)], 2.0) == (4.0, 1.0)
    assert keep_separation((4.0, 0.0), [(3.0, 0.0)], 0.0) == (4.0, 0.0)
    # already too close (1 m): step straight away by the missing metre
    assert keep_separation((0.5, 0.5), [(0.0, 1.0)], 2.0) == pytest.approx((0.0, -1.0))


def test_geofence_clamps_the_goal_into_the_box():
    assert geofence((5.0, -5.0), (8.0, 0.0), (-10.0, 10.0, -2.0, 2.0)) == (2.0, -2.0)
    assert geofence((1.0, 1.0), (0.0, 0.0), (-10.0, 10.0, -2.0, 2.0)) == (1.0, 1.0)


def _core(law="mixing", **over):
    p = load_params_file(CONFIG / f"thesis_{law}.yaml", over)  # the laws as printed
    return FollowerCore(p)


def _inputs(t, pixel, yaw=0.0):
    return FollowerInputs(t=t, position=(0.0, 0.0, 7.0), yaw=yaw, pixel=pixel, height=7.0,
                          left=NeighbourInput((3.0, 3.0, 0.0)),
                          right=NeighbourInput((3.0, -3.0, 0.0)))


def _deviation(gate: float) -> list[float]:
    """Setpoint difference between a clean run and one with a single bad pixel at tick 10."""
    good, bad = (640.0, 450.0), (1270.0, 5.0)
    a, b = _core(), _core(targetGate=gate)
    dev = []
    for k in range(20):
        oa = a.step(_inputs(0.04 * k, good))
        ob = b.step(_inputs(0.04 * k, bad if k == 10 else good))
        dev.append(math.dist(oa.setpoint, ob.setpoint))
    assert (b.rejected["outlier"] == 1) == (gate < 100.0)
    return dev


def test_one_outlier_pixel_does_not_become_a_setpoint():
    """Mixing law: a single bad pixel among good ones is gated (docs/laws.md)."""
    gated, open_gate = _deviation(1.5), _deviation(1e6)
    assert max(gated[:10]) == 0.0 and max(open_gate[:10]) == 0.0
    # the bad pixel (4 m off) moves an ungated setpoint by metres, a gated one by the
    # missing target term of one tick only (the exponential filter's memory)
    assert max(open_gate) > 2.0
    assert max(gated) < 0.25


def test_a_backwards_clock_resets_instead_of_a_huge_derivative():
    core = _core("exact")
    for k in range(50):
        core.step(_inputs(100.0 + 0.04 * k, (640.0, 450.0)))
    out = core.step(_inputs(0.0, (640.0, 450.0)))
    fresh = _core("exact").step(_inputs(0.0, (640.0, 450.0)))
    assert out.setpoint == pytest.approx(fresh.setpoint, abs=1e-12)
    assert out.predicted_velocity == pytest.approx(fresh.predicted_velocity, abs=1e-12)


def test_lost_target_turns_towards_the_last_estimate():
    core = _core("mixing", yawRule="neighbours_midpoint")
    core.step(_inputs(0.0, (900.0, 450.0)))  # target seen to the right
    est = core.state.last_target
    out = core.step(_inputs(0.04, None))  # lost by everyone (no shared velocities)
    psi = math.atan2(est[1], est[0])
    assert out.heading_change == pytest.approx(
        max(-0.5, min(0.5, core.params.yawDifferenceConstant * psi)), abs=1e-12)
    assert out.heading_change < 0.0  # the target is to the right (negative y)


# -- the scenario of the issue ----------------------------------------------------------
def test_six_uavs_lose_one_and_close_the_ring(reliability_n6_log):
    """uav3 killed at 30 s, 10 % loss, 2 % outliers, 50 ms latency, 2 px noise (the
    lockstep run of the scenario: conftest's, shared with test_collision_avoidance)."""
    sc = load_scenario(CONFIG / "scenarios" / "reliability_n6.yaml")
    assert sc.faults.kill == [(3, 30.0)] and sc.faults.drop_rate == 0.1
    log = reliability_n6_log
    assert log.sim_time == sc.duration and log.positions.shape[1] == 6
    m = compute_metrics(log)
    assert m["target_visible_any"] >= 0.95, m
    # Every live pair at least the spacing of two binding buffered Voronoi cells: each UAV
    # keeps its goal collisionRadius / 2 + avoidanceMargin from the bisector with each
    # peer (docs/avoidance.md), so two goals whose cells bind stay R + 2 m = 2.5 m apart
    # (the UAVs only about so: the tracker's inertia, docs/avoidance.md, "Limits").
    # The former bound, half the side = 3 m, was no property of the method: 3.006 m at
    # seed 0, 3.063 m at seed 1, 2.852 m at seed 2; 2.64 m with avoidanceRightShift 0.5,
    # 2.63 m with 40 % loss; 3.54 m without avoidance (this ring does not fold). The ring
    # neighbours' safety circles alone would give only safetyDistance, 2 m.
    p = build_world(sc).uavs[0].params
    assert m["min_separation"] >= p.collisionRadius + 2.0 * p.avoidanceMargin, m
    tail = compute_metrics(log, window=(sc.duration - 20.0, sc.duration))
    assert tail["formation_error_rms"] <= 1.0, tail  # the five re-formed a pentagon
    assert m["rejected"].get("outlier", 0) > 0  # the gate was needed and worked
    # the survivors' neighbour pairs: uav2 - uav4 is a pair now, at about a
    k = log.t > 50.0
    d24 = np.linalg.norm(log.positions[k, 1] - log.positions[k, 3], axis=1)
    assert abs(float(np.median(d24)) - sc.formation.side) < 1.0


def test_target_lost_by_everyone_formation_holds_then_reacquires():
    sc = load_scenario(CONFIG / "scenarios" / "default.yaml", ["faults.blackout=[[15.0, 6.0]]"])
    log = LockstepSim(build_world(sc)).run()
    dark = compute_metrics(log, window=(15.2, 21.0))
    assert dark["target_visible_any"] < 0.1
    assert dark["formation_error_rms"] <= 1.0 and dark["min_separation"] >= 5.0
    k = np.searchsorted(log.t, [15.2, 21.0])
    c = log.positions[:, :, :2].mean(axis=1)
    assert np.linalg.norm(c[k[1]] - c[k[0]]) < 1.5  # it held its place (target went 4.8 m)
    after = compute_metrics(log, window=(23.0, 30.0))
    assert after["target_visible_any"] >= 0.95 and after["centroid_error_max"] < 6.0


# -- bad files: one line, no traceback --------------------------------------------------
@pytest.mark.parametrize("setting,needle", [
    ("formation.size=0", "formation.size"),
    ("terrain.type=volcano", "terrain.type"),
    ("duration=-1", "duration"),
    ("follower.file=nope.yaml", "nope.yaml"),
    ("follower.overrides.alpha=-3.0", "alpha"),
    ("follower.overrides.expFiltConst=}8000", "expFiltConst"),
])
def test_bad_scenario_is_refused_in_one_line(setting, needle, tmp_path, capsys):
    rc = formation_sim.main([str(CONFIG / "scenarios" / "default.yaml"), "--out",
                             str(tmp_path), "--set", setting])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and needle in err[0], err
    assert not (tmp_path / "metrics.json").exists()
