"""The foreign publishers of ``faults.intruder`` in the multi-process run, and what the run
learns about them (when each appeared, was discoverable and left; the alerts the recorder
heard). Times are scenario seconds (t = 0 at the start time)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from ..sim.scenario.world import World
from .processes import ProcessSet
from .recorder_child import ALERTS_FILE

INTRUDER_MODULE = "formation_follower.nodes.intruder_node"


def intruder_file(out: Path, k: int) -> Path:
    """Where intruder ``k`` (1-based) writes its times."""
    return out / f"intruder{k}.json"


def spawn_intruders(procs: ProcessSet, world: World, start_time: float, out: Path) -> None:
    """One process ``intruder<k>`` per ``faults.intruder`` entry (``start_time``: t = 0 in
    epoch seconds)."""
    for k, s in enumerate(world.faults.intruder, start=1):
        intruder_file(out, k).unlink(missing_ok=True)
        ns, _, name = s.node.rpartition("/")
        procs.spawn(f"intruder{k}", [
            sys.executable, "-m", INTRUDER_MODULE, "--ros-args",
            "-r", f"__node:={name}", "-r", f"__ns:={ns or '/'}",
            "-p", f"topic:={s.topic}", "-p", f"start:={start_time + s.at!r}",
            "-p", f"stop:={start_time + s.until!r}",
            "-p", f"offset:=[{float(s.offset[0])!r}, {float(s.offset[1])!r}]",
            "-p", f"out_file:={intruder_file(out, k)}"])


def read_intruders(world: World, start_time: float, out: Path) -> list[dict]:
    """Per ``faults.intruder`` entry: topic, node, ``at``, ``until`` and the times it
    ``created``, ``matched`` and ``destroyed`` its publisher (missing: not reached)."""
    rows = []
    for k, s in enumerate(world.faults.intruder, start=1):
        row: dict = {"topic": s.topic, "node": s.node, "at": s.at, "until": s.until}
        path = intruder_file(out, k)
        if path.exists():
            times = json.loads(path.read_text())
            row.update({key: times[key] - start_time for key in ("created", "matched",
                                                                  "destroyed") if key in times})
        rows.append(row)
    return rows


def read_alerts(start_time: float, out: Path) -> list[dict]:
    """The level changes of the graph and members statuses the recorder heard, in order."""
    path = out / ALERTS_FILE
    if not path.exists():
        return []
    return [dict(a, t=a["t"] - start_time) for a in json.loads(path.read_text())]
