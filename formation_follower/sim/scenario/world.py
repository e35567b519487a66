"""What a scenario builds, for every mode: the UAVs' parameters and start poses, the
terrain, the target path, the camera and the tracker settings.

The lockstep simulator uses these objects directly; the ROS modes write the same
values into per-UAV parameter files.
"""

from __future__ import annotations

from dataclasses import dataclass

from ...core.camera.intrinsics import CameraIntrinsics
from ...core.laws.formation import ring_names
from ...core.params.files import load_params_file
from ...core.params.follower_params import FollowerParams
from ..vehicle.mpc_settings import Constraints
from ..world.target import target_position
from ..world.target_path import TargetPath
from ..world.terrain import Terrain
from .load import Scenario, initial_formation

# Rates of the stand-ins (docs/design.md section 2).
MPC_RATE = 100.0  # Hz, the tracker loop and its odometry
TARGET_RATE = 50.0  # Hz, /target/odometry
CAMERA_INFO_PERIOD = 1.0  # s


@dataclass(frozen=True)
class UAVSetup:
    """One UAV of the scenario.

    Attributes
    ----------
    index : int
        i, 1-based (ring order, counter-clockwise).
    name : str
        ``uav<i>``, its namespace.
    start : (float, float, float, float)
        x, y, z (metres, world) and yaw (radians) at t = 0.
    params : FollowerParams
        Its validated follower parameters.
    left_ring, right_ring : tuple of str
        Ring members to its left (i-1, i-2, ...) and right, nearest first.
    """

    index: int
    name: str
    start: tuple[float, float, float, float]
    params: FollowerParams
    left_ring: tuple[str, ...]
    right_ring: tuple[str, ...]


def follower_values(scenario: Scenario) -> dict:
    """Follower parameter overrides a scenario implies (thesis keys), before its own overrides.

    The formation of the scenario is the truth of the world: size, side, altitude and
    the target's height replace what the parameter file says.
    """
    return {
        "formationSize": scenario.formation.size,
        "defaultDistance": scenario.formation.side,
        "formationAltitude": scenario.formation.altitude,
        "supposedInitialHeight": scenario.target.height,
    }


@dataclass
class World:
    """The built scenario."""

    scenario: Scenario
    terrain: Terrain
    path: TargetPath
    uavs: list[UAVSetup]
    intrinsics: CameraIntrinsics
    constraints: Constraints

    @property
    def size(self) -> int:
        """N."""
        return len(self.uavs)

    def target_at(self, t: float) -> tuple[float, float, float]:
        """The target's position at time t, world frame, metres."""
        return target_position(self.path, self.terrain, self.scenario.target.height, t)


def build_world(scenario: Scenario, reach: int = 2,
                warnings: list[str] | None = None) -> World:
    """Build every model of a scenario (parameters validated here: ParameterError)."""
    terrain = scenario.build_terrain()
    path = scenario.build_path()
    n = scenario.formation.size
    overrides = {**follower_values(scenario), **scenario.follower.overrides}
    params = load_params_file(scenario.follower.file, overrides, warnings=warnings)
    uavs = []
    for i, (x, y, yaw) in enumerate(initial_formation(scenario), start=1):
        z = terrain.height(x, y) + scenario.formation.altitude
        # a follower told formationSize 1 flies alone (the baseline): no ring members
        left, right = ring_names(i, n, reach) if params.formationSize > 1 else ((), ())
        uavs.append(UAVSetup(i, f"uav{i}", (x, y, z, yaw), params, left, right))
    return World(scenario, terrain, path, uavs, CameraIntrinsics.thesis_default(),
                 Constraints.named(scenario.tracker.constraints))


def _yaml_inline(value) -> str:
    """A compact YAML text of a mapping (passed to nodes as a string parameter)."""
    import json

    return json.dumps(value)  # JSON is YAML


def node_parameters(world: World, index: int) -> dict[str, dict]:
    """ROS parameters of uav<index>'s three nodes, by node name (for files or overrides)."""
    sc = world.scenario
    u = world.uavs[index - 1]
    terrain = _yaml_inline(sc.terrain.raw)
    mount = {k: u.params.values[k] for k in ("cx", "cy", "cz", "croll", "cpitch", "cyaw")}
    follower = dict(u.params.values)
    follower.update(uav_name=u.name, left_neighbours=list(u.left_ring) or [""],
                    right_neighbours=list(u.right_ring) or [""],
                    fault_drop_rate=float(sc.faults.drop_rate), fault_seed=int(sc.seed + index),
                    fault_latency=float(sc.faults.latency))  # issue 16: the peer states' delay
    camera = dict(mount, uav_name=u.name, camera_rate=float(sc.camera.rate),
                  noise_px=float(sc.camera.noise_px), drop_rate=float(sc.faults.drop_rate),
                  outlier_rate=float(sc.faults.outlier_rate), latency=float(sc.faults.latency),
                  seed=int(sc.seed * 1000 + index), terrain=terrain,
                  blackout=_yaml_inline([list(b) for b in sc.faults.blackout]),
                  render=bool(sc.camera.render),
                  neighbour_names=[f"uav{j}" for j in range(1, world.size + 1)
                                   if j != index] or [""])
    detector = {"uav_name": u.name, "cpitch": mount["cpitch"], "outer_diameter": 0.4}
    tracker = dict(uav_name=u.name, initial_pose=[float(c) for c in u.start],
                   constraints=sc.tracker.constraints,
                   formationAltitude=float(sc.formation.altitude),
                   supposedInitialHeight=u.params.supposedInitialHeight, terrain=terrain)
    return {"follower": follower, "camera_simulator": camera, "mpc_tracker": tracker,
            "detector": detector}


def target_parameters(world: World) -> dict:
    """ROS parameters of the target node."""
    sc = world.scenario
    return {"path": _yaml_inline(sc.target.path), "terrain": _yaml_inline(sc.terrain.raw),
            "height": float(sc.target.height), "rate": TARGET_RATE}
