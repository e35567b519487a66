"""``uav_stack``: the follower, camera_simulator and mpc_tracker of one or more UAVs in one process.

One UAV: ``uav_stack --ros-args --params-file out/params/uav1.yaml -r __ns:=/uav1`` (the
three nodes share the ``--ros-args``). Several: ``uav_stack --uavs 1,2,3 --params-dir DIR``
(or names, ``b/uav1``), each in ``/uav<i>`` with ``DIR/uav<i>.yaml``; no ``__ns`` remap
then, it would put every UAV in one namespace. A bad parameter: one line, exit status 2.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

import yaml
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.utilities import remove_ros_args

from .camera_simulator_node import CameraSimulatorNode
from .common import run_nodes
from .detector_node import DetectorNode
from .follower_node import FollowerNode
from .mpc_tracker_node import MpcTrackerNode

PROG = "uav_stack"


def make_stack(detector: bool = False, **kwargs) -> list[Node]:
    """The nodes of one UAV (tracker, camera, follower, and the detector for rendered
    images); ``kwargs`` go to each."""
    nodes: list[Node] = []
    classes = (MpcTrackerNode, CameraSimulatorNode, FollowerNode) + (
        (DetectorNode,) if detector else ())
    try:
        for cls in classes:
            nodes.append(cls(**kwargs))
    except BaseException:
        for n in nodes:
            n.destroy_node()
        raise
    return nodes


def read_parameter_file(path: Path) -> dict:
    """The ``ros__parameters`` of the ``/**`` section of a ROS 2 parameter file."""
    try:
        doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ValueError(f"parameter file {path}: not found") from None
    except yaml.YAMLError as e:
        raise ValueError(f"parameter file {path}: invalid YAML "
                         f"({str(e).splitlines()[0]})") from None
    try:
        values = doc["/**"]["ros__parameters"]
    except (KeyError, TypeError):
        raise ValueError(f"parameter file {path}: expected a '/**: ros__parameters:' "
                         "section") from None
    if not isinstance(values, dict):
        raise ValueError(f"parameter file {path}: ros__parameters must be a mapping")
    return values


_NAME = re.compile(r"([a-z][a-z0-9_]*/)?uav[1-9][0-9]*")


def parse_uavs(text: str) -> list[str]:
    """``"1,2,3"`` -> [uav1, uav2, uav3] (also ranges: ``"1-4,7"``; names: ``b/uav1``)."""
    out: list[str] = []
    for part in (p.strip() for p in text.split(",")):
        if not part:
            continue
        if _NAME.fullmatch(part):
            out.append(part)
            continue
        lo, sep, hi = part.partition("-")
        try:
            ids = range(int(lo), int(hi) + 1) if sep else [int(lo)]
        except ValueError:
            raise ValueError(f"--uavs {text!r}: expected indices like 1,2,3 or 1-3, or "
                             "names like b/uav1") from None
        if min(ids, default=0) < 1:
            raise ValueError(f"--uavs {text!r}: expected indices >= 1")
        out += [f"uav{i}" for i in ids]
    if not out or len(set(out)) != len(out):
        raise ValueError(f"--uavs {text!r}: expected distinct UAVs")
    return out


def build_nodes(uavs: list[str] | None, params_dir: Path | None, **kwargs) -> list[Node]:
    """One stack from the global ``--ros-args``, or one per UAV name from ``params_dir``;
    ``kwargs`` go to every node."""
    if not uavs:
        return make_stack(**kwargs)
    if params_dir is None:
        raise ValueError("--uavs needs --params-dir DIR (holding uav<i>.yaml)")
    nodes: list[Node] = []
    try:
        for name in uavs:
            values = read_parameter_file(params_dir / f"{name}.yaml")
            nodes += make_stack(namespace=f"/{name}", parameter_overrides=[
                Parameter(k, value=v) for k, v in values.items()], **kwargs)
    except BaseException:
        for n in nodes:
            n.destroy_node()
        raise
    return nodes


def main(args: list[str] | None = None) -> int:
    """Console script ``uav_stack``; ``args`` as ``sys.argv`` (program name first)."""
    argv = list(sys.argv if args is None else args)
    ap = argparse.ArgumentParser(prog=PROG, description=__doc__.splitlines()[0])
    ap.add_argument("--uavs", default="", help="several UAVs in this process: 1,2,3")
    ap.add_argument("--params-dir", type=Path, default=None,
                    help="folder of uav<i>.yaml parameter files (with --uavs)")
    ap.add_argument("--no-qos-events", action="store_true",
                    help="no QoS event handlers (incompatible-QoS warnings): less work per "
                         "executor wait")
    ap.add_argument("--detector", action="store_true",
                    help="also the detector node (the camera renders image_raw)")
    opts = ap.parse_args(remove_ros_args(argv)[1:])
    try:
        uavs = parse_uavs(opts.uavs) if opts.uavs else None
    except ValueError as e:
        print(f"{PROG}: {e}", file=sys.stderr)
        return 2
    return run_nodes(lambda: build_nodes(uavs, opts.params_dir, detector=opts.detector,
                                         qos_events=not opts.no_qos_events), argv, PROG)


if __name__ == "__main__":
    raise SystemExit(main())
