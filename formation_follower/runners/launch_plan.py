"""What a multi-process launch starts, before anything runs: the parameter files, the UAVs
per process, the ``--only`` selection, what discovery must see, the nodes of
``launch/formation.launch.py``. ``start_time``: wall-clock epoch seconds."""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from ..sim.scenario.load import Scenario
from ..sim.scenario.world import World, node_parameters, target_parameters, trusted_members


def uav_parameters(world: World, index: int) -> dict:
    """The parameters of uav<index>'s three nodes in one mapping (shared keys must agree)."""
    merged: dict = {}
    for node, values in node_parameters(world, index).items():
        for k, v in values.items():
            if k in merged and merged[k] != v:
                raise ValueError(f"uav{index} parameter {k}: {node} has {v!r}, another node "
                                 f"{merged[k]!r}: cannot share one parameter file")
            merged[k] = v
    return merged


def write_ros_parameters(path: Path, values: dict) -> Path:
    """Write ``values`` as a ROS 2 parameter file applying to every node (``/**``)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    doc = {"/**": {"ros__parameters": values}}
    path.write_text(yaml.safe_dump(doc, sort_keys=False, default_flow_style=None,
                                   width=1 << 30), encoding="utf-8")
    return path


def recorder_parameters(world: World) -> dict:
    """The recorder's parameters: UAV names, target topics, the trusted nodes."""
    return {"formationSize": world.size, "uav_names": [u.name for u in world.uavs],
            "target_topics": [g.target_topic for g in world.groups],
            "trustedPublishers": trusted_members(world)}


def write_parameter_files(world: World, folder: Path, start_time: float) -> dict[str, Path]:
    """``folder/<name>.yaml`` per UAV, target (``b/target.yaml``) and the recorder;
    {name: path}."""
    files = {u.name: write_ros_parameters(folder / f"{u.name}.yaml",
                                          uav_parameters(world, u.index))
             for u in world.uavs}
    for k, g in enumerate(world.groups):
        target = dict(target_parameters(world, k), start_time=float(start_time))
        files[g.name("target")] = write_ros_parameters(folder / f"{g.name('target')}.yaml",
                                                       target)
    files["recorder"] = write_ros_parameters(folder / "recorder.yaml",
                                             recorder_parameters(world))
    return files


def process_groups(world: World, per_process: int = 1,
                   uavs: Collection[int] | None = None) -> list[list[int]]:
    """UAV indices (of ``uavs``, default all) per ``uav_stack`` process, ``per_process`` at a
    time; one that ``faults.kill`` names runs alone (its SIGKILL must not take others)."""
    if per_process < 1:
        raise ValueError(f"uavs_per_process = {per_process}: must be >= 1")
    killed = world.faults.killed()
    mine = [u.index for u in world.uavs if uavs is None or u.index in uavs]
    groups = [[i] for i in mine if i in killed]
    rest = [i for i in mine if i not in killed]
    groups += [rest[k:k + per_process] for k in range(0, len(rest), per_process)]
    return sorted(groups)


def parse_only(text: str, world: World) -> set[str]:
    """The processes of ``--only`` (``uav1,uav3-6``, ``b/uav2``, ``target``, ``recorder``) as
    names, ``uav<i>`` per UAV."""
    names: set[str] = set()
    by_name = {u.name: u.index for u in world.uavs}
    for part in (p.strip() for p in text.split(",")):
        if not part:
            continue
        if part in ("target", "recorder"):
            names.add(part)
            continue
        if "/" in part and part in by_name:
            names.add(f"uav{by_name[part]}")
            continue
        lo, sep, hi = part.removeprefix("uav").partition("-")
        try:
            ids = range(int(lo), int(hi.removeprefix("uav")) + 1) if sep else [int(lo)]
        except ValueError:
            raise ValueError(f"--only {text!r}: {part!r} is not uav<i>, uav<i>-<j>, target "
                             "or recorder") from None
        for i in ids:
            if not 1 <= i <= world.size:
                raise ValueError(f"--only {text!r}: uav{i} is not in the formation "
                                 f"(N = {world.size})")
            names.add(f"uav{i}")
    if not names:
        raise ValueError(f"--only {text!r}: names no process")
    return names


def only_uavs(only: Collection[str] | None) -> set[int] | None:
    """The UAV indices of an ``--only`` set (None: all)."""
    if only is None:
        return None
    return {int(n[3:]) for n in only if n.startswith("uav")}


