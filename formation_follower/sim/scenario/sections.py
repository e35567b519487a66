"""The sections of a scenario file (docs/design.md section 4) and their defaults.

One dataclass per block of the file: :class:`FormationSpec`, :class:`TargetSpec`,
:class:`TerrainSpec`, :class:`FollowerSpec`, :class:`CameraSpec` and
:class:`TrackerSpec` (the ``faults`` block is
:class:`~formation_follower.sim.world.faults.FaultSpec`), with the top-level key
list :data:`SCENARIO_KEYS`. The defaults are the thesis test run (about 0.8 m/s,
40 s out, a 10 s pause at the turn). Reading a raw mapping into these classes is
:mod:`formation_follower.sim.scenario.validation`.

Units: metres, seconds, m/s, Hz, pixels; positions in the world frame (ENU).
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
    """The formation: ``size`` N UAVs on a regular N-gon of side ``side``.

    Attributes
    ----------
    size : int
        Number of UAVs N, >= 1 (>= 3 for a formation; 1 = a single follower).
    side : float
        Distance a between neighbours at the start, metres, > 0.
    altitude : float
        Height of every UAV above the ground under it, metres, > target height.
    """

    size: int = 3
    side: float = 6.0
    altitude: float = 7.0


@dataclass
class TargetSpec:
    """The followed target.

    Attributes
    ----------
    height : float
        Height of the target above the ground, metres, >= 0 (the thesis's simulated
        target UAV flew at 3.0; 0.5 is a UGV).
    path : dict
        The ``target.path`` block as given (``type`` and its parameters, see
        :func:`formation_follower.sim.world.target.make_path`); validated on load.
    """

    height: float = 3.0
    path: dict[str, Any] = field(default_factory=thesis_path)

    def build_path(self, seed: int = 0) -> TargetPath:
        """Build the horizontal path model of :attr:`path` (``seed``: a random path's, unless
        it gives its own)."""
        return make_path(self.path, seed)


@dataclass
class TerrainSpec:
    """The ground.

    Attributes
    ----------
    type : str
        ``flat``, ``plane`` or ``hill``.
    raw : dict
        The ``terrain`` block as given (see
        :func:`formation_follower.sim.world.terrain.make_terrain`); validated on load.
    """

    type: str = "flat"
    raw: dict[str, Any] = field(default_factory=lambda: {"type": "flat"})

    def build(self) -> Terrain:
        """Build the terrain model of :attr:`raw`."""
        return make_terrain(self.raw)


@dataclass
class FollowerSpec:
    """The follower's parameter file and per-scenario overrides.

    Attributes
    ----------
    file : Path
        Parameter file (ROS 2 or flat YAML, thesis key names). After loading it is
        the absolute path found by :func:`formation_follower.paths.resolve_config`
        (the scenario's folder first, then the package's config folder).
    overrides : dict
        Thesis key -> value, applied on top of the file (validated by the
        parameter module when the follower is built).
    """

    file: Path = field(default_factory=lambda: Path(DEFAULT_FOLLOWER_FILE))
    overrides: dict[str, Any] = field(default_factory=dict)


@dataclass
class CameraSpec:
    """The simulated camera (the thesis camera of section 4.4 and eq. (36)).

    Attributes
    ----------
    noise_px : float
        Standard deviation of the Gaussian noise added to each detection, pixels, >= 0.
    rate : float
        Detection rate, Hz, > 0.
    render : bool
        True: rendered images go through the marker detector instead of the
        geometric projection.
    """

    noise_px: float = 0.0
    rate: float = 30.0
    render: bool = False


@dataclass
class TrackerSpec:
    """The MPC stand-in.

    Attributes
    ----------
    constraints : str
        MRS constraint set: ``slow``, ``medium`` or ``fast``.
    """

    constraints: str = "medium"
