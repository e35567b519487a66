"""Where the package's files are: the package folder and its ``config`` folder.

The configuration files (``config/*.yaml``, ``config/scenarios/*.yaml``) are installed
to ``share/formation_follower/config`` by ``colcon build`` and ``pip install`` (see
``setup.py``) and live in the top-level ``config/`` of a source checkout.
"""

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
    """The candidate ``config`` folders, in search order (existing or not).

    Returns
    -------
    list of Path
        1. ``<prefix>/share/formation_follower/config`` for every prefix of
           ``AMENT_PREFIX_PATH`` (when set), in its order;
        2. ``sys.prefix/share/formation_follower/config`` (a pip install);
        3. ``config/`` next to the package folder (a source checkout).
    """
    dirs: list[Path] = []
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix:
            dirs.append(Path(prefix) / "share" / PACKAGE / "config")
    dirs.append(Path(sys.prefix) / "share" / PACKAGE / "config")
    dirs.append(package_root().parent / "config")
    return dirs


def config_dir() -> Path:
    """The package's ``config`` folder: the first existing one of :func:`config_dirs`.

    Raises
    ------
    FileNotFoundError
        None of the candidates exists (one line listing them).
    """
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
    """Find a configuration file by name.

    Parameters
    ----------
    name : str or path-like
        File name; absolute, or relative (``mixing.yaml``, ``config/mixing.yaml``,
        ``scenarios/default.yaml``). ``~`` is expanded.
    base_dir : str or path-like, optional
        Folder searched first (the scenario file's folder).

    Returns
    -------
    Path
        The absolute path of the first existing candidate, in this order:
        ``base_dir/name``; ``config_dir()/name``; ``config_dir().parent/name`` (the
        package's share folder or the checkout's top level, so that
        ``config/mixing.yaml`` is found too).

    Raises
    ------
    FileNotFoundError
        No candidate exists (one line naming the file and the places searched).
    """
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
