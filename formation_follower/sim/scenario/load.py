"""Loading a scenario file (the format: docs/running.md): read, ``--set``, validate.

A wrong scenario is refused before anything runs, in one line naming the file, the
dotted key, the value and the reason (``scenario x.yaml: formation.size = 0: must be >= 1``).
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from formation_follower.sim.scenario.checks import ScenarioError
from formation_follower.sim.scenario.formations import FormationEntry
from formation_follower.sim.scenario.overrides import apply_sets
from formation_follower.sim.scenario.sections import (
    DEFAULT_DURATION,
    DEFAULT_SEED,
    SCENARIO_KEYS,
    CameraSpec,
    FollowerSpec,
    FormationSpec,
    TargetSpec,
    TerrainSpec,
    TrackerSpec,
)
from formation_follower.sim.scenario.validation import ScenarioValidator
from formation_follower.sim.scenario.yaml_io import parse_yaml, plain
from formation_follower.sim.world.faults import FaultSpec
from formation_follower.sim.world.target_path import TargetPath
from formation_follower.sim.world.terrain import Terrain

__all__ = ["Scenario", "load_scenario"]


@dataclass
class Scenario:
    """A validated scenario: ``duration`` simulated s, ``seed`` of every draw, the sections.

    ``formations`` empty: the one formation of ``formation``, ``target``, ``follower``.
    """

    duration: float = DEFAULT_DURATION
    seed: int = DEFAULT_SEED
    formation: FormationSpec = field(default_factory=FormationSpec)
    target: TargetSpec = field(default_factory=TargetSpec)
    terrain: TerrainSpec = field(default_factory=TerrainSpec)
    follower: FollowerSpec = field(default_factory=FollowerSpec)
    camera: CameraSpec = field(default_factory=CameraSpec)
    tracker: TrackerSpec = field(default_factory=TrackerSpec)
    faults: FaultSpec = field(default_factory=FaultSpec)
    formations: list[FormationEntry] = field(default_factory=list)
    source: Path | None = None

    @classmethod
    def from_dict(
        cls,
        raw: Mapping[str, Any] | None,
        source: str | os.PathLike[str] | None = None,
        base_dir: str | os.PathLike[str] | None = None,
    ) -> Scenario:
        """Validate a mapping (None: all defaults) and fill in the defaults; ``base_dir``
        (default ``source``'s folder) is searched first for the follower file."""
        if base_dir is None and source is not None:
            base_dir = Path(source).parent
        return cls(**ScenarioValidator(source, base_dir).sections(raw))

    def build_terrain(self) -> Terrain:
        """The terrain model."""
        return self.terrain.build()

    def build_path(self) -> TargetPath:
        """The target's path model (a random one seeded by :attr:`seed`)."""
        return self.target.build_path(self.seed)

    def rng(self) -> np.random.Generator:
        """A fresh ``numpy.random.Generator`` seeded with :attr:`seed`."""
        return np.random.default_rng(self.seed)

    def to_dict(self) -> dict[str, Any]:
        """A JSON- and YAML-safe mapping of every key; ``from_dict`` gives it back."""
        doc = {
            "duration": float(self.duration),
            "seed": int(self.seed),
            "formation": {
                "size": int(self.formation.size),
                "side": float(self.formation.side),
                "altitude": float(self.formation.altitude),
            },
            "target": {"height": float(self.target.height), "path": plain(self.target.path)},
            "terrain": plain(self.terrain.raw),
            "follower": {
                "file": str(self.follower.file),
                "overrides": plain(self.follower.overrides),
            },
            "camera": {
                "noise_px": float(self.camera.noise_px),
                "rate": float(self.camera.rate),
                "render": bool(self.camera.render),
            },
            "tracker": {"constraints": str(self.tracker.constraints)},
            "faults": {
                "drop_rate": float(self.faults.drop_rate),
                "latency": float(self.faults.latency),
                "outlier_rate": float(self.faults.outlier_rate),
                "kill": [{"uav": int(u), "at": float(t)} for u, t in self.faults.kill],
                "blackout": [[float(a), float(d)] for a, d in self.faults.blackout],
                **self._trust_faults(),
            },
        }
        if self.formations:
            doc["formations"] = [plain(e.to_dict()) for e in self.formations]
        return doc

    def _trust_faults(self) -> dict[str, Any]:
        """``faults.liar`` and ``faults.intruder``, when there are any."""
        out: dict[str, Any] = {}
        if self.faults.liar:
            out["liar"] = [{"uav": s.uav, "at": s.at, "until": s.until,
                            "offset": list(s.offset)} for s in self.faults.liar]
        if self.faults.intruder:
            out["intruder"] = [{"topic": s.topic, "at": s.at, "until": s.until,
                                "offset": list(s.offset), "node": s.node}
                               for s in self.faults.intruder]
        return out


def load_scenario(path: str | os.PathLike[str], sets: Iterable[str] = ()) -> Scenario:
    """Read, amend with ``dotted.key=value`` ``sets`` and validate a scenario file."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(f"scenario {path}: file not found") from None
    except OSError as err:
        raise ScenarioError(f"scenario {path}: cannot read ({err.strerror})") from None
    try:
        raw = parse_yaml(text)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        at = f" at line {mark.line + 1}" if mark is not None else ""
        problem = getattr(err, "problem", None) or str(err).splitlines()[0]
        raise ScenarioError(f"scenario {path}: invalid YAML{at}: {problem}") from None
    if raw is not None and not isinstance(raw, Mapping):
        raise ScenarioError(
            f"scenario {path}: must be a mapping of {', '.join(SCENARIO_KEYS)}, "
            f"not {type(raw).__name__}"
        )
    raw = apply_sets(raw, sets, source=path)
    return Scenario.from_dict(raw, source=path, base_dir=p.resolve().parent)
