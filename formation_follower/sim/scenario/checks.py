"""The scenario's one-line error and the typed key checks (bounds in the key's units)."""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from formation_follower.sim.world.terrain import format_value

__all__ = ["KeyChecks", "ScenarioError"]


class ScenarioError(ValueError):
    """A scenario that cannot run: ``scenario x.yaml: formation.size = 0: must be >= 1``."""

    def __init__(self, message: str, key: str | None = None, value: Any = None,
                 reason: str | None = None) -> None:
        super().__init__(message.replace("\n", " "))
        self.key = key
        self.value = value
        self.reason = reason

    @classmethod
    def for_key(cls, source: str | os.PathLike[str] | None, key: str, value: Any,
                reason: str) -> ScenarioError:
        """Build the standard message ``scenario <source>: <key> = <value>: <reason>``."""
        where = f"scenario {source}" if source is not None else "scenario"
        return cls(f"{where}: {key} = {format_value(value)}: {reason}", key, value, reason)


class KeyChecks:
    """Typed checks of scenario keys, raising one-line :class:`ScenarioError` s."""

    def __init__(self, source: str | os.PathLike[str] | None,
                 base_dir: str | os.PathLike[str] | None) -> None:
        self.source = source
        self.base_dir = base_dir

    def fail(self, key: str, value: Any, reason: str) -> ScenarioError:
        return ScenarioError.for_key(self.source, key, value, reason)

    def section(self, raw: Mapping[str, Any], name: str, known: Iterable[str]) -> dict[str, Any]:
        value = raw.get(name)
        if value is None:
            return {}
        if not isinstance(value, Mapping):
            raise self.fail(name, value, "must be a mapping")
        known = tuple(known)
        for key in value:
            if key not in known:
                raise self.fail(f"{name}.{key}", value[key],
                                f"unknown key (known: {', '.join(known)})")
        return dict(value)

    def number(self, key: str, value: Any, *, low: float | None = None,
               low_open: bool = False, high: float | None = None) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise self.fail(key, value, "must be a number")
        out = float(value)
        if not math.isfinite(out):
            raise self.fail(key, value, "must be finite")
        if low is not None:
            if low_open and out <= low:
                raise self.fail(key, value, f"must be > {low:g}")
            if not low_open and out < low:
                raise self.fail(key, value, f"must be >= {low:g}")
        if high is not None and out > high:
            if low is not None:
                raise self.fail(key, value, f"must be in [{low:g}, {high:g}]")
            raise self.fail(key, value, f"must be <= {high:g}")
        return out

    def integer(self, key: str, value: Any, *, low: int | None = None,
                high: int | None = None) -> int:
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            else:
                raise self.fail(key, value, "must be an integer")
        out = int(value)
        if low is not None and high is not None and not low <= out <= high:
            raise self.fail(key, value, f"must be in {low}..{high}")
        if low is not None and out < low:
            raise self.fail(key, value, f"must be >= {low}")
        return out
