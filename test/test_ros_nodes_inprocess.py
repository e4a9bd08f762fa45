"""The nodes in-process, without spinning, so that the order of events is exact: a newer goal
supersedes the one being solved, the status heartbeat, bad messages to the explainer.
In the supersede test the second goal arrives while the first is being solved (from the
solver's first progress report)."""

from __future__ import annotations

import contextlib
from typing import Iterator, TypeVar

from rclpy.parameter import Parameter

from explainable_nav.navigation.domain import find_config
from explainable_nav.navigation.formats import load_map
from explainable_nav.ros import convert
from explainable_nav.ros.planner_node import PlannerNode
from explainable_nav_msgs.msg import PlannerStatus

N = TypeVar("N")


@contextlib.contextmanager
def closing(node: N) -> Iterator[N]:
    """The node for the test's body; closed (recorder, worker) and destroyed however it ends."""
    try:
        yield node
    finally:
        node.close()
        node.destroy_node()


def test_newer_goal_supersedes_the_running_solve(rclpy_context):
    floor = find_config("maps/default_floor.yaml")
    nav = load_map(floor)
    with closing(PlannerNode(context=rclpy_context, parameter_overrides=[
            Parameter("map_file", value=str(floor)), Parameter("start", value="lobby")])) as node:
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


def test_goal_before_any_map_is_an_error_and_the_node_keeps_going(rclpy_context):
    with closing(PlannerNode(context=rclpy_context, parameter_overrides=[Parameter("start", value="0,0")])) as node:
        statuses = []
        node._status_pub.publish = statuses.append
        node._on_goal(convert.goal_pose(1.0, 1.0))
        node._work()
        [err] = [s for s in statuses if s.state == PlannerStatus.ERROR]
        assert err.message.startswith("no map yet: publish /map")


def test_heartbeat_repeats_solving_but_never_after_done(rclpy_context):
    with closing(PlannerNode(context=rclpy_context)) as node:
        statuses = []
        node._status_pub.publish = statuses.append
        node._plan_id = 3
        node._status(PlannerStatus.SOLVING, "computing alternatives", 0.5, 3)
        node._heartbeat()
        assert [(s.state, s.plan_id, s.message) for s in statuses[-2:]] == [
            (PlannerStatus.SOLVING, 3, "computing alternatives")] * 2
        node._status(PlannerStatus.DONE, "done", 1.0, 3)
        before = len(statuses)
        node._heartbeat()
        assert len(statuses) == before


def test_explainer_survives_bad_context_and_bad_plan(rclpy_context):
    from std_msgs.msg import String

    from explainable_nav.navigation.map import NavMap
    from explainable_nav.ros.explainer_node import ExplainerNode
    from explainable_nav.ros.planning import Planning

    with closing(ExplainerNode(context=rclpy_context)) as node:
        texts = []
        node._text_pub.publish = lambda m: texts.append(m.data)
        node._on_context(String(data="{not json"))
        assert node._context is None
        nav: NavMap = load_map(find_config("maps/default_floor.yaml"))
        solved = Planning().solve(nav, "lobby", "lab", plan_id=1)
        good = convert.explanation_msg(solved.contrast, start="lobby", goal="lab", plan_id=1)
        node._on_plan(good)  # held until the context arrives
        assert texts == []
        node._on_context(String(data=convert.context_of(solved)))
        assert len(texts) == 1 and texts[0].startswith("I'm planning to follow this policy (lobby")
        bad = convert.explanation_msg(solved.contrast, plan_id=2)
        bad.solution.qa = bad.solution.qa[:1]  # values missing for two QAs
        node._on_plan(bad)
        assert len(texts) == 1 and node._latest.plan_id == 1
        node._on_plan(convert.explanation_msg(solved.contrast, start="lobby", goal="lab", plan_id=3))
        assert len(texts) == 2 and node._latest.plan_id == 3


