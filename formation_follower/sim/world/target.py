"""The followed target in a scenario: its path built from the ``target.path`` block
(:func:`make_path`) and its 3-D position and velocity riding on the terrain.

Units: metres, m/s, seconds; world frame (ENU). The path classes are in
:mod:`formation_follower.sim.world.target_path`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from formation_follower.sim.world.target_path import (
    CirclePath,
    Figure8Path,
    TargetPath,
    WaypointPath,
)
from formation_follower.sim.world.terrain import SpecError, Terrain, spec_params

__all__ = ["PATH_TYPES", "make_path", "target_position", "target_velocity"]


#: Path types of the scenario file and the parameters each accepts.
PATH_TYPES: dict[str, tuple[str, ...]] = {
    "waypoints": ("points", "speed", "pauses"),
    "circle": ("center", "radius", "speed"),
    "figure8": ("center", "size", "speed"),
}

_REQUIRED = {
    "waypoints": ("points", "speed"),
    "circle": ("radius", "speed"),
    "figure8": ("size", "speed"),
}


def make_path(spec: Mapping[str, Any]) -> TargetPath:
    """Build a target path from the scenario's ``target.path`` block.

    Parameters
    ----------
    spec : Mapping
        ``{type: waypoints, points: [[x, y], ...], speed: v, pauses: [[start, duration]]}``,
        ``{type: circle, center: [x, y], radius: r, speed: v}`` or
        ``{type: figure8, center: [x, y], size: s, speed: v}``; the parameters may
        also be nested under the type's name (``{type: circle, circle: {...}}``; a
        nested value wins over a flat one, flat keys of other types are ignored).
        ``center`` defaults to the origin, ``pauses`` to none.

    Returns
    -------
    TargetPath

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
        if kind == "waypoints":
            return WaypointPath(**params)
        params.setdefault("center", (0.0, 0.0))
        if kind == "circle":
            return CirclePath(**params)
        return Figure8Path(**params)
    except SpecError as err:
        base, sep, rest = err.key.partition("[")
        raise SpecError(keys.get(base, base) + sep + rest, err.value, err.reason) from None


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
