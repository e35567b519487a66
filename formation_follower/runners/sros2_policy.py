"""SROS2 access control for a deployment: the policy of the processes ``formation-launch``
starts (``formation-launch SCENARIO --sros2-policy FILE``; docs/security.md).

One enclave per process (``/formation/uav<i>``, ``/formation/uavs_<i>_<j>``, the targets,
``/formation/recorder``), in each one profile per node with exactly its topics and services
as the graph shows them: the nodes are built here from the same parameter files, discovery
off, and the graph API asked. sros2's policy format 0.2.0, fully qualified names.
"""

from __future__ import annotations

import os
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from ..sim.scenario.world import World, target_parameters
from .launch_plan import process_groups, recorder_parameters, write_parameter_files

ENCLAVE_ROOT = "/formation"
POLICY_VERSION = "0.2.0"
RECORDER_ENCLAVE = f"{ENCLAVE_ROOT}/recorder"


def target_enclave(prefix: str = "") -> str:
    """The enclave of the target process of formation ``prefix`` (``/formation/b/target``)."""
    return f"{ENCLAVE_ROOT}/{prefix}/target" if prefix else f"{ENCLAVE_ROOT}/target"


def group_enclave(group: Sequence[int]) -> str:
    """The enclave of the ``uav_stack`` process of these UAV indices."""
    if len(group) == 1:
        return f"{ENCLAVE_ROOT}/uav{group[0]}"
    return f"{ENCLAVE_ROOT}/uavs_{'_'.join(str(i) for i in group)}"


@dataclass(frozen=True)
class NodeProfile:
    """What one node may do: fully qualified topic and service names, sorted."""

    namespace: str
    node: str
    publish: tuple[str, ...]
    subscribe: tuple[str, ...]
    reply: tuple[str, ...]  # the services it offers
    request: tuple[str, ...] = ()  # the services it calls


def graph_profile(observer, namespace: str, node: str) -> NodeProfile:
    """The profile of node ``namespace``/``node`` as ``observer``'s graph shows it."""
    def names(query) -> tuple[str, ...]:
        return tuple(sorted(t for t, _ in query(node, namespace)))

    return NodeProfile(namespace, node, names(observer.get_publisher_names_and_types_by_node),
                       names(observer.get_subscriber_names_and_types_by_node),
                       names(observer.get_service_names_and_types_by_node),
                       names(observer.get_client_names_and_types_by_node))


def process_nodes(world: World, per_process: int, params_dir: Path, context
                  ) -> dict[str, list]:
    """The nodes of each process of a launch, built as the processes build them (in
    ``context``), by enclave."""
    from rclpy.parameter import Parameter

    from ..nodes.recorder_node import RecorderNode
    from ..nodes.target_node import TargetNode
    from ..nodes.uav_stack import build_nodes

    kw = {"context": context, "qos_events": False}
    out: dict[str, list] = {}
    for g in process_groups(world, per_process):
        out[group_enclave(g)] = build_nodes([world.uavs[i - 1].name for i in g], params_dir,
                                            detector=world.camera.render, **kw)
    for k, f in enumerate(world.groups):
        target = [Parameter(n, value=v) for n, v in target_parameters(world, k).items()]
        out[target_enclave(f.prefix)] = [TargetNode(namespace=f.namespace,
                                                    parameter_overrides=target, **kw)]
    recorder = [Parameter(n, value=v) for n, v in recorder_parameters(world).items()]
    out[RECORDER_ENCLAVE] = [RecorderNode(parameter_overrides=recorder, **kw)]
    return out


def formation_policy(world: World, per_process: int = 1) -> dict[str, list[NodeProfile]]:
    """Every enclave of the launch and the profiles of its nodes (see the module docstring)."""
    import rclpy
    from rclpy.context import Context

    context = Context()
    old = os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE")
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "OFF"  # this process's nodes only
    try:
        rclpy.init(context=context)
    finally:
        if old is None:
            os.environ.pop("ROS_AUTOMATIC_DISCOVERY_RANGE")
        else:
            os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = old
    built: dict[str, list] = {}
    try:
        with tempfile.TemporaryDirectory() as tmp:
            write_parameter_files(world, Path(tmp), 0.0)
            built = process_nodes(world, per_process, Path(tmp), context)
        observer = next(iter(built.values()))[0]
        return {enclave: [graph_profile(observer, n.get_namespace(), n.get_name())
                          for n in nodes] for enclave, nodes in built.items()}
    finally:
        for nodes in built.values():
            for n in nodes:
                n.destroy_node()
        rclpy.shutdown(context=context)


def policy_xml(policy: dict[str, list[NodeProfile]]) -> str:
    """The sros2 policy document of ``policy`` (enclave -> profiles)."""
    root = ET.Element("policy", version=POLICY_VERSION)
    enclaves = ET.SubElement(root, "enclaves")
    for path, profiles in policy.items():
        enclave = ET.SubElement(enclaves, "enclave", path=path)
        parent = ET.SubElement(enclave, "profiles")
        for p in profiles:
            profile = ET.SubElement(parent, "profile", ns=p.namespace, node=p.node)
            for tag, kind, rule, names in (("topics", "topic", "publish", p.publish),
                                           ("topics", "topic", "subscribe", p.subscribe),
                                           ("services", "service", "reply", p.reply),
                                           ("services", "service", "request", p.request)):
                if names:
                    group = ET.SubElement(profile, tag, {rule: "ALLOW"})
                    for name in names:
                        ET.SubElement(group, kind).text = name
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, "unicode") + "\n"


def read_policy(path: Path) -> dict[str, list[NodeProfile]]:
    """A policy file back as enclave -> profiles (the ALLOW rules)."""
    out: dict[str, list[NodeProfile]] = {}
    for enclave in ET.parse(path).getroot().iter("enclave"):
        profiles = []
        for p in enclave.iter("profile"):
            rules: dict[str, list[str]] = {}
            for group in p:
                for rule, value in group.attrib.items():
                    if value == "ALLOW":
                        rules.setdefault(rule, []).extend(e.text or "" for e in group)
            profiles.append(NodeProfile(p.get("ns", ""), p.get("node", ""), *(
                tuple(sorted(rules.get(r, ()))) for r in ("publish", "subscribe", "reply",
                                                          "request"))))
        out[enclave.get("path", "")] = profiles
    return out


def write_policy(path: Path, world: World, per_process: int = 1) -> Path:
    """Write the policy of ``formation-launch`` with ``per_process`` UAVs per process."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(policy_xml(formation_policy(world, per_process)), encoding="utf-8")
    return path
