"""The speed envelope: for each law and N, the highest target speed at which the goals hold.

For each shipped law, formation size N, path (a straight line, the 25 m circle) and
constraint set, the target flies at ascending speeds (lockstep, ``default.yaml`` with its
acceleration-limited starts, the altitude that puts the target at the principal point of
the even ring, ``core/camera/ring_altitude.py``). A run passes the goals when no pair came
closer than 2 m, the bearing gap at the end is at most 1.5 x 360 / N and every camera saw
the target for at least 90 % of the run; the envelope is the highest speed up to which
every run passed. Prints the table (and each run's numbers), writes them to
``OUT/speed_envelope.json`` and plots visibility and gap against speed, a line per law,
a panel per (N, path, set) into ``OUT/speed_envelope.png``.

    nice -n 10 python benchmarks/bench_speed.py [--sizes 3 6 12] [--laws original exact
        mixing] [--paths straight circle] [--sets fast medium] [--jobs 1] [--out DIR]

Counts, not timings: the result does not depend on the machine's load.
"""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from formation_follower.core.camera.intrinsics import CameraIntrinsics
from formation_follower.core.camera.model import CameraModel
from formation_follower.core.camera.ring_altitude import ring_altitude
from formation_follower.core.follower import default_camera
from formation_follower.core.params.files import load_params_file
from formation_follower.paths import config_dir
from formation_follower.runners.lockstep import LockstepSim
from formation_follower.sim.analysis.metrics import compute_metrics
from formation_follower.sim.scenario.load import load_scenario
from formation_follower.sim.scenario.world import build_world

LAWS = ("original", "exact", "mixing")
#: speeds flown per constraint set, m/s (up to its speed limit)
SPEEDS = {"fast": (2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0), "medium": (1.0, 2.0, 3.0, 4.0)}
RADIUS = 25.0  # m, the circle's
SIDE, TARGET_HEIGHT, DURATION = 6.0, 3.0, 40.0
MIN_SEPARATION, VISIBLE = 2.0, 0.9  # m, fraction of the run


def altitude(size: int) -> float:
    """The flight altitude (m) that puts the target at the principal point of the even ring
    of ``size`` UAVs, side 6 m, with the shipped camera mount."""
    params = load_params_file(config_dir() / "mixing.yaml")
    camera = CameraModel(CameraIntrinsics.thesis_default(), default_camera(params).mount)
    return ring_altitude(camera, size, SIDE, TARGET_HEIGHT)


def path_sets(path: str, speed: float) -> list[str]:
    """The scenario keys of a path at ``speed`` (m/s): a line long enough, or the circle."""
    if path == "straight":
        length = speed * DURATION + 50.0
        return [f"target.path.points=[[0.0, 0.0], [{length}, 0.0]]", "target.path.pauses=[]",
                f"target.path.speed={speed}"]
    return ["target.path.type=circle",
            f"target.path.circle={{center: [-{RADIUS}, 0.0], radius: {RADIUS}, speed: {speed}}}"]


def run(case: tuple[str, int, str, str, float]) -> dict:
    """One run's metrics and whether it passed the goals."""
    law, size, path, cset, speed = case
    sets = [f"formation.size={size}", f"formation.altitude={altitude(size):.3f}",
            f"follower.file={law}.yaml", f"tracker.constraints={cset}",
            f"duration={DURATION}", *path_sets(path, speed)]
    world = build_world(load_scenario(config_dir() / "scenarios" / "default.yaml", sets))
    m = compute_metrics(LockstepSim(world).run(), constraints=world.constraints)
    gap_limit = 1.5 * 360.0 / size
    passed = (m["min_separation"] is not None and m["min_separation"] >= MIN_SEPARATION
              and m["bearing_gap_max"] <= gap_limit and m["target_visible_all"] >= VISIBLE)
    keys = ("min_separation", "bearing_gap_max", "target_visible_all", "target_visible_any",
            "target_speed_max", "v_lim", "v_lim_fraction")
    return {"law": law, "size": size, "path": path, "set": cset, "speed": speed,
            "passed": bool(passed), "gap_limit": gap_limit, **{k: m.get(k) for k in keys}}


