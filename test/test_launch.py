"""launch/explainable_nav.launch.py and `explainable-nav bringup` take the same arguments.

The launch packages are not on PyPI for Jazzy, so the file is read statically (ast) here: what
it declares, the executables and parameter files it names. Where ``launch_ros`` imports (a ROS
install), it is also loaded and its nodes built. Then bringup runs with those arguments as
options and ROS arguments straight after ``--ros-args``.
"""

from __future__ import annotations

import ast
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import rclpy
from rcl_interfaces.srv import GetParameters

from explainable_nav.cli.bringup import ARGUMENTS, split_ros_args
from explainable_nav_msgs.msg import PlannerStatus

REPO = Path(__file__).resolve().parents[1]
LAUNCH = REPO / "launch" / "explainable_nav.launch.py"
CLI = [sys.executable, "-c", "import sys; from explainable_nav.cli import main; sys.exit(main())"]


def _calls(tree: ast.AST, name: str) -> list[ast.Call]:
    return [n for n in ast.walk(tree) if isinstance(n, ast.Call)
            and getattr(n.func, "id", getattr(n.func, "attr", None)) == name]


def _bringup_parser():
    import argparse

    from explainable_nav.cli import bringup

    parser = argparse.ArgumentParser(prog="explainable-nav")
    bringup.add_parser(parser.add_subparsers(dest="command"))
    return parser


def test_the_launch_arguments_are_the_options_of_bringup():
    tree = ast.parse(LAUNCH.read_text())
    declared = [c.args[0].value for c in _calls(tree, "DeclareLaunchArgument")]
    assert sorted(declared) == sorted(ARGUMENTS)
    assert set(declared) >= {"params_file", "namespace", "use_sim_time", "record", "record_dir", "map_file"}
    parser = _bringup_parser()
    for name, (option, _help) in ARGUMENTS.items():
        assert option == "--" + name.replace("_", "-")
        value = "true" if name in ("use_sim_time", "record", "autostart") else "x"
        args = parser.parse_args(["bringup", option, value])
        assert getattr(args, name) not in (None, "", False, []), name


def test_the_launch_file_names_executables_and_parameter_files_that_exist():
    tree = ast.parse(LAUNCH.read_text())
    nodes = _calls(tree, "Node")
    executables = {k.value.value for n in nodes for k in n.keywords if k.arg == "executable"}
    assert executables == {"planner", "explainer"}
    setup = (REPO / "setup.py").read_text()
    for exe in executables:  # what colcon's `setup.py install` puts in lib/explainable_nav for `ros2 run`
        assert f'"{exe} = explainable_nav.ros.{exe}_node:main"' in setup
    files = {c.value for c in ast.walk(tree) if isinstance(c, ast.Constant) and isinstance(c.value, str)
             and c.value.endswith(".yaml") and " " not in c.value}
    assert files == {"planner.yaml", "explainer.yaml"}
    assert all((REPO / "config" / f).is_file() for f in files)
    assert '(f"share/{PACKAGE}/launch", ["launch/explainable_nav.launch.py"])' in setup  # installed beside config/


def test_the_launch_file_loads_with_launch_ros():
    pytest.importorskip("launch_ros", reason="launch_ros is not on PyPI for Jazzy; it is part of a ROS install "
                        "(colcon on a full ROS install runs this test)")
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
    from launch import LaunchContext
    from launch.launch_description_sources import PythonLaunchDescriptionSource

    try:
        get_package_share_directory("explainable_nav")
    except PackageNotFoundError:
        pytest.skip("explainable_nav is not in the ament index (source the install space)")
    description = PythonLaunchDescriptionSource(str(LAUNCH)).get_launch_description(LaunchContext())
    assert sorted(a.name for a in description.get_launch_arguments()) == sorted(ARGUMENTS)
    context = LaunchContext()
    for a in description.get_launch_arguments():
        a.visit(context)
    context.launch_configurations.update({"namespace": "robot1", "map_file": "floor.yaml"})
    opaque = description.entities[-1]
    nodes = opaque.execute(context)
    assert [n.node_executable for n in nodes] == ["planner", "explainer"]


def test_split_ros_args_like_a_ros_executable():
    assert split_ros_args(["bringup", "--namespace", "r1", "--ros-args", "-p", "a:=1"]) == \
        (["bringup", "--namespace", "r1"], ["--ros-args", "-p", "a:=1"])
    assert split_ros_args(["bringup", "--", "--ros-args", "-r", "x:=y"]) == (["bringup"], ["--ros-args", "-r", "x:=y"])
    assert split_ros_args(["bringup"]) == (["bringup"], [])


def test_bringup_with_the_launch_arguments_and_ros_args_straight_after(tmp_path, ros_env, rclpy_context):
    proc = subprocess.Popen(CLI + ["bringup", "--namespace", "robot7", "--map-file", "config/maps/default_floor.yaml",
                                   "--record", "--record-dir", str(tmp_path), "--use-sim-time", "false",
                                   "--ros-args", "-p", "snap_tolerance:=0.9"],
                            env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=str(REPO))
    node = rclpy.create_node("launch_test_client", context=rclpy_context)
    statuses: list[PlannerStatus] = []
    from explainable_nav.ros.common import LATCHED

    node.create_subscription(PlannerStatus, "/robot7/explainable_nav/status", statuses.append, LATCHED)
    params = node.create_client(GetParameters, "/robot7/planner/get_parameters")
    try:
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and not (statuses and params.service_is_ready()):
            _spin(node, rclpy_context)
        assert statuses, "no status on /robot7/explainable_nav/status"
        assert statuses[0].message == "waiting for a goal on /robot7/goal_pose (map: config/maps/default_floor.yaml)"
        future = params.call_async(GetParameters.Request(names=["snap_tolerance", "map_file", "use_sim_time"]))
        while time.monotonic() < deadline and not future.done():
            _spin(node, rclpy_context)
        values = future.result().values
        assert [values[0].double_value, values[1].string_value, values[2].bool_value] == \
            [0.9, "config/maps/default_floor.yaml", False]
        def names() -> list[str]:
            return [f"{ns.rstrip('/')}/{n}" for n, ns in node.get_node_names_and_namespaces()]

        # The graph's node list comes by its own discovery messages, which can trail the
        # service's: one loaded run saw only this client at first.
        while time.monotonic() < deadline and "/robot7/planner" not in names():
            _spin(node, rclpy_context)
        assert "/robot7/planner" in names()
    finally:
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=20)
        node.destroy_node()
    assert proc.returncode == 0, out[-2000:]
    assert len(list(tmp_path.glob("bringup_*.mcap"))) == 1


def _spin(node, context) -> None:
    from rclpy.executors import SingleThreadedExecutor

    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.spin_once(timeout_sec=0.1)
    executor.remove_node(node)
