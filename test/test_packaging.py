"""One list of dependencies: requirements.txt (runtime) and requirements-test.txt (tests).

setup.py reads both (install_requires, the "test" extra); package.xml is tested against them
here, and against what the code really imports, so the three cannot drift apart again.
"""

from __future__ import annotations

import ast
import functools
import importlib.metadata as md
import os
import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Mapping

REPO = Path(__file__).resolve().parents[1]
#: PyPI distribution -> its rosdep key (what a package.xml names); the rest are pip-only.
ROSDEP_KEYS = {"numpy": "python3-numpy", "scipy": "python3-scipy", "networkx": "python3-networkx",
               "pyyaml": "python3-yaml", "matplotlib": "python3-matplotlib", "pillow": "python3-pil",
               "pytest": "python3-pytest",
               "hypothesis": "python3-hypothesis", "pytest-timeout": "python3-pytest-timeout",
               "pytest-xdist": "python3-pytest-xdist"}
#: The ROS 2 wheels of requirements.txt -> the ROS packages they bring (package.xml names those).
ROS_WHEELS = {"ros-jazzy-rclpy": {"rclpy", "action_msgs", "lifecycle_msgs"},
              "ros-jazzy-ament-index-python": {"ament_index_python"},
              "ros-jazzy-common-interfaces": {"std_msgs", "geometry_msgs", "nav_msgs", "visualization_msgs",
                                              "builtin_interfaces", "rcl_interfaces", "diagnostic_msgs"},
              "ros-jazzy-rmw-fastrtps-cpp": set()}  # the middleware: loaded by rclpy, never imported
#: Our own: the package and the interfaces built from msg_defs/.
OURS = {"explainable_nav", "explainable_nav_msgs"}
#: Imported only where present (the launch file, tests that skip without them).
OPTIONAL = {"launch", "launch_ros"}
#: The modules beside the tests (brute_force, ros_graph, reference_builder, ...; a test may import
#: another test's data too).
TEST_LOCAL = {p.stem for p in (REPO / "test").glob("*.py")}


def _name(requirement: str) -> str:
    return re.split(r"[<>=!~; \[]", requirement, maxsplit=1)[0].strip().lower().replace("_", "-")


def _requirements(path: Path) -> list[str]:
    lines = [line.split("#")[0].strip() for line in path.read_text().splitlines()]
    return [r for r in lines if r]


def _package_xml() -> tuple[dict[str, set[str]], dict[str, set[str]]]:
    """The dependency keys per tag and the pip-only names of the ``<!-- pip-KIND: ... -->`` notes."""
    text = (REPO / "package.xml").read_text()
    root = ET.fromstring(text)
    tags: dict[str, set[str]] = {}
    for el in root:
        if el.tag.endswith("depend"):
            tags.setdefault(el.tag, set()).add(el.text.strip())
    notes = {kind: set(names.split()) for kind, names in re.findall(r"<!--\s*pip-(exec|test):([^>]*?)-->", text)}
    return tags, notes


def _imports(folder: Path) -> set[str]:
    """Top-level modules that the Python files under ``folder`` import (absolute imports only)."""
    out: set[str] = set()
    for path in folder.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                out |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                out.add(node.module.split(".")[0])
    return out - set(sys.stdlib_module_names) - {"__future__"}


@functools.lru_cache(maxsize=1)
def _distributions() -> Mapping[str, list[str]]:
    return md.packages_distributions()


def _provider(module: str) -> str:
    """The PyPI distribution (lower case) that installs ``module``, or the ROS package name."""
    for wheel, packages in ROS_WHEELS.items():
        if module in packages:
            return wheel
    dists = _distributions().get(module)
    if not dists:
        raise AssertionError(f"no installed distribution provides '{module}'")
    return _name(dists[0])


def test_setup_py_installs_what_the_requirements_list():
    meta = md.metadata("explainable_nav")
    requires = md.requires("explainable_nav") or []
    runtime = sorted(r for r in requires if "extra ==" not in r)
    test = sorted(r.split(";")[0].strip() for r in requires if 'extra == "test"' in r)
    listed = sorted(r for r in _requirements(REPO / "requirements.txt") if not r.startswith("ros-jazzy-"))
    assert sorted(_name(r) for r in runtime) == sorted(_name(r) for r in listed), meta["Name"]
    assert sorted(r.replace(" ", "") for r in runtime) == sorted(r.replace(" ", "") for r in listed)
    assert sorted(_name(r) for r in test) == sorted(_name(r) for r in _requirements(REPO / "requirements-test.txt"))


