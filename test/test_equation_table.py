"""The equation table of docs/laws.md and the code's citations agree, both ways.

Every thesis equation number cited in formation_follower/ (``(23)``, ``(52)-(56)``)
has a row in the table at the end of docs/laws.md, each row names a function that
exists, and every row's equation is cited in the code.
"""
import importlib
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CITE = re.compile(r"(?<![\w.])\((\d{1,2})\)(?:\s*-\s*\((\d{1,2})\))?")
ROW = re.compile(r"^\| \((\d{1,2})\) \| `([\w.]+)` \|", re.M)


def cited_in_code() -> dict[int, set[str]]:
    found: dict[int, set[str]] = {}
    for path in sorted((ROOT / "formation_follower").rglob("*.py")):
        for line in path.read_text().splitlines():
            for a, b in CITE.findall(line):
                lo = int(a)
                hi = int(b) if b else lo
                if 1 <= lo <= hi <= 59:
                    for n in range(lo, hi + 1):
                        found.setdefault(n, set()).add(path.relative_to(ROOT).as_posix())
    return found


def table() -> dict[int, str]:
    text = (ROOT / "docs" / "laws.md").read_text()
    rows = ROW.findall(text)
    out = {}
    for n, target in rows:
        assert int(n) not in out, f"docs/laws.md: equation ({n}) has two rows"
        out[int(n)] = target
    return out


def test_every_cited_equation_has_a_row_and_back():
    code, rows = cited_in_code(), table()
    missing = sorted(set(code) - set(rows))
    assert not missing, f"cited in the code but not in docs/laws.md: {missing} " \
                        f"(e.g. {[sorted(code[n])[0] for n in missing][:3]})"
    extra = sorted(set(rows) - set(code))
    assert not extra, f"in docs/laws.md's table but cited nowhere in the code: {extra}"


def test_every_row_names_a_real_function():
    for n, target in table().items():

        parts = target.split(".")
        obj = None
        for i in range(len(parts), 0, -1):
            try:
                obj = importlib.import_module(".".join(parts[:i]))
            except ImportError:
                continue
            for a in parts[i:]:
                obj = getattr(obj, a, None)
            break
        assert callable(obj), f"equation ({n}): {target} is not a function of the package"


def test_the_parser_reads_ranges():
    assert CITE.findall("x = 1  # (52)-(56), (7)") == [("52", "56"), ("7", "")]


def test_calls_are_not_citations():
    assert CITE.findall("rng.random(2), np.eye(2), m.group(2)") == []
