"""ament_python / setuptools build of formation_follower.

The same file serves ``colcon build`` in a ROS 2 Jazzy workspace and
``pip install .`` (or ``pip install <wheel>``) into an empty virtual environment:
``REQUIRES`` is everything the console scripts import, the ROS 2 Jazzy wheels from
PyPI included, as compatible ranges around the pins of ``requirements.txt``
(``test/test_package_xml.py`` checks that each pin lies in its range). colcon does
not install ``install_requires``: a colcon user gets the same through package.xml and
rosdep (README).
"""
import os
from glob import glob

from setuptools import find_packages, setup

package_name = "formation_follower"

NODES = {
    "follower": "formation_follower.nodes.follower_node:main",
    "camera_simulator": "formation_follower.nodes.camera_simulator_node:main",
    "mpc_tracker": "formation_follower.nodes.mpc_tracker_node:main",
    "target": "formation_follower.nodes.target_node:main",
    "detector": "formation_follower.nodes.detector_node:main",
    "uav_stack": "formation_follower.nodes.uav_stack:main",
    "recorder": "formation_follower.nodes.recorder_node:main",
    "viewer": "formation_follower.nodes.viewer_node:main",
}
TOOLS = {
    "formation-sim": "formation_follower.tools.formation_sim:main",
    "formation-params": "formation_follower.tools.params_cli:main",
    "formation-launch": "formation_follower.tools.launch:main",
    "formation-sweep": "formation_follower.tools.sweep:main",
    "formation-view": "formation_follower.tools.formation_view:main",
    "formation-track": "formation_follower.tools.formation_track:main",
}

REQUIRES = [
    "numpy>=1.26,<3",
    "PyYAML>=6.0,<7",
    "matplotlib>=3.6,<4",
    "opencv-python-headless>=4.8,<6",
    "rosbags>=0.11,<0.12",
    "ros-jazzy-rclpy>=7.1.6,<7.2",
    "ros-jazzy-common-interfaces>=5.3.6,<5.4",
    "ros-jazzy-rmw-fastrtps-cpp>=8.4.3,<8.5",
    # formation-sweep: the Dask engine and its tables (csv, parquet)
    "dask>=2026.8,<2027",
    "distributed>=2026.8,<2027",
    "pandas>=2.2,<4",
    "pyarrow>=15,<27",
]

#: Optional parts: ``pip install .[view]`` adds Rerun for ``--view``, ``--rrd``,
#: ``formation-view`` and the ``viewer`` node (the package works without it).
EXTRAS = {
    "view": ["rerun-sdk>=0.47,<0.48"],
    "test": ["pytest", "hypothesis"],
}

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
        ("share/" + package_name + "/config/scenarios", glob("config/scenarios/*.yaml")),
        ("share/" + package_name + "/config/tracks", glob("config/tracks/*.csv")),
        ("share/" + package_name + "/launch", glob("launch/*.launch.py")),
    ],
    # colcon takes dependencies from package.xml (rosdep), never from install_requires,
    # and sets COLCON=1 for the builds it runs: there the pip names would only make the
    # installed metadata of an apt-based workspace require distributions it does not have.
    install_requires=[] if os.environ.get("COLCON") == "1" else REQUIRES,
    extras_require=EXTRAS,
    zip_safe=True,
    maintainer="formation_follower maintainers",
    maintainer_email="maintainers@formation-follower.org",
    description="Formation following of a moving ground target by camera-equipped UAVs.",
    license="BSD-3-Clause",
    python_requires=">=3.10",
    entry_points={
        "console_scripts": [f"{k} = {v}" for k, v in {**NODES, **TOOLS}.items()],
    },
)
