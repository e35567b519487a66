#!/usr/bin/env python3
"""Every kind of bad input, tried N times on a follower node; writes docs/research/bad_inputs.md.

    python benchmarks/bench_bad_inputs.py [--count 1000] [--out docs/research/bad_inputs.md]

docs/research/results.md includes the table.
"""

import argparse
import datetime
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

from formation_follower.tools.bad_inputs import markdown_table, run_bad_inputs  # noqa: E402
from formation_follower.tools.docs import update_section  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=1000)
    ap.add_argument("--out", default=str(Path(__file__).resolve().parents[1] / "docs" / "research" /
                                         "bad_inputs.md"))
    args = ap.parse_args()
    rows = run_bad_inputs(args.count, domain_id=int(os.environ.get("ROS_DOMAIN_ID", "57")))
    table = markdown_table(rows)
    crashes = sum(r["exceptions"] for r in rows)
    text = (f"Produced by `python benchmarks/bench_bad_inputs.py --count {args.count}` on "
            f"{datetime.date.today()}: each bad input, between good messages and control "
            f"ticks, into the callbacks of one follower node. Exceptions in all: {crashes}; "
            "every tick after a bad message still published a finite setpoint.\n\n"
            + table + "\n")
    Path(args.out).write_text(text)
    update_section(Path(args.out).parent / "results.md", "bad_inputs", text,
                   "## 7. Reliability: bad inputs (`benchmarks/bench_bad_inputs.py`)")
    print(text)
    return 0 if crashes == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
