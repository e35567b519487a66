"""Collision avoidance in closed loop, simulated time (issue 16): head-on, a folding
mixing ring, a silent peer, a killed UAV, and the ros mode against lockstep."""

import json
import math
import os

import numpy as np
from follower_fixtures import SWEEPS
from ros_probe import STARTUP_LEAD

from formation_follower.core.avoidance.avoid import AvoidanceSettings, avoid
from formation_follower.core.avoidance.voronoi import PeerState
from formation_follower.core.params.follower_params import make_params
from formation_follower.paths import config_dir
from formation_follower.runners.lockstep import LockstepSim
from formation_follower.sim.analysis.metrics import RunLog, compute_metrics
from formation_follower.sim.scenario.load import load_scenario
from formation_follower.sim.scenario.world import build_world
from formation_follower.sim.vehicle.mpc_settings import Constraints
from formation_follower.sim.vehicle.tracker import TrackerLoop
from formation_follower.sim.vehicle.uav_model import PointMassUAV
from formation_follower.sim.world.terrain import FlatTerrain

SCENARIOS = config_dir() / "scenarios"
RADIUS = 2.0


def tracked(starts, goals, T, heard_until=math.inf, hover=(), params=None):
    """UAVs on the MPC tracker stand-in, each sent straight at its goal (at most 5 m per
    setpoint, 25 Hz) with avoidance against the others' peer states (10 Hz). A UAV in
    ``hover`` holds its start and stops publishing at ``heard_until`` seconds.

    Returns the smallest distance between two UAVs (m) and the final positions.
    """
    p = params or make_params({})
    keys = p.subset(AvoidanceSettings)
    loops = [TrackerLoop(PointMassUAV(Constraints.named("medium")), (x, y, 7.0, 0.0),
                         FlatTerrain(), 7.0) for x, y in starts]
    n = len(loops)
    heard: dict[int, dict[int, PeerState]] = {i: {} for i in range(n)}
    odo = [((x, y), (0.0, 0.0), 0.0) for x, y in starts]
    dmin = math.inf
    for k in range(1, int(T * 100) + 1):  # 100 Hz, as the tracker
        t = k * 0.01
        for i, lp in enumerate(loops):
            pos, _, vel = lp.tick(t)
            odo[i] = ((float(pos[0]), float(pos[1])), (float(vel[0]), float(vel[1])), t)
        dmin = min(dmin, *(math.dist(odo[i][0], odo[j][0]) for i in range(n)
                           for j in range(i + 1, n)))
        if k % 10 == 0:  # peer states at 10 Hz
            for j in range(n):
                if j in hover and t > heard_until:
                    continue
                for i in range(n):
                    if i != j:
                        heard[i][j] = PeerState(j + 1, odo[j][2], odo[j][0], odo[j][1])
        if k % 4 == 0:  # the followers at 25 Hz
            for i, lp in enumerate(loops):
                own = odo[i][0]
                if i in hover:
                    x = (starts[i][0] - own[0], starts[i][1] - own[1])
                else:
                    x = (goals[i][0] - own[0], goals[i][1] - own[1])
                    length = math.hypot(*x)
                    if length > 5.0:
                        x = (x[0] * 5.0 / length, x[1] * 5.0 / length)
                    if p.collisionAvoidance:
                        x, _ = avoid(x, own, i + 1, tuple(heard[i].values()), t, keys)
                lp.receive(t, (x[0], x[1], 0.0), 0.0)
    return dmin, [o[0] for o in odo]


def test_head_on_never_closer_than_the_radius_and_both_arrive():
    dmin, final = tracked([(-15.0, 0.0), (15.0, 0.0)], [(15.0, 0.0), (-15.0, 0.0)], 30.0)
    assert dmin >= RADIUS
    # the right-hand rule resolved the symmetric conflict: both reached their goals
    assert math.dist(final[0], (15.0, 0.0)) < 0.1 and math.dist(final[1], (-15.0, 0.0)) < 0.1


