"""The runs of a ``formation-sweep``: grid parsing, validation against the scenario, run keys.

Values are YAML (commas inside ``[...]``, ``{...}`` do not split); every combination is
loaded before anything runs. A run's key hashes its resolved scenario (the follower
parameters as resolved, not their file) and mode: two spellings of one run share a key.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from formation_follower.core.params.specs import ParameterError
from formation_follower.sim.scenario.load import Scenario, ScenarioError, apply_sets, load_scenario
from formation_follower.sim.scenario.world import build_world, follower_values
from formation_follower.sim.scenario.yaml_io import parse_yaml

__all__ = ["GridError", "RunSpec", "parse_grid", "parse_seeds", "split_values", "expand",
           "run_key"]

#: Modes a sweep can run in (``multiprocess`` starts processes of its own: not in a sweep).
SWEEP_MODES = ("lockstep", "ros")


class GridError(ValueError):
    """A grid, seed list or combination that cannot run; the message is one line."""


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep, as sent to a worker: ``name`` the scenario file's stem,
    ``scenario`` the resolved ``Scenario.to_dict()``, ``grid`` the (key, parsed value) pairs in
    grid order, ``keep`` keeps its folder in ``DIR/runs/KEY/``."""

    name: str
    scenario: dict
    grid: tuple[tuple[str, Any], ...]
    seed: int
    key: str
    law: str
    size: int
    mode: str = "lockstep"
    keep: bool = False


def split_values(text: str) -> list[str]:
    """Split ``"1,2,[3, 4]"`` on the commas outside brackets and braces; items stripped."""
    items, depth, cur = [], 0, []
    for ch in text:
        if ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        if ch == "," and depth == 0:
            items.append("".join(cur).strip())
            cur = []
        else:
            cur.append(ch)
    items.append("".join(cur).strip())
    return items


def parse_grid(items: Sequence[str]) -> list[tuple[str, list[str]]]:
    """Parse ``--grid KEY=V1,V2,...`` items into (key, value texts), in order (GridError:
    no ``=``, an empty or repeated key, an empty value)."""
    out: list[tuple[str, list[str]]] = []
    for item in items:
        key, sep, text = str(item).partition("=")
        key = key.strip()
        if not sep or not key or any(not p for p in key.split(".")):
            raise GridError(f"--grid {item!r}: expected dotted.key=V1,V2,...")
        if any(key == k for k, _ in out):
            raise GridError(f"--grid {key}: given twice")
        values = split_values(text) if text.strip() else []
        if not values or any(not v for v in values):
            raise GridError(f"--grid {key}={text}: an empty value (the product would be empty)")
        out.append((key, values))
    return out


def parse_seeds(text: str | None) -> list[int] | None:
    """``"0-4"`` -> [0, 1, 2, 3, 4]; ``"0,3,7"``, ``"5"``; None -> None (the file's seed).
    GridError: not integers, a reversed range, a negative or repeated seed."""
    if text is None:
        return None
    seeds: list[int] = []
    try:
        for part in split_values(text):
            a, dash, b = part.partition("-")
            lo, hi = (int(a), int(b)) if dash else (int(part), int(part))
            if hi < lo:
                raise GridError(f"--seeds {text}: range {part} is reversed")
            seeds.extend(range(lo, hi + 1))
    except ValueError as err:
        if isinstance(err, GridError):
            raise
        raise GridError(f"--seeds {text}: expected integers like 0-4 or 0,3,7") from None
    if any(s < 0 for s in seeds) or len(set(seeds)) != len(seeds) or not seeds:
        raise GridError(f"--seeds {text}: seeds must be distinct integers >= 0")
    return seeds


def run_key(doc: dict, mode: str, salt: str = "") -> str:
    """20 hex digits of SHA-256 of the canonical JSON of a resolved scenario and mode;
    ``salt`` names what else shapes a record (extra columns)."""
    text = json.dumps({"scenario": doc, "mode": mode, "salt": salt}, sort_keys=True,
                      separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:20]


