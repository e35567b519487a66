"""The ``--set dotted.key=value`` overrides of a scenario file (units: the key's)."""

from __future__ import annotations

import copy
import os
from collections.abc import Iterable, Mapping
from typing import Any

import yaml

from formation_follower.sim.scenario.checks import ScenarioError
from formation_follower.sim.scenario.sections import SCENARIO_KEYS
from formation_follower.sim.scenario.yaml_io import parse_yaml

__all__ = ["apply_sets"]


def apply_sets(
    raw: Mapping[str, Any] | None,
    sets: Iterable[str] = (),
    source: str | os.PathLike[str] | None = None,
) -> dict[str, Any]:
    """A copy of ``raw`` with the assignments applied in order (``formation.size=6``).

    Values are YAML (``[1, 2]``, ``{uav: 2, at: 30}``); missing mappings are created, a
    whole block can be replaced. ScenarioError names the key.
    """
    out: dict[str, Any] = copy.deepcopy(dict(raw)) if raw else {}
    where = f"scenario {source}" if source is not None else "scenario"
    for item in sets:
        key, sep, text = str(item).partition("=")
        key = key.strip()
        parts = key.split(".")
        if not sep or not key or any(not p for p in parts):
            raise ScenarioError(f"{where}: --set {item!r}: expected dotted.key=value", key, item,
                                "expected dotted.key=value")
        try:
            value = parse_yaml(text)
        except yaml.YAMLError as err:
            reason = f"value is not valid YAML ({str(err).splitlines()[0]})"
            raise ScenarioError.for_key(source, key, text, reason) from None
        if parts[0] not in SCENARIO_KEYS:
            raise ScenarioError.for_key(source, key, value,
                                        f"unknown top-level key {parts[0]!r} "
                                        f"(known: {', '.join(SCENARIO_KEYS)})")
        node = out
        for i, part in enumerate(parts[:-1]):
            child = node.get(part)
            if child is None:
                child = node[part] = {}
            elif not isinstance(child, dict):
                raise ScenarioError.for_key(source, ".".join(parts[: i + 1]), child,
                                            f"is not a mapping, cannot set {key}")
            node = child
        node[parts[-1]] = value
    return out
