"""One dataclass per block of a scenario file (docs/running.md), defaulting to the thesis'
test run (about 0.8 m/s, 40 s out, a 10 s pause). Metres, seconds, Hz, pixels; ENU.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from formation_follower.sim.world.target import make_path
from formation_follower.sim.world.target_path import TargetPath
from formation_follower.sim.world.terrain import Terrain, make_terrain

__all__ = [
    "DEFAULT_DURATION",
    "DEFAULT_SEED",
    "SCENARIO_KEYS",
    "TRACKER_CONSTRAINTS",
    "DEFAULT_FOLLOWER_FILE",
    "FormationSpec",
    "TargetSpec",
    "TerrainSpec",
    "FollowerSpec",
    "CameraSpec",
    "TrackerSpec",
    "thesis_path",
]

#: Top-level keys of a scenario file.
SCENARIO_KEYS = (
    "duration",
    "seed",
    "formation",
    "target",
    "terrain",
    "follower",
    "camera",
    "tracker",
    "faults",
    "formations",
)
#: The MRS tracker constraint sets.
TRACKER_CONSTRAINTS = ("slow", "medium", "fast")
#: Follower parameter file used when the scenario names none.
DEFAULT_FOLLOWER_FILE = "mixing.yaml"
DEFAULT_DURATION = 60.0  # simulated seconds
DEFAULT_SEED = 0


def thesis_path() -> dict[str, Any]:
    return {
        "type": "waypoints",
        "points": [[0.0, 0.0], [32.0, 0.0], [0.0, 0.0]],
        "speed": 0.8,
        "pauses": [[40.0, 10.0]],
    }


@dataclass
class FormationSpec:
    """``size`` N UAVs (1: a single follower) on an N-gon of ``side`` m, ``altitude`` m up."""

    size: int = 3
    side: float = 6.0
    altitude: float = 7.0


@dataclass
class TargetSpec:
    """``height`` m above ground (the thesis' target UAV: 3.0; a UGV 0.5); the raw ``path``."""

    height: float = 3.0
    path: dict[str, Any] = field(default_factory=thesis_path)

    def build_path(self, seed: int = 0) -> TargetPath:
        """The path model; ``seed`` seeds a random path that gives none."""
        return make_path(self.path, seed)


@dataclass
class TerrainSpec:
    """The ground: ``flat``, ``plane`` or ``hill``, and the raw block."""

    type: str = "flat"
    raw: dict[str, Any] = field(default_factory=lambda: {"type": "flat"})

    def build(self) -> Terrain:
        """Build the terrain model of :attr:`raw`."""
        return make_terrain(self.raw)


@dataclass
class FollowerSpec:
    """The follower's parameter file (absolute once loaded: the scenario's folder first, then
    the package's config) and thesis key -> value overrides on top."""

    file: Path = field(default_factory=lambda: Path(DEFAULT_FOLLOWER_FILE))
    overrides: dict[str, Any] = field(default_factory=dict)


@dataclass
class CameraSpec:
    """The simulated camera of (36): pixel noise std px, rate Hz, ``render``: the detector."""

    noise_px: float = 0.0
    rate: float = 30.0
    render: bool = False


@dataclass
class TrackerSpec:
    """The MPC stand-in's MRS constraint set."""

    constraints: str = "medium"
