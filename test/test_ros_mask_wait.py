"""The planner's first roadmap waits (mask_wait) for masks not yet received: one build with every
mask, no goal planned without one, the status names what is missing; the wait is bounded."""

from __future__ import annotations

import time

from rclpy.parameter import Parameter

from explainable_nav.ros import messages
from explainable_nav.ros.planner_node import PlannerNode
from explainable_nav_msgs.msg import PlannerStatus
from explainable_nav.testing.ros_graph import floor
from test_ros_nodes_inprocess import closing


def planner(rclpy_context, wait: float) -> PlannerNode:
    return PlannerNode(context=rclpy_context, parameter_overrides=[
        Parameter("start", value="0,0"), Parameter("mask_wait", value=wait)])


def test_goal_waits_for_both_masks_and_the_roadmap_is_built_once_with_them(rclpy_context, monkeypatch):
    occ, area, dens = floor()
    with closing(planner(rclpy_context, 60.0)) as node:
        published, statuses, builds = [], [], []
        node.outputs.plan_pub.publish = published.append
        node.outputs.status_pub.publish = statuses.append
        real = node.maps.rebuild
        monkeypatch.setattr(node.maps, "rebuild", lambda grids: builds.append(sorted(grids)) or real(grids))
        node._grid_callback("map", "map")(messages.grid_msg(occ))
        node._work()
        node._on_goal(messages.goal_pose(8.0, 4.0))
        node._work()
        assert builds == [] and published == []  # the goal waits
        node._heartbeat()
        assert "area_mask" in statuses[-1].message and "density_mask" in statuses[-1].message
        node._grid_callback("area_mask", "area_mask")(messages.grid_msg(area))
        node._work()
        node._heartbeat()
        assert builds == [] and "density_mask" in statuses[-1].message and "area_mask on" not in statuses[-1].message
        node._grid_callback("density_mask", "density_mask")(messages.grid_msg(dens))
        node._work()
        assert builds == [["area_mask", "density_mask", "map"]]
        assert [m.plan_id for m in published] == [1]
        ready = [s.message for s in statuses if "roadmap ready" in s.message]
        assert ready and "area_mask, density_mask" in ready[0]


def test_the_wait_is_bounded_and_then_builds_without_the_mask(rclpy_context):
    occ, area, _ = floor()
    with closing(planner(rclpy_context, 0.2)) as node:
        statuses = []
        node.outputs.status_pub.publish = statuses.append
        node._grid_callback("map", "map")(messages.grid_msg(occ))
        node._grid_callback("area_mask", "area_mask")(messages.grid_msg(area))
        node._work()
        assert node.maps.navmap is None
        time.sleep(0.25)
        node._heartbeat()  # the heartbeat: the wait is over
        node._work()
        assert node.maps.navmap is not None
        assert any("roadmap ready" in s.message and "(area_mask)" in s.message for s in statuses)
        assert all(s.state != PlannerStatus.ERROR for s in statuses)


def test_no_wait_by_default_builds_on_the_map_alone(rclpy_context):
    occ, _, _ = floor()
    with closing(PlannerNode(context=rclpy_context, parameter_overrides=[Parameter("start", value="0,0")])) as node:
        node._grid_callback("map", "map")(messages.grid_msg(occ))
        node._work()
        assert node.maps.navmap is not None
