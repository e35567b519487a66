"""Reading the follower's parameters from a YAML file, the ROS 2 form or the thesis's flat
form (figures 33-35), and printing them with their units."""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from .follower_params import PARAM_SPECS, FollowerParams, flattened, make_params
from .specs import ParameterError


def _yaml_error_line(path: Path, text: str, err: yaml.YAMLError) -> str:
    """One line for a YAML syntax error, naming the key and raw value of that line."""
    mark = getattr(err, "problem_mark", None)
    if mark is None:
        return f"{path}: not valid YAML ({err})"
    lines = text.splitlines()
    raw = lines[mark.line] if mark.line < len(lines) else ""
    m = re.match(r"\s*([^:#]+?)\s*:\s*(.*?)\s*(#.*)?$", raw)
    if m:
        return (f"{path}: {m.group(1)} = {m.group(2)!r} (line {mark.line + 1}): not a valid "
                f"value ({getattr(err, 'problem', err)})")
    return f"{path}: line {mark.line + 1}: not valid YAML ({getattr(err, 'problem', err)})"


def extract_ros_parameters(doc: Any, node_name: str | None = None) -> dict[str, Any]:
    """The parameters of a file: the ``ros__parameters`` of every section matching
    ``node_name`` (or ``/**``, any namespace), merged in file order; or the flat mapping."""
    if not isinstance(doc, dict):
        raise ParameterError("parameter file: top level must be a mapping")
    sections = [(k, v) for k, v in doc.items()
                if isinstance(v, dict) and "ros__parameters" in v]
    if not sections:
        return dict(doc)
    merged: dict[str, Any] = {}
    for key, sec in sections:
        key = str(key)
        if key in ("/**", "**") or node_name is None or key.rstrip("/").split("/")[-1] in (
                node_name, "**"):
            params = sec["ros__parameters"] or {}
            if not isinstance(params, dict):
                raise ParameterError(f"parameter file: {key}.ros__parameters must be a mapping")
            merged.update(params)
    return merged


def load_params_file(path: str | Path, overrides: Mapping[str, Any] | None = None,
                     warnings: list[str] | None = None,
                     node_name: str | None = "follower") -> FollowerParams:
    """Read and validate a parameter file with ``overrides`` over its values; ``warnings``
    receives the unknown-key and no-effect lines. ParameterError: one line."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ParameterError(f"{path}: no such parameter file") from None
    except OSError as e:
        raise ParameterError(f"{path}: cannot read ({e.strerror})") from None
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise ParameterError(_yaml_error_line(path, text, e)) from None
    if doc is None:
        doc = {}
    try:
        values = flattened(extract_ros_parameters(doc, node_name))
    except ParameterError as e:
        raise ParameterError(f"{path}: {e}") from None
    found: list[str] = []
    params = make_params(values, where=str(path), warnings=found)
    if overrides:
        # over the file's own values: the resolved ones would warn each no-effect key
        # again and hold an algorithm that an override of controlInput contradicts
        more: list[str] = []
        params = make_params({**values, **flattened(overrides)}, where=f"{path} (overrides)",
                             warnings=more)
        seen = {w.removeprefix(f"{path}: ") for w in found}
        found += [w for w in more if w.removeprefix(f"{path} (overrides): ") not in seen]
    if warnings is not None:
        warnings.extend(found)
    return params


def format_params(params: FollowerParams) -> str:
    """A readable table of every resolved parameter with unit and description."""
    rows = []
    for spec in PARAM_SPECS:
        v = params.values[spec.name]
        flag = " (runtime)" if spec.runtime else ("" if spec.effect else " (no effect)")
        rows.append(f"{spec.name:24s} {v!s:>22s} {spec.unit:12s} {spec.description}{flag}")
    return "\n".join(rows)