def test_head_on_without_avoidance_collides():
    p = make_params({"collisionAvoidance": False})
    dmin, _ = tracked([(-15.0, 0.0), (15.0, 0.0)], [(15.0, 0.0), (-15.0, 0.0)], 30.0,
                      params=p)
    assert dmin < 0.1  # the test above can fail


def test_silent_peer_is_kept_clear_of_at_its_last_position():
    p = make_params({})
    # uav2 hovers at (0, 0) and goes silent at 2 s; uav1 is sent through it
    dmin, final = tracked([(-12.0, 0.0), (0.0, 0.0)], [(12.0, 0.0), (0.0, 0.0)], 25.0,
                          heard_until=2.0, hover=(1,), params=p)
    assert dmin >= RADIUS
    # it yields alone: the whole radius, both margins and the largest age margin
    held = p.collisionRadius + 2.0 * p.avoidanceMargin + p.peerMarginMax
    assert math.dist(final[0], final[1]) >= held - 0.05


def run(name, sets=()):
    sim = LockstepSim(build_world(load_scenario(SCENARIOS / name, sets)))
    log = sim.run()
    return log, compute_metrics(log)


def test_mixing_ring_of_six_folds_without_avoidance_and_keeps_2m_with_it():
    # config/thesis_mixing.yaml: the mixing law as printed (its yaw rule folds the ring)
    sets = ("follower.file=thesis_mixing.yaml", "formation.size=6", "duration=25")
    _, off = run("default.yaml", sets + ("follower.overrides={collisionAvoidance: false}",))
    assert off["min_separation"] < 0.5 * RADIUS and off["radius_entries"] >= 1
    log, on = run("default.yaml", sets)
    assert on["min_separation"] >= RADIUS and on["radius_entries"] == 0
    assert on["avoided_ticks"] > 0.0 and log.avoided.any()


def test_killed_uav_neighbours_close_the_ring_without_touching(reliability_n6_log):
    # 10 % of the messages lost, 50 ms late detections, outliers; uav3 killed at 30 s
    # (the lockstep run of reliability_n6.yaml, shared with test_reliability: conftest)
    log = reliability_n6_log
    m = compute_metrics(log)
    assert m["min_separation"] >= RADIUS and m["radius_entries"] == 0
    assert not log.alive[-1, 2] and log.alive[-1].sum() == 5
    # the five left surround the target again (no half-plane through it holds them all),
    # though they must pass uav3's last position, an obstacle for the rest of the run
    assert m["bearing_gap_max"] < 180.0


def test_a_ring_slot_passing_a_lost_uavs_last_position_goes_round_it():
    # The acceptance sweep's mixing N = 7 circle with faults (uav2 killed at 30 s), 45 s:
    # the target drives over uav2's last position, held as an obstacle (never forgotten),
    # and uav3's slot passes it on the left. With the right-hand rule for every peer uav3
    # stayed pinned against the held disc and the ring lost the target: 0.763 (0.950 with
    # avoidance off); passing a held peer on the goal's side, 0.989; gone round at the
    # commanded speed on a side kept for 1 s (the defaults since), 0.954
    # (docs/research/avoidance.md).
    sets = ("formation={size: 7, side: 6.0, altitude: 8.7}", "follower.file=mixing.yaml",
            "duration=45", "target.path={type: circle, center: [-10.0, 0.0], radius: 10.0, "
            "speed: 0.8, max_accel: .inf}",
            "faults={drop_rate: 0.05, latency: 0.03, outlier_rate: 0.01, "
            "kill: [{uav: 2, at: 30.0}]}")
    sc = load_scenario(SWEEPS / "acceptance.yaml", sets)
    log = LockstepSim(build_world(sc)).run()
    m = compute_metrics(log)
    last = np.flatnonzero(log.alive[:, 1])[-1]
    ghost = log.positions[last, 1, :2]
    after = slice(last + 1, None)
    live = [j for j in range(7) if j != 1]
    gap = np.linalg.norm(log.positions[after][:, live, :2] - ghost, axis=2)
    assert gap.min() >= RADIUS  # the held disc was kept clear of ...
    assert log.avoided[after, 2].any()  # ... and uav3 had to go round it
    assert m["min_separation"] >= RADIUS and m["radius_entries"] == 0
    assert m["target_visible_all"] >= 0.9, m


