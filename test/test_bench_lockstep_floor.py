"""scripts/lockstep_ops.py (the operation counter) and the parts of
scripts/bench_lockstep_floor.py that can run quickly."""

import importlib.util
import math
import sys
from pathlib import Path

import pytest

_SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


def _load(name):
    spec = importlib.util.spec_from_file_location(name, _SCRIPTS / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


ops = _load("lockstep_ops")

SOURCE = '''\
from math import sqrt


def helper(a):
    return a * a - 1.0


def f(x, y):
    r = sqrt(x * x + y * y)
    if r > 1.0 and x < 0:
        r = -r
    s = (x +
         helper(y))
    for i in range(3):
        s += i * 2.0
    items = [v * 2 for v in (x, y)]
    return r, s, items
'''


@pytest.fixture
def module(tmp_path, monkeypatch):
    (tmp_path / "opsmod.py").write_text(SOURCE)
    monkeypatch.syspath_prepend(str(tmp_path))
    sys.modules.pop("opsmod", None)
    import opsmod

    yield opsmod, tmp_path
    sys.modules.pop("opsmod", None)


def test_statement_table_counted_by_hand():
    table = ops.statement_ops(SOURCE)
    assert table[5] == (2, 5)  # a * a - 1.0
    assert table[9] == (4, 9)  # x * x, y * y, +, sqrt
    assert table[10] == (3, 10)  # r > 1.0, x < 0, and (the test only)
    assert table[11] == (1, 11)  # -r
    assert table[12] == (1, 13)  # x + ..., over two lines
    assert table[14] == (0, 14)  # the for's iterable
    assert table[15] == (2, 15)  # += and *
    assert table[16] == (1, 16)  # v * 2 (once: the comprehension is not followed)
    assert 4 not in table and 8 not in table  # def lines


def test_counter_follows_the_executed_lines(module):
    mod, root = module
    # by hand, x = 3, y = 4: 4 + 3 + (1 + helper 2) + 0 x 4 + 2 x 3 + 1 = 17 (no -r)
    c = ops.OpCounter(root)
    with c:
        assert mod.f(3.0, 4.0)[0] == 5.0
    assert c.ops == 17
    # statements: 9, 10, 12, helper's 5, 14 four times, 15 three times, 16, 17
    assert c.statements == 1 + 1 + 1 + 1 + 4 + 3 + 1 + 1
    c = ops.OpCounter(root)
    with c:
        assert mod.f(-3.0, 4.0)[0] == -5.0
    assert c.ops == 18  # the branch adds -r
    assert sys.gettrace() != c._global  # the tracer is removed on leaving


def test_counter_ignores_code_outside_its_root(module, tmp_path_factory):
    mod, _ = module
    other = tmp_path_factory.mktemp("elsewhere")
    c = ops.OpCounter(other)
    with c:
        mod.f(3.0, 4.0)
        math.hypot(3.0, 4.0)
    assert c.ops == 0 and c.statements == 0


def test_the_follower_step_is_counted():
    """A real step runs some hundred operations (the bench's vectorisation bound)."""
    floor = _load("bench_lockstep_floor")
    sim, captured, inside = floor.capture(3, 1.0)
    assert len(inside) == sum(len(c) for c in captured) and min(inside) > 0.0
    assert "step" not in vars(sim.agents[0].core)  # the timer is removed after the run
    counts = floor.count_ops(sim, captured, every=5)
    assert len(counts) >= 3 * (len(captured[0]) // 5)
    assert 100 < sum(counts) / len(counts) < 2000
    steps = floor.replay_floats(sim, captured, between=2)
    assert len(steps) == 3 * min(len(c) for c in captured) and min(steps) > 0.0


def test_halves_run_together():
    floor = _load("bench_lockstep_floor")
    out = floor.run_together([1, 2], 0.2)
    assert len(out) == 2 and all(w > 0.0 and qp >= 0 for w, qp in out)
