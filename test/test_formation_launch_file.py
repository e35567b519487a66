"""launch/formation.launch.py, checked without launch_ros (no wheel of it here).

The file is compiled, then imported with small stand-ins for ``launch`` and
``launch_ros`` in ``sys.modules`` that record what the file constructs; its
OpaqueFunction is called with a context holding the launch arguments. Checked: every
executable is a console script of setup.py, every parameter file exists and is a ROS 2
parameter file, every argument read is declared, the defaults name files of config/,
and the nodes are the ones ``formation-launch`` starts for the scenario.
"""

from __future__ import annotations

import ast
import importlib.util
import sys
import types
from pathlib import Path

import pytest
import yaml

from formation_follower.runners.launch_plan import UAV_EXECUTABLES

ROOT = Path(__file__).resolve().parents[1]
LAUNCH_FILE = ROOT / "launch" / "formation.launch.py"


class Made:
    """Any launch object: keeps its constructor arguments."""

    def __init__(self, *args, **kwargs):
        self.args, self.kwargs = args, kwargs


class LaunchConfiguration(Made):
    read: list[str] = []

    def perform(self, context):
        LaunchConfiguration.read.append(self.args[0])
        return context.launch_configurations[self.args[0]]


class Context:
    def __init__(self, values: dict[str, str]):
        self.launch_configurations = values


def _module(name: str, **attrs) -> types.ModuleType:
    m = types.ModuleType(name)
    m.__dict__.update(attrs)
    return m


@pytest.fixture
def launch_file(monkeypatch):
    """The launch file's module, imported against the stand-ins."""
    classes = {n: type(n, (Made,), {}) for n in
               ("LaunchDescription", "DeclareLaunchArgument", "OpaqueFunction", "Node")}
    fakes = {
        "launch": _module("launch", LaunchDescription=classes["LaunchDescription"]),
        "launch.actions": _module("launch.actions",
                                  DeclareLaunchArgument=classes["DeclareLaunchArgument"],
                                  OpaqueFunction=classes["OpaqueFunction"]),
        "launch.substitutions": _module("launch.substitutions",
                                        LaunchConfiguration=LaunchConfiguration),
        "launch_ros": _module("launch_ros"),
        "launch_ros.actions": _module("launch_ros.actions", Node=classes["Node"]),
    }
    for name, mod in fakes.items():
        monkeypatch.setitem(sys.modules, name, mod)
    spec = importlib.util.spec_from_file_location("formation_launch_file", LAUNCH_FILE)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    LaunchConfiguration.read = []
    return mod


def _console_scripts() -> set[str]:
    tree = ast.parse((ROOT / "setup.py").read_text(encoding="utf-8"))
    names: set[str] = set()
    for node in tree.body:
        if isinstance(node, ast.Assign) and getattr(node.targets[0], "id", "") in ("NODES",
                                                                                  "TOOLS"):
            names |= set(ast.literal_eval(node.value))
    return names


def _declared(mod) -> dict[str, str]:
    desc = mod.generate_launch_description()
    actions = desc.args[0]
    declared = {a.args[0]: a.kwargs["default_value"] for a in actions
                if type(a).__name__ == "DeclareLaunchArgument"}
    opaque = [a for a in actions if type(a).__name__ == "OpaqueFunction"]
    assert len(opaque) == 1, f"expected one OpaqueFunction, got {len(opaque)}"
    return declared, opaque[0].kwargs["function"]


def _run(mod, tmp_path, **values) -> list:
    declared, function = _declared(mod)
    args = dict(declared, out_dir=str(tmp_path), **values)
    return function(Context(args))


def setup_keywords(monkeypatch) -> dict:
    """What setup.py passes to ``setuptools.setup``, run in the checkout with a stand-in
    ``setuptools`` that records it."""
    import runpy

    kw: dict = {}
    fake = _module("setuptools", setup=lambda **k: kw.update(k), find_packages=lambda **k: [])
    monkeypatch.setitem(sys.modules, "setuptools", fake)
    monkeypatch.chdir(ROOT)
    runpy.run_path(str(ROOT / "setup.py"))
    return kw


