"""ament_python package: builds with colcon on a full Jazzy install and with pip in a venv."""

import os
from glob import glob

from setuptools import find_packages, setup

PACKAGE = "explainable_nav"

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
        *_config_tree(),
    ],
    python_requires=">=3.10",
    install_requires=[
        "numpy>=1.24",
        "scipy>=1.10",
        "networkx>=3.0",
        "highspy>=1.7",
        "mcap>=1.1",
        "PyYAML>=6.0",
        "matplotlib>=3.6",
    ],
    extras_require={"test": ["pytest>=7", "hypothesis>=6", "pytest-timeout", "rosbags>=0.10", "mcap-ros2-support>=0.5"]},
    zip_safe=True,
    maintainer="explainable_nav developers",
    maintainer_email="dev@explainable-nav.invalid",
    description="Tradeoff-focused contrastive explanations of navigation plans",
    license="BSD-3-Clause",
    entry_points={
        "console_scripts": [
            "explainable-nav = explainable_nav.cli:main",
            "planner = explainable_nav.ros.planner_node:main",
            "explainer = explainable_nav.ros.explainer_node:main",
        ],
    },
)
