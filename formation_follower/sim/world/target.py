"""The target: its path from the ``target.path`` block, its 3-D position and velocity on
the terrain. Metres, m/s, seconds; ENU.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from typing import Any

import yaml

from formation_follower.core.checks import positive
from formation_follower.sim.world.profiled_paths import (
    profiled_circle,
    profiled_figure8,
    profiled_waypoints,
)
from formation_follower.sim.world.random_path import random_path
from formation_follower.sim.world.target_path import (
    CirclePath,
    Figure8Path,
    TargetPath,
    WaypointPath,
    spec_number,
)
from formation_follower.sim.world.terrain import SpecError, Terrain, spec_params
from formation_follower.sim.world.track_file import TrackError, track_path

__all__ = ["DEFAULT_MAX_ACCEL", "PATH_TYPES", "make_path", "path_max_accel", "path_text",
           "target_position", "target_velocity", "track_beside"]


#: Path types of the scenario file and the parameters each accepts.
PATH_TYPES: dict[str, tuple[str, ...]] = {
    "waypoints": ("points", "speed", "pauses", "max_accel", "corner_radius"),
    "circle": ("center", "radius", "speed", "max_accel"),
    "figure8": ("center", "size", "speed", "max_accel"),
    "random": ("center", "area", "speed", "min_speed", "min_radius", "length", "seed",
               "max_accel"),
    "file": ("file", "max_accel"),
}

_REQUIRED = {
    "waypoints": ("points", "speed"),
    "circle": ("radius", "speed"),
    "figure8": ("size", "speed"),
    "random": ("speed",),
    "file": ("file",),
}

#: ``max_accel`` of a path that does not give one, m/s^2.
DEFAULT_MAX_ACCEL = 2.0
_ACCEL_RULE = "must be a number > 0 (m/s^2), or .inf for the thesis' instant starts"


def path_max_accel(value: Any) -> float:
    """``target.path.max_accel`` as a float > 0 (m/s^2), or ``inf``; else SpecError."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SpecError("max_accel", value, _ACCEL_RULE)
    out = float(value)
    if not out > 0.0:  # NaN too
        raise SpecError("max_accel", value, _ACCEL_RULE)
    return out


def _random(params: dict[str, Any], accel: float, seed: int) -> TargetPath:
    seed = params.pop("seed", seed)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise SpecError("seed", seed, "must be an integer >= 0")
    for key in ("speed", "min_speed", "min_radius", "length"):
        if key in params:
            params[key] = spec_number(positive, key, params[key])
    return random_path(max_accel=accel, seed=seed, **params)


def _file(file: Any, accel: float) -> TargetPath:
    if not isinstance(file, str) or not file.strip():
        raise SpecError("file", file, "must be the name of a CSV file (t,x,y[,z])")
    try:
        return track_path(file, accel)
    except TrackError as err:
        raise SpecError("file", file, str(err)) from None


def _build(kind: str, params: dict[str, Any], seed: int) -> TargetPath:
    accel = path_max_accel(params.pop("max_accel", DEFAULT_MAX_ACCEL))
    if kind == "random":
        return _random(params, accel, seed)
    if kind == "file":
        return _file(params["file"], accel)
    corner = params.pop("corner_radius", None)
    if corner is not None:
        corner = spec_number(positive, "corner_radius", corner)
        if math.isinf(accel):
            raise SpecError("corner_radius", corner, "needs a finite max_accel")
    if kind == "waypoints":
        if math.isinf(accel):
            return WaypointPath(**params)
        return profiled_waypoints(**params, max_accel=accel, corner_radius=corner)
    params.setdefault("center", (0.0, 0.0))
    instant, profiled = {"circle": (CirclePath, profiled_circle),
                         "figure8": (Figure8Path, profiled_figure8)}[kind]
    return instant(**params) if math.isinf(accel) else profiled(**params, max_accel=accel)


def make_path(spec: Mapping[str, Any], seed: int = 0) -> TargetPath:
    """Build a target path from the ``target.path`` block (keys: :data:`PATH_TYPES`).

    Parameters may be nested under the type's name (``{type: circle, circle: {...}}``; a
    nested value wins). ``seed`` seeds a random path that gives none. An infinite
    ``max_accel`` gives a :mod:`.target_path` class, else a :mod:`.profiled_paths` one.
    Raises SpecError naming the key relative to the block.
    """
    kind, params, keys = spec_params(spec, PATH_TYPES, "path")
    for name in _REQUIRED[kind]:
        if name not in params:
            raise SpecError(name, None, f"required for path type {kind}")
    try:
        return _build(kind, dict(params), seed)
    except SpecError as err:
        base, sep, rest = err.key.partition("[")
        raise SpecError(keys.get(base, base) + sep + rest, err.value, err.reason) from None


def track_beside(spec: Any, folder: str | os.PathLike[str] | None) -> Any:
    """``spec`` with a file path's relative ``file`` made absolute from ``folder`` (the
    scenario's; None: the working folder)."""
    if not (isinstance(spec, Mapping) and spec.get("type") == "file"
            and isinstance(spec.get("file"), str) and spec["file"].strip()):
        return spec
    return {**spec, "file": os.path.abspath(os.path.join(folder or os.curdir, spec["file"]))}


def path_text(spec: Mapping[str, Any], seed: int = 0) -> str:
    """The ``target.path`` block as one line of YAML (``.inf`` survives, unlike JSON), the
    target node's ``path`` parameter; a random path gets ``seed`` unless it has one."""
    out = dict(spec)
    if out.get("type") == "random":
        out.setdefault("seed", int(seed))
    return yaml.safe_dump(out, default_flow_style=True, width=1 << 30).strip()


def target_position(
    path: TargetPath, terrain: Terrain, height: float, t: float
) -> tuple[float, float, float]:
    """``(x, y, ground + height + lift)`` at time ``t`` s, metres, ENU."""
    x, y = path.position(t)
    return (x, y, terrain.height(x, y) + height + path.lift(t)[0])


def target_velocity(path: TargetPath, terrain: Terrain, t: float) -> tuple[float, float, float]:
    """``(vx, vy, vz)`` m/s, ENU; ``vz = dz/dx vx + dz/dy vy`` plus the lift's rate."""
    x, y = path.position(t)
    vx, vy = path.velocity(t)
    gx, gy = terrain.gradient(x, y)
    vz, rise = gx * vx + gy * vy, path.lift(t)[1]
    return (vx, vy, vz + rise if rise else vz)
