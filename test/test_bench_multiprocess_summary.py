"""benchmarks/bench_multiprocess.py: the summary counts a size only when every run of it held."""

import importlib.util
from pathlib import Path

_PATH = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_multiprocess.py"
_spec = importlib.util.spec_from_file_location("bench_multiprocess", _PATH)
bench = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(bench)


def _row(n: int, k: int, ok: bool) -> dict:
    return {"N": n, "K": k, "executor": "events", "ok": ok}


def test_summary_needs_every_repeat():
    rows = [_row(12, 2, True), _row(12, 2, True), _row(15, 2, True), _row(15, 2, True),
            _row(18, 2, False), _row(18, 2, True), _row(18, 2, False),
            _row(12, 1, False), _row(12, 1, True)]
    text = bench.summary(rows)
    assert ("events executor, K=2: largest N real time in every run 15 "
            "(in some runs: N=18 1 of 3) (tried 12, 15, 18)") in text
    assert ("events executor, K=1: largest N real time in every run none "
            "(in some runs: N=12 1 of 2) (tried 12)") in text
