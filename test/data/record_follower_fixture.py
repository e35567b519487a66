"""Record the regression fixture of ``FollowerCore.step`` (test/test_follower_reference.py).

Run against the tree whose behaviour is the reference (the fixture in the repository was
made from commit 18138e5)::

    PYTHONPATH=/path/to/that/tree python test/data/record_follower_fixture.py

It wraps ``FollowerCore.step`` and records, for every recorded UAV, each call's inputs,
``dt`` and output in consecutive ticks (the step is stateful) while the lockstep simulation
runs the thesis scenarios and an N = 6 and an N = 12 variant of default.yaml; then it
replays random ticks of every law and option (``random_ticks``) through fresh cores. The
parameters of each core are stored as their full resolved mapping of thesis keys.

Encoding (test/data/follower_fixture.npz): ``inputs`` (K, 31) and ``outputs`` (K, 16)
float64 rows, NaN for None (every real input is finite); ``run`` (K,) the index of the
core a row belongs to (consecutive rows of one core are consecutive ticks); ``runs`` a
JSON list of ``{"name", "uav", "params"}``. Columns: see ``IN_COLS`` and ``OUT_COLS``.
"""

from __future__ import annotations

import json
import math
import random
import sys
from pathlib import Path

import numpy as np

from formation_follower.core.follower import FollowerCore
from formation_follower.core.geometry import rotate2

try:  # today's tree; commit 18138e5 (the fixture's source) had them in core.follower
    from formation_follower.core.follower_io import FollowerInputs, NeighbourInput
except ImportError:
    from formation_follower.core.follower import FollowerInputs, NeighbourInput

try:  # today's tree; commit 18138e5 (the fixture's source) had it in core.params
    from formation_follower.core.params.files import load_params_file
except ImportError:
    from formation_follower.core.params.follower_params import load_params_file

ROOT = Path(__file__).resolve().parents[2]
OUT = Path(__file__).resolve().parent / "follower_fixture.npz"
NAN = math.nan
IN_COLS = ("dt", "t", "x", "y", "z", "roll", "pitch", "yaw", "u", "v",
           "img_x", "img_y", "img_z", "img_roll", "img_pitch", "img_yaw", "height",
           "l_x", "l_y", "l_z", "l_vx", "l_vy", "r_x", "r_y", "r_z", "r_vx", "r_vy",
           "vx", "vy", "l_present", "r_present")
OUT_COLS = ("sx", "sy", "sz", "heading_change", "pvx", "pvy", "ex", "ey", "ez", "mode",
            "magnitude", "ix", "iy", "kind", "shape_bad", "zeta_l", "zeta_r")
MODES = ("target", "intersection", "mixing", "hold")
KINDS = ("none", "single", "intersection", "disjoint")
# (scenario file, --set overrides, recorded UAV indices or None for all, seconds recorded)
SCENARIOS = (
    ("fig11_original", (), None, 60.0),
    ("fig13_exact", (), None, 60.0),
    ("fig37_mixing", (), None, 60.0),
    ("fig14_mixing_slope", (), None, 60.0),
    ("default", ("formation.size=6",), (0, 1, 3), 60.0),
    ("default", ("formation.size=12",), (0, 5, 11), 60.0),
)


def _opt(x, n: int) -> list[float]:
    return [NAN] * n if x is None else [float(c) for c in x]


def encode_input(inp: FollowerInputs, dt: float | None) -> list[float]:
    """One row of ``IN_COLS``."""
    pose = inp.pixel_pose
    row = [NAN if dt is None else float(dt), float(inp.t), *_opt(inp.position, 3),
           float(inp.roll), float(inp.pitch), float(inp.yaw), *_opt(inp.pixel, 2),
           *(_opt(None, 6) if pose is None else _opt(pose[0], 3) + _opt(pose[1], 3)),
           NAN if inp.height is None else float(inp.height)]
    for nb in (inp.left, inp.right):
        row += _opt(None if nb is None else nb.rel, 3)
        row += _opt(None if nb is None else nb.predicted_velocity, 2)
    row += _opt(inp.velocity, 2)
    row += [float(inp.left is not None), float(inp.right is not None)]
    return row


def encode_output(o) -> list[float]:
    """One row of ``OUT_COLS``."""
    return [*_opt(o.setpoint, 3), float(o.heading_change), *_opt(o.predicted_velocity, 2),
            *_opt(o.target_estimate, 3), float(MODES.index(o.mode)),
            NAN if o.magnitude is None else float(o.magnitude), *_opt(o.intersection, 2),
            float(KINDS.index(o.intersection_kind)), float(o.shape_bad),
            NAN if o.zeta[0] is None else float(o.zeta[0]),
            NAN if o.zeta[1] is None else float(o.zeta[1])]


# -- random ticks of every law and option (the former bitwise test's generator) ----------
OPTIONS = {
    "idealTarget": ("optical_axis", "formation_centre"),
    "yawRule": ("neighbours_midpoint", "formation_centre", "target"),
    "intersectionRule": ("naive", "original"),
    "usePositionPrediction": (False, True),
    "useTargetKalman": (False, True),
    "useNeighboursKalman": (False, True),
    "useCorrectedTarget": (False, True),
    "undistortTarget": (False, True),
    "useLASER": (True, False),
    "noDoZone": (0.0, 0.3),
    "safetyDistance": (2.0, 0.0, 5.0),
    "maxSetpoint": (5.0, 0.5),
    "maxVelocity": (100.0, 0.3),
    "distanceThreshold": (2.0, 0.2),
    "formationShapeWeight": (0.0, 0.5, -0.7),
}


