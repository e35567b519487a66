"""Several formations in one airspace (the ``formations:`` list, docs/running.md): each with
its own prefix, target, law file and size; missing keys take the top-level sections.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from formation_follower.sim.scenario.checks import KeyChecks
from formation_follower.sim.scenario.sections import FollowerSpec, FormationSpec, TargetSpec

__all__ = ["ENTRY_KEYS", "FORMATION_KEYS", "FormationChecks", "FormationEntry"]

FORMATION_KEYS = ("size", "side", "altitude")
ENTRY_KEYS = ("prefix", *FORMATION_KEYS, "target", "follower")
_PREFIX = re.compile(r"[a-z][a-z0-9_]*")  # one ROS name token


@dataclass
class FormationEntry:
    """One formation of the airspace; its UAVs are ``<prefix>/uav<i>``."""

    prefix: str
    formation: FormationSpec
    target: TargetSpec
    follower: FollowerSpec

    def to_dict(self) -> dict[str, Any]:
        """The entry as a plain mapping (every key filled in)."""
        return {"prefix": self.prefix, "size": int(self.formation.size),
                "side": float(self.formation.side),
                "altitude": float(self.formation.altitude),
                "target": {"height": float(self.target.height), "path": self.target.path},
                "follower": {"file": str(self.follower.file),
                             "overrides": dict(self.follower.overrides)}}


class FormationChecks:
    """Reads ``formations:`` with a ``ScenarioValidator``'s section readers."""

    def __init__(self, checks: Any) -> None:
        self.checks = checks

    def entries(self, value: Any, seed: int,
                defaults: tuple[FormationSpec, TargetSpec, FollowerSpec]) -> list[FormationEntry]:
        """The validated list (empty for None); ``defaults``: the top-level sections."""
        c: KeyChecks = self.checks
        if value is None:
            return []
        if not isinstance(value, list) or not value:
            raise c.fail("formations", value, "must be a non-empty list of formations")
        formation, target, follower = defaults
        out: list[FormationEntry] = []
        for i, item in enumerate(value):
            where = f"formations[{i}]"
            if not isinstance(item, Mapping):
                raise c.fail(where, item, f"must be a mapping of {', '.join(ENTRY_KEYS)}")
            for key in item:
                if key not in ENTRY_KEYS:
                    raise c.fail(f"{where}.{key}", item[key],
                                 f"unknown key (known: {', '.join(ENTRY_KEYS)})")
            prefix = item.get("prefix")
            if not isinstance(prefix, str) or not _PREFIX.fullmatch(prefix):
                raise c.fail(f"{where}.prefix", prefix,
                             "must be a lower-case name token ([a-z][a-z0-9_]*)")
            if prefix in {e.prefix for e in out}:
                raise c.fail(f"{where}.prefix", prefix, "used by an earlier formation")
            form = self.checks.formation_keys(item, where, formation)
            out.append(FormationEntry(
                prefix=prefix, formation=form,
                target=self.checks.target_keys(self._mapping(item, "target", where), seed,
                                               form, f"{where}.target", target),
                follower=self.checks.follower_keys(self._mapping(item, "follower", where),
                                                   f"{where}.follower", follower)))
        return out

    def _mapping(self, item: Mapping[str, Any], key: str, where: str) -> Mapping[str, Any]:
        got = item.get(key)
        if got is None:
            return {}
        if not isinstance(got, Mapping):
            raise self.checks.fail(f"{where}.{key}", got, "must be a mapping")
        return got