def envelope(runs: list[dict]) -> dict[tuple, float]:
    """(law, size, path, set) -> the highest speed up to which every run passed (0: none)."""
    out: dict[tuple, float] = {}
    failed: set[tuple] = set()
    for r in sorted(runs, key=lambda r: r["speed"]):
        key = (r["law"], r["size"], r["path"], r["set"])
        out.setdefault(key, 0.0)
        if not r["passed"]:
            failed.add(key)
        elif key not in failed:
            out[key] = r["speed"]
    return out


def table(runs: list[dict]) -> str:
    """The envelope as text: one row per (N, path, set), a column per law, with v_lim."""
    env = envelope(runs)
    v_lim = {(r["size"], r["path"], r["set"]): r["v_lim"] for r in runs}
    laws = sorted({r["law"] for r in runs}, key=LAWS.index)
    lines = ["N  path      set     v_lim  " + "  ".join(f"{law:>14s}" for law in laws)]
    for size, path, cset in sorted(v_lim):
        cells = []
        for law in laws:
            s = env.get((law, size, path, cset))
            lim = v_lim[(size, path, cset)]
            cells.append("             -" if s is None else
                         f"{s:4.1f} ({s / lim:4.0%})".rjust(14))
        lines.append(f"{size:<2d} {path:9s} {cset:7s} {v_lim[(size, path, cset)]:5.2f}  "
                     + "  ".join(cells))
    return "\n".join(lines)


def plot(runs: list[dict], out: Path) -> Path:
    """Visibility and gap against speed, a line per law, a column per (N, path, set)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = sorted({(r["size"], r["path"], r["set"]) for r in runs})
    fig, axes = plt.subplots(2, len(panels), figsize=(2.6 * len(panels), 5.0), squeeze=False,
                             sharey="row")
    for j, (size, path, cset) in enumerate(panels):
        for law in LAWS:
            rs = sorted((r for r in runs if (r["size"], r["path"], r["set"], r["law"]) ==
                         (size, path, cset, law)), key=lambda r: r["speed"])
            if not rs:
                continue
            x = [r["speed"] for r in rs]
            axes[0][j].plot(x, [r["target_visible_all"] for r in rs], marker="o", label=law)
            axes[1][j].plot(x, [r["bearing_gap_max"] / r["gap_limit"] for r in rs],
                            marker="o", label=law)
        axes[0][j].axhline(VISIBLE, color="grey", lw=0.8, ls="--")
        axes[1][j].axhline(1.0, color="grey", lw=0.8, ls="--")
        axes[0][j].set_title(f"N = {size}, {path}, {cset}", fontsize=9)
        axes[1][j].set_xlabel("target speed [m/s]")
    axes[0][0].set_ylabel("every camera sees it")
    axes[1][0].set_ylabel("gap / (1.5 x 360 / N)")
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    path = out / "speed_envelope.png"
    fig.savefig(path, dpi=110)
    return path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[3, 6, 12])
    ap.add_argument("--laws", nargs="+", default=list(LAWS), choices=LAWS)
    ap.add_argument("--paths", nargs="+", default=["straight", "circle"],
                    choices=["straight", "circle"])
    ap.add_argument("--sets", nargs="+", default=["fast", "medium"], choices=list(SPEEDS))
    ap.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    ap.add_argument("--out", type=Path, default=Path("benchmarks/out"))
    args = ap.parse_args(argv)
    cases = [(law, n, path, cset, s) for n in args.sizes for path in args.paths
             for cset in args.sets for law in args.laws for s in SPEEDS[cset]]
    print(f"{len(cases)} lockstep runs of {DURATION:g} s", file=sys.stderr)
    with ProcessPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        runs = list(pool.map(run, cases))
    for r in runs:
        print(f"{r['law']:8s} N={r['size']:<2d} {r['path']:8s} {r['set']:6s} "
              f"{r['speed']:4.1f} m/s  sep {r['min_separation']:5.2f}  gap "
              f"{r['bearing_gap_max']:5.1f} (<= {r['gap_limit']:.0f})  all "
              f"{r['target_visible_all']:.3f}  {'ok' if r['passed'] else 'FAIL'}")
    print(table(runs))
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "speed_envelope.json").write_text(json.dumps(runs, indent=1) + "\n")
    print(f"plot: {plot(runs, args.out)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
