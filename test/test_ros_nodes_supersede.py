"""A newer goal supersedes the one being solved: only the latest result is published.

In-process and without spinning, so that the order of events is exact: the second goal
arrives while the first is being solved (from the solver's first progress report)."""

from __future__ import annotations

import pytest
from rclpy.parameter import Parameter

from explainable_nav.navigation.domain import find_config
from explainable_nav.navigation.formats import load_map
from explainable_nav.ros import convert
from explainable_nav.ros.planner_node import PlannerNode
from explainable_nav_msgs.msg import PlannerStatus


def test_newer_goal_supersedes_the_running_solve(rclpy_context):
    floor = find_config("maps/default_floor.yaml")
    nav = load_map(floor)
    node = PlannerNode(context=rclpy_context, parameter_overrides=[
        Parameter("map_file", value=str(floor)), Parameter("start", value="lobby")])
    try:
        published, statuses = [], []
        node._plan_pub.publish = published.append
        node._status_pub.publish = statuses.append
        second = convert.goal_pose(nav.location("lab").x, nav.location("lab").y)

        def progress_then_new_goal(status):
            statuses.append(status)
            if status.state == PlannerStatus.SOLVING and status.plan_id == 1 and status.progress > 0:
                node._status_pub.publish = statuses.append
                node._on_goal(second)  # arrives while plan 1 is being solved

        node._status_pub.publish = progress_then_new_goal
        node._on_goal(convert.goal_pose(nav.location("server_room").x, nav.location("server_room").y))
        node._work()  # solves plan 1 until it sees plan 2, then drops it
        assert published == []
        node._work()  # solves plan 2
        assert [(m.plan_id, m.goal) for m in published] == [(2, "lab")]
        assert not any(s.state in (PlannerStatus.DONE, PlannerStatus.ERROR) and s.plan_id == 1 for s in statuses)
        assert [s.plan_id for s in statuses if s.state == PlannerStatus.DONE] == [2]
    finally:
        node.close()
        node.destroy_node()


def test_goal_before_any_map_is_an_error_and_the_node_keeps_going(rclpy_context):
    node = PlannerNode(context=rclpy_context, parameter_overrides=[Parameter("start", value="0,0")])
    try:
        statuses = []
        node._status_pub.publish = statuses.append
        node._on_goal(convert.goal_pose(1.0, 1.0))
        node._work()
        [err] = [s for s in statuses if s.state == PlannerStatus.ERROR]
        assert err.message.startswith("no map yet: publish /map")
    finally:
        node.close()
        node.destroy_node()
