"""The planner's /diagnostics over DDS: the map and its age, then the last plan's solve time and
whether its alternatives are proven optimal, then the last error, each as a diagnostics tool reads it."""

from __future__ import annotations

import threading
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

from explainable_nav.navigation.domain import find_config
from explainable_nav.navigation.formats import load_map
from explainable_nav.ros import messages
from explainable_nav.ros.diagnostics import DIAGNOSTICS
from explainable_nav.ros.planner_node import PlannerNode

FLOOR = find_config("maps/default_floor.yaml")


def test_diagnostics_say_the_map_the_last_solve_and_the_last_error(rclpy_context):
    planner = PlannerNode(context=rclpy_context, parameter_overrides=[
        Parameter("map_file", value=str(FLOOR)), Parameter("start", value="lobby")])
    tool = Node("rqt_robot_monitor", context=rclpy_context)
    got: list[DiagnosticStatus] = []
    tool.create_subscription(DiagnosticArray, DIAGNOSTICS, lambda m: got.extend(m.status), 10)
    executor = MultiThreadedExecutor(num_threads=4, context=rclpy_context)
    for n in (planner, tool):
        executor.add_node(n)
    stop = threading.Event()

    def spin() -> None:
        while not stop.is_set() and rclpy_context.ok():
            executor.spin_once(timeout_sec=0.05)

    def next_status(where, timeout: float = 30.0) -> DiagnosticStatus:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            found = [s for s in got if where(s)]
            if found:
                return found[-1]
            time.sleep(0.05)
        raise AssertionError(f"no such diagnostics within {timeout} s: {[s.message for s in got[-3:]]}")

    thread = threading.Thread(target=spin, daemon=True)
    thread.start()
    try:
        first = next_status(lambda s: True)
        values = {v.key: v.value for v in first.values}
        assert first.name == "explainable_nav: /planner" and first.level == DiagnosticStatus.OK
        assert values["map"] == str(FLOOR) and float(values["map age (s)"]) >= 0
        assert first.message == "map ready, no plan yet" and values["last solve time (s)"] == ""
        lab = load_map(FLOOR).location("lab")
        planner._on_goal(messages.goal_pose(lab.x, lab.y))
        solved = next_status(lambda s: s.message.startswith("plan 1 solved"), 60)
        values = {v.key: v.value for v in solved.values}
        alternatives = planner.missions.solved.contrast.alternatives  # recomputed from the plan the node kept
        assert values["proven optimal"] == str(all(a.proven_optimal for a in alternatives)).lower()
        assert float(values["last solve time (s)"]) == pytest.approx(planner.missions.solved.seconds, abs=1e-3)
        planner._on_goal(messages.goal_pose(500.0, 500.0))  # off the map
        failed = next_status(lambda s: s.level == DiagnosticStatus.ERROR, 60)
        assert "snap_tolerance" in failed.message and {v.key: v.value for v in failed.values}["last error"]
    finally:
        stop.set()
        thread.join(timeout=10)
        executor.shutdown(timeout_sec=1.0)
        planner.close()
        planner.destroy_node()
        tool.destroy_node()
