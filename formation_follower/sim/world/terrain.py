"""Terrain models: the ground height ``z = h(x, y)`` under the UAVs and the target.

World frame ENU, metres. The scalar methods take and return plain floats (called every
tick); ``heights`` is the vectorised form.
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
    """A bad value in a model specification (terrain, path): ``"<key> = <value>: <reason>"``.

    The scenario loader prefixes the key with its section and the file name.
    """

    def __init__(self, key: str, value: Any, reason: str) -> None:
        self.key = key
        self.value = value
        self.reason = reason
        super().__init__(f"{key} = {format_value(value)}: {reason}")


def format_value(value: Any) -> str:
    """A short one-line form of a YAML value for an error message."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, np.ndarray):
        value = value.tolist()
    text = repr(value).replace("\n", " ")
    return text if len(text) <= 80 else text[:77] + "..."


def as_float(key: str, value: Any) -> float:
    """A specification value as a finite float, else ``SpecError`` (booleans are refused)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise SpecError(key, value, "must be a number")
    out = float(value)
    if not math.isfinite(out):
        raise SpecError(key, value, "must be finite")
    return out


def as_vec2(key: str, value: Any) -> tuple[float, float]:
    """A specification value as a pair of finite floats, else ``SpecError``."""
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)):
        raise SpecError(key, value, "must be a list of two numbers [x, y]")
    if len(value) != 2:
        raise SpecError(key, value, "must be a list of two numbers [x, y]")
    try:
        return (as_float(key, value[0]), as_float(key, value[1]))
    except SpecError:
        raise SpecError(key, value, "must be a list of two finite numbers [x, y]") from None


class Terrain:
    """Base of the terrain models; subclasses implement ``height`` and ``gradient``."""

    def height(self, x: float, y: float) -> float:
        """Ground height z (m) at the world position (x, y) (m)."""
        raise NotImplementedError

    def gradient(self, x: float, y: float) -> tuple[float, float]:
        """Slope ``(dz/dx, dz/dy)`` (m/m) at the world position (x, y) (m)."""
        raise NotImplementedError

    def heights(self, xy: np.ndarray) -> np.ndarray:
        """Ground heights (n,) at world positions (n, 2), metres."""
        pts = np.asarray(xy, dtype=float).reshape(-1, 2)
        return np.array([self.height(float(x), float(y)) for x, y in pts], dtype=float)

    def normal(self, x: float, y: float) -> np.ndarray:
        """Upward unit normal (3,) of the ground, ``(-dz/dx, -dz/dy, 1) / norm``."""
        gx, gy = self.gradient(x, y)
        n = math.sqrt(gx * gx + gy * gy + 1.0)
        return np.array([-gx / n, -gy / n, 1.0 / n])


class FlatTerrain(Terrain):
    """Horizontal ground at height ``z0`` (m)."""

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
    """A tilted plane ``z = z0 + sx * x + sy * y`` (thesis figure 14), slope in m/m."""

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
    """A Gaussian hill ``z = z0 + h * exp(-r^2 / (2 sigma^2))``, ``r = |(x, y) - center|``, m.

    A negative ``height`` is a hollow.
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
    """(type, parameters, the key each was given under) of a typed block (terrain, path).

    Parameters come flat next to ``type`` or nested under the type's name (nested wins);
    blocks and flat keys of other types are ignored, so ``--set terrain.type=hill`` can
    switch to a block kept in the file; any other key is a ``SpecError``.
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
    """The terrain of the scenario's ``terrain:`` block (None: flat at 0).

    A bad value raises ``SpecError`` naming the key relative to the block.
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
