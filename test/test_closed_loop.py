"""The closed loop on the thesis scenario (docs/running.md, the scenario file), every law.

a = 6 m, altitude 7 m, target at 3 m going 0.8 m/s for 40 s, a 10 s pause, back.
Lockstep and the real nodes on one executor (/clock-driven) must both follow the
target, and give the same trajectories.
"""

import math
import os

import numpy as np
import pytest

from formation_follower.paths import config_dir
from formation_follower.runners.lockstep import LockstepSim
from formation_follower.sim.analysis.metrics import RunLog, compute_metrics
from formation_follower.sim.scenario.load import load_scenario
from formation_follower.sim.scenario.world import build_world

LAWS = ("original", "exact", "mixing")
SCENARIO = config_dir() / "scenarios" / "default.yaml"


def thesis_scenario(law: str, *sets: str):
    return load_scenario(SCENARIO, [f"follower.file={law}.yaml", *sets])


def final_centroid_error(log) -> float:
    live = log.alive[-1]
    c = log.positions[-1, live, :2].mean(axis=0)
    return float(np.hypot(*(c - log.target[-1, :2])))


def check_follows(log) -> dict:
    m = compute_metrics(log)
    assert m["target_visible_any"] >= 0.95, m
    assert m["min_separation"] >= 3.0, m
    assert final_centroid_error(log) <= 5.0, m
    return m


def test_scenario_is_the_thesis_run():
    sc = thesis_scenario("mixing")
    assert (sc.formation.size, sc.formation.side, sc.formation.altitude) == (3, 6.0, 7.0)
    assert sc.target.height == 3.0 and sc.duration == 60.0
    path = sc.build_path()
    # 0.8 m/s out, each start and stop at 2 m/s^2 (0.2 s later than at constant speed):
    # at 20 s, 16 - 0.16 m; paused from 40.4 to 50.4 s at 32 m; 0.8 m/s back from 50.6 s
    assert path.position(20.0) == pytest.approx((16.0 - 0.8 * 0.2, 0.0))
    assert path.position(45.0) == pytest.approx((32.0, 0.0))
    assert path.position(60.0) == pytest.approx((32.0 - 0.8 * (60.0 - 50.6), 0.0))


@pytest.mark.parametrize("law", LAWS)
def test_lockstep_follows_the_target(law):
    log = LockstepSim(build_world(thesis_scenario(law))).run()
    m = check_follows(log)
    # the formation moved with the target (not a formation that stayed at the start)
    assert np.nanmax(log.positions[:, :, 0]) > 20.0, m


def test_lockstep_is_deterministic():
    noisy = ("mixing", "camera.noise_px=2.0", "duration=10")
    a = LockstepSim(build_world(thesis_scenario(*noisy))).run()
    b = LockstepSim(build_world(thesis_scenario(*noisy))).run()
    np.testing.assert_array_equal(a.positions, b.positions)
    c = LockstepSim(build_world(thesis_scenario(*noisy, "seed=1"))).run()
    assert not np.array_equal(a.positions, c.positions)


def test_single_uav_follows_without_neighbours():
    """Formation size 1 (the thesis' single-UAV runs): pure target following."""
    log = LockstepSim(build_world(thesis_scenario("mixing", "formation.size=1"))).run()
    m = compute_metrics(log)
    assert m["target_visible_all"] >= 0.95, m
    # its ideal place: the target defaultDistance = 6 m ahead (a few mm beyond it, with
    # the feed-forward's lead)
    assert final_centroid_error(log) <= 6.05, m


@pytest.mark.parametrize("law", LAWS)
def test_ros_nodes_follow_and_match_lockstep(law, request):
    """The real nodes on one SingleThreadedExecutor, simulated time, one process: the
    first 10 s of the thesis run give the lockstep's trajectories (RMS below 1e-9 m).
    The mixing law's is the default scenario's: conftest's ros run (formation-sim)."""
    from formation_follower.runners.inprocess import InProcessRun

    sc = thesis_scenario(law, "duration=10")
    if law == "mixing":
        ros = RunLog.load(request.getfixturevalue("default_ros_run") / "log.npz")
        # conftest's run of default.yaml is this scenario
        assert load_scenario(SCENARIO, [f"duration={ros.sim_time:g}"]) == sc
    else:
        run = InProcessRun(build_world(sc), domain_id=int(os.environ["ROS_DOMAIN_ID"]))
        try:
            ros = run.run()
        finally:
            run.close()
    m = compute_metrics(ros)
    assert m["target_visible_any"] >= 0.95, m
    assert m["min_separation"] >= 3.0, m
    lock = LockstepSim(build_world(sc)).run()
    assert ros.positions.shape == lock.positions.shape, (ros.positions.shape,
                                                         lock.positions.shape)
    d = np.linalg.norm(ros.positions - lock.positions, axis=2)
    rms = math.sqrt(float(np.nanmean(d**2)))
    assert rms <= 1e-9, f"ros mode against lockstep: RMS {rms:.3e} m, expected <= 1e-9"
