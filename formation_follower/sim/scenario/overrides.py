"""The ``--set dotted.key=value`` overrides of a scenario file.

:func:`apply_sets` applies assignments such as ``formation.size=6`` or
``follower.overrides.alpha=1.25`` to the raw scenario mapping before validation.
The value is parsed as YAML (:func:`~formation_follower.sim.scenario.yaml_io.parse_yaml`);
the dotted key walks (and creates) nested mappings. Errors are one-line
:class:`~formation_follower.sim.scenario.checks.ScenarioError` s naming the key.

Units and frames are those of the key that is set (see docs/design.md section 4).
"""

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
    """Apply ``--set dotted.key=value`` assignments to a raw scenario mapping.

    Parameters
    ----------
    raw : Mapping or None
        The scenario as read from YAML; not modified.
    sets : iterable of str
        Assignments ``"formation.size=6"``, ``"follower.overrides.alpha=1.25"``. The
        value is parsed as YAML (``true``, ``[1, 2]``, ``{uav: 2, at: 30}``, ``1e-3``);
        missing intermediate mappings are created; a whole block can be replaced
        (``target.path={type: circle, radius: 10, speed: 1}``).
    source : str or path-like, optional
        Scenario file name for the messages.

    Returns
    -------
    dict
        A new mapping with the assignments applied, in order.

    Raises
    ------
    ScenarioError
        No ``=``, an empty key part, an unknown top-level key, a value that is not
        YAML, or a path through a value that is not a mapping.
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
