#!/usr/bin/env python3
"""The lockstep simulator's cost against N, side by side with an older commit in one run.

Each tree runs its own ``config/scenarios/default.yaml`` with ``formation.size=N`` (the
thesis run, mixing law, 60 s) in a fresh child process of the same interpreter; the two
trees take turns, N by N, ``--repeat`` times, so that the load of a shared machine falls
on both alike. A run's cost is the CPU time of ``LockstepSim.run`` in its process (the
models' build apart); the table gives the lowest of the repetitions, the ratio to the
reference tree, cost(N) / cost(12) (linear growth would be N / 12) and the real-time
factor (simulated / wall seconds, which the load of other jobs lowers).

``--calls`` counts the Python function calls of each run instead (cProfile: does not
depend on the load; slower). ``--callgrind`` counts the instructions of the process
(valgrind; much slower: use short ``--duration`` and few sizes).

Usage::

    python benchmarks/bench_cost.py [--sizes 3,6,12,24,48,96] [--repeat 3]
        [--duration 60] [--ref 18138e5 | --ref-root DIR] [--calls | --callgrind]
        [--scenario FILE] [--plot FILE.png] [--json FILE]
    python benchmarks/bench_cost.py --multiprocess 3 --duration 20 [--repeat 2]

``--tree-scenario NAME`` runs each tree's ``config/scenarios/NAME`` instead of
``default.yaml`` (a thesis figure, the same file in both trees).
``--ref`` is a commit of this repository (unpacked with ``git archive`` into a temporary
folder); ``--ref-root`` a checkout. ``--scenario`` runs one scenario file of this tree
(e.g. ``config/scenarios/airspace_8x12.yaml``) instead of the sizes, this tree only.
``--multiprocess N`` runs ``formation-launch`` of each tree (N UAVs, one process each, in
real time) and compares their CPU per UAV process (percent of a core over the run): every
run with its load, each turn's ratio, the lowest of each tree and the turns' median ratio;
``--ref-root`` may be given several times then (``ref1``, ``ref2``, ... in that order).
"""

from __future__ import annotations

import argparse
import json
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from benchutil import ROOT, fmt, load, load_text, md_table, stamp, write_json  # noqa: E402

#: What a child runs: one lockstep run of a tree (either package layout), its cost as JSON.
CHILD = r"""
import json, sys, time
root, scenario, sets, how = sys.argv[1], sys.argv[2], json.loads(sys.argv[3]), sys.argv[4]
sys.path.insert(0, root)
try:
    from formation_follower.runners.lockstep import LockstepSim
    from formation_follower.sim.scenario.load import load_scenario
    from formation_follower.sim.scenario.world import build_world
    sim = LockstepSim(build_world(load_scenario(scenario, sets)))
except ImportError:  # the layout before the house move
    from formation_follower.sim.lockstep import LockstepSim
    from formation_follower.sim.scenario import load_scenario
    sim = LockstepSim(load_scenario(scenario, sets))
out = {}
if how == "calls":
    import cProfile, pstats
    prof = cProfile.Profile()
    prof.enable(); sim.run(); prof.disable()
    out["calls"] = pstats.Stats(prof).total_calls
else:
    c0, w0 = time.process_time(), time.perf_counter()
    sim.run()
    out["cpu"], out["wall"] = time.process_time() - c0, time.perf_counter() - w0
print("BENCH " + json.dumps(out))
"""


def unpack(commit: str, into: Path) -> Path:
    """The tree of ``commit`` of this repository, unpacked into ``into``."""
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", commit],
                             capture_output=True, check=True).stdout
    subprocess.run(["tar", "-x", "-C", str(into)], input=archive, check=True)
    return into


def run_child(root: Path, scenario: Path, sets: list[str], how: str) -> dict:
    """One run in a child process; ``how``: ``time``, ``calls`` or ``callgrind``."""
    cmd = [sys.executable, "-c", CHILD, str(root), str(scenario), json.dumps(sets),
           "calls" if how == "calls" else "time"]
    if how == "callgrind":
        cmd = ["valgrind", "--tool=callgrind", "--trace-children=yes",
               "--callgrind-out-file=/dev/null", *cmd]
    env = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
           "PATH": "/usr/bin:/bin", "HOME": str(Path.home())}
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=root, env=env, check=False)
    found = re.search(r"^BENCH (.*)$", proc.stdout, re.M)
    if found is None:
        raise RuntimeError(f"{root} N run failed:\n{proc.stderr[-2000:]}")
    out = json.loads(found.group(1))
    if how == "callgrind":
        ir = re.findall(r"Collected : (\d+)", proc.stderr)
        out["instructions"] = int(ir[-1])
    return out