def _blame(err: Exception, combo: Sequence[tuple[str, str]]) -> str:
    """The grid items an error is about (``--grid k=v``), or the whole combination."""
    key = getattr(err, "key", None)
    hit = [(k, v) for k, v in combo if key and (key == k or key.startswith(k + ".")
                                                 or k.startswith(key + "."))]
    if not hit and isinstance(err, ParameterError):
        hit = [(k, v) for k, v in combo if k.startswith("follower.")]
    return " ".join(f"--grid {k}={v}" for k, v in (hit or combo))


def expand(scenario_path: str | Path, grids: Sequence[tuple[str, list[str]]],
           seeds: Sequence[int] | None = None, sets: Sequence[str] = (),
           mode: str = "lockstep", keep_runs: bool = False, salt: str = "") -> list[RunSpec]:
    """Every run of a sweep, each combination validated by loading its scenario.

    ``grids`` as :func:`parse_grid` returns (last key fastest); one run per seed per
    combination (default: the scenario's seed); ``sets`` apply before the grid; ``salt``
    goes into :func:`run_key`. GridError: one line naming the key and value that cannot run.
    """
    if mode not in SWEEP_MODES:
        raise GridError(f"--mode {mode}: must be one of {', '.join(SWEEP_MODES)}")
    path = Path(scenario_path)
    try:
        base = load_scenario(path, sets)  # the file and the --set items alone
        raw = apply_sets(parse_yaml(path.read_text(encoding="utf-8")), sets, source=path)
    except (ScenarioError, yaml.YAMLError) as err:
        raise GridError(str(err).splitlines()[0]) from None
    seeds = list(seeds) if seeds is not None else [base.seed]
    bad = [x for x in seeds if isinstance(x, bool) or not isinstance(x, int) or x < 0]
    if bad or not seeds:
        raise GridError(f"--seeds {bad[0] if bad else '(none)'}: seeds must be integers >= 0")
    base_dir = path.resolve().parent
    resolved: dict[str, Any] = {}  # follower file + overrides -> (law, params) or error
    values_of = {v: parse_yaml(v) for _, vs in grids for v in vs}
    specs: list[RunSpec] = []
    names = [k for k, _ in grids]
    for values in itertools.product(*[v for _, v in grids]):
        combo = list(zip(names, values, strict=True))
        try:  # the combination is loaded once; the seeds only change the seed
            scenario = Scenario.from_dict(apply_sets(raw, [f"{k}={v}" for k, v in combo],
                                                     source=path),
                                          source=path, base_dir=base_dir)
            law, params = _follower(scenario, resolved)
        except (ScenarioError, ParameterError) as err:
            raise GridError(f"{_blame(err, combo)}: {err}" if combo else str(err)) from None
        doc = scenario.to_dict()
        grid = tuple((k, values_of[v]) for k, v in combo)
        for seed in seeds:
            run = dict(doc, seed=int(seed))
            specs.append(RunSpec(
                name=path.stem, scenario=run, grid=grid, seed=int(seed),
                key=run_key(dict(run, follower=params), mode, salt), law=law,
                size=scenario.formation.size, mode=mode, keep=keep_runs))
    if not specs:
        raise GridError("formation-sweep: the grid is empty")
    return specs


def _follower(scenario: Scenario, cache: dict[str, Any]) -> tuple[str, dict]:
    """The law and the resolved follower parameters, built once per distinct follower file,
    overrides and formation."""
    fp = json.dumps([str(scenario.follower.file), scenario.follower.overrides,
                     follower_values(scenario)], sort_keys=True, default=str)
    if fp not in cache:
        try:
            params = build_world(scenario).uavs[0].params
            cache[fp] = (params.law, json.loads(json.dumps(params.as_dict(), default=str)))
        except (ScenarioError, ParameterError) as err:
            cache[fp] = err
    hit = cache[fp]
    if isinstance(hit, Exception):
        raise hit
    return hit
