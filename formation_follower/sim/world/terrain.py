"""Terrain models: the ground height under the UAVs and the target.

All coordinates are in the world frame (ENU, metres): ``x`` east, ``y`` north,
``z`` up. A terrain is a height field ``z = h(x, y)``; the UAVs keep their altitude
above it (thesis 2.5) and the target rides on it at a constant height.

The scalar methods (``height``, ``gradient``) take and return plain floats: the
camera simulator and the lockstep loop call them at every tick. ``heights`` is the
vectorised form for plots and tests.

The scenario's ``terrain:`` block (docs/design.md section 4) is turned into a model by
:func:`make_terrain`. The parameters of a type may be given as flat keys or nested
under the type's name; both forms mean the same::

    terrain: {type: plane, slope: [0.1, 0.0]}
    terrain: {type: plane, plane: {slope: [0.1, 0.0]}}
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

__all__ = [
    "SpecError",
    "Terrain",
    "FlatTerrain",
    "PlaneTerrain",
    "HillTerrain",
    "TERRAIN_TYPES",
    "make_terrain",
]


class SpecError(ValueError):
    """A bad value in a model specification (terrain, path).

    The message is one line, ``"<key> = <value>: <reason>"``. The scenario loader
    prefixes the key with its section (``terrain.sigma``) and the file name.

    Parameters
    ----------
    key : str
        Dotted key of the bad value, relative to the specification.
    value : Any
        The value as given.
    reason : str
        Why it is refused (``"must be > 0"``).
    """

    def __init__(self, key: str, value: Any, reason: str) -> None:
        self.key = key
        self.value = value
        self.reason = reason
        super().__init__(f"{key} = {format_value(value)}: {reason}")


def format_value(value: Any) -> str:
    """Format a configuration value for a one-line error message.

    Parameters
    ----------
    value : Any
        A value as read from YAML (numbers, strings, lists, dicts, None).

    Returns
    -------
    str
        A short single-line representation (``repr`` of plain Python values).
    """
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, np.ndarray):
        value = value.tolist()
    text = repr(value).replace("\n", " ")
    return text if len(text) <= 80 else text[:77] + "..."


def as_float(key: str, value: Any) -> float:
    """Convert a specification value to a finite float or raise :class:`SpecError`.

    Parameters
    ----------
    key : str
        Key named in the error message.
    value : Any
        Value to convert; booleans are refused (YAML ``yes`` is not a number).
    """
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise SpecError(key, value, "must be a number")
    out = float(value)
    if not math.isfinite(out):
        raise SpecError(key, value, "must be finite")
    return out


def as_vec2(key: str, value: Any) -> tuple[float, float]:
    """Convert a specification value to a pair of finite floats or raise :class:`SpecError`.

    Parameters
    ----------
    key : str
        Key named in the error message.
    value : Any
        A sequence of two numbers (``[x, y]``).
    """
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)):
        raise SpecError(key, value, "must be a list of two numbers [x, y]")
    if len(value) != 2:
        raise SpecError(key, value, "must be a list of two numbers [x, y]")
    try:
        return (as_float(key, value[0]), as_float(key, value[1]))
    except SpecError:
        raise SpecError(key, value, "must be a list of two finite numbers [x, y]") from None


class Terrain:
    """Base class of the terrain models: a height field ``z = h(x, y)``.

    Subclasses implement :meth:`height` and :meth:`gradient` with plain floats;
    :meth:`heights` and :meth:`normal` are derived (subclasses may override
    ``heights`` with a vectorised form).
    """

    def height(self, x: float, y: float) -> float:
        """Ground height ``z`` (metres, world frame) at the world position ``(x, y)``
        (ENU, metres)."""
        raise NotImplementedError

    def gradient(self, x: float, y: float) -> tuple[float, float]:
        """Slope ``(dz/dx, dz/dy)`` of the ground (metres per metre) at the world position
        ``(x, y)`` (ENU, metres)."""
        raise NotImplementedError

    def heights(self, xy: np.ndarray) -> np.ndarray:
        """Ground heights at many horizontal positions.

        Parameters
        ----------
        xy : array_like, shape (n, 2)
            World positions (ENU), metres.

        Returns
        -------
        numpy.ndarray, shape (n,)
            Ground heights, metres.
        """
        pts = np.asarray(xy, dtype=float).reshape(-1, 2)
        return np.array([self.height(float(x), float(y)) for x, y in pts], dtype=float)

    def normal(self, x: float, y: float) -> np.ndarray:
        """Upward unit normal of the ground, ``(-dz/dx, -dz/dy, 1) / norm``.

        Parameters
        ----------
        x, y : float
            World position (ENU), metres.

        Returns
        -------
        numpy.ndarray, shape (3,)
            Unit vector in the world frame with a positive z component.
        """
        gx, gy = self.gradient(x, y)
        n = math.sqrt(gx * gx + gy * gy + 1.0)
        return np.array([-gx / n, -gy / n, 1.0 / n])


class FlatTerrain(Terrain):
    """Horizontal ground at a constant height.

    Parameters
    ----------
    z0 : float, optional
        Ground height, metres (world frame). Default 0.
    """

    def __init__(self, z0: float = 0.0) -> None:
        self.z0 = as_float("z0", z0)

    def height(self, x: float, y: float) -> float:
        return self.z0

    def gradient(self, x: float, y: float) -> tuple[float, float]:
        return (0.0, 0.0)

    def heights(self, xy: np.ndarray) -> np.ndarray:
        pts = np.asarray(xy, dtype=float).reshape(-1, 2)
        return np.full(pts.shape[0], self.z0)

    def __repr__(self) -> str:
        return f"FlatTerrain(z0={self.z0})"


class PlaneTerrain(Terrain):
    """A tilted plane ``z = z0 + sx * x + sy * y`` (thesis figure 14: a slanted plane).

    Parameters
    ----------
    slope : tuple of float
        ``(dz/dx, dz/dy)``, metres per metre.
    z0 : float, optional
        Height at the world origin, metres. Default 0.
    """

    def __init__(self, slope: Sequence[float] = (0.0, 0.0), z0: float = 0.0) -> None:
        self.slope = as_vec2("slope", slope)
        self.z0 = as_float("z0", z0)

    def height(self, x: float, y: float) -> float:
        return self.z0 + self.slope[0] * x + self.slope[1] * y

    def gradient(self, x: float, y: float) -> tuple[float, float]:
        return self.slope

    def heights(self, xy: np.ndarray) -> np.ndarray:
        pts = np.asarray(xy, dtype=float).reshape(-1, 2)
        return self.z0 + pts @ np.asarray(self.slope)

    def __repr__(self) -> str:
        return f"PlaneTerrain(slope={self.slope}, z0={self.z0})"


class HillTerrain(Terrain):
    """A Gaussian hill ``z = z0 + h * exp(-r^2 / (2 sigma^2))``, ``r = |(x, y) - center|``.

    Parameters
    ----------
    height : float
        Peak height above ``z0``, metres (negative: a hollow).
    sigma : float
        Standard deviation of the bump, metres, > 0.
    center : tuple of float, optional
        ``(x, y)`` of the peak, metres (world frame). Default the origin.
    z0 : float, optional
        Height of the surrounding plain, metres. Default 0.
    """

    def __init__(
        self,
        height: float,
        sigma: float,
        center: Sequence[float] = (0.0, 0.0),
        z0: float = 0.0,
    ) -> None:
        self.peak = as_float("height", height)
        self.sigma = as_float("sigma", sigma)
        if self.sigma <= 0.0:
            raise SpecError("sigma", sigma, "must be > 0")
        self.center = as_vec2("center", center)
        self.z0 = as_float("z0", z0)
        self._k = 1.0 / (2.0 * self.sigma * self.sigma)

    def height(self, x: float, y: float) -> float:
        dx = x - self.center[0]
        dy = y - self.center[1]
        return self.z0 + self.peak * math.exp(-(dx * dx + dy * dy) * self._k)

    def gradient(self, x: float, y: float) -> tuple[float, float]:
        dx = x - self.center[0]
        dy = y - self.center[1]
        # d/dx [h exp(-r^2 k)] = -2 k dx h exp(-r^2 k)
        g = -2.0 * self._k * self.peak * math.exp(-(dx * dx + dy * dy) * self._k)
        return (g * dx, g * dy)

    def heights(self, xy: np.ndarray) -> np.ndarray:
        pts = np.asarray(xy, dtype=float).reshape(-1, 2)
        r2 = np.sum((pts - np.asarray(self.center)) ** 2, axis=1)
        return self.z0 + self.peak * np.exp(-r2 * self._k)

    def __repr__(self) -> str:
        return (
            f"HillTerrain(height={self.peak}, sigma={self.sigma}, "
            f"center={self.center}, z0={self.z0})"
        )


#: Terrain types of the scenario file and the parameters each accepts.
TERRAIN_TYPES: dict[str, tuple[str, ...]] = {
    "flat": ("z0",),
    "plane": ("slope", "z0"),
    "hill": ("height", "sigma", "center", "z0"),
}


def spec_params(
    spec: Mapping[str, Any], types: Mapping[str, tuple[str, ...]], what: str
) -> tuple[str, dict[str, Any], dict[str, str]]:
    """Collect the parameters of a typed specification block (terrain, path).

    The parameters may be flat keys next to ``type`` or nested in a block named
    after the type; a nested value wins over the flat one. Blocks named after other
    types, and flat keys that only other types take, are ignored, so that
    ``--set terrain.type=hill`` or ``--set target.path.type=circle`` can switch to a
    block kept in the file. Any other key is refused (a typo).

    Parameters
    ----------
    spec : Mapping
        The block as read from YAML.
    types : Mapping
        Allowed types and the parameter names of each.
    what : str
        Name of the block for the error messages (``"terrain"``).

    Returns
    -------
    kind : str
        The type.
    params : dict
        Parameter name -> value.
    keys : dict
        Parameter name -> the key it was given under (``"plane.slope"``), for messages.

    Raises
    ------
    SpecError
        Missing or unknown type, unknown key, or a nested block that is not a mapping.
    """
    if not isinstance(spec, Mapping):
        raise SpecError(what, spec, "must be a mapping with a 'type' key")
    kind = spec.get("type")
    if kind not in types:
        raise SpecError("type", kind, f"unknown {what} type (known: {'|'.join(types)})")
    allowed = types[kind]
    others = {name for params in types.values() for name in params}
    params: dict[str, Any] = {}
    keys: dict[str, str] = {}
    for key, value in spec.items():
        if key == "type" or (key in types and key not in allowed):
            continue
        if key not in allowed:
            if key in others:
                continue
            raise SpecError(
                str(key), value, f"unknown key for {what} type {kind} (known: {', '.join(allowed)})"
            )
        params[key] = value
        keys[key] = str(key)
    nested = spec.get(kind) if kind not in allowed else None  # {type: file, file: PATH}
    if nested is not None:
        if not isinstance(nested, Mapping):
            raise SpecError(kind, nested, "must be a mapping of parameters")
        for key, value in nested.items():
            name = f"{kind}.{key}"
            if key not in allowed:
                raise SpecError(
                    name, value, f"unknown key for {what} type {kind} (known: {', '.join(allowed)})"
                )
            params[key] = value
            keys[key] = name
    return kind, params, keys


def make_terrain(spec: Mapping[str, Any] | None) -> Terrain:
    """Build a terrain model from the scenario's ``terrain:`` block.

    Parameters
    ----------
    spec : Mapping or None
        ``{type: flat|plane|hill, ...}``; the parameters either flat
        (``{type: plane, slope: [0.1, 0]}``) or nested
        (``{type: hill, hill: {height: 2, sigma: 8, center: [10, 0]}}``).
        ``flat`` takes ``z0``; ``plane`` takes ``slope`` (required) and ``z0``;
        ``hill`` takes ``height`` and ``sigma`` (required), ``center`` and ``z0``.
        None means flat ground at height 0.

    Returns
    -------
    Terrain

    Raises
    ------
    SpecError
        One line naming the key (relative to the block), the value and the reason.
    """
    if spec is None:
        return FlatTerrain()
    kind, params, keys = spec_params(spec, TERRAIN_TYPES, "terrain")
    required = {"flat": (), "plane": ("slope",), "hill": ("height", "sigma")}[kind]
    for name in required:
        if name not in params:
            raise SpecError(name, None, f"required for terrain type {kind}")
    try:
        if kind == "flat":
            return FlatTerrain(**params)
        if kind == "plane":
            return PlaneTerrain(**params)
        return HillTerrain(**params)
    except SpecError as err:
        raise SpecError(keys.get(err.key, err.key), err.value, err.reason) from None
