"""The followed target in a scenario: its path built from the ``target.path`` block
(:func:`make_path`) and its 3-D position and velocity riding on the terrain.

Units: metres, m/s, seconds; world frame (ENU). The path classes are in
:mod:`formation_follower.sim.world.target_path`.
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
    """``target.path.max_accel`` as a float: > 0, or ``inf`` (instant starts and turns).

    Raises
    ------
    SpecError
        Not a number, or not > 0.
    """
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
    """Build a target path from the scenario's ``target.path`` block.

    Parameters
    ----------
    spec : Mapping
        ``{type: waypoints, points: [[x, y], ...], speed: v, pauses: [[start, duration]],
        corner_radius: r}``, ``{type: circle, center: [x, y], radius: r, speed: v}`` or
        ``{type: figure8, center: [x, y], size: s, speed: v}``, each with ``max_accel``
        (m/s^2, default :data:`DEFAULT_MAX_ACCEL`; ``.inf``: the thesis' instant starts,
        constant speed, sharp corners); the parameters may
        also be nested under the type's name (``{type: circle, circle: {...}}``; a
        nested value wins over a flat one, flat keys of other types are ignored).
        ``center`` defaults to the origin, ``pauses`` to none. ``{type: random, speed:
        v, min_speed, min_radius, area: [w, h], center, length, seed}``
        (:mod:`.random_path`) and ``{type: file, file: PATH}`` (:mod:`.track_file`).
    seed : int, optional
        Seed of a random path that gives none (the scenario's ``seed``).

    Returns
    -------
    TargetPath
        :mod:`.target_path` with an infinite ``max_accel``, else :mod:`.profiled_paths`.

    Raises
    ------
    SpecError
        One line naming the key (relative to the block), the value and the reason.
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
    """3-D position of the target: on its path, ``height`` above the ground.

    Parameters
    ----------
    path : TargetPath
        The horizontal path.
    terrain : Terrain
        The ground.
    height : float
        Height of the target above the ground, metres.
    t : float
        Simulated time, seconds.

    Returns
    -------
    tuple of float
        ``(x, y, terrain.height(x, y) + height + dz)``, metres, world frame (ENU);
        ``dz`` the path's :meth:`~.target_path.TargetPath.lift` (a track's rise).
    """
    x, y = path.position(t)
    return (x, y, terrain.height(x, y) + height + path.lift(t)[0])


def target_velocity(path: TargetPath, terrain: Terrain, t: float) -> tuple[float, float, float]:
    """3-D velocity of the target riding on the terrain at a constant height.

    Parameters
    ----------
    path : TargetPath
        The horizontal path.
    terrain : Terrain
        The ground.
    t : float
        Simulated time, seconds.

    Returns
    -------
    tuple of float
        ``(vx, vy, vz)``, m/s, world frame, with ``vz = dz/dx vx + dz/dy vy`` plus the
        rate of the path's lift.
    """
    x, y = path.position(t)
    vx, vy = path.velocity(t)
    gx, gy = terrain.gradient(x, y)
    vz, rise = gx * vx + gy * vy, path.lift(t)[1]
    return (vx, vy, vz + rise if rise else vz)