def _config(rng: random.Random) -> dict:
    over = {k: rng.choice(v) for k, v in OPTIONS.items()}
    if rng.random() < 0.2:
        over.update(geofenceMinX=-3.0, geofenceMaxX=3.0, geofenceMinY=-2.0, geofenceMaxY=2.0)
    return over


def _neighbour(rng: random.Random, side: float, yaw: float) -> NeighbourInput | None:
    r = rng.random()
    if r < 0.1:
        return None
    a = 6.0 * (rng.uniform(0.2, 3.0) if r < 0.2 else rng.uniform(0.8, 1.2))
    x, y = rotate2(a * math.sqrt(3) / 2, side * a / 2, yaw)
    v = None if rng.random() < 0.3 else (rng.uniform(-2, 2), rng.uniform(-2, 2))
    return NeighbourInput(rel=(x + rng.gauss(0, 0.5), y + rng.gauss(0, 0.5), rng.gauss(0, 0.3)),
                          predicted_velocity=v)


def random_ticks(rng: random.Random, n: int):
    """``n`` random inputs: neighbours and detections come and go, time sometimes jumps back."""
    t, pos, yaw = 0.0, [0.0, 0.0, 7.0], 0.0
    for _ in range(n):
        t = t + 0.04 if rng.random() > 0.01 else max(0.0, t - 1.0)
        pos = [pos[0] + rng.gauss(0, 0.05), pos[1] + rng.gauss(0, 0.05), 7.0 + rng.gauss(0, 0.1)]
        yaw += rng.gauss(0, 0.05)
        left, right = _neighbour(rng, 1.0, yaw), _neighbour(rng, -1.0, yaw)
        if rng.random() < 0.03 and left is not None and right is not None:
            right = NeighbourInput(rel=left.rel, predicted_velocity=right.predicted_velocity)
        pixel = None if rng.random() < 0.2 else (rng.uniform(0, 1279), rng.uniform(0, 719))
        pose = None
        if pixel is not None and rng.random() < 0.5:
            pose = ((pos[0] - 0.02, pos[1], pos[2]), (rng.gauss(0, 0.05), rng.gauss(0, 0.05), yaw))
        yield FollowerInputs(
            t=t, position=tuple(pos), roll=rng.gauss(0, 0.05), pitch=rng.gauss(0, 0.05), yaw=yaw,
            pixel=pixel, pixel_pose=pose,
            height=None if rng.random() < 0.1 else pos[2] + rng.gauss(0, 0.05),
            left=left, right=right,
            velocity=None if rng.random() < 0.1 else (rng.gauss(0, 1), rng.gauss(0, 1)))


def main() -> int:
    from formation_follower.core.camera.intrinsics import CameraIntrinsics
    from formation_follower.runners.lockstep import LockstepSim
    from formation_follower.sim.scenario.load import load_scenario
    from formation_follower.sim.scenario.world import build_world

    runs: list[dict] = []
    inputs: list[list[float]] = []
    outputs: list[list[float]] = []
    owner: list[int] = []
    thesis = CameraIntrinsics.thesis_default()
    original_step = FollowerCore.step
    current: dict = {}

    def recording_step(self, inp, dt=None):
        out = original_step(self, inp, dt)
        key = id(self)
        if key in current:
            k, end = current[key]
            if inp.t <= end:
                inputs.append(encode_input(inp, dt))
                outputs.append(encode_output(out))
                owner.append(k)
        return out

    FollowerCore.step = recording_step
    try:
        for name, sets, uavs, seconds in SCENARIOS:
            scenario = load_scenario(ROOT / "config" / "scenarios" / f"{name}.yaml", sets)
            sim = LockstepSim(build_world(scenario))
            current.clear()
            for a in sim.agents:
                if uavs is None or a.index in uavs:
                    assert a.core.camera.intrinsics == thesis, name
                    current[id(a.core)] = (len(runs), seconds)
                    runs.append({"name": " ".join((name, *sets)), "uav": a.index,
                                 "params": dict(a.core.params.values)})
            sim.run()
            print(f"{name} {' '.join(sets)}: {len(inputs)} rows", file=sys.stderr)
        for law in ("original", "exact", "mixing"):
            for seed in range(6):
                rng = random.Random(1000 * seed + len(law))
                params = load_params_file(ROOT / "config" / f"{law}.yaml",
                                          overrides=_config(rng))
                core = FollowerCore(params)
                current.clear()
                current[id(core)] = (len(runs), math.inf)
                runs.append({"name": f"random {law} {seed}", "uav": 0,
                             "params": dict(params.values)})
                for inp in random_ticks(rng, 250):
                    core.step(inp)
    finally:
        FollowerCore.step = original_step
    np.savez_compressed(OUT, inputs=np.array(inputs, dtype=np.float64),
                        outputs=np.array(outputs, dtype=np.float64),
                        run=np.array(owner, dtype=np.int32),
                        runs=np.array(json.dumps(runs)),
                        in_cols=np.array(json.dumps(IN_COLS)),
                        out_cols=np.array(json.dumps(OUT_COLS)))
    print(f"{OUT}: {len(inputs)} rows, {OUT.stat().st_size / 1e6:.2f} MB", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
