"""Validation of the ``faults`` block of a scenario.

:class:`FaultChecks` reads the raw ``faults`` mapping into a
:class:`~formation_follower.sim.world.faults.FaultSpec` (lost messages, detection
latency, outliers, a camera blackout of the target, UAVs killed mid-run), raising one-line
:class:`~formation_follower.sim.scenario.checks.ScenarioError` s that name the key
(``faults.kill[0].uav``, ``faults.blackout[1][0]``).

Units: seconds (latency, blackout start and duration, kill time), fractions in
[0, 1] (drop and outlier rates); UAVs are numbered 1..N.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from formation_follower.sim.scenario.checks import KeyChecks
from formation_follower.sim.world.faults import (
    INTRUDER_TOPICS,
    FaultSpec,
    IntruderSpec,
    LieSpec,
)

__all__ = ["FaultChecks"]


class FaultChecks(KeyChecks):
    """Reads the ``faults`` block into a :class:`FaultSpec`, raising one-line errors."""

    def faults(self, raw: Mapping[str, Any], size: int, duration: float) -> FaultSpec:
        """The ``faults`` block of the raw scenario ``raw``; kills need N and the duration."""
        fa = self.section(raw, "faults", ("drop_rate", "latency", "outlier_rate", "kill",
                                          "blackout", "liar", "intruder"))
        return FaultSpec(
            drop_rate=self.number("faults.drop_rate", fa.get("drop_rate", 0.0),
                                  low=0.0, high=1.0),
            latency=self.number("faults.latency", fa.get("latency", 0.0), low=0.0),
            outlier_rate=self.number("faults.outlier_rate", fa.get("outlier_rate", 0.0),
                                     low=0.0, high=1.0),
            kill=self.kills(fa.get("kill"), size, duration),
            blackout=self.spans(fa.get("blackout")),
            liar=self.liars(fa.get("liar"), size, duration),
            intruder=self.intruders(fa.get("intruder"), size, duration),
        )

    def items(self, key: str, value: Any, required: tuple[str, ...],
              optional: tuple[str, ...]) -> list[tuple[str, Mapping[str, Any]]]:
        """``value`` as a list of mappings with the ``required`` keys (and ``optional``
        ones): (``key[i]``, item) pairs."""
        if value is None:
            return []
        form = "{" + ", ".join(required) + "}"
        if not isinstance(value, list):
            raise self.fail(key, value, f"must be a list of {form}")
        out = []
        for i, item in enumerate(value):
            k = f"{key}[{i}]"
            if not isinstance(item, Mapping) or not set(required) <= set(item) or (
                    set(item) - set(required) - set(optional)):
                raise self.fail(k, item, f"must be {form} (optional: {', '.join(optional)})")
            out.append((k, item))
        return out

    def pair(self, key: str, value: Any) -> tuple[float, float]:
        if not (isinstance(value, (list, tuple)) and len(value) == 2):
            raise self.fail(key, value, "must be [x, y]")
        return self.number(f"{key}[0]", value[0]), self.number(f"{key}[1]", value[1])

    def liars(self, value: Any, size: int, duration: float) -> list[LieSpec]:
        """``faults.liar``: [{uav, at, offset: [x, y] (m), until (s, optional)}]."""
        out = []
        for k, item in self.items("faults.liar", value, ("uav", "at", "offset"), ("until",)):
            at = self.number(f"{k}.at", item["at"], low=0.0, high=duration)
            until = self.number(f"{k}.until", item.get("until", duration), low=at)
            out.append(LieSpec(self.integer(f"{k}.uav", item["uav"], low=1, high=size), at,
                               self.pair(f"{k}.offset", item["offset"]), until))
        return out

    def intruders(self, value: Any, size: int, duration: float) -> list[IntruderSpec]:
        """``faults.intruder``: [{topic: /uav<i>/<one of INTRUDER_TOPICS>, at, until
        (default: the end), offset: [a, b], node: /name}]."""
        out = []
        for k, item in self.items("faults.intruder", value, ("topic", "at"),
                                  ("until", "offset", "node")):
            topic = item["topic"]
            ns, _, suffix = str(topic).strip("/").partition("/")
            index = ns[3:] if ns.startswith("uav") else ""
            if not (str(topic).startswith("/") and index.isdigit() and
                    1 <= int(index) <= size and suffix in INTRUDER_TOPICS):
                raise self.fail(f"{k}.topic", topic, f"must be /uav<1..{size}>/<"
                                f"{' | '.join(INTRUDER_TOPICS)}>")
            node = str(item.get("node", "/intruder"))
            if not node.startswith("/") or node.endswith("/"):
                raise self.fail(f"{k}.node", node, "must be a fully qualified node name")
            at = self.number(f"{k}.at", item["at"], low=0.0, high=duration)
            until = self.number(f"{k}.until", item.get("until", duration), low=at)
            offset = self.pair(f"{k}.offset", item["offset"]) if "offset" in item else (
                IntruderSpec.offset)
            out.append(IntruderSpec(str(topic), at, until, offset, node))
        return out

    def spans(self, value: Any) -> list[tuple[float, float]]:
        if value is None:
            return []
        if not isinstance(value, list):
            raise self.fail("faults.blackout", value, "must be a list of [start, duration]")
        out = []
        for i, item in enumerate(value):
            key = f"faults.blackout[{i}]"
            if not (isinstance(item, (list, tuple)) and len(item) == 2):
                raise self.fail(key, item, "must be [start s, duration s]")
            out.append((self.number(f"{key}[0]", item[0], low=0.0),
                        self.number(f"{key}[1]", item[1], low=0.0)))
        return out

    def kills(self, value: Any, size: int, duration: float) -> list[tuple[int, float]]:
        if value is None:
            return []
        if not isinstance(value, list):
            raise self.fail("faults.kill", value, "must be a list of {uav: i, at: t}")
        out = []
        for i, item in enumerate(value):
            key = f"faults.kill[{i}]"
            if isinstance(item, Mapping):
                extra = set(item) - {"uav", "at"}
                if extra or "uav" not in item or "at" not in item:
                    raise self.fail(key, item, "must be {uav: i, at: t}")
                uav, at = item["uav"], item["at"]
            elif isinstance(item, (list, tuple)) and len(item) == 2:
                uav, at = item
            else:
                raise self.fail(key, item, "must be {uav: i, at: t}")
            u = self.integer(f"{key}.uav", uav, low=1, high=size)
            t = self.number(f"{key}.at", at, low=0.0, high=duration)
            out.append((u, t))
        return out