def test_a_slot_straight_behind_a_lost_uavs_last_position_is_reached_round_it():
    # The acceptance sweep's exact N = 5 figure-8 with faults (uav2 killed at 30 s, flat,
    # seed 0): the target leaves uav2's last position behind and uav4's slot lies beyond
    # the held disc, almost straight behind it. With the side of the disc chosen afresh
    # each tick and a slide of 0.2 x the cut (the defaults before) uav4 stays against the
    # disc for 10 s, the ring stretches and puts uav5 over the target, and no camera sees
    # it for 43 ticks (target_visible_any 0.971, _all 0.769); gone round at the commanded
    # speed on a side kept for 1 s (the defaults): 1.0 and 0.993 (docs/research/avoidance.md;
    # either half alone 0.82 and 0.99). Without exact.yaml's heading band, which alone
    # also keeps the target in a camera there (test/test_yaw_band.py), and without its
    # liveRingRadius, which re-forms the ring along its circle, away from the disc (0.98
    # with the old defaults): this is the held peer's test.
    sets = ("formation={size: 5, side: 6.0, altitude: 7.17}", "follower.file=exact.yaml",
            "target.path={type: figure8, center: [0.0, 0.0], size: 15.0, speed: 0.8, "
            "max_accel: .inf}",
            "faults={drop_rate: 0.05, latency: 0.03, outlier_rate: 0.01, "
            "kill: [{uav: 2, at: 30.0}]}", "seed=0", "follower.overrides.yawTargetBand=0.0",
            "follower.overrides.liveRingRadius=false")
    before = ("follower.overrides.avoidanceHeldShift=0.2",
              "follower.overrides.avoidanceSideHold=0.0")
    old = compute_metrics(LockstepSim(build_world(load_scenario(
        SWEEPS / "acceptance.yaml", sets + before))).run())
    assert old["target_visible_any"] < 0.99  # the miss the defaults remove
    log = LockstepSim(build_world(load_scenario(SWEEPS / "acceptance.yaml", sets))).run()
    m = compute_metrics(log)
    last = np.flatnonzero(log.alive[:, 1])[-1]
    ghost = log.positions[last, 1, :2]
    gap = np.linalg.norm(log.positions[last + 1:][:, [0, 2, 3, 4], :2] - ghost, axis=2)
    assert gap.min() >= RADIUS and log.avoided[last + 1:, 3].any()  # uav4 went round it
    assert m["min_separation"] >= RADIUS and m["radius_entries"] == 0
    assert m["target_visible_any"] == 1.0 and m["target_visible_all"] >= 0.95, m


