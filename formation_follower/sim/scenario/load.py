"""The scenario file of docs/design.md section 4: loading, defaults, ``--set``, validation.

A scenario is a YAML file read by ``formation-sim``::

    duration: 60.0
    seed: 0
    formation: {size: 3, side: 6.0, altitude: 7.0}
    target:
      height: 3.0
      path: {type: waypoints, points: [[0, 0], [32, 0], [0, 0]], speed: 0.8,
             pauses: [[40.0, 10.0]]}
    terrain: {type: flat}
    follower: {file: mixing.yaml, overrides: {alpha: 1.5}}
    camera: {noise_px: 0.0, rate: 30.0, render: false}
    tracker: {constraints: medium}
    faults: {drop_rate: 0.0, latency: 0.0, outlier_rate: 0.0, kill: [{uav: 2, at: 30.0}]}

Every key is optional; a missing key takes the value above (the thesis test run,
section 3: about 0.8 m/s, 40 s out, a 10 s pause at the turn, 60 s in all; the
follower file defaults to ``mixing.yaml`` without overrides). A wrong scenario is
refused before anything runs with a :class:`ScenarioError` whose message is one line
naming the file, the dotted key, the value and the reason::

    scenario config/x.yaml: formation.size = 0: must be >= 1

Units: metres, seconds, m/s, Hz, pixels; positions in the world frame (ENU).

The file's parts live in small modules:
:mod:`~formation_follower.sim.scenario.sections` (the section dataclasses and
defaults), :mod:`~formation_follower.sim.scenario.faults` (the ``faults`` block, read into
:class:`~formation_follower.sim.world.faults.FaultSpec`),
:mod:`~formation_follower.sim.scenario.checks` (:class:`ScenarioError` and the typed key checks),
:mod:`~formation_follower.sim.scenario.validation` (raw mapping -> :class:`Scenario`),
:mod:`~formation_follower.sim.scenario.overrides` (``--set``) and
:mod:`~formation_follower.sim.scenario.yaml_io` (YAML parsing).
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
    """A validated scenario (docs/design.md section 4).

    Attributes
    ----------
    duration : float
        Simulated seconds, > 0.
    seed : int
        Seed of every random draw, >= 0 (see :meth:`rng`).
    formation, target, terrain, follower, camera, tracker, faults
        The sections, see their classes.
    formations : list of FormationEntry
        Several formations in one airspace (``sim.scenario.formations``); empty: the one
        formation of ``formation``, ``target`` and ``follower``.
    source : Path or None
        The file it was loaded from (not part of :meth:`to_dict`).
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
        """Validate a scenario mapping (as read from YAML) and fill in the defaults.

        Parameters
        ----------
        raw : Mapping or None
            The scenario's keys (None: all defaults).
        source : str or path-like, optional
            Name of the file, for the messages and :attr:`source`.
        base_dir : str or path-like, optional
            Folder the follower file is searched in first; default the folder of
            ``source``.

        Raises
        ------
        ScenarioError
            One line naming the key, the value and the reason.
        """
        if base_dir is None and source is not None:
            base_dir = Path(source).parent
        return cls(**ScenarioValidator(source, base_dir).sections(raw))

    def build_terrain(self) -> Terrain:
        """The terrain model."""
        return self.terrain.build()

    def build_path(self) -> TargetPath:
        """The target's horizontal path model (a random one seeded by :attr:`seed`)."""
        return self.target.build_path(self.seed)

    def rng(self) -> np.random.Generator:
        """A fresh ``numpy.random.Generator`` seeded with :attr:`seed`."""
        return np.random.default_rng(self.seed)

    def to_dict(self) -> dict[str, Any]:
        """The scenario as a JSON- and YAML-safe mapping with every key filled in.

        ``Scenario.from_dict(s.to_dict())`` gives back an equal scenario (apart from
        :attr:`source`). ``follower.file`` is the absolute path as a string.
        """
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
        """``faults.liar`` and ``faults.intruder``, when there are any (docs/security.md)."""
        out: dict[str, Any] = {}
        if self.faults.liar:
            out["liar"] = [{"uav": s.uav, "at": s.at, "until": s.until,
                            "offset": list(s.offset)} for s in self.faults.liar]
        if self.faults.intruder:
            out["intruder"] = [{"topic": s.topic, "at": s.at, "until": s.until,
                                "offset": list(s.offset), "node": s.node}
                               for s in self.faults.intruder]
        return out


# --------------------------------------------------------------------------- loading


def load_scenario(path: str | os.PathLike[str], sets: Iterable[str] = ()) -> Scenario:
    """Read, amend (``--set``) and validate a scenario file.

    Parameters
    ----------
    path : str or path-like
        The YAML file. The follower file is searched relative to its folder first.
    sets : iterable of str
        ``dotted.key=value`` assignments applied before validation, see :func:`apply_sets`.

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        The file is missing or not YAML, or any key is wrong (one line).
    """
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
