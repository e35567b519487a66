"""package.xml is rosdep-complete: every third-party import has its key, every key an import.

One table, :data:`KEYS`, maps each third-party top-level module to its rosdep key and
(for the pip path) its PyPI distribution. The test parses every import statement of
``formation_follower/**`` and ``launch/*.py`` (exec dependencies) and of ``test/**``
(test dependencies) with :mod:`ast`, and fails on

- an import without a table entry, or a table entry whose key package.xml lacks;
- a table entry that nothing imports, and a package.xml key that no entry names
  (except :data:`INDIRECT`), so that neither side can rot;
- a ``-pip`` key that this package's ``rosdep.yaml`` does not resolve, or resolves to
  another PyPI package than the table says;
- a PyPI distribution of the table missing from setup.py's ``REQUIRES``, or a pin of
  requirements.txt outside its range there.
"""

from __future__ import annotations

import ast
import importlib.metadata
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import yaml
from packaging.requirements import Requirement

ROOT = Path(__file__).resolve().parents[1]

#: module -> (rosdep key, PyPI distribution of the pip path or None for a ROS package
#: that comes with the ROS 2 wheels of setup.py's REQUIRES).
KEYS: dict[str, tuple[str, str | None]] = {
    "rclpy": ("rclpy", None),
    "launch": ("launch", None),
    "launch_ros": ("launch_ros", None),
    "nav_msgs": ("nav_msgs", None),
    "geometry_msgs": ("geometry_msgs", None),
    "sensor_msgs": ("sensor_msgs", None),
    "visualization_msgs": ("visualization_msgs", None),
    "rosgraph_msgs": ("rosgraph_msgs", None),
    "diagnostic_msgs": ("diagnostic_msgs", None),
    "trajectory_msgs": ("trajectory_msgs", None),
    "rcl_interfaces": ("rcl_interfaces", None),
    "builtin_interfaces": ("builtin_interfaces", None),
    "std_msgs": ("std_msgs", None),
    "numpy": ("python3-numpy", "numpy"),
    "cv2": ("python3-opencv", "opencv-python-headless"),
    "yaml": ("python3-yaml", "PyYAML"),
    "matplotlib": ("python3-matplotlib", "matplotlib"),
    "rosbags": ("python3-rosbags-pip", "rosbags"),
    "pandas": ("python3-pandas", "pandas"),
    "dask": ("python3-dask-pip", "dask"),
    "distributed": ("python3-distributed-pip", "distributed"),
    "rerun": ("python3-rerun-sdk-pip", "rerun-sdk"),
    "pytest": ("python3-pytest", None),
    "hypothesis": ("python3-hypothesis", None),
    "packaging": ("python3-packaging", None),
    "playwright": ("python3-playwright-pip", "playwright"),
}
#: Keys of package.xml that no import names, with the reason they are there.
INDIRECT = {
    "python3-pyarrow-pip": "pandas' parquet engine for formation-sweep's runs.parquet",
    "python3-datafusion-pip": "Rerun's dataframe API, which test_viewer reads a recording with",
}
#: Runtime imports that an extra of setup.py brings (module -> extra), not REQUIRES.
EXTRA_OF = {"rerun": "view"}
#: The ROS 2 wheels (setup.py REQUIRES) that bring the ROS packages of KEYS to pip users.
ROS_WHEELS = {"ros-jazzy-rclpy", "ros-jazzy-common-interfaces", "ros-jazzy-rmw-fastrtps-cpp"}
#: Packages that only the launch file uses: no wheel, colcon users have them.
COLCON_ONLY = {"launch", "launch_ros"}


