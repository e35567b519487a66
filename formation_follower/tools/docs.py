"""Keep generated tables in the docs up to date: the named blocks between
``<!-- section: NAME -->`` and ``<!-- /section: NAME -->`` (appended when missing)."""

from __future__ import annotations

import re
from pathlib import Path


def update_section(path: str | Path, name: str, text: str, heading: str = "") -> Path:
    """Replace (or append) the block ``name`` of the markdown file ``path`` with ``text``."""
    path = Path(path)
    begin, end = f"<!-- section: {name} -->", f"<!-- /section: {name} -->"
    block = f"{begin}\n{text.rstrip()}\n{end}"
    doc = path.read_text(encoding="utf-8") if path.exists() else ""
    pattern = re.compile(re.escape(begin) + r".*?" + re.escape(end), re.S)
    if pattern.search(doc):
        doc = pattern.sub(lambda _: block, doc)
    else:
        doc = doc.rstrip() + "\n\n" + (f"{heading}\n\n" if heading else "") + block + "\n"
    path.write_text(doc, encoding="utf-8")
    return path


def read_section(path: str | Path, name: str) -> str | None:
    """The text of block ``name`` of ``path``, or None."""
    path = Path(path)
    if not path.exists():
        return None
    m = re.search(re.escape(f"<!-- section: {name} -->") + r"\n(.*?)\n" +
                  re.escape(f"<!-- /section: {name} -->"), path.read_text(encoding="utf-8"), re.S)
    return m.group(1) if m else None
