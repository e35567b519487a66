"""The core and the models never import rclpy (docs/architecture.md).

Each check runs in a fresh interpreter. A meta-path hook records every attempt to
import a ROS package, so the check also bites where rclpy is not installed (an
``import rclpy`` guarded by ``try``/``except ImportError`` is still an attempt).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

PROBE = r"""
import importlib, json, pkgutil, sys, traceback

ROS = ("rclpy", "rosidl_runtime_py", "rosidl_parser", "rcl_interfaces", "builtin_interfaces",
       "std_msgs", "geometry_msgs", "nav_msgs", "sensor_msgs", "visualization_msgs",
       "rosgraph_msgs", "launch", "launch_ros", "ament_index_python", "rosbag2_py")
attempts = []

class Recorder:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in ROS:
            attempts.append(name)
        return None

sys.meta_path.insert(0, Recorder())
packages = sys.argv[1:]
imported, failed = [], {}
for pkg_name in packages:
    try:
        pkg = importlib.import_module(pkg_name)
    except Exception as e:
        failed[pkg_name] = repr(e)
        continue
    imported.append(pkg_name)
    for info in pkgutil.walk_packages(getattr(pkg, "__path__", []), pkg_name + "."):
        try:
            importlib.import_module(info.name)
            imported.append(info.name)
        except Exception as e:
            failed[info.name] = repr(e)
print(json.dumps({"imported": imported, "failed": failed, "attempts": attempts,
                  "loaded": sorted(m for m in sys.modules if m.split(".")[0] in ROS)}))
"""


def _probe(*packages: str) -> dict:
    proc = subprocess.run([sys.executable, "-c", PROBE, *packages], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])


CORE_MODULES = ("camera.model", "follower", "laws.formation", "geometry", "inputs",
                "estimation.kalman", "params.follower_params", "laws.shaping",
                "estimation.slope", "laws.thrust", "laws.velocity", "avoidance.voronoi")


def test_core_imports_without_rclpy():
    res = _probe("formation_follower.core")
    assert res["failed"] == {}, res["failed"]
    for m in CORE_MODULES:  # every module the architecture lists is there and imports
        assert f"formation_follower.core.{m}" in res["imported"], m
    assert res["attempts"] == [], res["attempts"]
    assert "rclpy" not in res["loaded"] and res["loaded"] == []


@pytest.mark.parametrize("package", ["formation_follower.sim", "formation_follower.vision"])
def test_models_import_without_rclpy(package):
    res = _probe(package)
    assert package not in res["failed"], res["failed"].get(package)
    assert res["attempts"] == [], res["attempts"]
    assert res["loaded"] == []
    # a module that fails to import must not fail because of ROS
    for name, err in res["failed"].items():
        assert "rclpy" not in err and "_msgs" not in err, (name, err)


def test_params_cli_imports_without_rclpy():
    res = _probe("formation_follower.tools.params_cli")
    assert res["imported"] == ["formation_follower.tools.params_cli"], res["failed"]
    assert res["attempts"] == [] and res["loaded"] == []


def test_the_probe_sees_ros_imports():
    # the recorder works: the nodes do import rclpy (installed here or not)
    res = _probe("formation_follower.nodes")
    assert any(a.startswith("rclpy") for a in res["attempts"]), res


BLOCKED = r"""
import importlib, pkgutil, sys
for name in ("cv2", "rclpy"):
    sys.modules[name] = None  # any import of it raises ImportError
import formation_follower.core
for info in pkgutil.walk_packages(formation_follower.core.__path__, "formation_follower.core."):
    importlib.import_module(info.name)
import formation_follower.runners.lockstep
print("imported")
"""


def test_core_and_lockstep_import_without_cv2_and_rclpy():
    proc = subprocess.run([sys.executable, "-c", BLOCKED], cwd=ROOT, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "imported"


def test_the_blocking_bites():
    probe = BLOCKED.replace("import formation_follower.core\n", "import cv2\n", 1)
    proc = subprocess.run([sys.executable, "-c", probe], cwd=ROOT, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode != 0 and "ModuleNotFoundError" in proc.stderr
