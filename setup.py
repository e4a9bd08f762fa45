"""ament_python package: builds with colcon on a full Jazzy install and with pip in a venv."""

import os
import sys

from setuptools import find_packages, setup

PACKAGE = "explainable_nav"

def requirements(path: str, ros: bool = False) -> list[str]:
    """The requirement lines of ``path``, the one list of dependencies (package.xml is tested
    against it). The ROS 2 wheels (``ros-jazzy-*``) are left out unless ``ros``: under colcon they
    come from the ROS install, which pip cannot see."""
    with open(path, encoding="utf-8") as f:
        lines = [line.split("#")[0].strip() for line in f]
    return [r for r in lines if r and (ros or not r.startswith("ros-jazzy-"))]


def _ros_executables() -> list[str]:
    """``ros2 run explainable_nav planner|explainer`` finds executables by these plain names in
    lib/explainable_nav (setup.cfg puts scripts there): only for colcon's ``setup.py install`` /
    ``develop``. A pip install (a wheel) would put them on a venv's PATH, where they must say
    whose they are (``explainable-nav-planner``)."""
    if not {"install", "develop"} & set(sys.argv[1:]):
        return []
    return ["planner = explainable_nav.ros.planner_node:main", "explainer = explainable_nav.ros.explainer_node:main"]


def _config_tree() -> list[tuple[str, list[str]]]:
    """config/ and its sub-folders (maps, missions, examples) under share/explainable_nav."""
    out = []
    for root, _dirs, files in os.walk("config"):
        paths = [os.path.join(root, f) for f in sorted(files) if f.endswith((".yaml", ".yml", ".json"))]
        if paths:
            out.append((os.path.join("share", PACKAGE, root), paths))
    return sorted(out)


setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*", "bench"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/launch", ["launch/explainable_nav.launch.py"]),
        (f"share/{PACKAGE}/rviz", ["rviz/explainable_nav.rviz"]),
        *_config_tree(),
    ],
    python_requires=">=3.10",
    install_requires=requirements("requirements.txt"),
    extras_require={"test": requirements("requirements-test.txt")},
    zip_safe=True,
    maintainer="explainable_nav developers",
    maintainer_email="dev@explainable-nav.invalid",
    description="Tradeoff-focused contrastive explanations of navigation plans",
    license="BSD-3-Clause",
    entry_points={
        "console_scripts": [
            "explainable-nav = explainable_nav.cli:main",
            "explainable-nav-planner = explainable_nav.ros.planner_node:main",
            "explainable-nav-explainer = explainable_nav.ros.explainer_node:main",
            *_ros_executables(),
        ],
    },
)
