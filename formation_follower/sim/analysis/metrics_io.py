"""Writing ``metrics.json`` (strict JSON): the metrics of ``compute_metrics`` and extra entries."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["json_safe", "write_metrics"]


def json_safe(value: Any) -> Any:
    """Plain JSON values: numpy -> Python, NaN/inf -> None, tuples/arrays -> lists, paths -> str."""
    if isinstance(value, Mapping):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return json_safe(value.tolist())
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    return value


def write_metrics(
    path: str | os.PathLike[str],
    metrics: Mapping[str, Any],
    extra: Mapping[str, Any] | None = None,
) -> Path:
    """Write ``metrics.json`` (indented, no NaN): the metrics, then ``extra`` top-level entries.

    An ``extra`` key that is also a metric key is a ``ValueError``; returns the path.
    """
    doc = dict(json_safe(metrics))
    for key, value in (extra or {}).items():
        if key in doc:
            raise ValueError(f"write_metrics extra key {key!r}: clashes with a metric key")
        doc[str(key)] = json_safe(value)
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(json.dumps(doc, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    return p
