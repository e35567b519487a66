"""The ring altitude (core/camera/ring_altitude.py): the height that puts the target at the image
centre of every UAV of an even ring, checked against a projection of the target into the
image, a hand formula, and the altitudes the acceptance sweep's grid files fly."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from follower_fixtures import SWEEPS

from formation_follower.core.camera.intrinsics import CameraIntrinsics
from formation_follower.core.camera.ring_altitude import ring_altitude, ring_height
from formation_follower.core.follower import default_camera
from formation_follower.core.geometry import euler_to_matrix
from formation_follower.core.laws.formation import regular_polygon
from formation_follower.core.params.files import load_params_file
from formation_follower.sim.scenario.yaml_io import parse_yaml
from formation_follower.tools.sweep import _Parser
from formation_follower.tools.sweep_grid import parse_grid

ROOT = Path(__file__).resolve().parents[1]
TARGET_HEIGHT = 3.0  # research/sweeps/acceptance.yaml


def _camera():
    return default_camera(load_params_file(ROOT / "config" / "exact.yaml"))


def _pixel_of_target(camera, n: int, side: float, altitude: float, k: int = 0):
    """The target (the ring's centre, TARGET_HEIGHT up) seen by UAV k of the even ring,
    level, facing the centre: the camera model's own projection, undistorted pixels."""
    x, y, yaw = regular_polygon(n, side)[k]
    R_wb = euler_to_matrix(0.0, 0.0, yaw)
    return camera.project_point((0.0, 0.0, TARGET_HEIGHT), (x, y, altitude), R_wb,
                                distort=False)


@pytest.mark.parametrize("n,side", [(3, 6.0), (6, 6.0), (9, 6.0), (12, 6.0), (16, 4.0),
                                    (24, 4.0)])
def test_target_lands_on_the_principal_point(n, side):
    cam = _camera()
    alt = ring_altitude(cam, n, side, TARGET_HEIGHT)
    intr = cam.intrinsics
    for k in (0, n // 2):
        u, v = _pixel_of_target(cam, n, side, alt, k)
        assert u == pytest.approx(intr.cx, abs=1e-6)
        assert v == pytest.approx(intr.cy, abs=1e-6)


def test_height_by_hand_for_the_thesis_mount():
    # mount (36): cx 0.211 m forward, cz -0.05 m, pitched 0.7 rad down; the optical axis
    # leaves the optical centre at 0.7 rad below the horizon
    cam = _camera()
    for radius in (3.0, 11.59, 15.3):
        assert ring_height(cam, radius) == pytest.approx(
            0.05 + (radius - 0.211) * math.tan(0.7), abs=1e-9)


def test_the_old_altitude_put_the_big_rings_target_at_the_top_edge():
    """At 7 m (4 m above the target) an even ring of N = 12, a = 6 m sees the target
    75 px (5 degrees) below the image's top edge, which a UAV pitching forward to follow
    loses; N = 24, a = 4 m 6 px below it: what the ring altitude fixes."""
    cam = _camera()
    _, v = _pixel_of_target(cam, 12, 6.0, 7.0)
    depression = math.atan2(4.0, 11.591) - 0.7  # below the optical axis, radians (< 0)
    v_hand = cam.intrinsics.cy + cam.intrinsics.fy * math.tan(depression)
    assert v == pytest.approx(v_hand, abs=3.0)  # the mount's 0.2 m offsets aside
    assert 70.0 < v < 80.0
    _, v = _pixel_of_target(cam, 24, 4.0, 7.0)
    assert 0.0 <= v < 10.0


def test_refused_where_the_axis_never_meets_the_plane():
    level = default_camera(load_params_file(ROOT / "config" / "exact.yaml", {"cpitch": 0.0}),
                           CameraIntrinsics.thesis_default())
    with pytest.raises(ValueError):
        ring_height(level, 10.0)
    with pytest.raises(ValueError):
        ring_height(_camera(), 0.1)  # nearer than the camera's offset ahead
    with pytest.raises(ValueError):
        ring_height(_camera(), -1.0)


@pytest.mark.parametrize("name", ["acceptance_full.args", "acceptance_subset.args",
                                  "acceptance_n24.args"])
def test_sweep_blocks_fly_the_ring_altitude(name):
    ap = _Parser(fromfile_prefix_chars="@")
    ap.add_argument("--grid", action="append", default=[])
    ap.add_argument("--seeds")
    blocks = dict(parse_grid(ap.parse_args([f"@{SWEEPS / name}"]).grid))["formation"]
    assert parse_yaml((SWEEPS / "acceptance.yaml").read_text())["target"]["height"] == (
        TARGET_HEIGHT)
    cam = _camera()
    for block in map(parse_yaml, blocks):
        n, side, alt = block["size"], block["side"], block["altitude"]
        assert alt == round(ring_altitude(cam, n, side, TARGET_HEIGHT), 2), block
        v = _pixel_of_target(cam, n, side, alt)[1]
        assert abs(v - cam.intrinsics.cy) < 2.0, block  # rounded to the centimetre
