"""Where the package's files are: the package folder and its ``config`` folder (installed to
``share/formation_follower/config``; the top-level ``config/`` of a source checkout)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

__all__ = ["PACKAGE", "package_root", "config_dir", "config_dirs", "resolve_config"]

PACKAGE = "formation_follower"


def package_root() -> Path:
    """The folder of the Python package ``formation_follower`` (holding ``__init__.py``)."""
    return Path(__file__).resolve().parent


def config_dirs() -> list[Path]:
    """The candidate ``config`` folders in search order (existing or not): each
    ``AMENT_PREFIX_PATH`` prefix's share, ``sys.prefix``'s (pip), the source checkout's."""
    dirs: list[Path] = []
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix:
            dirs.append(Path(prefix) / "share" / PACKAGE / "config")
    dirs.append(Path(sys.prefix) / "share" / PACKAGE / "config")
    dirs.append(package_root().parent / "config")
    return dirs


def config_dir() -> Path:
    """The first existing folder of :func:`config_dirs`; FileNotFoundError listing them."""
    dirs = config_dirs()
    for d in dirs:
        if d.is_dir():
            return d
    raise FileNotFoundError(
        f"{PACKAGE} config folder not found (looked in: {', '.join(str(d) for d in dirs)})"
    )


def resolve_config(
    name: str | os.PathLike[str], base_dir: str | os.PathLike[str] | None = None
) -> Path:
    """A configuration file (``mixing.yaml``, ``config/mixing.yaml``, ``scenarios/x.yaml``):
    the first of ``base_dir/name``, ``config_dir()/name``, ``config_dir().parent/name``."""
    path = Path(name).expanduser()
    if path.is_absolute():
        if path.is_file():
            return path
        raise FileNotFoundError(f"config file {str(name)!r} not found")
    candidates: list[Path] = []
    if base_dir is not None:
        candidates.append(Path(base_dir).expanduser() / path)
    try:
        cfg = config_dir()
        candidates += [cfg / path, cfg.parent / path]
    except FileNotFoundError:
        pass
    for c in candidates:
        if c.is_file():
            return c.resolve()
    where = ", ".join(str(c.parent) for c in candidates) or "no config folder found"
    raise FileNotFoundError(f"config file {str(name)!r} not found (looked in: {where})")