def test_ros_mode_equals_lockstep_with_avoidance_active():
    from formation_follower.runners.inprocess import InProcessRun

    # the printed mixing law in the forced conflict (CONFLICT, below): avoidance acts
    # from the first ticks, at some ticks of each UAV and not at others (lockstep: 241
    # of the 450 UAV-ticks of 3 s; without the conflict it starts at 10 s, when the
    # ring folds, and at uav1 only)
    sc = load_scenario(SCENARIOS / "default.yaml", ("formation.size=6", "duration=3",
                                                    "follower.file=thesis_mixing.yaml",
                                                    *CONFLICT))
    a = LockstepSim(build_world(sc)).run()
    assert a.avoided.any()  # avoidance acts
    # ... for every UAV, which also flies ticks without it
    assert a.avoided.any(axis=0).all() and not a.avoided.all(axis=0).any()
    ros = InProcessRun(build_world(sc), domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    try:
        b = ros.run()
    finally:
        ros.close()
    np.testing.assert_allclose(b.positions, a.positions, atol=1e-9, rtol=0)
    np.testing.assert_allclose(b.setpoint, a.setpoint, atol=1e-9, rtol=0)
    assert np.array_equal(a.avoided, b.avoided)
    # the ros mode records the ticks from the followers' follower/avoided topic: each
    # UAV's marked ticks are the ticks its node counted, and the metric is lockstep's
    for f in ros.followers:
        assert int(b.avoided[:, f.core.uav - 1].sum()) == len(f.avoided_stamps)
    assert compute_metrics(b)["avoided_ticks"] == compute_metrics(a)["avoided_ticks"] > 0.0


#: A forced conflict: neighbours 2.2 m apart at the start, inside the 2.5 m that two
#: binding cells keep (radius + both margins): avoidance acts at almost every tick
#: (lockstep: 98 % of the ticks of 4 s).
CONFLICT = ("formation.side=2.2",)


def test_multiprocess_run_reports_the_avoided_ticks_the_nodes_published(tmp_path):
    """The multiprocess recorder hears /uav<i>/follower/avoided: avoided_ticks > 0, and
    each UAV's marked ticks are the messages its follower published in the run."""
    from rosbags.highlevel import AnyReader

    from formation_follower.tools.launch import main as launch_main

    duration = 5.0
    out = tmp_path / "run"
    code = launch_main([str(SCENARIOS / "default.yaml"), "--out", str(out), "--no-plots",
                        "--startup-lead", str(STARTUP_LEAD),
                        "--set", f"duration={duration}", *(f"--set={s}" for s in CONFLICT)])
    assert code == 0
    doc = json.loads((out / "metrics.json").read_text())
    log = RunLog.load(out / "log.npz")
    assert doc["avoided_ticks"] > 0.5  # lockstep: 0.98
    assert doc["avoided_ticks"] == compute_metrics(log)["avoided_ticks"]
    rate = 25.0
    start = doc["run"]["start_time"]  # wall clock (s since the epoch) of scenario time 0
    published: dict[str, list] = {}
    with AnyReader([out / "run"]) as reader:
        conns = [c for c in reader.connections if c.topic.endswith("/follower/avoided")]
        assert {c.topic for c in conns} == {f"/uav{i}/follower/avoided" for i in (1, 2, 3)}
        for conn, _, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            published.setdefault(conn.topic, []).append(
                msg.stamp.sec + msg.stamp.nanosec * 1e-9)
    for i in (1, 2, 3):
        stamps = np.asarray(published[f"/uav{i}/follower/avoided"])
        marked = int(log.avoided[:, i - 1].sum())
        assert marked > 0
        # the ticks of the published stamps, snapped to the run's tick lattice k / rate
        slots = {round((s - start) * rate) for s in stamps}
        assert marked == len({k for k in slots if 1 <= k <= len(log.t)})


def test_avoidance_that_never_binds_changes_nothing():
    """A ring that keeps its distances: the same run with avoidance on and off."""
    sets = ("duration=12",)
    a, m = run("fig37_mixing.yaml", sets)
    b, _ = run("fig37_mixing.yaml", sets + (
        "follower.overrides={formationShapeWeight: 0.0, beta: 1.5, collisionAvoidance: false}",))
    assert m["avoided_ticks"] == 0.0
    assert np.array_equal(a.positions, b.positions, equal_nan=True)


def test_launch_expects_every_peer_state_subscription():
    from formation_follower.runners.launch_plan import discovery_expectations

    sc = load_scenario(SCENARIOS / "default.yaml", (
        "formation.size=4", "follower.overrides={avoidancePeers: 'uav1, 2'}"))
    exp = discovery_expectations(build_world(sc))
    topic = "/uav{}/formation/peer_state".format
    assert all(exp["publishers"][topic(i)] == 1 for i in range(1, 5))
    # uav1 is avoided by uav2, 3, 4; uav2 by uav1, 3, 4; nobody avoids uav3 and uav4
    assert [exp["subscribers"][topic(i)] for i in range(1, 5)] == [3, 3, 0, 0]