def multiprocess_cpu(root: Path, n: int, duration: float, domain: int, out: Path) -> float:
    """CPU per UAV process of one ``formation-launch`` run of a tree (percent of a core over
    the run window, the mean over the UAV processes)."""
    env = {"OMP_NUM_THREADS": "1", "PATH": "/usr/bin:/bin", "HOME": str(Path.home()),
           "PYTHONPATH": str(root), "ROS_DOMAIN_ID": str(domain),
           "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "RMW_IMPLEMENTATION": "rmw_fastrtps_cpp"}
    cmd = [sys.executable, "-m", "formation_follower.tools.launch",
           str(root / "config" / "scenarios" / "default.yaml"), "--out", str(out), "--no-plots",
           "--set", f"formation.size={n}", "--set", f"duration={duration}"]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=root, env=env, check=False)
    doc = out / "metrics.json"
    if not doc.exists():
        raise RuntimeError(f"{root} multiprocess run failed:\n{proc.stderr[-2000:]}")
    procs = json.loads(doc.read_text())["run"]["processes"]
    cpu = [p["run_cpu_percent"] for name, p in procs.items() if name.startswith("uav")]
    return sum(cpu) / len(cpu)


def measure_multiprocess(trees: dict[str, Path], n: int, duration: float, repeat: int,
                         domain: int, tmp: Path) -> dict:
    """CPU per UAV process of each tree over ``repeat`` turns; prints every run with the
    load before and after it, each turn's ratio of the first tree to the last (the two ran
    minutes apart: a shared machine's load falls on both alike only within a turn; with
    several reference trees, the first to each of the others; each turn starts with the
    next tree), and the lowest of each tree with the median of the turns' ratios."""
    names = list(trees)
    got: dict[str, list[float]] = {name: [] for name in names}
    loads: dict[str, list[list[float]]] = {name: [] for name in names}
    pairs: dict[str, list[float]] = {ref: [] for ref in names[1:]}
    for rep in range(repeat):
        # each turn starts with the next tree: a load that rises or falls over a turn
        # does not always fall on the same one
        turn = names[rep % len(names):] + names[:rep % len(names)]
        for name in turn:
            root = trees[name]
            before = load()
            got[name].append(multiprocess_cpu(root, n, duration, domain,
                                              tmp / f"mp_{name}_{rep}"))
            after = load()
            loads[name].append([before["load1"], after["load1"]])
            print(f"  rep {rep + 1} {name}: {got[name][-1]:.1f} % per UAV process "
                  f"({load_text(before, after)})", flush=True)
        for ref, ratios in pairs.items():
            ratios.append(got[names[0]][-1] / got[ref][-1])
            print(f"  rep {rep + 1} {names[0]} / {ref}: {ratios[-1]:.2f}", flush=True)
    best = {name: min(v) for name, v in got.items()}
    print(md_table(["tree", "lowest CPU per UAV process, %", "ratio"],
                   [[name, fmt(best[name], 1), fmt(best[name] / best[names[-1]])]
                    for name in names]))
    for ref, ratios in pairs.items():
        print(f"{names[0]} / {ref}: pairs {', '.join(f'{r:.2f}' for r in ratios)}; median "
              f"{statistics.median(ratios):.2f}, lowest-of ratio "
              f"{best[names[0]] / best[ref]:.2f}")
    return {"cpu_percent": got, "load1": loads, "pair_ratios": pairs}


def cost_key(how: str) -> str:
    return {"time": "cpu", "calls": "calls", "callgrind": "instructions"}[how]


def measure(trees: dict[str, Path], sizes: list[int], duration: float, repeat: int,
            how: str, scenario: str = "default.yaml") -> list[dict]:
    """The lowest cost of each tree and N over ``repeat`` turns, each tree running its own
    ``config/scenarios/<scenario>``."""
    key = cost_key(how)
    best: dict[tuple[str, int], dict] = {}
    for rep in range(repeat):
        for n in sizes:
            for name, root in trees.items():
                before = load()
                got = run_child(root, root / "config" / "scenarios" / scenario,
                                [f"formation.size={n}", f"duration={duration}"], how)
                print(f"  rep {rep + 1} N={n:3d} {name:5s} {key} {got[key]:.4g}  "
                      f"({load_text(before)})", flush=True)
                old = best.get((name, n))
                if old is None or got[key] < old[key]:
                    best[(name, n)] = got
    rows = []
    for n in sizes:
        row: dict = {"N": n}
        for name in trees:
            row[name] = best[(name, n)]
        rows.append(row)
    return rows


