"""The live formation size (core/laws/live_size.py, parameter ``liveFormationSize``): the count
from the peer states, the formation centre's distance for N_live, and a lockstep ring that
loses a UAV (simulated time).

Hand geometry (a = 6 m): two UAVs a apart stand a / 2 = 3 m from their centre; the
equilateral triangle's circumradius is a / sqrt(3) = 3.4641 m; the regular pentagon's
a sqrt((5 + sqrt 5) / 10) = 5.1039 m (from its coordinates: cos 72 = (sqrt 5 - 1) / 4).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from formation_follower.core.avoidance.voronoi import PeerState
from formation_follower.core.camera.ideal_pixel import ideal_pixel
from formation_follower.core.follower import FollowerCore
from formation_follower.core.follower_io import FollowerInputs, NeighbourInput
from formation_follower.core.geometry import euler_to_matrix
from formation_follower.core.laws.live_size import RingSize, formation_size, live_size, ring_sides
from formation_follower.core.params.files import load_params_file
from formation_follower.core.params.follower_params import make_params
from formation_follower.core.params.specs import ParameterError
from formation_follower.runners.lockstep import LockstepSim
from formation_follower.sim.scenario.load import load_scenario
from formation_follower.sim.scenario.world import build_world

CONFIG = Path(__file__).resolve().parents[1] / "config"
A = 6.0
TRIANGLE = A / math.sqrt(3.0)
PENTAGON = A * math.sqrt((5.0 + math.sqrt(5.0)) / 10.0)


def peer(i: int, stamp: float) -> PeerState:
    return PeerState(i, stamp, (0.0, 0.0), (0.0, 0.0))


# --------------------------------------------------------------------------- the count
def test_live_count_against_hand_made_peer_sets():
    now, timeout = 10.0, 0.75  # binary fractions: the boundary is exact
    fresh = [peer(i, 9.9) for i in (2, 3, 4, 5, 6)]
    assert live_size(6, 1, fresh, now, timeout) == 6
    assert live_size(6, 1, (), now, timeout) == 6  # nothing heard: formationSize
    # uav2 and uav5 last heard 0.9 s and 5 s ago: lost; uav3 exactly 0.75 s ago: live
    mixed = [peer(2, 9.1), peer(3, 9.25), peer(4, 9.95), peer(5, 5.0), peer(6, 10.0)]
    assert live_size(6, 1, mixed, now, timeout) == 4
    # a peer never heard (uav4 missing from the set) counts as live
    assert live_size(6, 1, [peer(2, 1.0), peer(3, 9.9)], now, timeout) == 5
    # every peer stale: the UAV alone; never below one
    assert live_size(6, 1, [peer(i, 0.0) for i in range(2, 7)], now, timeout) == 1
    # itself and UAVs outside uav1..uav6 are never counted as lost
    assert live_size(6, 1, [peer(1, 0.0), peer(7, 0.0), peer(0, 0.0)], now, timeout) == 6


def test_the_count_is_off_by_default_and_follows_delay_threshold():
    stale = [peer(2, 0.0), peer(3, 9.5)]
    off = make_params({"formationSize": 4})
    assert not off.liveFormationSize and formation_size(off.subset(RingSize), 1, stale, 10.0) == 4
    on = make_params({"formationSize": 4, "liveFormationSize": True})
    assert formation_size(on.subset(RingSize), 1, stale, 10.0) == 3  # uav2 10 s silent, uav3 0.5 s
    on2 = make_params({"formationSize": 4, "liveFormationSize": True, "delayThreshold": 0.4})
    assert formation_size(on2.subset(RingSize), 1, stale, 10.0) == 2


def test_the_parameter_is_validated_and_off_in_every_shipped_file():
    with pytest.raises(ParameterError) as e:
        make_params({"liveFormationSize": "sometimes"}, where="p.yaml")
    assert "liveFormationSize" in str(e.value) and "\n" not in str(e.value)
    for name in ("original", "exact", "mixing"):
        # off: it costs visibility at the altitude flown for N (docs/research/extensions.md)
        assert not load_params_file(CONFIG / f"{name}.yaml").liveFormationSize, name
        assert not load_params_file(CONFIG / f"thesis_{name}.yaml").liveFormationSize, name


# --------------------------------------------------------------------------- the centre
def _core_after_a_tick(size: int, lost: int, live: bool = True, **extra) -> FollowerCore:
    """uav1 of ``size`` after one tick at t = 10 s with ``lost`` peers silent for 2 s."""
    p = make_params({"formationSize": size, "defaultDistance": A,
                     "idealTarget": "formation_centre", "liveFormationSize": live, **extra})
    core = FollowerCore(p)
    core.uav = 1
    peers = tuple(peer(i, 8.0 if i - 2 < lost else 9.95) for i in range(2, size + 1))
    core.step(FollowerInputs(t=10.0, position=(0.0, 0.0, 7.0), peers=peers))
    return core


@pytest.mark.parametrize("size, lost, radius", [
    (6, 4, A / 2.0),  # N_live = 2: the middle of the segment
    (6, 3, TRIANGLE),  # N_live = 3
    (6, 1, PENTAGON),  # N_live = 5
    (5, 0, PENTAGON),  # nobody lost
    (4, 3, A),  # alone: defaultDistance, as regular_polygon places one UAV
])
def test_formation_centre_offset_for_the_live_size(size, lost, radius):
    core = _core_after_a_tick(size, lost)
    assert core.formation_centre_offset() == pytest.approx((radius, 0.0), abs=1e-12)
    assert core.ideal_offset(4.0) == pytest.approx((radius, 0.0), abs=1e-12)


def test_without_the_extension_the_centre_is_formation_size():
    # a hexagon's circumradius is its side; N = 2 keeps defaultDistance (as built)
    assert _core_after_a_tick(6, 4, live=False).formation_centre_offset() == (
        pytest.approx(A), 0.0)
    assert _core_after_a_tick(2, 0, live=False).formation_centre_offset() == (A, 0.0)
    assert _core_after_a_tick(2, 0).formation_centre_offset() == (pytest.approx(A / 2), 0.0)


def test_original_law_zero_error_at_the_live_centre_pixel():
    # pixelTarget formation_centre, three UAVs of which one is lost: the zero of the
    # pixel error is where a level UAV sees the point a / 2 ahead, h = 4 m below
    p = make_params({"algorithm": "original", "formationSize": 3, "defaultDistance": A,
                     "liveFormationSize": True,
                     "pixelTarget": "formation_centre", "formationAltitude": 7.0,
                     "supposedInitialHeight": 3.0, "useLASER": False})
    peers = (peer(2, 8.0), peer(3, 9.95))
    for live, zero_at in ((True, A / 2.0), (False, TRIANGLE)):
        core = FollowerCore(p.replace(liveFormationSize=live))
        core.uav = 1
        u, v = ideal_pixel(core.camera, 4.0, zero_at, True)
        out = core.step(FollowerInputs(t=10.0, position=(0.0, 0.0, 7.0), pixel=(u, v),
                                       peers=peers))
        assert out.magnitude == pytest.approx(0.0, abs=1e-9), live
    # the two pixels differ: the live size moved the zero (by more than 10 px)
    far = ideal_pixel(core.camera, 4.0, TRIANGLE, True)
    near = ideal_pixel(core.camera, 4.0, A / 2.0, True)
    assert near[1] - far[1] > 10.0


def test_ring_spacing_gate_uses_the_live_size():
    # ringSpacingMinSize 4 with four UAVs: the term acts; with one lost (N_live = 3) not
    def step(lost: int, gain: float):
        p = load_params_file(CONFIG / "thesis_mixing.yaml", overrides={
            "formationSize": 4, "ringSpacingGain": gain, "ringSpacingMinSize": 4,
            "liveFormationSize": True, "expFiltConst": 1.0, "safetyDistance": 0.0,
            "maxSetpoint": 100.0})
        core = FollowerCore(p)
        core.uav = 1
        uv, _ = core.camera.project(np.array([6.0, 0.0, 3.0]), np.array([0.0, 0.0, 7.0]),
                                    euler_to_matrix(0.0, 0.0, 0.0))
        nb = [(6.0 + 6.0 * math.cos(b), 6.0 * math.sin(b), 0.0)
              for b in (math.pi - 0.9, math.pi + 1.3)]
        peers = tuple(peer(i, 8.0 if i - 2 < lost else 9.95) for i in (2, 3, 4))
        return core.step(FollowerInputs(
            t=10.0, position=(0.0, 0.0, 7.0), pixel=tuple(float(c) for c in uv[0]),
            height=7.0, left=NeighbourInput(rel=nb[0]), right=NeighbourInput(rel=nb[1]),
            peers=peers)).setpoint
    assert step(1, 0.4) == step(1, 0.0)  # gated: N_live = 3 < 4
    moved = math.dist(step(0, 0.4), step(0, 0.0))
    assert moved > 0.4  # the term acts with all four live (0.477 m, test_ring_spacing)


# --------------------------------------------------------------------------- closed loop
def _ring_after_a_kill(n: int, law_file: str, override: str, duration: float,
                       *more: str):
    """The ``law_file`` ring of ``n`` around a standing target, uav2 killed at 2 s, with
    ``follower.overrides.<override>`` (and each of ``more``): the survivors' final positions
    relative to the target in bearing order (m, world frame), their largest bearing gap (deg)."""
    sc = load_scenario(CONFIG / "scenarios" / "default.yaml", (
        f"formation.size={n}", f"duration={duration}", f"follower.file={law_file}",
        *(f"follower.overrides.{o}" for o in (override, *more)),
        "target.path={type: waypoints, points: [[0.0, 0.0], [0.001, 0.0]], speed: 0.0001}",
        "faults.kill=[{uav: 2, at: 2.0}]"))
    log = LockstepSim(build_world(sc)).run()
    rel = log.positions[-1, log.alive[-1], :2] - log.target[-1, :2]
    ring = rel[np.argsort(np.arctan2(rel[:, 1], rel[:, 0]))]
    bearings = np.degrees(np.arctan2(ring[:, 1], ring[:, 0]))
    gaps = np.diff(np.r_[bearings, bearings[0] + 360.0])
    return ring, float(gaps.max())


def _survivors(n: int, live: bool, duration: float = 20.0):
    """mixing.yaml with ``liveFormationSize`` = ``live``: the survivors' distances from
    the target (m), their largest bearing gap (deg) and their number."""
    ring, gap = _ring_after_a_kill(n, "mixing.yaml",
                                   f"liveFormationSize={str(live).lower()}", duration)
    return np.hypot(ring[:, 0], ring[:, 1]), gap, len(ring)


def test_a_six_ring_that_loses_a_uav_stands_on_the_pentagon():
    r, gap, n_live = _survivors(6, True)
    assert n_live == 5
    # the pentagon's circumradius (without the extension: 5.39 m, between it and the
    # hexagon's 6 m, since the five are kept a apart)
    np.testing.assert_allclose(r, PENTAGON, atol=0.05)
    assert abs(gap - 72.0) < 3.0


def test_three_that_lose_one_stand_opposite_across_the_target():
    r, gap, n_live = _survivors(3, True)
    assert n_live == 2
    # towards a / 2 from the target (the printed law's weak pull near its zero (46): 3.09 m
    # 18 s after the kill, 3.06 m after 35 s); without the extension the triangle's 3.46 m,
    # 120 degrees apart seen from the target
    np.testing.assert_allclose(r, A / 2.0 + 0.075, atol=0.075)
    assert gap < 225.0  # 216 (180 once at a / 2, a apart)
    r_off, gap_off, _ = _survivors(3, False)
    np.testing.assert_allclose(r_off, TRIANGLE, atol=0.05)
    assert gap_off > 230.0


def test_ros_mode_counts_the_same_live_size_as_lockstep():
    # the follower nodes feed the same core from their own PeerBuffer: after uav2's kill
    # at 1 s each survivor's core counts three (from 1.8 s on), and the run is lockstep's
    import os

    from formation_follower.runners.inprocess import InProcessRun

    sc = load_scenario(CONFIG / "scenarios" / "default.yaml", (
        "formation.size=4", "duration=3", "follower.file=exact.yaml",
        "follower.overrides.liveFormationSize=true", "faults.kill=[{uav: 2, at: 1.0}]"))
    lock = LockstepSim(build_world(sc))
    a = lock.run()
    ros = InProcessRun(build_world(sc), domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    try:
        b = ros.run()
    finally:
        ros.close()
    sizes = {f.core.uav: f.core.size for f in ros.followers}
    assert sizes == {ag.index: ag.core.size for ag in lock.agents}
    assert {i: sizes[i] for i in (1, 3, 4)} == {1: 3, 3: 3, 4: 3}
    np.testing.assert_array_equal(b.positions, a.positions)
    np.testing.assert_array_equal(b.setpoint, a.setpoint)


# --------------------------------------------------------------------------- ring sides
# liveRingSpacing: after a loss d_L = d_R = the side of the N_live-gon on the circle of N.
# Hand values: the hexagon's circumradius is its side a = 6 m; the pentagon's side on that
# circle is 2 * 6 * sin 36 deg, sin 36 deg = sqrt(10 - 2 sqrt 5) / 4.
PENTAGON_SIDE_ON_HEXAGON = 12.0 * math.sqrt(10.0 - 2.0 * math.sqrt(5.0)) / 4.0  # 7.0534 m


def _sides(params, peers) -> tuple[float, float]:
    """ring_sides for uav1 at t = 10 s, with the live count the core would pass it."""
    keys = params.subset(RingSize)
    return ring_sides(keys, formation_size(keys, 1, peers, 10.0))


def test_ring_sides_by_hand():
    on = make_params({"formationSize": 6, "liveRingSpacing": True})
    lost = [peer(i, 0.0 if i == 2 else 9.9) for i in range(2, 7)]  # uav2 10 s silent
    assert _sides(on, lost) == pytest.approx((PENTAGON_SIDE_ON_HEXAGON,) * 2)
    fresh = [peer(i, 9.9) for i in range(2, 7)]
    assert _sides(on, fresh) == (A, A)  # no loss: as given
    assert _sides(on, ()) == (A, A)  # nothing heard: as given
    off = make_params({"formationSize": 6})
    assert _sides(off, lost) == (A, A)
    three = make_params({"formationSize": 3, "liveRingSpacing": True})
    # two left: opposite on the triangle's circle, its diameter 2 a / sqrt 3 apart
    assert _sides(three, [peer(2, 0.0), peer(3, 9.9)]) == pytest.approx(
        (2.0 * TRIANGLE,) * 2)
    # alone (N_live = 1): as given
    assert _sides(three, [peer(2, 0.0), peer(3, 0.0)]) == (A, A)
    sides = make_params({"formationSize": 6, "liveRingSpacing": True, "leftDistance": 5.0})
    assert _sides(sides, fresh) == (5.0, A)


def test_ring_spacing_after_a_loss_is_on_in_exact_and_original_only():
    for name, on in (("exact", True), ("original", True), ("mixing", False)):
        assert load_params_file(CONFIG / f"{name}.yaml").liveRingSpacing is on, name
        assert not load_params_file(CONFIG / f"thesis_{name}.yaml").liveRingSpacing, name


def _exact_survivors(spacing: bool):
    """exact.yaml's ring of six, 30 s, ``liveRingSpacing`` = ``spacing`` (without
    ``liveRingRadius``, which alone keeps the five on the circle): the survivors' distances
    from the target and from their ring neighbours (m), the largest gap (deg)."""
    ring, gap = _ring_after_a_kill(6, "exact.yaml",
                                   f"liveRingSpacing={str(spacing).lower()}", 30.0,
                                   "liveRingRadius=false")
    sides = np.hypot(*(np.roll(ring, -1, axis=0) - ring).T)
    return np.hypot(ring[:, 0], ring[:, 1]), sides, gap


def test_a_six_ring_that_loses_a_uav_spreads_on_its_circle_with_ring_spacing():
    r, sides, gap = _exact_survivors(True)
    # on the hexagon's circle (R = a = 6 m) with the pentagon's sides on it (7.05 m); the
    # exact law corrects a side only past its shape test, so within 0.4 m of both
    assert abs(r.mean() - A) < 0.4 and abs(sides.mean() - PENTAGON_SIDE_ON_HEXAGON) < 0.4
    assert abs(gap - 72.0) < 3.0
    r_off, sides_off, _ = _exact_survivors(False)
    # without it the sides stay near a and the five draw inward, off the circle
    assert A - r_off.mean() > 0.5 and PENTAGON_SIDE_ON_HEXAGON - sides_off.mean() > 0.5
