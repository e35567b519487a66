"""What a scenario builds, for every mode: the UAVs' parameters and start poses, the
models and settings (lockstep uses them directly, the ROS modes as parameter files).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

from ...core.camera.intrinsics import CameraIntrinsics
from ...core.laws.formation import peer_names, ring_names
from ...core.params.files import load_params_file
from ...core.params.follower_params import FollowerParams
from ...core.security.graph import member_nodes
from ..vehicle.mpc_settings import Constraints
from ..world.faults import FaultSpec, camera_seed, link_seed
from ..world.target import path_text, target_position
from ..world.target_path import TargetPath
from ..world.terrain import Terrain
from .formations import FormationEntry
from .load import Scenario
from .sections import CameraSpec

MPC_RATE = 100.0  # Hz, the tracker loop and its odometry
TARGET_RATE = 50.0  # Hz, /target/odometry
CAMERA_INFO_PERIOD = 1.0  # s


@dataclass(frozen=True)
class UAVSetup:
    """One UAV: ``index`` 1-based over the world (ring order), ``name`` its namespace.

    ``start`` x, y, z m and yaw rad, ENU; ring members nearest first; ``peers`` the UAVs it
    avoids (name -> index, other formations' too); ``peer_scope`` those kept at any
    distance; ``mates`` its own formation's others.
    """

    index: int
    name: str
    start: tuple[float, float, float, float]
    params: FollowerParams
    left_ring: tuple[str, ...]
    right_ring: tuple[str, ...]
    peers: dict[str, int] = field(default_factory=dict)
    peer_scope: tuple[str, ...] = ()
    group: int = 0
    mates: dict[str, int] = field(default_factory=dict)


def follower_values(scenario: Scenario) -> dict:
    """The thesis keys the scenario's formation and target override (before its own)."""
    return {
        "formationSize": scenario.formation.size,
        "defaultDistance": scenario.formation.side,
        "formationAltitude": scenario.formation.altitude,
        "supposedInitialHeight": scenario.target.height,
    }


@dataclass(frozen=True)
class FormationGroup:
    """One formation: namespace ``prefix`` ("" alone), target, a and altitude (m), the
    world index of its ``first`` UAV and its ``size``."""

    prefix: str
    path: TargetPath
    path_spec: dict
    target_height: float
    side: float
    altitude: float
    first: int
    size: int

    def name(self, local: str) -> str:
        """A UAV name of this formation (``uav2`` -> ``<prefix>/uav2``)."""
        return f"{self.prefix}/{local}" if self.prefix else local

    @property
    def namespace(self) -> str:
        """The namespace of its target node: ``/<prefix>``, ``/`` without a prefix."""
        return f"/{self.prefix}"

    @property
    def target_topic(self) -> str:
        """Its target's odometry topic: ``/<prefix>/target/odometry`` (``/target/odometry``)."""
        return f"/{self.name('target')}/odometry"


@dataclass
class World:
    """The built scenario: the models and the settings a run needs (metres, seconds).

    ``path``, ``side``, ``altitude``, ``target_height``, ``path_spec`` are the first
    group's; ``*_spec`` the blocks the ROS nodes rebuild the models from.
    """

    terrain: Terrain
    path: TargetPath
    uavs: list[UAVSetup]
    intrinsics: CameraIntrinsics
    constraints: Constraints
    duration: float
    seed: int
    side: float
    altitude: float
    target_height: float
    camera: CameraSpec
    faults: FaultSpec
    terrain_spec: dict
    path_spec: dict
    constraints_name: str
    groups: list[FormationGroup] = field(default_factory=list)

    @property
    def size(self) -> int:
        """N."""
        return len(self.uavs)

    def target_at(self, t: float, group: int = 0) -> tuple[float, float, float]:
        """The target of formation ``group`` at ``t`` s, m, ENU."""
        g = self.groups[group] if self.groups else None
        if g is None:
            return target_position(self.path, self.terrain, self.target_height, t)
        return target_position(g.path, self.terrain, g.target_height, t)


def initial_formation(size: int, side: float, centre: tuple[float, float]
                      ) -> list[tuple[float, float, float]]:
    """(x, y m, yaw rad) of UAVs 1..N on a regular N-gon of side a m about ``centre``, ENU.

    Counter-clockwise, facing the centre; uav i at angle ``pi + 2 pi (i - 1) / N``, radius
    ``a / (2 sin(pi / N))`` (N = 1: a on the -x side). The height is the caller's.
    """
    n, a = size, side
    x0, y0 = centre
    radius = a if n == 1 else a / (2.0 * math.sin(math.pi / n))
    poses = []
    for i in range(n):
        ang = math.pi + 2.0 * math.pi * i / n
        yaw = (ang + math.pi + math.pi) % (2.0 * math.pi) - math.pi  # facing the centre
        poses.append((x0 + radius * math.cos(ang), y0 + radius * math.sin(ang), yaw))
    return poses


def build_world(scenario: Scenario, reach: int = 2,
                 warnings: list[str] | None = None) -> World:
    """Build every model of a scenario (parameters validated here: ParameterError)."""
    terrain = scenario.build_terrain()
    entries = scenario.formations or [FormationEntry("", scenario.formation, scenario.target,
                                                     scenario.follower)]
    groups: list[FormationGroup] = []
    uavs: list[UAVSetup] = []
    for k, e in enumerate(entries):
        group = FormationGroup(e.prefix, e.target.build_path(scenario.seed), e.target.path,
                               e.target.height, e.formation.side, e.formation.altitude,
                               len(uavs) + 1, e.formation.size)
        groups.append(group)
        uavs += _group_uavs(group, k, e, terrain, reach, warnings)
    everyone = {u.name: u.index for u in uavs}
    for u in uavs:  # the other formations' UAVs are avoided too
        u.peers.update({n: i for n, i in everyone.items() if uavs[i - 1].group != u.group})
    g0 = groups[0]
    return World(terrain=terrain, path=g0.path, uavs=uavs,
                 intrinsics=CameraIntrinsics.thesis_default(),
                 constraints=Constraints.named(scenario.tracker.constraints),
                 duration=scenario.duration, seed=scenario.seed,
                 side=g0.side, altitude=g0.altitude,
                 target_height=g0.target_height, camera=scenario.camera,
                 faults=scenario.faults, terrain_spec=scenario.terrain.raw,
                 path_spec=g0.path_spec,
                 constraints_name=scenario.tracker.constraints, groups=groups)


def _group_uavs(g: FormationGroup, k: int, e: FormationEntry, terrain: Terrain, reach: int,
                warnings: list[str] | None) -> list[UAVSetup]:
    """The UAVs of formation ``g`` (the ``k``-th), from its entry ``e``."""
    n = g.size
    overrides = {"formationSize": n, "defaultDistance": g.side,
                 "formationAltitude": g.altitude, "supposedInitialHeight": g.target_height,
                 **e.follower.overrides}
    params = load_params_file(e.follower.file, overrides, warnings=warnings)
    out = []
    for i, (x, y, yaw) in enumerate(initial_formation(n, g.side, g.path.position(0.0)), start=1):
        z = terrain.height(x, y) + g.altitude
        # a follower told formationSize 1 flies alone (the baseline): no ring members
        left, right = ring_names(i, n, reach) if params.formationSize > 1 else ((), ())
        own = [name for name in peer_names(params.avoidancePeers, i, params.formationSize)
               if int(name[3:]) <= n]
        peers = {g.name(name): g.first + int(name[3:]) - 1 for name in own}
        scope = (tuple(peers) if params.liveFormationSize or params.liveRingSpacing
                 or params.liveRingRadius else ())
        out.append(UAVSetup(g.first + i - 1, g.name(f"uav{i}"), (x, y, z, yaw), params,
                            tuple(map(g.name, left)), tuple(map(g.name, right)), peers, scope,
                            group=k, mates={g.name(f"uav{j}"): g.first + j - 1
                                            for j in range(1, n + 1) if j != i}))
    return out


def yaml_inline(value: object) -> str:
    """A compact YAML text of a mapping (passed to nodes as a string parameter)."""
    return json.dumps(value)  # JSON is YAML


def node_parameters(world: World, index: int) -> dict[str, dict]:
    """ROS parameters of uav<index>'s nodes, by node name."""
    w = world
    u = w.uavs[index - 1]
    terrain = yaml_inline(w.terrain_spec)
    mount = {k: u.params.values[k] for k in ("cx", "cy", "cz", "croll", "cpitch", "cyaw")}
    g = w.groups[u.group]
    follower = dict(u.params.values)
    follower.update(uav_name=u.name, uav_id=index, left_neighbours=list(u.left_ring) or [""],
                    right_neighbours=list(u.right_ring) or [""],
                    avoided_peers=list(u.peers) or [""],
                    avoided_peer_ids=list(u.peers.values()) or [0],
                    fault_drop_rate=float(w.faults.drop_rate),
                    fault_seed=link_seed(w.seed, index), fault_latency=float(w.faults.latency))
    camera = dict(mount, uav_name=u.name, camera_rate=float(w.camera.rate),
                  noise_px=float(w.camera.noise_px), drop_rate=float(w.faults.drop_rate),
                  outlier_rate=float(w.faults.outlier_rate), latency=float(w.faults.latency),
                  seed=camera_seed(w.seed, index), terrain=terrain,
                  blackout=yaml_inline([list(b) for b in w.faults.blackout]),
                  render=bool(w.camera.render), target_topic=g.target_topic,
                  neighbour_names=[v.name for v in w.uavs if v.index != index] or [""])
    detector = {"uav_name": u.name, "cpitch": mount["cpitch"], "outer_diameter": 0.4}
    tracker = dict(uav_name=u.name, initial_pose=[float(c) for c in u.start],
                   constraints=w.constraints_name, formationAltitude=float(g.altitude),
                   supposedInitialHeight=u.params.supposedInitialHeight, terrain=terrain)
    nodes = {"follower": follower, "camera_simulator": camera, "mpc_tracker": tracker,
             "detector": detector}
    trusted = trusted_members(w)
    for values in nodes.values():  # the graph watch's: the launch's own nodes only
        values["trustedPublishers"] = trusted
    return nodes


def trusted_members(world: World) -> list[str]:
    """Every node the launch starts (the graph watch's ``trustedPublishers``)."""
    return list(member_nodes([u.name for u in world.uavs], detector=bool(world.camera.render),
                             prefixes=[g.prefix for g in world.groups]))


def target_parameters(world: World, group: int = 0) -> dict:
    """ROS parameters of the target node of formation ``group`` (in its ``namespace``)."""
    g = world.groups[group]
    return {"path": path_text(g.path_spec, world.seed),
            "terrain": yaml_inline(world.terrain_spec),
            "height": float(g.target_height), "rate": TARGET_RATE, "topic": g.target_topic}
