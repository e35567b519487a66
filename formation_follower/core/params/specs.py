"""One follower parameter: its row (``ParamSpec``), its check, its declaration ``param``
(``follower_params.PARAM_SPECS`` collects the rows in declaration order)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, TypeVar

ParamValue = bool | int | float | str
V = TypeVar("V", bool, int, float, str)

ALGORITHMS = ("original", "exact", "mixing")
# Table 4: the three laws as (controlInput, controlOutput).
LAW_KEYS: dict[str, tuple[str, str]] = {
    "original": ("cameraCoords", "velocity"),
    "exact": ("relativeDifference", "velocity"),
    "mixing": ("relativeDifference", "relativeMove"),
}
SPEC_KEY = "spec"  # the key of a field's metadata that holds its ParamSpec
BLOCK_KEY = "block"  # ... and the one that holds a nested block's class
B = TypeVar("B")


class ParameterError(ValueError):
    """A parameter value, file or combination that cannot be used; the message is one line."""


@dataclass(frozen=True)
class ParamSpec:
    """Type, default, unit, range and meaning of one parameter."""

    name: str
    type: type
    default: ParamValue
    unit: str
    description: str
    min: float | None = None
    max: float | None = None
    choices: tuple[str, ...] | None = None
    runtime: bool = False  # may change while the node runs
    effect: bool = True  # False: printed by the thesis, accepted, no effect here
    min_open: bool = False  # True: the minimum itself is not allowed

    def check(self, value: object, where: str = "") -> ParamValue:
        """``value`` as this parameter's type, in range; else ParameterError naming ``where``."""
        prefix = f"{where}: " if where else ""
        bad = f"{prefix}{self.name} = {value!r}"
        v = coerce(self.type, value)
        if v is None:
            raise ParameterError(f"{bad}: expected {self.type.__name__}")
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            self._check_range(v, bad)
        if self.choices is not None and v not in self.choices:
            raise ParameterError(f"{bad}: must be one of {', '.join(self.choices)}")
        return v

    def _check_range(self, v: float, bad: str) -> None:
        if not math.isfinite(v):
            raise ParameterError(f"{bad}: must be finite")
        if self.min is not None and (v < self.min or (self.min_open and v == self.min)):
            op = ">" if self.min_open else ">="
            raise ParameterError(f"{bad}: must be {op} {self.min} {self.unit}".rstrip())
        if self.max is not None and v > self.max:
            raise ParameterError(f"{bad}: must be <= {self.max} {self.unit}".rstrip())


def coerce(t: type, value: object) -> ParamValue | None:
    """Return ``value`` as type ``t``, or None when it cannot be read as one."""
    if t is bool:
        if isinstance(value, bool):
            return value
        if isinstance(value, str) and value.strip().lower() in ("yes", "true", "on", "1"):
            return True
        if isinstance(value, str) and value.strip().lower() in ("no", "false", "off", "0"):
            return False
        return None
    if t is int:
        if isinstance(value, bool):
            return None
        if isinstance(value, int):
            return value
        if isinstance(value, float) and value.is_integer():
            return int(value)
        return None
    if t is float:
        if isinstance(value, bool):
            return None
        if isinstance(value, (int, float)):
            return float(value)
        if isinstance(value, str):  # YAML 1.1 reads 1e3 as a string
            try:
                return float(value)
            except ValueError:
                return None
        return None
    if t is str:
        return value if isinstance(value, str) else None
    raise TypeError(t)


def param(default: V, unit: str, description: str, *, min: float | None = None,
          max: float | None = None, choices: tuple[str, ...] | None = None,
          runtime: bool = False, effect: bool = True, min_open: bool = False) -> V:
    """Declare one ``FollowerParams`` field: default, unit, range, meaning (the flags as in
    ``ParamSpec``); its name and annotation complete the row (``spec_of``)."""
    row = ParamSpec("", type(default), default, unit, description, min=min, max=max,
                    choices=choices, runtime=runtime, effect=effect, min_open=min_open)
    return field(default=default, metadata={SPEC_KEY: row})


def block(cls: type[B]) -> B:
    """Declare a nested block of parameters: a frozen dataclass of ``param`` fields whose
    keys are ``<field>.<key>`` (a nested mapping in YAML, as ROS 2 reads it)."""
    return field(default_factory=cls, metadata={BLOCK_KEY: cls})


def spec_of(name: str, annotation: Any, metadata: Any) -> ParamSpec:
    """The full row of a field declared with ``param`` (TypeError for any other field)."""
    row = metadata.get(SPEC_KEY) if metadata else None
    if not isinstance(row, ParamSpec):
        raise TypeError(f"FollowerParams.{name}: declare it with param(default, unit, doc)")
    if annotation not in (bool, int, float, str):
        raise TypeError(f"FollowerParams.{name}: type {annotation!r} is not bool, int, float "
                        "or str")
    return replace(row, name=name, type=annotation)
