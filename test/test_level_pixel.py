"""The original law's level pixel (``levelPixel``, core/target_stage.py): the pixel error
of the target estimate seen from the UAV held level, so the tilt of the UAV's own
acceleration does not move the zero error. Checked against a level UAV's step by hand.

Geometry: test/follower_fixtures.py (the UAV 4 m above the target plane, the ideal
triangle's neighbours); the target 6 m ahead and 1 m to the left.
"""

from __future__ import annotations

import pytest
from follower_fixtures import H_TGT, ideal_neighbours, inputs, params, pixel_of

from formation_follower.core.follower import FollowerCore

TARGET = (6.0, 1.0, H_TGT)


def step(level: bool, pitch: float):
    # raw (distorted) pixels, undistorted by the law: its reprojection is then exact
    core = FollowerCore(params("original", levelPixel=level, undistortTarget=True))
    px = pixel_of(core, TARGET, pitch=pitch, distort=True)
    return core.step(inputs(t=1.0, pixel=px, pitch=pitch, nb=ideal_neighbours()))


def test_a_tilted_uav_sees_the_error_of_a_level_one():
    flat = step(False, 0.0)
    tilted = step(False, 0.15)  # pitched forward: the target appears higher in the image
    levelled = step(True, 0.15)
    assert tilted.magnitude != pytest.approx(flat.magnitude, abs=1e-3)
    assert levelled.magnitude == pytest.approx(flat.magnitude, abs=1e-6)
    assert levelled.setpoint == pytest.approx(flat.setpoint, abs=1e-6)
    assert step(True, 0.0).setpoint == pytest.approx(flat.setpoint, abs=1e-6)