def test_package_xml_declares_every_requirement_and_nothing_else():
    tags, notes = _package_xml()
    runtime = [_name(r) for r in _requirements(REPO / "requirements.txt")]
    test = [_name(r) for r in _requirements(REPO / "requirements-test.txt")]
    want_exec = {ROSDEP_KEYS[r] for r in runtime if r in ROSDEP_KEYS}
    want_exec |= set().union(*(ROS_WHEELS[r] for r in runtime if r in ROS_WHEELS)) | {"explainable_nav_msgs"}
    want_test = {ROSDEP_KEYS[r] for r in test if r in ROSDEP_KEYS}
    assert tags.get("exec_depend", set()) == want_exec
    assert tags.get("test_depend", set()) == want_test
    assert notes.get("exec", set()) == {r for r in runtime if r not in ROSDEP_KEYS and r not in ROS_WHEELS}
    assert notes.get("test", set()) == {r for r in test if r not in ROSDEP_KEYS}


def test_every_import_is_a_declared_dependency():
    runtime = {_name(r) for r in _requirements(REPO / "requirements.txt")}
    test = {_name(r) for r in _requirements(REPO / "requirements-test.txt")}
    code = _imports(REPO / "explainable_nav") - OURS
    assert {m: _provider(m) for m in code if _provider(m) not in runtime} == {}
    # requirements-bench.txt lists what only the benchmarks import (pyscipopt: not installed here)
    bench_only = {_name(r) for r in _requirements(REPO / "requirements-bench.txt")}
    bench = _imports(REPO / "bench")
    assert bench_only <= {m.lower() for m in bench}
    bench -= {p.stem for p in (REPO / "bench").glob("*.py")}  # the benchmarks' own helpers (study.py)
    tests = _imports(REPO / "test") | {m for m in bench if m.lower() not in bench_only}
    tests -= OURS | OPTIONAL | TEST_LOCAL | {"setup"}
    assert {m: _provider(m) for m in tests if _provider(m) not in runtime | test} == {}
    # ...and nothing declared that nothing uses (the middleware is loaded by rclpy, not imported)
    used = {_provider(m) for m in code | tests}
    if any("pytest.mark.timeout" in p.read_text() for p in (REPO / "test").glob("test_*.py")):
        used.add("pytest-timeout")  # a pytest plugin: used through its marker, never imported
    if " -n 2 " in (REPO / "Makefile").read_text():
        used.add("pytest-xdist")  # a pytest plugin: used through `make test`'s -n, never imported
    assert (runtime | test) - used == {"ros-jazzy-rmw-fastrtps-cpp"}


def test_the_path_gets_only_names_that_say_whose_they_are():
    dist = md.distribution("explainable_nav")
    scripts = {ep.name for ep in dist.entry_points if ep.group == "console_scripts"}
    ours = {"explainable-nav", "explainable-nav-planner", "explainable-nav-explainer"}
    prefixes = [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    colcon = [p for p in prefixes if (p / "lib" / "explainable_nav" / "planner").exists()]
    if colcon:  # a colcon install space: ros2 run's names too, in lib/explainable_nav only
        assert scripts == ours | {"planner", "explainer"}
        assert not (colcon[0] / "bin" / "planner").exists()
    else:  # pip: a venv's bin/ is on its PATH
        assert scripts == ours
        bindir = Path(sys.executable).parent
        assert not (bindir / "planner").exists() and not (bindir / "explainer").exists()
        assert (bindir / "explainable-nav-planner").exists()


def test_colcon_install_gets_the_ros2_run_executables():
    """``setup.py install`` / ``develop`` (what colcon runs) adds ``planner`` and ``explainer``;
    setup.cfg sends all scripts to lib/explainable_nav, where ``ros2 run`` looks."""
    tree = ast.parse((REPO / "setup.py").read_text())
    fn = next(n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == "_ros_executables")
    scope: dict = {"sys": type("S", (), {"argv": ["setup.py", "install"]})}
    exec(compile(ast.Module([fn], []), "setup.py", "exec"), scope)  # noqa: S102 - our own setup.py
    assert [e.split(" = ") for e in scope["_ros_executables"]()] == [
        ["planner", "explainable_nav.ros.planner_node:main"], ["explainer", "explainable_nav.ros.explainer_node:main"]]
    scope["sys"].argv = ["setup.py", "bdist_wheel"]
    assert scope["_ros_executables"]() == []
    cfg = (REPO / "setup.cfg").read_text()
    assert "install_scripts=$base/lib/explainable_nav" in cfg and "script_dir=$base/lib/explainable_nav" in cfg
