"""The followed target in a scenario: its path built from the ``target.path`` block
(:func:`make_path`) and its 3-D position and velocity riding on the terrain.

Units: metres, m/s, seconds; world frame (ENU). The path classes are in
:mod:`formation_follower.sim.world.target_path`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import yaml

from formation_follower.core.checks import positive
from formation_follower.sim.world.profiled_paths import (
    profiled_circle,
    profiled_figure8,
    profiled_waypoints,
)
from formation_follower.sim.world.target_path import (
    CirclePath,
    Figure8Path,
    TargetPath,
    WaypointPath,
    spec_number,
)
from formation_follower.sim.world.terrain import SpecError, Terrain, spec_params

__all__ = ["DEFAULT_MAX_ACCEL", "PATH_TYPES", "make_path", "path_max_accel", "path_text",
           "target_position", "target_velocity"]


#: Path types of the scenario file and the parameters each accepts.
PATH_TYPES: dict[str, tuple[str, ...]] = {
    "waypoints": ("points", "speed", "pauses", "max_accel", "corner_radius"),
    "circle": ("center", "radius", "speed", "max_accel"),
    "figure8": ("center", "size", "speed", "max_accel"),
}

_REQUIRED = {
    "waypoints": ("points", "speed"),
    "circle": ("radius", "speed"),
    "figure8": ("size", "speed"),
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


def _build(kind: str, params: dict[str, Any]) -> TargetPath:
    accel = path_max_accel(params.pop("max_accel", DEFAULT_MAX_ACCEL))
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


def make_path(spec: Mapping[str, Any]) -> TargetPath:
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
        ``center`` defaults to the origin, ``pauses`` to none.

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
        return _build(kind, dict(params))
    except SpecError as err:
        base, sep, rest = err.key.partition("[")
        raise SpecError(keys.get(base, base) + sep + rest, err.value, err.reason) from None


def path_text(spec: Mapping[str, Any]) -> str:
    """The ``target.path`` block as one line of YAML (``.inf`` survives, unlike JSON), the
    target node's ``path`` parameter."""
    return yaml.safe_dump(dict(spec), default_flow_style=True, width=1 << 30).strip()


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
        ``(x, y, terrain.height(x, y) + height)``, metres, world frame (ENU).
    """
    x, y = path.position(t)
    return (x, y, terrain.height(x, y) + height)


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
        ``(vx, vy, vz)``, m/s, world frame, with ``vz = dz/dx vx + dz/dy vy``.
    """
    x, y = path.position(t)
    vx, vy = path.velocity(t)
    gx, gy = terrain.gradient(x, y)
    return (vx, vy, gx * vx + gy * vy)
