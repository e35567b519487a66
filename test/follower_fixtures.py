"""The hand-calculation geometry and parameters shared by the FollowerCore tests
(test_follower_laws, test_follower_modes, test_follower_robustness, test_target_yaw); not a
test module.

The UAV at (0, 0, 7) over flat ground (range 7 m), the target plane
supposedInitialHeight = 3 m, so the UAV is h = 4 m above it. The formation is the ideal
triangle of side a = 6 m with this UAV facing the centre: the left neighbour at
(a sqrt(3)/2, +a/2), the right one at (a sqrt(3)/2, -a/2) in the heading frame
(x forward, y left), rotated by the yaw to world axes.

The parameters: config/thesis_<law>.yaml as printed (``params``), with the values the hand
calculations use: ALPHA = alpha, Q = expFiltConst, DT = 1 / rate; PP is the thesis
camera's principal point (57).

Also the source tree's folders for every test: CONFIG and SWEEPS (the research sweeps of
research/sweeps, not installed: read from the checkout, never through ``config_dir()``).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from formation_follower.core.camera.intrinsics import CameraIntrinsics
from formation_follower.core.follower import FollowerCore
from formation_follower.core.follower_io import FollowerInputs, NeighbourInput
from formation_follower.core.geometry import euler_to_matrix
from formation_follower.core.params.files import load_params_file

A = 6.0
H_UAV = 7.0
H_TGT = 3.0

CONFIG = Path(__file__).resolve().parents[1] / "config"
SWEEPS = CONFIG.parent / "research" / "sweeps"  # the research sweeps, not installed
DT = 0.04
ALPHA = 1.5
Q = 0.2
K = CameraIntrinsics.thesis_default()
PP = (K.cx, K.cy)  # principal point (57)


def params(law: str, **over):
    return load_params_file(CONFIG / f"thesis_{law}.yaml", overrides=over or None)  # as printed


def rot(x, y, a):
    c, s = math.cos(a), math.sin(a)
    return c * x - s * y, s * x + c * y


def ideal_neighbours(yaw=0.0, shift=(0.0, 0.0), left_scale=1.0):
    """Ideal triangle neighbours (world axes, relative to the UAV), optionally moved."""
    lx, ly = rot(A * math.sqrt(3) / 2 * left_scale, A / 2 * left_scale, yaw)
    rx, ry = rot(A * math.sqrt(3) / 2, -A / 2, yaw)
    return ((lx + shift[0], ly + shift[1], 0.0), (rx + shift[0], ry + shift[1], 0.0))


def inputs(t=0.0, yaw=0.0, pixel=None, nb=None, roll=0.0, pitch=0.0, pos=(0.0, 0.0, H_UAV),
           vel=None, nb_vel=(None, None)):
    left = right = None
    if nb is not None:
        left = NeighbourInput(rel=nb[0], predicted_velocity=nb_vel[0]) if nb[0] else None
        right = NeighbourInput(rel=nb[1], predicted_velocity=nb_vel[1]) if nb[1] else None
    return FollowerInputs(t=t, position=pos, roll=roll, pitch=pitch, yaw=yaw, pixel=pixel,
                          height=H_UAV, left=left, right=right, velocity=vel)


def pixel_of(core: FollowerCore, X_w, pos=(0.0, 0.0, H_UAV), roll=0.0, pitch=0.0, yaw=0.0,
             distort=False):
    """The pixel of world point ``X_w`` by CameraModel.project (the forward model)."""
    R = euler_to_matrix(roll, pitch, yaw)
    uv, front = core.camera.project(np.asarray(X_w, float), np.asarray(pos, float), R,
                                    distort=distort)
    assert front[0]
    u, v = (float(c) for c in uv[0])
    assert 0 <= u < 1280 and 0 <= v < 720, (u, v)
    return u, v
