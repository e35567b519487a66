"""The scenario file of DESIGN.md section 3: loading, defaults, ``--set``, validation.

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
"""

from __future__ import annotations

import copy
import math
import os
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from formation_follower.paths import resolve_config
from formation_follower.sim.target_path import TargetPath, make_path
from formation_follower.sim.terrain import SpecError, Terrain, format_value, make_terrain

__all__ = [
    "ScenarioError",
    "SCENARIO_KEYS",
    "TRACKER_CONSTRAINTS",
    "DEFAULT_FOLLOWER_FILE",
    "FormationSpec",
    "TargetSpec",
    "TerrainSpec",
    "FollowerSpec",
    "CameraSpec",
    "TrackerSpec",
    "FaultSpec",
    "Scenario",
    "load_scenario",
    "apply_sets",
    "parse_yaml",
    "initial_formation",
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
)
#: The MRS tracker constraint sets.
TRACKER_CONSTRAINTS = ("slow", "medium", "fast")
#: Follower parameter file used when the scenario names none.
DEFAULT_FOLLOWER_FILE = "mixing.yaml"


def _thesis_path() -> dict[str, Any]:
    return {
        "type": "waypoints",
        "points": [[0.0, 0.0], [32.0, 0.0], [0.0, 0.0]],
        "speed": 0.8,
        "pauses": [[40.0, 10.0]],
    }


class ScenarioError(ValueError):
    """A scenario that cannot run; the message is one line.

    Parameters
    ----------
    message : str
        The full one-line message (``"scenario x.yaml: formation.size = 0: must be >= 1"``).
    key : str, optional
        Dotted scenario key at fault (``"formation.size"``).
    value : Any, optional
        The offending value.
    reason : str, optional
        Why it is refused.
    """

    def __init__(self, message: str, key: str | None = None, value: Any = None,
                 reason: str | None = None) -> None:
        super().__init__(message.replace("\n", " "))
        self.key = key
        self.value = value
        self.reason = reason

    @classmethod
    def for_key(cls, source: str | os.PathLike[str] | None, key: str, value: Any,
                reason: str) -> ScenarioError:
        """Build the standard message ``scenario <source>: <key> = <value>: <reason>``."""
        where = f"scenario {source}" if source is not None else "scenario"
        return cls(f"{where}: {key} = {format_value(value)}: {reason}", key, value, reason)


# --------------------------------------------------------------------------- YAML


class _Loader(yaml.SafeLoader):
    """Safe YAML loader that also reads ``1e-3`` as a float (YAML 1.2, not 1.1)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
        |[-+]?\.[0-9_]+(?:[eE][-+]?[0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)


def parse_yaml(text: str) -> Any:
    """Parse YAML text safely; ``1e-3`` is a float (as in YAML 1.2).

    Parameters
    ----------
    text : str
        YAML document.

    Raises
    ------
    yaml.YAMLError
        The text is not valid YAML.
    """
    return yaml.load(text, Loader=_Loader)  # noqa: S506 - a SafeLoader subclass


# --------------------------------------------------------------------------- sections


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
        :func:`formation_follower.sim.target_path.make_path`); validated on load.
    """

    height: float = 3.0
    path: dict[str, Any] = field(default_factory=_thesis_path)

    def build_path(self) -> TargetPath:
        """Build the horizontal path model of :attr:`path`."""
        return make_path(self.path)


