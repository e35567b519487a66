"""The small sweep of the formation-sweep tests and its table computed run by run.

2 sizes x 2 laws x 2 seeds of the default scenario cut to 4 simulated seconds, with
camera noise so that the seed matters. :func:`reference_rows` runs every combination
with ``load_scenario`` + ``run_scenario`` directly (no sweep code), the independent
result the sweep's table must equal.
"""

from __future__ import annotations

import math
from pathlib import Path

from formation_follower.sim.analysis.metrics import METRIC_KEYS
from formation_follower.sim.scenario.load import load_scenario
from formation_follower.tools.formation_sim import run_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "config" / "scenarios" / "default.yaml"
SETS = ["duration=4", "camera.noise_px=1.0"]
SIZES = (3, 4)
FILES = ("exact.yaml", "mixing.yaml")
SEEDS = (0, 1)
GRID = [f"formation.size={','.join(map(str, SIZES))}", f"follower.file={','.join(FILES)}"]
#: Metrics that must be equal (the wall-time ones change from run to run).
COMPARED = tuple(k for k in METRIC_KEYS if k not in ("wall_time", "realtime_factor"))


def reference_rows(tmp: Path) -> dict[tuple, dict]:
    """(size, file, seed) -> metrics, each run on its own, in this process."""
    out = {}
    for n in SIZES:
        for f in FILES:
            for seed in SEEDS:
                sc = load_scenario(SCENARIO, [*SETS, f"formation.size={n}",
                                              f"follower.file={f}", f"seed={seed}"])
                metrics, _, _ = run_scenario(sc, tmp)
                out[(n, f, seed)] = metrics
    return out


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if a is None or (isinstance(a, float) and math.isnan(a)):
        return b is None or (isinstance(b, float) and math.isnan(b))
    return a == b


def assert_table_matches(df, ref: dict[tuple, dict]) -> None:
    """Every row of a sweep table is ok and equals the reference run's metrics exactly."""
    assert len(df) == len(ref)
    assert set(df["status"]) == {"ok"}, df[["status", "error"]]
    seen = set()
    for row in df.to_dict("records"):
        k = (int(row["formation.size"]), row["follower.file"], int(row["seed"]))
        seen.add(k)
        for key in COMPARED:
            if key == "rejected":
                got = {c[len("rejected."):]: int(v) for c, v in row.items()
                       if c.startswith("rejected.") and v}
                assert got == {k2: v for k2, v in ref[k]["rejected"].items() if v}, (k, key)
            else:
                assert _same(row[key], ref[k][key]), (k, key, row[key], ref[k][key])
    assert seen == set(ref)
