"""``ros2 launch formation_follower formation.launch.py [name:=value ...]``: the formation.

Starts what ``formation-launch`` starts (``tools/launch_plan.node_plan`` builds both
from the scenario, so the two cannot drift), one process per node: for each UAV ``i``,
in namespace ``/uav<i>``, ``mpc_tracker``, ``camera_simulator`` and ``follower`` (and
``detector`` when the scenario renders images) with the parameter file
``out_dir/uav<i>.yaml``; the ``target``; with ``record:=true`` the ``recorder``. The
nodes run until Ctrl-C (``formation-launch`` instead stops after the scenario's
duration and computes the metrics).

Arguments:

``scenario``      scenario YAML, a path or a name in the package's config folder
                  (default ``scenarios/default.yaml``)
``size``          N UAVs (default: the scenario's ``formation.size``)
``params_file``   the control law's parameter file, e.g. ``exact.yaml`` (default: the
                  scenario's ``follower.file``)
``use_sim_time``  ``true``: every node follows ``/clock`` (something must publish it)
``start_delay``   seconds from the launch to the target's start (default 5); with
                  ``use_sim_time`` the target starts at this simulated time
``record``        ``true``: also the recorder, its MCAP bag in ``out_dir``
``view``          ``true``: also the viewer, a Rerun web viewer on 127.0.0.1 (needs the
                  ``view`` extra; docs/viewer.md)
``view_port``     its port (default 0: 9090 when free)
``out_dir``       folder of the parameter files and the bag (default: a new temporary
                  folder)
"""

import tempfile
import time
from pathlib import Path

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

PACKAGE = "formation_follower"
#: name -> (default, description)
ARGUMENTS = {
    "scenario": ("scenarios/default.yaml", "scenario YAML (path, or name in the package's "
                 "config folder)"),
    "size": ("", "N UAVs; empty: the scenario's formation.size"),
    "params_file": ("", "the law's parameter file, e.g. mixing.yaml; empty: the "
                    "scenario's follower.file"),
    "use_sim_time": ("false", "true: every node on /clock"),
    "start_delay": ("5.0", "seconds from the launch to the target's start"),
    "record": ("false", "true: also the recorder (MCAP bag in out_dir)"),
    "view": ("false", "true: also the viewer (Rerun web viewer on 127.0.0.1)"),
    "view_port": ("0", "the viewer's web port; 0: 9090 when free"),
    "out_dir": ("", "folder of the parameter files and the bag; empty: a temporary folder"),
}


def _flag(name: str, text: str) -> bool:
    value = text.strip().lower()
    if value in ("true", "1", "yes"):
        return True
    if value in ("false", "0", "no"):
        return False
    raise ValueError(f"launch argument {name}:={text!r}: expected true or false")


def _nodes(context) -> list:
    from formation_follower.paths import resolve_config
    from formation_follower.runners.launch_plan import node_plan
    from formation_follower.sim.scenario.load import load_scenario
    from formation_follower.sim.scenario.world import build_world

    arg = {name: LaunchConfiguration(name).perform(context) for name in ARGUMENTS}
    sets = []
    if arg["size"]:
        sets.append(f"formation.size={int(arg['size'])}")
    if arg["params_file"]:
        sets.append(f"follower.file={arg['params_file']}")
    scenario = Path(arg["scenario"]).expanduser()
    if not scenario.is_file():
        scenario = resolve_config(arg["scenario"])
    loaded = load_scenario(scenario, sets)
    world = build_world(loaded)
    sim_time = _flag("use_sim_time", arg["use_sim_time"])
    delay = float(arg["start_delay"])
    folder = arg["out_dir"] or tempfile.mkdtemp(prefix="formation_launch_")
    plan = node_plan(world, folder, delay if sim_time else time.time() + delay,
                     record=_flag("record", arg["record"]), use_sim_time=sim_time,
                     view=_flag("view", arg["view"]), view_port=int(arg["view_port"]),
                     scenario=loaded)
    return [Node(package=PACKAGE, executable=n.executable, namespace=n.namespace or None,
                 parameters=[str(f) for f in n.parameter_files] + [n.parameters],
                 output="screen")
            for n in plan]


def generate_launch_description() -> LaunchDescription:
    """The launch arguments, then the nodes (built when the arguments are known)."""
    return LaunchDescription(
        [DeclareLaunchArgument(name, default_value=default, description=text)
         for name, (default, text) in ARGUMENTS.items()]
        + [OpaqueFunction(function=_nodes)])