@dataclass
class TerrainSpec:
    """The ground.

    Attributes
    ----------
    type : str
        ``flat``, ``plane`` or ``hill``.
    raw : dict
        The ``terrain`` block as given (see
        :func:`formation_follower.sim.terrain.make_terrain`); validated on load.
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


@dataclass
class FaultSpec:
    """Injected faults.

    Attributes
    ----------
    drop_rate : float
        Fraction of detection and neighbour messages lost, in [0, 1].
    latency : float
        Delay added to every detection, seconds, >= 0.
    outlier_rate : float
        Fraction of detections replaced by a random pixel, in [0, 1].
    blackout : list of (float, float)
        ``(start, duration)``: no camera sees the target from ``start`` for ``duration``
        seconds (the target lost by everyone). Written ``[[20.0, 5.0]]``.
    kill : list of (int, float)
        ``(uav, at)``: UAV ``uav`` (1..N) stops publishing at time ``at`` seconds
        (0..duration). Written ``[{uav: 2, at: 30.0}]`` (or ``[[2, 30.0]]``).
    """

    drop_rate: float = 0.0
    latency: float = 0.0
    outlier_rate: float = 0.0
    kill: list[tuple[int, float]] = field(default_factory=list)
    blackout: list[tuple[float, float]] = field(default_factory=list)


@dataclass
class Scenario:
    """A validated scenario (DESIGN.md section 3).

    Attributes
    ----------
    duration : float
        Simulated seconds, > 0.
    seed : int
        Seed of every random draw, >= 0 (see :meth:`rng`).
    formation, target, terrain, follower, camera, tracker, faults
        The sections, see their classes.
    source : Path or None
        The file it was loaded from (not part of :meth:`to_dict`).
    """

    duration: float = 60.0
    seed: int = 0
    formation: FormationSpec = field(default_factory=FormationSpec)
    target: TargetSpec = field(default_factory=TargetSpec)
    terrain: TerrainSpec = field(default_factory=TerrainSpec)
    follower: FollowerSpec = field(default_factory=FollowerSpec)
    camera: CameraSpec = field(default_factory=CameraSpec)
    tracker: TrackerSpec = field(default_factory=TrackerSpec)
    faults: FaultSpec = field(default_factory=FaultSpec)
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
        return _Validator(source, base_dir).scenario(raw)

    def build_terrain(self) -> Terrain:
        """The terrain model."""
        return self.terrain.build()

    def build_path(self) -> TargetPath:
        """The target's horizontal path model."""
        return self.target.build_path()

    def rng(self) -> np.random.Generator:
        """A fresh ``numpy.random.Generator`` seeded with :attr:`seed`."""
        return np.random.default_rng(self.seed)

    def to_dict(self) -> dict[str, Any]:
        """The scenario as a JSON- and YAML-safe mapping with every key filled in.

        ``Scenario.from_dict(s.to_dict())`` gives back an equal scenario (apart from
        :attr:`source`). ``follower.file`` is the absolute path as a string.
        """
        return {
            "duration": float(self.duration),
            "seed": int(self.seed),
            "formation": {
                "size": int(self.formation.size),
                "side": float(self.formation.side),
                "altitude": float(self.formation.altitude),
            },
            "target": {"height": float(self.target.height), "path": _plain(self.target.path)},
            "terrain": _plain(self.terrain.raw),
            "follower": {
                "file": str(self.follower.file),
                "overrides": _plain(self.follower.overrides),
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
            },
        }