def table(rows: list[dict], names: list[str], how: str, duration: float) -> str:
    key = cost_key(how)
    base = {name: next((r[name][key] for r in rows if r["N"] == 12), None) for name in names}
    header = ["N"] + [f"{n} {key}" for n in names]
    if len(names) == 2:
        header.append(f"{names[0]} / {names[1]}")
    header += [f"{n} cost(N)/cost(12)" for n in names]
    if how == "time":
        header += [f"{n} x real time" for n in names]
    out = []
    for r in rows:
        cells = [r["N"]] + [fmt(r[n][key], 3 if how == "time" else 0) for n in names]
        if len(names) == 2:
            cells.append(fmt(r[names[0]][key] / r[names[1]][key]))
        cells += [fmt(r[n][key] / base[n]) if base[n] else "-" for n in names]
        if how == "time":
            cells += [fmt(duration / r[n]["wall"], 1) for n in names]
        out.append(cells)
    return md_table(header, out)


def plot(rows: list[dict], names: list[str], how: str, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    key = cost_key(how)
    fig, ax = plt.subplots(figsize=(6.0, 4.2))
    ns = [r["N"] for r in rows]
    for name in names:
        ax.loglog(ns, [r[name][key] for r in rows], "o-", label=name)
    ref = next((r[names[0]][key] for r in rows if r["N"] == 12), rows[0][names[0]][key])
    ax.loglog(ns, [ref * n / 12 for n in ns], ":", color="grey", label="linear in N")
    ax.set_xlabel("N (UAVs)")
    ax.set_ylabel({"cpu": "CPU s per run", "calls": "Python calls per run",
                   "instructions": "instructions per run"}[key])
    ax.set_title("lockstep cost, default.yaml, formation.size=N")
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="3,6,12,24,48,96")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--ref", default="18138e5", help="commit to compare with ('' for none)")
    ap.add_argument("--ref-root", type=Path, action="append",
                    help="a checkout to compare with instead (with --multiprocess "
                         "repeatable: every tree takes its turn)")
    how = ap.add_mutually_exclusive_group()
    how.add_argument("--calls", action="store_true", help="count Python calls (cProfile)")
    how.add_argument("--callgrind", action="store_true", help="count instructions (valgrind)")
    ap.add_argument("--scenario", type=Path, help="one scenario of this tree instead")
    ap.add_argument("--tree-scenario", default="default.yaml", metavar="NAME",
                    help="the file of each tree's config/scenarios the sizes run "
                         "(default.yaml; e.g. fig37_mixing.yaml, the same in both trees)")
    ap.add_argument("--multiprocess", type=int, metavar="N",
                    help="CPU per UAV process of formation-launch runs of N UAVs instead")
    ap.add_argument("--domain-id", type=int, default=17, help="for --multiprocess")
    ap.add_argument("--plot", type=Path)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    mode = "calls" if args.calls else "callgrind" if args.callgrind else "time"
    print(f"bench_cost {stamp()}, {load_text(load())}, {mode}")
    if args.scenario is not None:
        best = None
        for _ in range(args.repeat):
            got = run_child(ROOT, args.scenario.resolve(), [], mode)
            if best is None or got[cost_key(mode)] < best[cost_key(mode)]:
                best = got
        print(json.dumps(best))
        write_json(args.json, best)
        return 0
    sizes = [int(s) for s in args.sizes.split(",")]
    with tempfile.TemporaryDirectory(prefix="bench_cost_") as tmp:
        trees = {"this": ROOT}
        if args.ref_root and len(args.ref_root) > 1 and args.multiprocess is None:
            ap.error("several --ref-root only with --multiprocess")
        if args.ref_root:
            for k, root in enumerate(args.ref_root):
                trees[f"ref{k + 1}" if len(args.ref_root) > 1 else "ref"] = root.resolve()
        elif args.ref:
            trees[args.ref] = unpack(args.ref, Path(tmp))
        if args.multiprocess is not None:
            got = measure_multiprocess(trees, args.multiprocess, args.duration, args.repeat,
                                       args.domain_id, Path(tmp))
            write_json(args.json, got)
            return 0
        rows = measure(trees, sizes, args.duration, args.repeat, mode, args.tree_scenario)
        names = list(trees)
        print(table(rows, names, mode, args.duration))
        print(f"({load_text(load())} after)")
        if args.plot is not None:
            plot(rows, names, mode, args.plot)
        write_json(args.json, rows)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
