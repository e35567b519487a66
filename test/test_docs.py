"""The README and docs/ stay true to the tree: links resolve, named files exist, the module
map matches the subpackages, the README's test command is the one CI runs, and the
reference pages stay short and carry no issue numbers or section tags."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "formation_follower"
README = ROOT / "README.md"
REFERENCE = sorted((ROOT / "docs").glob("*.md"))
ALL_DOCS = [README, *REFERENCE, *sorted((ROOT / "docs" / "research").glob("*.md"))]
LINK = re.compile(r"\]\(([^)\s]+)\)")
CODE = re.compile(r"`([^`\s]+)`")
HEADING = re.compile(r"^#{1,6} (.+)$", re.M)


def slug(heading: str) -> str:
    """GitHub's anchor of a markdown heading."""
    text = heading.strip().lower().replace("`", "")
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def broken_links(doc: Path) -> list[str]:
    """Every relative link of ``doc`` whose file, or heading in it, does not exist."""
    bad = []
    for target in LINK.findall(doc.read_text(encoding="utf-8")):
        if re.match(r"[a-z]+:", target):
            continue
        path, _, anchor = target.partition("#")
        dest = (doc.parent / path).resolve() if path else doc
        if not dest.exists():
            bad.append(target)
        elif anchor and dest.suffix == ".md":
            if anchor not in {slug(h) for h in HEADING.findall(dest.read_text("utf-8"))}:
                bad.append(target)
    return bad


def test_slug_by_hand():
    assert slug("A ring that holds: the shipped files") == "a-ring-that-holds-the-shipped-files"
    assert slug("One process per UAV: formation-launch") == "one-process-per-uav-formation-launch"
    assert slug("`ring_altitude` (N = 3)") == "ring_altitude-n--3"


def test_links_resolve(tmp_path):
    (tmp_path / "a.md").write_text("# Top\n## Sub part\n[x](a.md#sub-part) [y](b.md) [z](#nope)")
    assert broken_links(tmp_path / "a.md") == ["b.md", "#nope"]
    for doc in ALL_DOCS:
        assert not broken_links(doc), f"{doc.relative_to(ROOT)}: {broken_links(doc)}"


def named_path_exists(name: str) -> bool:
    """A path named in a reference page: from the top, the package, or its config folder."""
    return any((base / name).exists() for base in (ROOT, PACKAGE, ROOT / "config"))


def test_files_named_in_the_reference_exist():
    for doc in [README, *REFERENCE]:
        for name in CODE.findall(doc.read_text(encoding="utf-8")):
            name = name.split(":")[0]
            if "/" in name and re.fullmatch(r"[\w./-]+\.(py|yaml|args|sh|md)", name):
                assert named_path_exists(name), f"{doc.name}: `{name}` does not exist"


def module_map() -> dict[str, list[str]]:
    """The module map of docs/architecture.md: package -> the modules its row names."""
    text = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    table = text.split("## Module map")[1].split("\n## ")[0]
    rows = re.findall(r"^\| `([\w/]+)` \| (.+) \|$", table, re.M)
    return {pkg: re.findall(r"`(\w+\.py)`", cells) for pkg, cells in rows}


def test_the_module_map_has_a_row_per_subpackage_and_its_modules_exist():
    rows = module_map()
    folders = {f.parent for f in PACKAGE.rglob("[!_]*.py")} - {PACKAGE}
    assert sorted(rows) == sorted(d.relative_to(PACKAGE).as_posix() for d in folders), \
        "docs/architecture.md, module map: one row per subpackage that holds modules"
    for pkg, modules in rows.items():
        missing = [m for m in modules if not (PACKAGE / pkg / m).is_file()]
        assert not missing, f"docs/architecture.md, module map: no {pkg}/{missing}"


def test_ci_runs_the_readme_test_command():
    ci = [line.strip() for line in (ROOT / ".ci" / "run").read_text().splitlines()]
    assert ci[-1] == "bash scripts/test.sh", "the last command of .ci/run"
    assert "\n## Test it\n\n```bash\nbash scripts/test.sh\n```\n" in README.read_text()


def test_the_house_limits():
    assert len(README.read_text().splitlines()) <= 170
    assert sum(len(d.read_text().splitlines()) for d in REFERENCE) <= 1600


def test_no_issue_numbers_or_section_tags_in_the_reference():
    tag = re.compile(r"\bissues? \d+|\bsections? \d+(?![.\d])", re.I)
    for doc in [README, *REFERENCE]:
        found = tag.findall(doc.read_text(encoding="utf-8"))
        assert not found, f"{doc.name}: {found}"
    assert tag.findall("issue 16, section 12, section 4.4") == ["issue 16", "section 12"]


def pasted_errors(text: str) -> list[str]:
    """Lines of a command's failure pasted into a page: a traceback or an exception line."""
    error = re.compile(r"Traceback \(most recent call last\)|^\s*File \"[^\"]+\", line \d+|"
                       r"^\w+(?:Error|Exception): .+$", re.M)
    return [m.group(0) for m in error.finditer(text)]


def test_no_pasted_error_output_in_any_page():
    assert pasted_errors("ok Traceback (most recent call last):\n  File \"a.py\", line 2, in f\n"
                         "ModuleNotFoundError: No module named 'x'\nan Error: in prose\n") == [
        "Traceback (most recent call last)", "  File \"a.py\", line 2",
        "ModuleNotFoundError: No module named 'x'"]
    for doc in ALL_DOCS:
        found = pasted_errors(doc.read_text(encoding="utf-8"))
        assert not found, f"{doc.relative_to(ROOT)}: {found}"