def _plain(value: Any) -> Any:
    """Deep copy into plain Python containers and scalars (tuples -> lists, numpy -> Python)."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    return copy.deepcopy(value)


# --------------------------------------------------------------------------- validation


class _Validator:
    """Reads a raw scenario mapping into a :class:`Scenario`, raising one-line errors."""

    def __init__(self, source: str | os.PathLike[str] | None,
                 base_dir: str | os.PathLike[str] | None) -> None:
        self.source = source
        self.base_dir = base_dir

    def fail(self, key: str, value: Any, reason: str) -> ScenarioError:
        return ScenarioError.for_key(self.source, key, value, reason)

    def section(self, raw: Mapping[str, Any], name: str, known: Iterable[str]) -> dict[str, Any]:
        value = raw.get(name)
        if value is None:
            return {}
        if not isinstance(value, Mapping):
            raise self.fail(name, value, "must be a mapping")
        known = tuple(known)
        for key in value:
            if key not in known:
                raise self.fail(f"{name}.{key}", value[key],
                                f"unknown key (known: {', '.join(known)})")
        return dict(value)

    def number(self, key: str, value: Any, *, low: float | None = None,
               low_open: bool = False, high: float | None = None) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise self.fail(key, value, "must be a number")
        out = float(value)
        if not math.isfinite(out):
            raise self.fail(key, value, "must be finite")
        if low is not None:
            if low_open and out <= low:
                raise self.fail(key, value, f"must be > {low:g}")
            if not low_open and out < low:
                raise self.fail(key, value, f"must be >= {low:g}")
        if high is not None and out > high:
            if low is not None:
                raise self.fail(key, value, f"must be in [{low:g}, {high:g}]")
            raise self.fail(key, value, f"must be <= {high:g}")
        return out

    def integer(self, key: str, value: Any, *, low: int | None = None,
                high: int | None = None) -> int:
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            else:
                raise self.fail(key, value, "must be an integer")
        out = int(value)
        if low is not None and high is not None and not low <= out <= high:
            raise self.fail(key, value, f"must be in {low}..{high}")
        if low is not None and out < low:
            raise self.fail(key, value, f"must be >= {low}")
        return out

    def scenario(self, raw: Mapping[str, Any] | None) -> Scenario:
        if raw is None:
            raw = {}
        if not isinstance(raw, Mapping):
            raise ScenarioError(
                f"scenario {self.source}: must be a mapping of {', '.join(SCENARIO_KEYS)}"
                if self.source is not None
                else f"scenario: must be a mapping of {', '.join(SCENARIO_KEYS)}"
            )
        for key in raw:
            if key not in SCENARIO_KEYS:
                raise self.fail(str(key), raw[key],
                                f"unknown top-level key (known: {', '.join(SCENARIO_KEYS)})")
        d = Scenario()
        duration = self.number("duration", raw.get("duration", d.duration), low=0.0, low_open=True)
        seed = self.integer("seed", raw.get("seed", d.seed), low=0)

        f = self.section(raw, "formation", ("size", "side", "altitude"))
        formation = FormationSpec(
            size=self.integer("formation.size", f.get("size", d.formation.size), low=1),
            side=self.number("formation.side", f.get("side", d.formation.side),
                             low=0.0, low_open=True),
            altitude=self.number("formation.altitude", f.get("altitude", d.formation.altitude),
                                 low=0.0, low_open=True),
        )

        tg = self.section(raw, "target", ("height", "path"))
        height = self.number("target.height", tg.get("height", d.target.height), low=0.0)
        path = tg.get("path")
        path = _thesis_path() if path is None else _plain(path)
        try:
            make_path(path)
        except SpecError as err:
            key = "target.path" if err.key == "path" else f"target.path.{err.key}"
            raise self.fail(key, err.value, err.reason) from None
        target = TargetSpec(height=height, path=path)
        if formation.altitude <= height:
            raise self.fail("formation.altitude", formation.altitude,
                            f"must be above target.height = {format_value(height)}")

        terrain_raw = raw.get("terrain")
        terrain_raw = {"type": "flat"} if terrain_raw is None else _plain(terrain_raw)
        try:
            make_terrain(terrain_raw)
        except SpecError as err:
            key = "terrain" if err.key == "terrain" else f"terrain.{err.key}"
            raise self.fail(key, err.value, err.reason) from None
        terrain = TerrainSpec(type=terrain_raw["type"], raw=terrain_raw)

        fo = self.section(raw, "follower", ("file", "overrides"))
        name = fo.get("file", DEFAULT_FOLLOWER_FILE)
        if not isinstance(name, (str, os.PathLike)) or not str(name).strip():
            raise self.fail("follower.file", name, "must be a file name")
        try:
            file = resolve_config(name, self.base_dir)
        except FileNotFoundError:
            raise self.fail("follower.file", str(name),
                            "file not found (looked relative to the scenario's folder "
                            "and the package's config folder)") from None
        overrides = fo.get("overrides")
        if overrides is None:
            overrides = {}
        if not isinstance(overrides, Mapping):
            raise self.fail("follower.overrides", overrides, "must be a mapping of thesis keys")
        for key in overrides:
            if not isinstance(key, str):
                raise self.fail(f"follower.overrides.{key}", overrides[key],
                                "key must be a string")
        follower = FollowerSpec(file=file, overrides=_plain(overrides))

        c = self.section(raw, "camera", ("noise_px", "rate", "render"))
        render = c.get("render", d.camera.render)
        if not isinstance(render, bool):
            raise self.fail("camera.render", render, "must be true or false")
        camera = CameraSpec(
            noise_px=self.number("camera.noise_px", c.get("noise_px", d.camera.noise_px), low=0.0),
            rate=self.number("camera.rate", c.get("rate", d.camera.rate), low=0.0, low_open=True),
            render=render,
        )

        tr = self.section(raw, "tracker", ("constraints",))
        constraints = tr.get("constraints", d.tracker.constraints)
        if constraints not in TRACKER_CONSTRAINTS:
            raise self.fail("tracker.constraints", constraints,
                            f"must be one of {'|'.join(TRACKER_CONSTRAINTS)}")
        tracker = TrackerSpec(constraints=constraints)

        fa = self.section(raw, "faults", ("drop_rate", "latency", "outlier_rate", "kill",
                                          "blackout"))
        faults = FaultSpec(
            drop_rate=self.number("faults.drop_rate", fa.get("drop_rate", 0.0),
                                  low=0.0, high=1.0),
            latency=self.number("faults.latency", fa.get("latency", 0.0), low=0.0),
            outlier_rate=self.number("faults.outlier_rate", fa.get("outlier_rate", 0.0),
                                     low=0.0, high=1.0),
            kill=self.kills(fa.get("kill"), formation.size, duration),
            blackout=self.spans(fa.get("blackout")),
        )
        return Scenario(
            duration=duration,
            seed=seed,
            formation=formation,
            target=target,
            terrain=terrain,
            follower=follower,
            camera=camera,
            tracker=tracker,
            faults=faults,
            source=Path(self.source) if self.source is not None else None,
        )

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


# --------------------------------------------------------------------------- loading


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


# --------------------------------------------------------------------------- start


def initial_formation(scenario: Scenario) -> list[tuple[float, float, float]]:
    """Start poses of the UAVs: a regular N-gon of side a around the target's start.

    Thesis 2.1.1: the target is in the centre and every UAV faces it. UAVs 1..N sit
    counter-clockwise, uav i's left neighbour being i-1 (seen facing the centre),
    uav 1 on the -x side of the target facing +x.

    Parameters
    ----------
    scenario : Scenario
        Uses ``formation.size`` N, ``formation.side`` a and the target path's
        position at t = 0.

    Returns
    -------
    list of (x, y, yaw)
        Per UAV 1..N: horizontal position, metres, world frame (ENU), and yaw,
        radians in [-pi, pi), towards the target. The height is the terrain's
        plus ``formation.altitude``, left to the caller.

    Notes
    -----
    UAV i is at angle ``pi + 2 pi (i - 1) / N`` from the target at the circumradius
    ``R = a / (2 sin(pi / N))``. N = 2 gives the two UAVs at -a/2 and +a/2 on the x
    axis; N = 1 (no polygon) puts the single UAV at distance a on the -x side.
    """
    n = scenario.formation.size
    a = scenario.formation.side
    x0, y0 = scenario.build_path().position(0.0)
    radius = a if n == 1 else a / (2.0 * math.sin(math.pi / n))
    poses = []
    for i in range(n):
        ang = math.pi + 2.0 * math.pi * i / n
        yaw = (ang + math.pi + math.pi) % (2.0 * math.pi) - math.pi  # facing the centre
        poses.append((x0 + radius * math.cos(ang), y0 + radius * math.sin(ang), yaw))
    return poses