def _top_level_imports(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            names.update(a.name.partition(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.partition(".")[0])
    return names


def _imports(files) -> dict[str, list[str]]:
    """Third-party top-level module -> the files importing it."""
    found: dict[str, list[str]] = {}
    for f in files:
        for name in _top_level_imports(f) - set(sys.stdlib_module_names) - {"formation_follower"}:
            found.setdefault(name, []).append(str(f.relative_to(ROOT)))
    return found


def exec_imports() -> dict[str, list[str]]:
    return _imports(sorted((ROOT / "formation_follower").rglob("*.py"))
                    + sorted((ROOT / "launch").glob("*.py")))


def imports_of_the_tests() -> dict[str, list[str]]:
    """The tests' imports of installed distributions (not of modules a test writes, nor
    of the repository's scripts)."""
    installed = importlib.metadata.packages_distributions()
    return {m: f for m, f in _imports(sorted((ROOT / "test").rglob("*.py"))).items()
            if m in installed}


def package_xml() -> dict[str, set[str]]:
    root = ET.parse(ROOT / "package.xml").getroot()
    return {tag: {e.text.strip() for e in root.findall(tag)}
            for tag in ("depend", "exec_depend", "test_depend")}


def requires() -> dict[str, Requirement]:
    tree = ast.parse((ROOT / "setup.py").read_text(encoding="utf-8"))
    for node in tree.body:
        if isinstance(node, ast.Assign) and getattr(node.targets[0], "id", "") == "REQUIRES":
            reqs = [Requirement(r) for r in ast.literal_eval(node.value)]
            return {r.name.lower(): r for r in reqs}
    raise AssertionError("setup.py: no REQUIRES list")


def test_every_import_of_the_package_has_its_exec_key():
    xml = package_xml()
    run_keys = xml["depend"] | xml["exec_depend"]
    for module, files in sorted(exec_imports().items()):
        assert module in KEYS, (f"{files[0]} imports {module!r}: no rosdep key in "
                                "test_package_xml.KEYS (add it there and to package.xml)")
        key = KEYS[module][0]
        assert key in run_keys, (f"{files[0]} imports {module!r}: package.xml has no "
                                 f"<exec_depend>{key}</exec_depend>")


def test_every_import_of_the_tests_has_its_key():
    xml = package_xml()
    keys = xml["depend"] | xml["exec_depend"] | xml["test_depend"]
    for module, files in sorted(imports_of_the_tests().items()):
        assert module in KEYS, f"{files[0]} imports {module!r}: no rosdep key in KEYS"
        assert KEYS[module][0] in keys, (f"{files[0]} imports {module!r}: package.xml has "
                                         f"no <test_depend>{KEYS[module][0]}</test_depend>")


def test_no_table_entry_or_package_xml_key_without_an_import():
    used = set(exec_imports()) | set(imports_of_the_tests())
    stale = sorted(set(KEYS) - used)
    assert not stale, f"KEYS entries that nothing imports: {stale}"
    xml = package_xml()
    named = {key for key, _ in KEYS.values()} | set(INDIRECT)
    extra = sorted((xml["depend"] | xml["exec_depend"] | xml["test_depend"]) - named)
    assert not extra, f"package.xml keys no import needs (nor INDIRECT names): {extra}"
    indirect_imported = sorted(k for k in INDIRECT if k in used)
    assert not indirect_imported, f"INDIRECT keys now imported (move them to KEYS): " \
                                  f"{indirect_imported}"


def test_pip_keys_resolve_through_the_packages_rosdep_yaml():
    rules = yaml.safe_load((ROOT / "rosdep.yaml").read_text(encoding="utf-8"))
    xml = package_xml()
    all_keys = xml["depend"] | xml["exec_depend"] | xml["test_depend"]
    pip_keys = {k for k in all_keys if k.endswith("-pip")}
    assert set(rules) == pip_keys, (f"rosdep.yaml defines {sorted(rules)}, package.xml "
                                    f"uses the -pip keys {sorted(pip_keys)}")
    for key, dist in KEYS.values():
        if key in rules:
            for os_name in ("ubuntu", "debian"):
                got = rules[key][os_name]["pip"]["packages"]
                assert got == [dist], f"rosdep.yaml {key} on {os_name}: {got}, expected [{dist}]"


def extras() -> dict[str, dict[str, Requirement]]:
    """setup.py's ``EXTRAS``: extra -> {distribution: requirement}."""
    tree = ast.parse((ROOT / "setup.py").read_text(encoding="utf-8"))
    for node in tree.body:
        if isinstance(node, ast.Assign) and getattr(node.targets[0], "id", "") == "EXTRAS":
            return {name: {Requirement(r).name.lower(): Requirement(r) for r in reqs}
                    for name, reqs in ast.literal_eval(node.value).items()}
    raise AssertionError("setup.py: no EXTRAS mapping")


def test_the_pip_path_installs_every_runtime_import():
    reqs = requires()
    for module in exec_imports():
        if module in COLCON_ONLY:
            continue
        dist = KEYS[module][1]
        if module in EXTRA_OF:
            extra = extras()[EXTRA_OF[module]]
            assert dist.lower() in extra, (f"{module!r} is imported but setup.py EXTRAS "
                                           f"{EXTRA_OF[module]!r} has no {dist}")
            assert dist.lower() not in reqs, f"{dist} is an extra, not in REQUIRES"
            continue
        if dist is None:
            assert ROS_WHEELS <= set(reqs), f"setup.py REQUIRES lacks {ROS_WHEELS - set(reqs)}"
        else:
            assert dist.lower() in reqs, (f"{module!r} is imported but setup.py REQUIRES has "
                                          f"no {dist}")


def test_requirements_pins_lie_in_the_setup_py_ranges():
    reqs = requires()
    pins = {}
    for line in (ROOT / "requirements.txt").read_text(encoding="utf-8").splitlines():
        line = line.partition("#")[0].strip()
        if line:
            r = Requirement(line)
            pins[r.name.lower()] = next(iter(r.specifier)).version
    assert set(reqs) <= set(pins), f"REQUIRES without a pin: {sorted(set(reqs) - set(pins))}"
    for name, req in reqs.items():
        assert req.specifier.contains(pins[name]), (
            f"requirements.txt pins {name}=={pins[name]}, setup.py allows {req.specifier}")


def test_the_extras_are_pinned_for_the_tests_within_their_ranges():
    pins = {}
    for line in (ROOT / "requirements-test.txt").read_text(encoding="utf-8").splitlines():
        line = line.partition("#")[0].strip()
        if line and not line.startswith("-r"):
            r = Requirement(line)
            pins[r.name.lower()] = next(iter(r.specifier)).version
    for module, extra in EXTRA_OF.items():
        dist = KEYS[module][1].lower()
        req = extras()[extra][dist]
        assert dist in pins, f"requirements-test.txt does not pin {dist} (CI tests the extra)"
        assert req.specifier.contains(pins[dist]), (
            f"requirements-test.txt pins {dist}=={pins[dist]}, setup.py EXTRAS {extra!r} "
            f"allows {req.specifier}")
