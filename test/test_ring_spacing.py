"""The extensions of the printed laws: ring spacing (core/laws/ring_spacing.py, parameter
``ringSpacingGain``) and the original law's formation-centre zero (core/camera/ideal_pixel.py).

Expected values are worked out by hand in the comments (cos 0.2 = 0.9800666,
sin 0.2 = 0.1986693, cos 0.6 = 0.8253356, sin 0.6 = 0.5646425).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from formation_follower.core.camera.ideal_pixel import ideal_pixel
from formation_follower.core.follower import FollowerCore
from formation_follower.core.follower_io import FollowerInputs, NeighbourInput
from formation_follower.core.geometry import euler_to_matrix
from formation_follower.core.laws.ring_spacing import (
    RingSpacing,
    midway_bearing,
    pair_spacing_offset,
    ring_spacing_offset,
    spacing_move,
)
from formation_follower.core.params.files import load_params_file
from formation_follower.core.params.follower_params import make_params
from formation_follower.core.params.specs import ParameterError
from formation_follower.runners.lockstep import LockstepSim
from formation_follower.sim.analysis.bearings import bearing_gap_max
from formation_follower.sim.analysis.metrics import compute_metrics
from formation_follower.sim.scenario.load import load_scenario
from formation_follower.sim.scenario.world import build_world

CONFIG = Path(__file__).resolve().parents[1] / "config"
TRIANGLE = 2.0 * math.pi / 3.0  # a 120-degree guard: the hand numbers below use it


@pytest.mark.parametrize("left, right, mid", [
    (-0.5, 0.5, 0.0),  # the ccw arc from -0.5 to 0.5: its middle is 0
    (0.5, -0.5, -math.pi),  # the ccw arc from 0.5 round to -0.5 (2 pi - 1): middle pi
    (3.0, -3.0, -math.pi),  # across the +-pi seam: arc 2 pi - 6 = 0.283, middle pi
    (1.0, 2.0, 1.5),
])
def test_midway_bearing_by_hand(left, right, mid):
    assert midway_bearing(left, right) == pytest.approx(mid, abs=1e-12)


@pytest.mark.parametrize("both, mid", [(0.3, 0.3 - math.pi), (-2.0, math.pi - 2.0),
                                       (0.0, -math.pi)])
def test_midway_bearing_of_one_neighbour_on_both_sides_is_across(both, mid):
    # a ring of two: the arc from the neighbour round to itself is the whole circle
    assert midway_bearing(both, both) == pytest.approx(mid, abs=1e-12)


def test_pair_offset_by_hand():
    # target 10 m east of the UAV (the UAV seen from it at bearing pi, rho = 10 m), the one
    # neighbour 5 m north of the target (bearing pi / 2): 90 degrees apart, under 120; the
    # UAV is asked to bearing pi / 2 + 2 pi / 3 = 210 degrees: q = 10 (-0.8660254, -0.5)
    # from the target, (1.3397460, -5) from the UAV; times the gain 0.3
    nb = (10.0, 5.0)
    assert pair_spacing_offset((10.0, 0.0), nb, 0.3, TRIANGLE) == pytest.approx(
        (0.3 * 1.339745962, -1.5), abs=1e-9)
    # the neighbour 5 m south: the mirror image (the UAV's side of it is the other one)
    assert pair_spacing_offset((10.0, 0.0), (10.0, -5.0), 0.3, TRIANGLE) == pytest.approx(
        (0.3 * 1.339745962, 1.5), abs=1e-9)


def test_pair_offset_leaves_a_spread_pair_alone():
    g = (10.0, 0.0)  # the UAV at bearing pi from the target
    for b in (math.pi / 3 - 1e-6, 0.0, -math.pi / 3 + 1e-6):  # 120-180 degrees away
        nb = (10.0 + 4.0 * math.cos(b), 4.0 * math.sin(b))
        assert pair_spacing_offset(g, nb, 1.0, TRIANGLE) == (0.0, 0.0)
    # 110 degrees apart: moved with a 120-degree guard, left alone with a 100-degree one
    nb = (10.0 + 4.0 * math.cos(math.radians(70.0)), 4.0 * math.sin(math.radians(70.0)))
    assert pair_spacing_offset(g, nb, 1.0, math.radians(100.0)) == (0.0, 0.0)
    assert pair_spacing_offset(g, nb, 1.0, TRIANGLE) != (0.0, 0.0)
    assert pair_spacing_offset((0.0, 0.0), (3.0, 0.0), 1.0, TRIANGLE) == (0.0, 0.0)
    assert pair_spacing_offset(g, g, 1.0, TRIANGLE) == (0.0, 0.0)  # neighbour on the target
    # the same bearing: counter-clockwise of the neighbour, 120 degrees round (rho 10)
    dx, dy = pair_spacing_offset(g, (5.0, 0.0), 1.0, TRIANGLE)
    assert (dx, dy) == pytest.approx((10.0 + 10.0 * math.cos(math.pi + 2 * math.pi / 3),
                                      10.0 * math.sin(math.pi + 2 * math.pi / 3)), abs=1e-9)


def test_offset_by_hand():
    # target 10 m east of the UAV: the UAV is seen from it at bearing pi, rho = 10 m.
    # left neighbour seen from the target at bearing pi - 0.6, 8 m; right at pi + 0.2, 9 m.
    # midway bearing pi - 0.2: q = 10 (-cos 0.2, sin 0.2) = (-9.800666, 1.986693);
    # from the UAV at (-10, 0): (0.199334, 1.986693); times the gain 0.5.
    g = (10.0, 0.0)
    c_l = (10.0 - 8.0 * 0.8253356149, 8.0 * 0.5646424734)
    c_r = (10.0 - 9.0 * 0.9800665778, -9.0 * 0.1986693308)
    dx, dy = ring_spacing_offset(g, c_l, c_r, 0.5)
    assert (dx, dy) == pytest.approx((0.5 * 0.199334222, 0.5 * 1.986693308), abs=1e-8)
    # the neighbours' own distances from the target do not matter, only their bearings
    assert ring_spacing_offset(g, (10.0 - 3.0 * 0.8253356149, 3.0 * 0.5646424734), c_r,
                               0.5) == pytest.approx((dx, dy), abs=1e-8)


def test_even_ring_and_degenerate_cases_give_no_move():
    # a regular hexagon of radius 6 around the target; this UAV at bearing 0
    g = (-6.0, 0.0)
    nb = [(-6.0 + 6.0 * math.cos(b), 6.0 * math.sin(b)) for b in (-math.pi / 3, math.pi / 3)]
    assert ring_spacing_offset(g, nb[0], nb[1], 1.0) == pytest.approx((0.0, 0.0), abs=1e-12)
    assert ring_spacing_offset(g, nb[0], (0.0, 3.0), 0.0) == (0.0, 0.0)  # gain 0
    assert ring_spacing_offset((0.0, 0.0), nb[0], nb[1], 1.0) == (0.0, 0.0)  # at the target
    assert ring_spacing_offset(g, g, nb[1], 1.0) == (0.0, 0.0)  # neighbour on the target


@pytest.mark.parametrize("value, reason", [(1.5, "<= 1.0"), (-0.1, ">= 0.0"),
                                           ("much", "expected float")])
def test_gain_is_validated(value, reason):
    with pytest.raises(ParameterError) as e:
        make_params({"ringSpacingGain": value}, where="p.yaml")
    msg = str(e.value)
    assert "\n" not in msg and "ringSpacingGain" in msg and reason in msg and "p.yaml" in msg


def _step(gain: float, bearings=(math.pi - 0.9, math.pi + 1.3), **overrides):
    """One step of the printed mixing law, target seen 6 m ahead, neighbours off-spacing
    (at 6 m from the target at ``bearings``: left, right, radians)."""
    p = load_params_file(CONFIG / "thesis_mixing.yaml", overrides={
        "ringSpacingGain": gain, "expFiltConst": 1.0, "safetyDistance": 0.0,
        "maxSetpoint": 100.0, **overrides})
    core = FollowerCore(p)
    # the UAV at the origin facing +x, the target 6 m ahead (on the ground plane 4 m below
    # the UAV): the pixel from the camera's own forward model

    X = np.array([6.0, 0.0, 3.0])
    uv, _ = core.camera.project(X, np.array([0.0, 0.0, 7.0]), euler_to_matrix(0.0, 0.0, 0.0))
    u, v = (float(c) for c in uv[0])
    # neighbours at 6 m from the target at bearings pi - 0.9 (left) and pi + 1.3 (right)
    nb = [None if b is None else NeighbourInput(rel=(6.0 + 6.0 * math.cos(b), 6.0 * math.sin(b),
                                                     0.0)) for b in bearings]
    inp = FollowerInputs(t=0.0, position=(0.0, 0.0, 7.0), pixel=(u, v), height=7.0,
                         left=nb[0], right=nb[1])
    out = core.step(inp)
    return out, p


def test_step_adds_beta_times_the_offset():
    # with q = 1 and no bounds the setpoint is beta x^r (27)/(49): the extension adds
    # beta * ring_spacing_offset(target estimate - own, c_L, c_R, k) to it
    base, p = _step(0.0)
    out, _ = _step(0.4)
    est = out.target_estimate
    nb = [(6.0 + 6.0 * math.cos(b), 6.0 * math.sin(b)) for b in (math.pi - 0.9, math.pi + 1.3)]
    dx, dy = ring_spacing_offset((est[0], est[1]), nb[0], nb[1], 0.4)
    # by hand: the UAV seen from the target at bearing pi, rho = 6 m; the ccw arc from
    # pi - 0.9 to pi + 1.3 has its middle at pi + 0.2: the move is
    # 0.4 * 6 (1 - cos 0.2, -sin 0.2) = (0.047840, -0.476806) (the estimate within 1 mm)
    assert (dx, dy) == pytest.approx((0.4 * 6.0 * (1.0 - 0.9800665778),
                                      -0.4 * 6.0 * 0.1986693308), abs=1e-3)
    assert out.setpoint[0] - base.setpoint[0] == pytest.approx(p.beta * dx, abs=1e-9)
    assert out.setpoint[1] - base.setpoint[1] == pytest.approx(p.beta * dy, abs=1e-9)


@pytest.mark.parametrize("key, value, reason", [
    ("ringSpacingMinSize", 2, ">= 3"), ("ringSpacingMinSize", 1.5, "expected int"),
    ("ringSpacingPairAngle", 0.0, "> 0.0"), ("ringSpacingPairAngle", 3.2, "<= 3.14159")])
def test_min_size_and_pair_angle_are_validated(key, value, reason):
    with pytest.raises(ParameterError) as e:
        make_params({key: value}, where="p.yaml")
    assert key in str(e.value) and reason in str(e.value), str(e.value)


def test_min_size_gates_the_term_by_the_formation_size():
    # ringSpacingMinSize 4: no term for the triangle, the whole term from four UAVs on
    base3, _ = _step(0.0, formationSize=3)
    gated, _ = _step(0.4, formationSize=3, ringSpacingMinSize=4)
    assert gated.setpoint == base3.setpoint
    base4, p = _step(0.0, formationSize=4)
    on, _ = _step(0.4, formationSize=4, ringSpacingMinSize=4)
    est = on.target_estimate
    nb = [(6.0 + 6.0 * math.cos(b), 6.0 * math.sin(b)) for b in (math.pi - 0.9, math.pi + 1.3)]
    dx, dy = ring_spacing_offset((est[0], est[1]), nb[0], nb[1], 0.4)
    assert on.setpoint[0] - base4.setpoint[0] == pytest.approx(p.beta * dx, abs=1e-9)
    assert on.setpoint[1] - base4.setpoint[1] == pytest.approx(p.beta * dy, abs=1e-9)
    assert abs(dy) > 0.4  # the term is there to be gated (0.477 m, see above)


def test_a_ring_of_two_gets_the_term_below_the_min_size():
    # the survivors of a triangle: the input buffer gives the one neighbour as the left
    # one, 6 m from the target at bearing pi / 2; ringSpacingMinSize 4 does not gate it
    # (a pair is not rigid in angle)
    base, p = _step(0.0, bearings=(math.pi / 2, None), formationSize=3)
    on, _ = _step(0.4, bearings=(math.pi / 2, None), formationSize=3, ringSpacingMinSize=4,
                  ringSpacingPairAngle=TRIANGLE)
    # by hand: the UAV seen from the target at bearing pi, rho = 6 m, 90 degrees from the
    # neighbour; asked to 210 degrees: the move 0.4 (6 (cos 210, sin 210) - (-6, 0)) =
    # (0.3215390, -1.2) (from the target estimate, a few mm off the true target)
    est = on.target_estimate
    dx, dy = pair_spacing_offset((est[0], est[1]), (6.0, 6.0), 0.4, TRIANGLE)
    assert (dx, dy) == pytest.approx((0.321539, -1.2), abs=1e-2)
    assert on.setpoint[0] - base.setpoint[0] == pytest.approx(p.beta * dx, abs=1e-9)
    assert on.setpoint[1] - base.setpoint[1] == pytest.approx(p.beta * dy, abs=1e-9)


def test_pair_angle_default_is_100_degrees():
    assert make_params({}).ringSpacingPairAngle == pytest.approx(math.radians(100.0), abs=1e-15)


def test_a_hole_in_a_larger_ring_gets_no_term():
    # one neighbour known in a ring of six (nothing counted: N_live = N): not a pair
    base, _ = _step(0.0, bearings=(math.pi / 2, None), formationSize=6)
    on, _ = _step(0.4, bearings=(math.pi / 2, None), formationSize=6)
    assert on.setpoint == base.setpoint


@pytest.mark.parametrize("c_l, c_r, big, size, n_live, expected", [
    ((1.0, 0.0), (0.0, 1.0), True, 6, 6, ((1.0, 0.0), (0.0, 1.0))),
    ((1.0, 0.0), (0.0, 1.0), False, 3, 3, None),  # a triangle under the min size
    ((1.0, 0.0), None, False, 3, 3, ((1.0, 0.0), (1.0, 0.0))),  # the pair left of three
    (None, (0.0, 1.0), False, 6, 2, ((0.0, 1.0), (0.0, 1.0))),  # a pair counted live
    ((1.0, 0.0), None, True, 6, 6, None),  # a hole in a ring of six
    ((1.0, 0.0), None, True, 6, 3, None),
    (None, None, True, 3, 1, None),
])
def test_spacing_move_cases(c_l, c_r, big, size, n_live, expected):
    # expected: the neighbours spaced between ((one, one): a ring of two), or no term
    p = make_params({"formationSize": size, "ringSpacingGain": 0.5,
                     "ringSpacingMinSize": 3 if big else 4})
    g = (3.0, -2.0)  # the target estimate relative to the UAV
    move = spacing_move(g, c_l, c_r, p.subset(RingSpacing), size, n_live)
    if expected is None:
        assert move is None
    elif expected[0] == expected[1]:
        assert move == pair_spacing_offset(g, expected[0], 0.5, p.ringSpacingPairAngle)
    else:
        assert move == ring_spacing_offset(g, expected[0], expected[1], 0.5)


def test_shipped_files_space_the_ring():
    # exact and original from N = 4 on (the triangle is rigid); mixing at every N
    for law, min_size in (("original", 4), ("exact", 4), ("mixing", 3)):
        p = load_params_file(CONFIG / f"{law}.yaml")
        assert (p.ringSpacingGain, p.ringSpacingMinSize) == (1.0, min_size), law


def test_thesis_files_keep_the_laws_as_printed():
    # the figure scenarios use these: no extension, the printed yaw rule and ideal target
    for law, w, beta in (("original", 0.5, 1.0), ("exact", 0.5, 1.0), ("mixing", 0.0, 1.5)):
        p = load_params_file(CONFIG / f"thesis_{law}.yaml")
        assert (p.law, p.formationShapeWeight, p.beta, p.alpha) == (law, w, beta, 1.5)
        assert (p.yawRule, p.idealTarget, p.pixelTarget, p.ringSpacingGain) == (
            "neighbours_midpoint", "optical_axis", "principal_point", 0.0)
    scen = CONFIG / "scenarios"
    for f in sorted(scen.glob("fig*.yaml")):
        assert "file: thesis_" in f.read_text(), f.name


def test_ideal_pixel_by_hand():
    # a pinhole (no distortion), camera pitched 0.7 rad down at (0.211, 0, -0.05) in the
    # body frame, the point 11.6 m ahead and h = 4 m below the body origin: seen from the
    # optical centre 11.389 m ahead and 3.95 m below, atan(3.95 / 11.389) = 0.33406 rad
    # below the horizon, 0.7 - 0.33406 = 0.36594 rad above the optical axis:
    # v = cy - fy tan(0.36594), u = cx
    p = load_params_file(CONFIG / "thesis_original.yaml")
    core = FollowerCore(p)
    K = core.camera.intrinsics
    u, v = ideal_pixel(core.camera, 4.0, 11.6, distort=False)
    up = math.atan2(3.95, 11.6 - 0.211)
    assert u == pytest.approx(K.cx, abs=1e-9)
    assert v == pytest.approx(K.cy - K.fy * math.tan(0.7 - up), abs=1e-6)
    assert ideal_pixel(core.camera, 4.0, 1000.0, distort=False) is None  # above the image


def test_original_law_error_from_the_ideal_pixel():
    # the target exactly at the ideal pixel: no thrust, so the first setpoint is zero
    p = load_params_file(CONFIG / "thesis_original.yaml", overrides={
        "pixelTarget": "formation_centre", "formationSize": 6})  # circumradius 6 m
    core = FollowerCore(p)
    px = ideal_pixel(core.camera, 4.0, 6.0, distort=True)
    out = core.step(FollowerInputs(t=0.0, position=(0.0, 0.0, 7.0), pixel=px, height=7.0))
    assert out.magnitude == pytest.approx(0.0, abs=1e-9)
    printed = FollowerCore(load_params_file(CONFIG / "thesis_original.yaml"))
    out = printed.step(FollowerInputs(t=0.0, position=(0.0, 0.0, 7.0), pixel=px, height=7.0))
    assert out.magnitude > 0.1  # the printed law wants it at the principal point


def _ring_run(file: str, n: int = 9, duration: float = 35.0, avoidance: bool = True):
    sc = load_scenario(CONFIG / "scenarios" / "default.yaml", [
        f"follower.file={file}", f"formation.size={n}", f"duration={duration:g}",
        f"follower.overrides={{collisionAvoidance: {str(avoidance).lower()}}}"])
    log = LockstepSim(build_world(sc)).run()
    gap = bearing_gap_max(log.t, log.positions, log.alive, log.target)
    m = compute_metrics(log)
    return gap, m["min_separation"], m  # min_separation: every pair of live UAVs


def test_shipped_mixing_holds_the_ring_of_nine_where_the_printed_law_folds():
    # the thesis run, N = 9, 35 s: the printed mixing law folds the ring to one side of
    # the target and two UAVs meet; the shipped file (yaw to the target, formation-centre
    # ideal, ring spacing) keeps it spread (goal: the largest gap <= 1.5 x 40 deg); the
    # law alone: collision avoidance (on by default, issue 16) off in the printed run
    gap_t, sep_t, _ = _ring_run("thesis_mixing.yaml", avoidance=False)
    gap_s, sep_s, m = _ring_run("mixing.yaml")
    assert gap_t > 1.5 * 360.0 / 9 and sep_t < 1.0, (gap_t, sep_t)  # 75.6 deg, 0.015 m
    assert gap_s <= 1.5 * 360.0 / 9 and sep_s >= 2.0, (gap_s, sep_s)
    assert m["target_visible_any"] == 1.0 and m["target_visible_all"] >= 0.9, m
