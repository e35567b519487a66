"""Validation of a raw scenario mapping into its sections (the ``Scenario`` keyword
arguments), defaults filled in. Metres, seconds, Hz, pixels; ENU.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from formation_follower.paths import resolve_config
from formation_follower.sim.scenario.checks import ScenarioError
from formation_follower.sim.scenario.faults import FaultChecks
from formation_follower.sim.scenario.formations import FORMATION_KEYS, FormationChecks
from formation_follower.sim.scenario.sections import (
    DEFAULT_DURATION,
    DEFAULT_FOLLOWER_FILE,
    DEFAULT_SEED,
    SCENARIO_KEYS,
    TRACKER_CONSTRAINTS,
    CameraSpec,
    FollowerSpec,
    FormationSpec,
    TargetSpec,
    TerrainSpec,
    TrackerSpec,
    thesis_path,
)
from formation_follower.sim.scenario.yaml_io import plain
from formation_follower.sim.world.target import make_path, track_beside
from formation_follower.sim.world.terrain import SpecError, format_value, make_terrain

__all__ = ["ScenarioValidator"]


class ScenarioValidator(FaultChecks):
    """Reads a raw scenario mapping into its sections, raising one-line errors."""

    def sections(self, raw: Mapping[str, Any] | None) -> dict[str, Any]:
        """Validate ``raw`` (None: all defaults): the keyword arguments of a ``Scenario``."""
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
        duration = self.number("duration", raw.get("duration", DEFAULT_DURATION), low=0.0,
                               low_open=True)
        seed = self.integer("seed", raw.get("seed", DEFAULT_SEED), low=0)
        formation = self.formation_keys(self.section(raw, "formation", FORMATION_KEYS))
        target = self.target_keys(self.section(raw, "target", ("height", "path")), seed,
                                  formation)
        follower = self.follower(raw)
        formations = FormationChecks(self).entries(raw.get("formations"), seed,
                                                   (formation, target, follower))
        size = sum(e.formation.size for e in formations) if formations else formation.size
        return dict(
            duration=duration,
            seed=seed,
            formation=formation,
            target=target,
            terrain=self.terrain(raw),
            follower=follower,
            camera=self.camera(raw),
            tracker=self.tracker(raw),
            faults=self.faults(raw, size, duration),
            formations=formations,
            source=Path(self.source) if self.source is not None else None,
        )

    def formation_keys(self, f: Mapping[str, Any], where: str = "formation",
                       base: FormationSpec | None = None) -> FormationSpec:
        """The formation's keys of ``f`` (``where``: their dotted prefix) over ``base``."""
        b = base or FormationSpec()
        return FormationSpec(
            size=self.integer(f"{where}.size", f.get("size", b.size), low=1),
            side=self.number(f"{where}.side", f.get("side", b.side), low=0.0, low_open=True),
            altitude=self.number(f"{where}.altitude", f.get("altitude", b.altitude),
                                 low=0.0, low_open=True),
        )

    def target_keys(self, tg: Mapping[str, Any], seed: int, formation: FormationSpec,
                    where: str = "target", base: TargetSpec | None = None) -> TargetSpec:
        """The target's keys of ``tg`` over ``base``; its path must build (a random one
        with ``seed``), below ``formation``'s altitude."""
        height = self.number(f"{where}.height", tg.get(
            "height", TargetSpec.height if base is None else base.height), low=0.0)
        path = tg.get("path")
        given = (thesis_path() if base is None else base.path) if path is None else plain(path)
        path = track_beside(given, self.base_dir)
        try:
            make_path(path, seed)
        except SpecError as err:
            key = f"{where}.path" if err.key == "path" else f"{where}.path.{err.key}"
            value = given.get("file") if err.key == "file" else err.value
            raise self.fail(key, value, err.reason) from None
        if formation.altitude <= height:
            alt = "formation" if where == "target" else where.removesuffix(".target")
            raise self.fail(f"{alt}.altitude", formation.altitude,
                            f"must be above target.height = {format_value(height)}")
        return TargetSpec(height=height, path=path)

    def terrain(self, raw: Mapping[str, Any]) -> TerrainSpec:
        """The ``terrain`` block; it must build."""
        terrain_raw = raw.get("terrain")
        terrain_raw = {"type": "flat"} if terrain_raw is None else plain(terrain_raw)
        try:
            make_terrain(terrain_raw)
        except SpecError as err:
            key = "terrain" if err.key == "terrain" else f"terrain.{err.key}"
            raise self.fail(key, err.value, err.reason) from None
        return TerrainSpec(type=terrain_raw["type"], raw=terrain_raw)

    def follower(self, raw: Mapping[str, Any]) -> FollowerSpec:
        """The ``follower`` block: the file found, the overrides a mapping of names."""
        return self.follower_keys(self.section(raw, "follower", ("file", "overrides")))

    def follower_keys(self, fo: Mapping[str, Any], where: str = "follower",
                      base: FollowerSpec | None = None) -> FollowerSpec:
        """The follower's keys of ``fo`` over ``base``: the file found, the overrides."""
        name = fo.get("file", DEFAULT_FOLLOWER_FILE if base is None else base.file)
        if not isinstance(name, (str, os.PathLike)) or not str(name).strip():
            raise self.fail(f"{where}.file", name, "must be a file name")
        try:
            file = resolve_config(name, self.base_dir)
        except FileNotFoundError:
            raise self.fail(f"{where}.file", str(name),
                            "file not found (looked relative to the scenario's folder "
                            "and the package's config folder)") from None
        overrides = fo.get("overrides")
        if overrides is None:
            overrides = {} if base is None else base.overrides
        if not isinstance(overrides, Mapping):
            raise self.fail(f"{where}.overrides", overrides, "must be a mapping of thesis keys")
        for key in overrides:
            if not isinstance(key, str):
                raise self.fail(f"{where}.overrides.{key}", overrides[key],
                                "key must be a string")
        return FollowerSpec(file=file, overrides=plain(overrides))

    def camera(self, raw: Mapping[str, Any]) -> CameraSpec:
        """The ``camera`` block."""
        c = self.section(raw, "camera", ("noise_px", "rate", "render"))
        render = c.get("render", CameraSpec.render)
        if not isinstance(render, bool):
            raise self.fail("camera.render", render, "must be true or false")
        return CameraSpec(
            noise_px=self.number("camera.noise_px", c.get("noise_px", CameraSpec.noise_px),
                                 low=0.0),
            rate=self.number("camera.rate", c.get("rate", CameraSpec.rate), low=0.0, low_open=True),
            render=render,
        )

    def tracker(self, raw: Mapping[str, Any]) -> TrackerSpec:
        """The ``tracker`` block."""
        tr = self.section(raw, "tracker", ("constraints",))
        constraints = tr.get("constraints", TrackerSpec.constraints)
        if constraints not in TRACKER_CONSTRAINTS:
            raise self.fail("tracker.constraints", constraints,
                            f"must be one of {'|'.join(TRACKER_CONSTRAINTS)}")
        return TrackerSpec(constraints=constraints)
