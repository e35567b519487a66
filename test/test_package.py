"""The package as colcon and pip see it: entry points, package.xml, data files."""

import ast
import importlib
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _entry_points() -> dict[str, str]:
    tree = ast.parse((ROOT / "setup.py").read_text())
    out = {}
    for node in tree.body:
        if isinstance(node, ast.Assign) and node.targets[0].id in ("NODES", "TOOLS"):
            out.update(ast.literal_eval(node.value))
    return out


@pytest.mark.parametrize("name,target", sorted(_entry_points().items()))
def test_every_console_script_resolves(name, target):
    module, func = target.split(":")
    assert callable(getattr(importlib.import_module(module), func)), name


def test_the_nodes_of_the_design_have_executables():
    eps = _entry_points()
    for node in ("follower", "camera_simulator", "mpc_tracker", "target", "detector"):
        assert node in eps
    for tool in ("formation-sim", "formation-params", "formation-launch"):
        assert tool in eps


def test_package_xml_is_format_3_with_a_valid_maintainer():
    root = ET.parse(ROOT / "package.xml").getroot()
    assert root.get("format") == "3"
    assert root.findtext("name") == "formation_follower"
    email = root.find("maintainer").get("email")
    assert re.fullmatch(r"[^@\s]+@[^@\s]+\.[a-z]{2,}", email), email
    deps = {e.text for e in root.findall("exec_depend")}
    for dep in ("rclpy", "nav_msgs", "geometry_msgs", "sensor_msgs", "std_msgs",
                "visualization_msgs", "rosgraph_msgs", "python3-numpy", "python3-opencv",
                "python3-yaml"):
        assert dep in deps, dep
    assert "python3-pytest" in {e.text for e in root.findall("test_depend")}
    assert root.find("export").findtext("build_type") == "ament_python"


def test_data_files_and_resource_marker():
    assert (ROOT / "resource" / "formation_follower").exists()
    for name in ("original.yaml", "exact.yaml", "mixing.yaml", "thesis_fig34.yaml"):
        assert (ROOT / "config" / name).exists(), name
    assert (ROOT / "config" / "scenarios" / "default.yaml").exists()
    cfg = (ROOT / "setup.cfg").read_text()
    assert "script_dir=$base/lib/formation_follower" in cfg
    assert "install_scripts=$base/lib/formation_follower" in cfg


def test_requirements_are_pinned():
    for line in (ROOT / "requirements.txt").read_text().splitlines():
        line = line.strip()
        if line and not line.startswith("#"):
            assert "==" in line, line
    text = (ROOT / "requirements.txt").read_text()
    for wheel in ("ros-jazzy-rclpy", "ros-jazzy-common-interfaces", "ros-jazzy-rmw-fastrtps-cpp"):
        assert wheel in text
