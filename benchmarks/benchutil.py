"""Helpers of the DDS benchmark scripts (bench_ros, bench_multiprocess, bench_latency).

- :func:`load`: the machine's load averages and core count, recorded with every number;
- :func:`free_domain`: a ROS_DOMAIN_ID on which no other participant is seen on this
  host (the test suite picks 1..100 from its pid, so a benchmark can meet one);
- :func:`md_table`: a markdown table.

Importing it puts the package on ``sys.path`` and sets localhost discovery.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from collections.abc import Iterable, Sequence
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: FF_PACKAGE_ROOT=DIR imports formation_follower from DIR instead (e.g. an unpacked
#: ``git archive`` of an older commit, for before/after numbers); the config stays ROOT's.
PACKAGE_ROOT = Path(os.environ.get("FF_PACKAGE_ROOT") or ROOT)
if str(PACKAGE_ROOT) not in sys.path:
    sys.path.insert(0, str(PACKAGE_ROOT))
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")


def load() -> dict:
    """Load averages (1, 5, 15 min), core count and the ``uptime`` line."""
    one, five, fifteen = os.getloadavg()
    try:
        line = subprocess.run(["uptime"], capture_output=True, text=True,
                              timeout=5).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        line = ""
    return {"load1": round(one, 2), "load5": round(five, 2), "load15": round(fifteen, 2),
            "cores": os.cpu_count(), "uptime": line}


def load_text(before: dict, after: dict | None = None) -> str:
    """``load 1.2 -> 1.5`` (1-minute load averages before and after)."""
    if after is None:
        return f"load {before['load1']:.2f}"
    return f"load {before['load1']:.2f} -> {after['load1']:.2f}"


def domain_is_free(domain_id: int, listen: float = 1.2) -> bool:
    """True when no other ROS 2 node shows up on ``domain_id`` within ``listen`` seconds
    (a subprocess, so that this process keeps no DDS participant)."""
    code = (
        "import sys, time, rclpy\n"
        "from rclpy.context import Context\n"
        "c = Context(); rclpy.init(context=c, domain_id=int(sys.argv[1]))\n"
        "n = rclpy.create_node('ff_domain_probe', context=c, start_parameter_services=False)\n"
        "end = time.time() + float(sys.argv[2]); seen = []\n"
        "while time.time() < end and not seen:\n"
        "    seen = [x for x in n.get_node_names() if x != 'ff_domain_probe']\n"
        "    time.sleep(0.1)\n"
        "n.destroy_node(); rclpy.shutdown(context=c); sys.exit(1 if seen else 0)\n")
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id))
    try:
        return subprocess.run([sys.executable, "-c", code, str(domain_id), str(listen)],
                              env=env, capture_output=True, timeout=30).returncode == 0
    except subprocess.TimeoutExpired:
        return False


def free_domain(preferred: Iterable[int] = (101, 0, 99, 98, 97, 96, 95, 94, 93, 92)) -> int:
    """The first domain of ``preferred`` with no other participant on this host."""
    tried = []
    for d in preferred:
        tried.append(d)
        if domain_is_free(d):
            return d
    raise RuntimeError(f"no free ROS domain among {tried}")


def md_table(header: Sequence[str], rows: Iterable[Sequence], align: str = "") -> str:
    """A markdown table; ``align`` one letter per column, ``l`` or ``r`` (default r, the
    first column l)."""
    header = list(header)
    align = align or ("l" + "r" * (len(header) - 1))
    sep = ["---" if a == "l" else "---:" for a in align]
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join(sep) + " |"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def fmt(x, digits: int = 2, none: str = "-") -> str:
    """A number with ``digits`` decimals, ``none`` for None."""
    if x is None:
        return none
    if isinstance(x, int):
        return str(x)
    return f"{x:.{digits}f}"


def stamp() -> str:
    """Local date and time for the docs."""
    return time.strftime("%Y-%m-%d %H:%M")


def write_json(path: Path | None, rows) -> None:
    """Write the rows of a benchmark as JSON to ``path`` (nothing when None)."""
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(rows, indent=1))
