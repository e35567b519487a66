"""Argument checks: each returns the value as a float or raises a one-line ``ValueError``."""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable

__all__ = ["finite", "nonneg", "point", "positive"]


def finite(name: str, value: object) -> float:
    """Return ``value`` as a float; ``ValueError`` unless it is a finite real number."""
    if isinstance(value, bool) or not isinstance(value, (numbers.Real, str)):
        raise ValueError(f"{name} {value!r}: not a number")
    try:
        v = float(value)
    except ValueError:
        raise ValueError(f"{name} {value!r}: not a number") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} {value!r}: must be finite")
    return v


def positive(name: str, value: object) -> float:
    """Return ``value`` as a float; ``ValueError`` unless finite and > 0."""
    v = finite(name, value)
    if not v > 0.0:
        raise ValueError(f"{name} {value!r}: must be finite and > 0")
    return v


def nonneg(name: str, value: object) -> float:
    """Return ``value`` as a float; ``ValueError`` unless finite and >= 0."""
    v = finite(name, value)
    if not v >= 0.0:
        raise ValueError(f"{name} {value!r}: must be finite and >= 0")
    return v


def point(name: str, p: object) -> tuple[float, float]:
    """Return ``p`` as an ``(x, y)`` float tuple; ``ValueError`` unless two finite numbers."""
    try:
        if not isinstance(p, Iterable):
            raise TypeError(p)
        x, y = p
    except (TypeError, ValueError):
        raise ValueError(f"{name} {p!r}: not a 2-D point (x, y)") from None
    return finite(f"{name} x", x), finite(f"{name} y", y)
