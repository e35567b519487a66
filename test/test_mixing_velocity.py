"""The shipped mixing law's bounded velocity (config/mixing.yaml, maxVelocity 4 m/s).

The mixing law uses its agreed velocity v of (10)-(13) only for the candidate point
x_c = v dt of (23), which picks one of the two intersections (24). Hand geometry: the
UAV at the back of a hexagon (side 6 m), at the origin facing +x, with its neighbours
at (3, +-3 sqrt 3): the circles of radius 6 m about them meet at the UAV's own spot
(0, 0) and at (6, 0), on the target's side. A target that drives away in surges makes
the thrust grow again and again, and (10) adds to v each time (nothing takes it away):
with the printed bound (100 m/s) x_c = v dt grows past 3 m, the middle of the two points
(v > 75 m/s), and (24) switches to (6, 0) (docs/research/acceptance.md: the UAV dived into the
ring); with the shipped 4 m/s x_c stays under 0.16 m and the intersection is (0, 0).
"""

import math
from pathlib import Path

import numpy as np
import pytest

from formation_follower.core.follower import FollowerCore
from formation_follower.core.follower_io import FollowerInputs, NeighbourInput
from formation_follower.core.geometry import euler_to_matrix
from formation_follower.core.params.files import load_params_file

CONFIG = Path(__file__).resolve().parents[1] / "config"
S3 = 3.0 * math.sqrt(3.0)
H_UAV, H_TGT, DT = 7.0, 3.0, 0.04
OMEGA = 2.0 * math.pi  # rad/s


def run(**over) -> list:
    """250 ticks (10 s): the target drives away along +x (0.8 +- 0.4 m/s), the UAV follows its
    setpoint at 1 m/s per metre (as the tracker, TRACKER_GAIN of core/avoidance/voronoi.py) and
    its neighbours keep their places relative to it (the ring translates)."""
    p = load_params_file(CONFIG / "mixing.yaml", overrides={  # without the feed-forward
        "formationSize": 6, "feed_forward": {"enabled": False}, **over})
    core = FollowerCore(p)
    rot = euler_to_matrix(0.0, 0.0, 0.0)
    left = NeighbourInput(rel=(3.0, S3, 0.0), predicted_velocity=None)
    right = NeighbourInput(rel=(3.0, -S3, 0.0), predicted_velocity=None)
    outs, x = [], 0.0
    for k in range(250):
        t = k * DT  # the target surges (0.8 +- 0.4 m/s): the thrust grows and shrinks
        target = np.array([7.0 + 0.8 * t + 0.4 / OMEGA * (1.0 - math.cos(OMEGA * t)), 0.0,
                           H_TGT])
        uv, front = core.camera.project(target, np.array([x, 0.0, H_UAV]), rot)
        assert front[0]
        u, v = (float(c) for c in uv[0])
        assert 0 <= u < 1280 and 0 <= v < 720, (k, u, v)  # seen all along
        outs.append(core.step(FollowerInputs(
            t=k * DT, position=(x, 0.0, H_UAV), roll=0.0, pitch=0.0, yaw=0.0, pixel=(u, v),
            height=H_UAV, left=left, right=right, velocity=(outs[-1].setpoint[0], 0.0)
            if outs else (0.0, 0.0))))
        x += outs[-1].setpoint[0] * DT
    return outs


def test_the_shipped_bound_keeps_the_intersection_at_the_uav():
    assert load_params_file(CONFIG / "mixing.yaml").maxVelocity == 4.0
    for o in run():
        assert o.intersection_kind == "intersection"
        assert o.intersection == pytest.approx((0.0, 0.0), abs=1e-9)
        assert math.hypot(*o.predicted_velocity) <= 4.0 + 1e-12


def test_the_printed_bound_winds_up_and_switches_to_the_inner_intersection():
    outs = run(maxVelocity=100.0)
    inner = [k for k, o in enumerate(outs) if o.intersection == pytest.approx((6.0, 0.0))]
    assert inner and outs[inner[0] - 1].intersection == pytest.approx((0.0, 0.0), abs=1e-9)
    # no neighbour shares a velocity here: the agreed v is the UAV's own (13)
    assert outs[inner[0]].predicted_velocity[0] * DT > 3.0  # x_c past the middle
    assert outs[inner[0] - 1].predicted_velocity[0] * DT <= 3.0
