"""Regression test of ``FollowerCore.step`` against outputs recorded from commit 18138e5.

test/data/follower_fixture.npz holds, for the thesis scenarios (original fig11, exact
fig13, mixing fig37, mixing with slope correction fig14), an N = 6 and an N = 12 run of
default.yaml, and random ticks of every law and option, each recorded core's parameters
and every ``step`` input, ``dt`` and output in consecutive ticks
(test/data/record_follower_fixture.py re-makes it). Replaying the inputs through today's
``FollowerCore`` must give the same outputs to 1e-12 (and the same modes, intersection
kinds, shape flags and the same None-ness of every optional field).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from formation_follower.core.follower import FollowerCore
from formation_follower.core.follower_io import FollowerInputs, NeighbourInput
from formation_follower.core.params.follower_params import make_params

FIXTURE = Path(__file__).resolve().parent / "data" / "follower_fixture.npz"
MODES = ("target", "intersection", "mixing", "hold")
KINDS = ("none", "single", "intersection", "disjoint")
TOL = 1e-12


def _load():
    with np.load(FIXTURE) as z:
        return (z["inputs"], z["outputs"], z["run"], json.loads(str(z["runs"])),
                json.loads(str(z["in_cols"])), json.loads(str(z["out_cols"])))


INPUTS, OUTPUTS, RUN, RUNS, IN_COLS, OUT_COLS = _load()


def _opt(row, cols: list[str]):
    vals = [float(row[IN_COLS.index(c)]) for c in cols]
    return None if math.isnan(vals[0]) else tuple(vals)


def _neighbour(row, side: str) -> NeighbourInput | None:
    if row[IN_COLS.index(f"{side}_present")] == 0.0:
        return None
    return NeighbourInput(rel=_opt(row, [f"{side}_x", f"{side}_y", f"{side}_z"]),
                          predicted_velocity=_opt(row, [f"{side}_vx", f"{side}_vy"]))


def decode_input(row) -> tuple[FollowerInputs, float | None]:
    """A fixture row back into (FollowerInputs, dt)."""
    col = {c: float(row[i]) for i, c in enumerate(IN_COLS)}
    img = _opt(row, ["img_x", "img_y", "img_z"])
    pose = None if img is None else (img, _opt(row, ["img_roll", "img_pitch", "img_yaw"]))
    inp = FollowerInputs(
        t=col["t"], position=_opt(row, ["x", "y", "z"]), roll=col["roll"], pitch=col["pitch"],
        yaw=col["yaw"], pixel=_opt(row, ["u", "v"]), pixel_pose=pose,
        height=None if math.isnan(col["height"]) else col["height"],
        left=_neighbour(row, "l"), right=_neighbour(row, "r"), velocity=_opt(row, ["vx", "vy"]))
    return inp, None if math.isnan(col["dt"]) else col["dt"]


def encode_output(o) -> list[float]:
    """An output as a row of ``OUT_COLS`` (NaN for None)."""
    def opt(x, n):
        return [math.nan] * n if x is None else list(x)
    return [*o.setpoint, o.heading_change, *opt(o.predicted_velocity, 2),
            *opt(o.target_estimate, 3), MODES.index(o.mode),
            math.nan if o.magnitude is None else o.magnitude, *opt(o.intersection, 2),
            KINDS.index(o.intersection_kind), float(o.shape_bad),
            *(math.nan if z is None else z for z in o.zeta)]


def test_fixture_covers_every_law_and_the_formation_sizes():
    names = {r["name"] for r in RUNS}
    assert {"fig11_original", "fig13_exact", "fig37_mixing", "fig14_mixing_slope",
            "default formation.size=6", "default formation.size=12"} <= names
    assert {r["params"]["algorithm"] for r in RUNS} == {"original", "exact", "mixing"}
    assert any(r["params"]["useCorrectedTarget"] for r in RUNS)
    assert {r["params"]["formationSize"] for r in RUNS} >= {3, 6, 12}
    # every mode and intersection kind occurs in the recorded outputs
    assert set(OUTPUTS[:, OUT_COLS.index("mode")].astype(int)) == set(range(len(MODES)))
    assert set(OUTPUTS[:, OUT_COLS.index("kind")].astype(int)) == set(range(len(KINDS)))


@pytest.mark.parametrize("k", range(len(RUNS)), ids=[f"{r['name']}-uav{r['uav']}" for r in RUNS])
def test_replayed_step_equals_the_recorded_one(k):
    run = RUNS[k]
    core = FollowerCore(make_params(run["params"], where=run["name"]))
    rows = np.flatnonzero(RUN == k)
    assert rows.size > 200
    got = np.array([encode_output(core.step(*decode_input(INPUTS[i]))) for i in rows])
    want = OUTPUTS[rows]
    assert np.array_equal(np.isnan(got), np.isnan(want)), run["name"]
    for c in ("mode", "kind", "shape_bad"):
        j = OUT_COLS.index(c)
        bad = np.flatnonzero(got[:, j] != want[:, j])
        assert bad.size == 0, (run["name"], c, int(rows[bad[0]]) if bad.size else None)
    err = np.abs(np.nan_to_num(got) - np.nan_to_num(want))
    worst = np.unravel_index(np.argmax(err), err.shape)
    assert err.max() <= TOL * max(1.0, abs(want[worst])), (
        run["name"], OUT_COLS[worst[1]], int(rows[worst[0]]), err.max())