def test_the_file_compiles_and_is_installed(monkeypatch):
    """setup.py's data_files put the launch file, compiling, in share/<package>/launch."""
    kw = setup_keywords(monkeypatch)
    installed = {dest: files for dest, files in kw["data_files"]}
    files = installed[f"share/{kw['name']}/launch"]
    assert str(LAUNCH_FILE.relative_to(ROOT)) in files, files
    for f in files:
        compile((ROOT / f).read_text(encoding="utf-8"), f, "exec")


def test_arguments_are_declared_and_their_defaults_exist(launch_file, tmp_path):
    declared, _ = _declared(launch_file)
    assert set(declared) == {"scenario", "size", "params_file", "use_sim_time", "start_delay",
                             "record", "out_dir", "view", "view_port"}
    assert (ROOT / "config" / declared["scenario"]).is_file(), declared["scenario"]
    _run(launch_file, tmp_path)
    undeclared = sorted(set(LaunchConfiguration.read) - set(declared))
    assert not undeclared, f"arguments read but not declared: {undeclared}"


def test_the_nodes_of_formation_launch_with_existing_files(launch_file, tmp_path):
    nodes = _run(launch_file, tmp_path, size="4", params_file="exact.yaml", record="true")
    scripts = _console_scripts()
    by_ns: dict[str, list[str]] = {}
    for n in nodes:
        kw = n.kwargs
        assert kw["package"] == "formation_follower"
        assert kw["executable"] in scripts, f"{kw['executable']!r} is no console script"
        by_ns.setdefault(kw["namespace"] or "/", []).append(kw["executable"])
        files = [p for p in kw["parameters"] if isinstance(p, str)]
        for f in files:
            doc = yaml.safe_load(Path(f).read_text(encoding="utf-8"))
            assert set(doc) == {"/**"} and "ros__parameters" in doc["/**"], f
        assert kw["parameters"][-1]["use_sim_time"] is False
    assert by_ns == {**{f"/uav{i}": list(UAV_EXECUTABLES) for i in range(1, 5)},
                     "/": ["target", "recorder"]}, by_ns
    uav2 = yaml.safe_load((tmp_path / "uav2.yaml").read_text())["/**"]["ros__parameters"]
    exact = yaml.safe_load((ROOT / "config" / "exact.yaml").read_text())["/**"][
        "ros__parameters"]
    assert uav2["controlOutput"] == exact["controlOutput"]
    assert uav2["controlInput"] == exact["controlInput"]
    assert uav2["uav_name"] == "uav2"
    recorder = nodes[-1].kwargs["parameters"][-1]
    assert recorder["formationSize"] == 4 and recorder["out_dir"] == str(tmp_path)


def test_sim_time_starts_the_target_at_the_delay(launch_file, tmp_path):
    nodes = _run(launch_file, tmp_path, use_sim_time="true", start_delay="2.5")
    assert all(n.kwargs["parameters"][-1]["use_sim_time"] is True for n in nodes)
    assert len(nodes) == 3 * len(UAV_EXECUTABLES) + 1  # the default scenario: N = 3
    target = yaml.safe_load((tmp_path / "target.yaml").read_text())["/**"]["ros__parameters"]
    assert target["start_time"] == 2.5


def test_a_bad_flag_is_named(launch_file, tmp_path):
    with pytest.raises(ValueError, match="record"):
        _run(launch_file, tmp_path, record="maybe")


def test_view_adds_the_viewer_with_the_scenario_of_the_run(launch_file, tmp_path):
    nodes = _run(launch_file, tmp_path, size="5", view="true", view_port="9123")
    viewers = [n.kwargs for n in nodes if n.kwargs["executable"] == "viewer"]
    assert len(viewers) == 1 and viewers[0]["executable"] in _console_scripts()
    params = viewers[0]["parameters"][-1]
    assert (params["formationSize"], params["port"]) == (5, 9123)
    from formation_follower.sim.scenario.load import load_scenario

    assert load_scenario(params["scenario"]).formation.size == 5
    assert not any(n.kwargs["executable"] == "viewer" for n in _run(launch_file, tmp_path))