def test_a_new_map_replans_the_goal_but_a_goal_sent_during_the_rebuild_wins(rclpy_context):
    from ros_graph import GOAL, START, blocked, floor

    from explainable_nav.navigation.change import ReplanReason

    with closing(PlannerNode(context=rclpy_context, parameter_overrides=[
            Parameter("start", value=f"{START[0]},{START[1]}"), Parameter("snap_tolerance", value=0.75)])) as node:
        done: list[PlannerStatus] = []
        node._status_pub.publish = lambda m: done.append(m) if m.state == PlannerStatus.DONE else None
        occ, area, dens = floor()
        node._grids.update(map=occ, area_mask=area, density_mask=dens)
        node._roadmap_dirty = True
        node._work()  # the first roadmap: no goal yet, nothing to re-plan
        node._on_goal(convert.goal_pose(*GOAL, frame_id="map"))
        node._work()
        assert node._request is None and done[-1].plan_id == 1
        node._roadmap_dirty = True  # the same map again: the roadmap does not differ, nothing is re-planned
        node._work()
        assert done[-1].plan_id == 1 and node._plan_id == 1
        # a new map (the lower corridor closed) while the goal is active: re-planned
        node._grids["map"], node._changed_grids = blocked(occ, slice(0, 2), slice(6, 8)), {"map"}
        node._roadmap_dirty = True
        node._work()
        assert done[-1].plan_id == 2 and done[-1].message.endswith("(re-planned: the map changed)")

        rebuild = node._rebuild

        def goal_meanwhile(grids):  # a goal arrives while the roadmap is being rebuilt
            node._on_goal(convert.goal_pose(4.0, 4.0, frame_id="map"))
            return rebuild(grids)
        node._rebuild = goal_meanwhile
        node._roadmap_dirty = True
        node._work()
        assert node._request is not None and node._request.why is ReplanReason.GOAL  # kept for the next _work
        node._rebuild = rebuild
        node._work()
        assert done[-1].plan_id == node._plan_id and done[-1].message.startswith("(0, 0) -> (4, 4)")


def test_a_roadmap_over_the_memory_budget_is_refused_before_it_is_built_naming_the_parameter(rclpy_context):
    # Issue 13: the budget is the planner's parameter; the refusal names it and a spacing that fits,
    # and the node keeps serving (a later roadmap within the budget is built).
    from ros_graph import floor

    with closing(PlannerNode(context=rclpy_context, parameter_overrides=[
            Parameter("roadmap.spacing", value=0.5), Parameter("roadmap.memory_budget_mb", value=1)])) as node:
        statuses: list[PlannerStatus] = []
        node._status_pub.publish = statuses.append
        occ, area, dens = floor()
        node._grids.update(map=occ, area_mask=area, density_mask=dens)
        node._roadmap_dirty = True
        node._work()
        [err] = [s for s in statuses if s.state == PlannerStatus.ERROR]
        assert "roadmap.memory_budget_mb" in err.message and "raise roadmap.spacing to >=" in err.message
        assert node._navmap is None  # the 9 m x 5 m floor at 0.5 m: 180 lattice points > 1 MiB's ~65
        node.set_parameters([Parameter("roadmap.spacing", value=1.0)])  # 45 points fit
        node._roadmap_dirty = True
        node._work()
        assert node._navmap is not None and node._navmap.graph.number_of_nodes() > 0


def test_a_robot_pushed_off_its_route_replans_from_where_it_is_and_says_why(rclpy_context):
    # Issue 11: a followed pose at a location off the announced route re-plans the goal from there
    # (reason pose), and the change says where the robot now is instead of the announced start.
    from geometry_msgs.msg import PoseWithCovarianceStamped
    from ros_graph import GOAL, START, floor

    from explainable_nav.navigation.change import ReplanReason, route_locations
    from explainable_nav_msgs.msg import PlanChange

    with closing(PlannerNode(context=rclpy_context, parameter_overrides=[
            Parameter("start", value=f"{START[0]},{START[1]}"), Parameter("snap_tolerance", value=0.75)])) as node:
        published: list = []
        node._publish = lambda pub, topic, msg, qos: published.append(msg)
        occ, area, dens = floor()
        node._grids.update(map=occ, area_mask=area, density_mask=dens)
        node._roadmap_dirty = True
        node._work()
        node._on_goal(convert.goal_pose(*GOAL, frame_id="map"))
        node._work()
        announced = node._solved
        on_route = route_locations(announced.problem, announced.contrast.solution)

        def pose_at(loc: str) -> PoseWithCovarianceStamped:
            msg = PoseWithCovarianceStamped()
            msg.header.frame_id = "map"
            p = node._navmap.location(loc)
            msg.pose.pose.position.x, msg.pose.pose.position.y = p.x + 0.1, p.y
            return msg

        node._on_pose(pose_at(sorted(on_route)[0]))  # on the route: nothing to re-plan
        assert node._request is None
        off = next(loc for loc in node._navmap.graph if loc not in on_route and node._navmap.graph.degree(loc) > 0)
        node._on_pose(pose_at(off))
        assert node._request is not None and node._request.why is ReplanReason.POSE
        node._work()
        assert node._solved.problem.mission.start == off
        [change] = [m for m in published if isinstance(m, PlanChange)]
        assert change.reason == PlanChange.REASON_POSE and change.previous_plan_id == announced.plan_id
        assert [(c.before, c.after) for c in change.changes if c.kind == "start"] == [
            (announced.problem.mission.start, off)]
        node._on_pose(pose_at(off))  # now on the new route: no second re-plan
        assert node._request is None
