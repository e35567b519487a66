"""FollowerCore.step's state and robustness (core/follower.py): a backwards time jump and
reset() start afresh (f); edge geometries and the Kalman options stay finite; a property
test: any inputs and parameters give finite, bounded outputs.

Inputs: test/follower_fixtures.py.
"""

from __future__ import annotations

import math

import pytest
from follower_fixtures import DT, PP, ideal_neighbours, inputs, params
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from formation_follower.core.follower import FollowerCore
from formation_follower.core.follower_io import FollowerInputs, FollowerOutput, NeighbourInput


# --------------------------------------------------------------------------- (f) reset
def _sequence():
    seq = []
    for k in range(15):
        px = (PP[0] + 20.0 * math.sin(k), PP[1] - 80.0 + 5.0 * k) if k % 4 != 3 else None
        nb = ideal_neighbours(shift=(0.1 * k, -0.05 * k))
        seq.append(inputs(t=5.0 + k * DT, pixel=px, nb=nb, yaw=0.02 * k,
                          nb_vel=((0.3, 0.0) if k > 5 else None, None)))
    return seq


@pytest.mark.parametrize("law", ["original", "exact", "mixing"])
def test_backwards_time_jump_resets(law):
    seq = _sequence()
    core = FollowerCore(params(law))
    first = [core.step(i) for i in seq]
    second = [core.step(i) for i in seq]  # t jumps back to 5.0
    fresh = FollowerCore(params(law))
    expected = [fresh.step(i) for i in seq]
    assert second == expected
    assert first == expected  # and the step is deterministic
    # a non-trivial sequence
    assert any(o.setpoint != (0.0, 0.0, 0.0) for o in expected)


def test_reset_method():
    seq = _sequence()
    core = FollowerCore(params("original"))
    a = [core.step(i) for i in seq]
    core.reset()
    assert [core.step(i) for i in seq] == a


# --------------------------------------------------------------------------- edge cases
def test_exact_target_plane_just_below_the_body_origin():
    # h = 3.03 - 3 = 0.03 m: the plane is above the camera (cz = -0.05); a pixel near the
    # centre of the image seen with the nose up (the camera rises to z = +0.06) meets it.
    for law in ("exact", "mixing"):
        core = FollowerCore(params(law))
        inp = inputs(pixel=(640.0, 360.0), pitch=-0.5, nb=ideal_neighbours())
        inp.height = 3.03
        out = core.step(inp)
        assert all(math.isfinite(c) for c in out.setpoint)
        assert out.magnitude is None and out.predicted_velocity is None


def test_exact_level_camera_has_no_ideal_point():
    # cpitch = 0 is a valid mount: the optical axis never meets the plane, so the
    # optical_axis zero error is undefined; the step must not raise
    for law in ("exact", "mixing"):
        core = FollowerCore(params(law, cpitch=0.0))
        out = core.step(inputs(pixel=(640.0, 600.0), nb=ideal_neighbours()))
        assert out.target_estimate is not None and out.magnitude is None
        assert all(math.isfinite(c) for c in out.setpoint)


def test_kalman_options_run():
    for law in ("original", "exact", "mixing"):
        core = FollowerCore(params(law, useTargetKalman=True, useNeighboursKalman=True,
                                   usePositionPrediction=True, useCorrectedTarget=True))
        for i in _sequence():
            out = core.step(i)
            assert all(math.isfinite(c) for c in out.setpoint)


# --------------------------------------------------------------------------- properties
coord = st.floats(-200.0, 200.0)
angle = st.floats(-0.5, 0.5)
pixel = st.one_of(st.none(), st.tuples(st.floats(0.0, 1279.999), st.floats(0.0, 719.999)))
vel = st.one_of(st.none(), st.tuples(st.floats(-300.0, 300.0), st.floats(-300.0, 300.0)))
neighbour = st.one_of(
    st.none(),
    st.builds(NeighbourInput,
              rel=st.tuples(st.floats(-40.0, 40.0), st.floats(-40.0, 40.0),
                            st.floats(-5.0, 5.0)),
              predicted_velocity=vel))
tick = st.builds(
    lambda dt_, pos, r, p, y, px, h, left, right, v: (dt_, dict(
        position=pos, roll=r, pitch=p, yaw=y, pixel=px, height=h, left=left, right=right,
        velocity=v)),
    st.floats(0.001, 0.2), st.tuples(coord, coord, st.floats(0.5, 50.0)), angle, angle,
    st.floats(-math.pi, math.pi), pixel,
    st.one_of(st.none(), st.floats(0.5, 50.0, exclude_min=True, exclude_max=True)),
    neighbour, neighbour, vel)


overrides = st.fixed_dictionaries({
    "alpha": st.floats(0.0, 100.0),
    "beta": st.floats(0.0, 100.0),
    "formationShapeWeight": st.floats(-1.0, 1.0),
    "expFiltConst": st.floats(1e-6, 1.0),
    "maxSetpoint": st.floats(1e-3, 50.0),
    "maxVelocity": st.floats(1e-3, 200.0),
    "maxHeadingChange": st.floats(0.0, math.pi),
    "yawDifferenceConstant": st.floats(0.0, 1.0),
    "noDoZone": st.floats(0.0, 1.0),
    "tau_a": st.integers(1, 20),
    "distanceTimeout": st.floats(0.0, 2.0),
    "intersectionRule": st.sampled_from(["original", "naive"]),
    "idealTarget": st.sampled_from(["optical_axis", "formation_centre"]),
    "yawRule": st.sampled_from(["neighbours_midpoint", "formation_centre", "target"]),
    "useLASER": st.booleans(),
    "undistortTarget": st.booleans(),
    "useTargetKalman": st.booleans(),
    "useNeighboursKalman": st.booleans(),
    "usePositionPrediction": st.booleans(),
    "useCorrectedTarget": st.booleans(),
    "cpitch": st.floats(-1.0, 1.5),
    "cz": st.floats(-0.3, 0.3),
    "cyaw": st.sampled_from([0.0, math.pi / 2, -0.4]),
    "formationSize": st.integers(1, 12),
})


def _check_output(out: FollowerOutput, p) -> None:
    vals = list(out.setpoint) + [out.heading_change]
    for group in (out.predicted_velocity, out.target_estimate, out.intersection):
        if group is not None:
            vals += list(group)
    vals += [z for z in out.zeta if z is not None]
    if out.magnitude is not None:
        vals.append(out.magnitude)
        assert 0.0 <= out.magnitude <= 1.0
    assert all(math.isfinite(x) for x in vals), out
    assert math.hypot(*out.setpoint) <= p.maxSetpoint + 1e-9
    assert abs(out.heading_change) <= p.maxHeadingChange + 1e-12
    if out.predicted_velocity is not None:
        assert math.hypot(*out.predicted_velocity) <= p.maxVelocity * (1 + 1e-12)
    assert out.mode in ("target", "intersection", "mixing", "hold")


@pytest.mark.parametrize("law", ["original", "exact", "mixing"])
@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(over=overrides, ticks=st.lists(tick, min_size=1, max_size=4))
def test_property_outputs_finite_and_bounded(law, over, ticks):
    p = params(law, **over)
    core = FollowerCore(p)
    t = 0.0
    for dt_, kw in ticks:
        t += dt_
        out = core.step(FollowerInputs(t=t, **kw), dt_)
        _check_output(out, p)
