"""ament_python / setuptools build of formation_follower.

The same file serves ``colcon build`` in a ROS 2 Jazzy workspace and
``pip install`` into a virtual environment holding the ROS 2 wheels.
"""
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
}
TOOLS = {
    "formation-sim": "formation_follower.tools.formation_sim:main",
    "formation-params": "formation_follower.tools.params_cli:main",
    "formation-launch": "formation_follower.tools.launch:main",
    "formation-sweep": "formation_follower.tools.sweep:main",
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
    ],
    install_requires=["setuptools", "numpy", "PyYAML"],
    extras_require={"test": ["pytest", "hypothesis"]},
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