def discovery_expectations(world: World) -> dict[str, dict[str, int]]:
    """What the recorder must see before the run starts: publishers and subscriptions per
    topic (the recorder's own subscriptions included)."""
    watchers = {u.name: 0 for u in world.uavs}
    for u in world.uavs:
        for name in set(u.left_ring) | set(u.right_ring):
            if name in watchers and name != u.name:
                watchers[name] += 1
    pubs: dict[str, int] = {g.target_topic: 1 for g in world.groups}
    subs: dict[str, int] = {g.target_topic: g.size + 1 for g in world.groups}  # + recorder
    for u in world.uavs:
        ns, w = f"/{u.name}", watchers[u.name]
        for suffix in ("odometry", "target_detection", "reference",
                       "formation/predicted_velocity", "camera_info", "range"):
            pubs[f"{ns}/{suffix}"] = 1
        subs[f"{ns}/odometry"] = 3 + w  # camera, follower, recorder + watching followers
        subs[f"{ns}/formation/predicted_velocity"] = 1 + w
        subs[f"{ns}/reference"] = 2  # tracker, recorder
        subs[f"{ns}/target_detection"] = 2  # follower, recorder
        pubs[f"{ns}/follower/avoided"] = 1  # heard by the recorder only
        subs[f"{ns}/follower/avoided"] = 1
    # peer_state to the followers avoiding it; feed-forward: target_estimate to those of
    # its formation, reference_trajectory to the tracker
    for u in world.uavs:
        ff = u.params.feed_forward.enabled
        topics = ("formation/peer_state",) + (("formation/target_estimate",) if ff else ())
        for topic in topics:
            pubs[f"/{u.name}/{topic}"] = 1
            subs.setdefault(f"/{u.name}/{topic}", 0)
        if ff:
            pubs[f"/{u.name}/reference_trajectory"] = subs[f"/{u.name}/reference_trajectory"] = 1
        for name in u.peers:
            for topic in topics[:1] + tuple(t for t in topics[1:] if name in u.mates):
                subs[f"/{name}/{topic}"] = subs.get(f"/{name}/{topic}", 0) + 1
    return {"publishers": pubs, "subscribers": subs}


#: The executables of one UAV, as ``uav_stack.make_stack`` hosts them in one process.
UAV_EXECUTABLES = ("mpc_tracker", "camera_simulator", "follower")


@dataclass(frozen=True)
class NodeLaunch:
    """One node process of a launch: a console script of setup.py in ``namespace``
    (``""``: the root), with its parameter files and then ``parameters`` (values win)."""

    executable: str
    namespace: str
    parameter_files: tuple[Path, ...] = ()
    parameters: dict = field(default_factory=dict)


def node_plan(world: World, folder: Path, start_time: float, *, record: bool = False,
              use_sim_time: bool = False, view: bool = False, view_port: int = 0,
              scenario: Scenario | None = None) -> list[NodeLaunch]:
    """The nodes ``formation-launch`` starts, one process each, for a ROS 2 launch file.

    Per UAV :data:`UAV_EXECUTABLES` (and ``detector`` when rendering), each target, with
    ``record`` the recorder, with ``view`` the viewer (``view_port`` 0: 9090 when free; the
    scene written to ``folder/scenario.yaml``); the parameter files into ``folder``.
    ``start_time``: the path start on the nodes' clock [s] (simulated with ``use_sim_time``).
    """
    files = write_parameter_files(world, Path(folder), start_time)
    common = {"use_sim_time": bool(use_sim_time)}
    per_uav = UAV_EXECUTABLES + (("detector",) if world.camera.render else ())
    plan = [NodeLaunch(exe, f"/{u.name}", (files[u.name],), common)
            for u in world.uavs for exe in per_uav]
    plan += [NodeLaunch("target", g.namespace if g.prefix else "", (files[g.name("target")],),
                        common) for g in world.groups]
    if record:
        plan.append(NodeLaunch("recorder", "", (files["recorder"],),
                               dict(common, formationSize=world.size,
                                    out_dir=str(folder))))
    if view:
        scene = ""
        if scenario is not None:
            scene = str(Path(folder) / "scenario.yaml")
            Path(scene).write_text(yaml.safe_dump(scenario.to_dict(), sort_keys=False),
                                   encoding="utf-8")
        plan.append(NodeLaunch("viewer", "", (), dict(
            common, formationSize=world.size, scenario=scene, port=int(view_port),
            start_time=float(start_time))))
    return plan
