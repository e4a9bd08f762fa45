"""The action's path starts at the robot's pose and ends at the goal pose, each joined to the roadmap
by a segment the robot's disc fits along (checked here cell by cell, brute_clearance), on a
map_server map given as map_file; a pose that cannot be joined is refused, saying why."""

from __future__ import annotations

import math

import numpy as np
import pytest
from action_msgs.msg import GoalStatus
from rclpy.parameter import Parameter

import brute_clearance
from explainable_nav.navigation.map_server import write_map_yaml
from explainable_nav.navigation.roadmap import Grid
from explainable_nav.ros import messages
from test_ros_action import Result, running_planner

RADIUS = 0.2


def floor() -> Grid:
    """6 x 4 m at 5 cm, walled, with a wall at x = 3 m and a 1 m door in it, far from the origin."""
    d = np.zeros((80, 120), dtype=np.int8)
    d[0, :] = d[-1, :] = d[:, 0] = d[:, -1] = 100
    d[:, 60] = 100
    d[30:50, 60] = 0
    return Grid(d, 0.05, 40.0, 35.0)


def free() -> np.ndarray:
    g = floor()
    return (g.data >= 0) & (g.data < 65)


def poses(result) -> list[tuple[float, float]]:
    return [(p.pose.position.x, p.pose.position.y) for p in result.path.poses]


def test_the_path_runs_from_the_robot_to_the_goal_and_is_free_all_along(rclpy_context, tmp_path):
    path = write_map_yaml(floor(), tmp_path / "floor.yaml")
    start, goal = (40.63, 36.41), (45.37, 38.12)  # neither on the lattice
    with running_planner(rclpy_context, Parameter("map_file", value=str(path)),
                         Parameter("roadmap.robot_radius", value=RADIUS)) as (node, client):
        sent = client.send(*goal, use_start=True, start=messages.goal_pose(*start))
        res = client.result(client.accepted(sent))
        assert res.status == GoalStatus.STATUS_SUCCEEDED, res.result.error_msg
        r = res.result
        xy = poses(r)
        assert xy[0] == pytest.approx(start) and xy[-1] == pytest.approx(goal)
        assert r.speeds.from_location[0] == "start pose" and r.speeds.to_location[-1] == "goal pose"
        assert r.speeds.to_location[0] == r.explanation.start and r.speeds.from_location[-1] == r.explanation.goal
        g = floor()
        for leg in zip(r.speeds.start_index, r.speeds.end_index):  # every leg, the joins too, fits the disc
            p, q = xy[leg[0]], xy[leg[1]]
            assert brute_clearance.fits(free(), g.resolution, g.origin_x, g.origin_y, p, q, RADIUS), (p, q)
        assert max(math.dist(p, q) for p, q in zip(xy, xy[1:])) <= 0.05 + 1e-9


@pytest.mark.parametrize("goal,words", [
    ((43.02, 36.5), "not free space for the robot"),  # on the wall
    ((42.9, 35.1), "not free space for the robot"),  # within the radius of the outer wall
])
def test_a_goal_that_cannot_be_joined_is_refused_saying_why(rclpy_context, tmp_path, goal, words):
    path = write_map_yaml(floor(), tmp_path / "floor.yaml")
    with running_planner(rclpy_context, Parameter("map_file", value=str(path)),
                         Parameter("roadmap.robot_radius", value=RADIUS)) as (node, client):
        sent = client.send(*goal, use_start=True, start=messages.goal_pose(40.63, 36.41))
        res = client.result(client.accepted(sent))
        assert res.result.error_code == Result.GOAL_OUTSIDE_MAP
        assert "goal_pose: (" in res.result.error_msg and words in res.result.error_msg
