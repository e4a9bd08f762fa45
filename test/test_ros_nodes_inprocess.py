"""The nodes in-process, without spinning, so that the order of events is exact: a newer goal
supersedes the one being solved, the status heartbeat, bad messages to the explainer.
In the supersede test the second goal arrives while the first is being solved (from the
solver's first progress report)."""

from __future__ import annotations

import contextlib
import json
from typing import Iterator, TypeVar

from rclpy.parameter import Parameter

from explainable_nav.navigation.domain import find_config
from explainable_nav.navigation.formats import load_map
from explainable_nav.ros import messages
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
        node.outputs.plan_pub.publish = published.append
        node.outputs.status_pub.publish = statuses.append
        second = messages.goal_pose(nav.location("lab").x, nav.location("lab").y)

        def progress_then_new_goal(status):
            statuses.append(status)
            if status.state == PlannerStatus.SOLVING and status.plan_id == 1 and status.progress > 0:
                node.outputs.status_pub.publish = statuses.append
                node._on_goal(second)  # arrives while plan 1 is being solved

        node.outputs.status_pub.publish = progress_then_new_goal
        node._on_goal(messages.goal_pose(nav.location("server_room").x, nav.location("server_room").y))
        node._work()  # solves plan 1 until it sees plan 2, then drops it
        assert published == []
        node._work()  # solves plan 2
        assert [(m.plan_id, m.goal) for m in published] == [(2, "lab")]
        assert not any(s.state in (PlannerStatus.DONE, PlannerStatus.ERROR) and s.plan_id == 1 for s in statuses)
        assert [s.plan_id for s in statuses if s.state == PlannerStatus.DONE] == [2]


def test_goal_before_any_map_is_an_error_and_the_node_keeps_going(rclpy_context):
    with closing(PlannerNode(context=rclpy_context, parameter_overrides=[Parameter("start", value="0,0")])) as node:
        statuses = []
        node.outputs.status_pub.publish = statuses.append
        node._on_goal(messages.goal_pose(1.0, 1.0))
        node._work()
        [err] = [s for s in statuses if s.state == PlannerStatus.ERROR]
        assert err.message.startswith("no map yet: publish /map")


def test_heartbeat_repeats_solving_but_never_after_done(rclpy_context):
    with closing(PlannerNode(context=rclpy_context)) as node:
        statuses = []
        node.outputs.status_pub.publish = statuses.append
        for _ in range(3):
            node._requests.next_id()  # plan 3 is the latest
        node.outputs.status(PlannerStatus.SOLVING, "computing alternatives", 0.5, 3)
        node._heartbeat()
        assert [(s.state, s.plan_id, s.message) for s in statuses[-2:]] == [
            (PlannerStatus.SOLVING, 3, "computing alternatives")] * 2
        node.outputs.status(PlannerStatus.DONE, "done", 1.0, 3)
        before = len(statuses)
        node._heartbeat()
        assert len(statuses) == before


def test_explainer_survives_bad_context_and_bad_plan(rclpy_context):
    from std_msgs.msg import String

    from explainable_nav.navigation.map import NavMap
    from explainable_nav.ros.explainer_node import ExplainerNode
    from explainable_nav.ros.context import context_of, to_msg
    from explainable_nav.ros.planning import Planning

    with closing(ExplainerNode(context=rclpy_context)) as node:
        texts = []
        node._text_pub.publish = lambda m: texts.append(m.data)
        node._on_context(String(data="{not json"))
        assert node._problem is None
        nav: NavMap = load_map(find_config("maps/default_floor.yaml"))
        solved = Planning().solve(nav, "lobby", "lab", plan_id=1)
        good = messages.explanation_msg(solved.contrast, start="lobby", goal="lab", plan_id=1)
        node._on_plan(good)  # held until the context arrives
        assert texts == []
        node._on_context(to_msg(context_of(solved)))
        assert len(texts) == 1 and texts[0].startswith("I'm planning to follow this policy (lobby")
        bad = messages.explanation_msg(solved.contrast, plan_id=2)
        bad.solution.qa = bad.solution.qa[:1]  # values missing for two QAs
        node._on_plan(bad)
        assert len(texts) == 1 and node._latest.plan_id == 1
        node._on_plan(messages.explanation_msg(solved.contrast, start="lobby", goal="lab", plan_id=3))
        assert len(texts) == 2 and node._latest.plan_id == 3


def test_a_new_map_replans_the_goal_but_a_goal_sent_during_the_rebuild_wins(rclpy_context):
    from explainable_nav.testing.ros_graph import GOAL, START, blocked, floor

    from explainable_nav.navigation.change import ReplanReason

    with closing(PlannerNode(context=rclpy_context, parameter_overrides=[
            Parameter("start", value=f"{START[0]},{START[1]}"), Parameter("snap_tolerance", value=0.75)])) as node:
        done: list[PlannerStatus] = []
        node.outputs.status_pub.publish = lambda m: done.append(m) if m.state == PlannerStatus.DONE else None
        occ, area, dens = floor()
        node.maps.grids.update(map=occ, area_mask=area, density_mask=dens)
        node.maps.dirty = True
        node._work()  # the first roadmap: no goal yet, nothing to re-plan
        node._on_goal(messages.goal_pose(*GOAL, frame_id="map"))
        node._work()
        assert node._requests.peek() is None and done[-1].plan_id == 1
        node.maps.dirty = True  # the same map again: the roadmap does not differ, nothing is re-planned
        node._work()
        assert done[-1].plan_id == 1 and node._requests.plan_id == 1
        # a new map (the lower corridor closed) while the goal is active: re-planned
        node.maps.grids["map"], node.maps.changed = blocked(occ, slice(0, 2), slice(6, 8)), {"map"}
        node.maps.dirty = True
        node._work()
        assert done[-1].plan_id == 2 and done[-1].message.endswith("(re-planned: the map changed)")

        rebuild = node.maps.rebuild

        def goal_meanwhile(grids):  # a goal arrives while the roadmap is being rebuilt
            node._on_goal(messages.goal_pose(4.0, 4.0, frame_id="map"))
            return rebuild(grids)
        node.maps.rebuild = goal_meanwhile
        node.maps.dirty = True
        node._work()
        pending = node._requests.peek()
        assert pending is not None and pending.why is ReplanReason.GOAL  # kept for the next _work
        node.maps.rebuild = rebuild
        node._work()
        assert done[-1].plan_id == node._requests.plan_id and done[-1].message.startswith("(0, 0) -> (4, 4)")


def test_a_roadmap_over_the_memory_budget_is_refused_before_it_is_built_naming_the_parameter(rclpy_context):
    # Issue 13: the budget is the planner's parameter; the refusal names it and a spacing that fits,
    # and the node keeps serving (a later roadmap within the budget is built).
    from explainable_nav.testing.ros_graph import floor

    with closing(PlannerNode(context=rclpy_context, parameter_overrides=[
            Parameter("roadmap.spacing", value=0.5), Parameter("roadmap.memory_budget_mb", value=1),
            Parameter("roadmap.refine", value=1)])) as node:  # the counts below are the plain lattice's
        statuses: list[PlannerStatus] = []
        node.outputs.status_pub.publish = statuses.append
        occ, area, dens = floor()
        node.maps.grids.update(map=occ, area_mask=area, density_mask=dens)
        node.maps.dirty = True
        node._work()
        [err] = [s for s in statuses if s.state == PlannerStatus.ERROR]
        assert "roadmap.memory_budget_mb" in err.message and "raise roadmap.spacing to >=" in err.message
        assert node.maps.navmap is None  # the 9 m x 5 m floor at 0.5 m: 180 lattice points > 1 MiB's ~65
        node.set_parameters([Parameter("roadmap.spacing", value=1.0)])  # 45 points fit
        node.maps.dirty = True
        node._work()
        assert node.maps.navmap is not None and node.maps.navmap.graph.number_of_nodes() > 0


# --- issue 11: a robot pushed off its announced route -------------------------------------------
# The floor of ros_graph on its 1 m lattice: the goal (8, 0) from (0, 0) along the dense lower
# corridor; the upper corridor (y = 4) is off that route, (4, 2) an island nothing reaches.

def _amcl(x: float, y: float, frame: str = "map"):
    from geometry_msgs.msg import PoseWithCovarianceStamped

    msg = PoseWithCovarianceStamped()
    msg.header.frame_id = frame
    msg.pose.pose.position.x, msg.pose.pose.position.y = x, y
    msg.pose.pose.orientation.w = 1.0
    return msg


def _on_the_floor(node: PlannerNode) -> None:
    from explainable_nav.testing.ros_graph import floor

    occ, area, dens = floor()
    for key, topic, g in (("map", "/map", occ), ("area_mask", "/explainable_nav/area_mask", area),
                          ("density_mask", "/explainable_nav/density_mask", dens)):
        node._grid_callback(key, topic)(messages.grid_msg(g))
    node._work()


def _lattice_planner(rclpy_context, recording=None, **params) -> PlannerNode:
    from explainable_nav.testing.ros_graph import START

    overrides = [Parameter("start", value=f"{START[0]},{START[1]}"), Parameter("snap_tolerance", value=0.75),
                 Parameter("roadmap.refine", value=1)]  # the tests' routes: floor()'s plain lattice
    overrides += [Parameter(k, value=v) for k, v in params.items()]
    return PlannerNode(recording, context=rclpy_context, parameter_overrides=overrides)


def test_a_robot_pushed_off_its_route_replans_once_from_where_it_is_explained_recorded_and_replayed(
        rclpy_context, tmp_path):
    from explainable_nav.testing.ros_graph import GOAL

    from explainable_nav.navigation.change import ReplanReason, route_locations
    from explainable_nav.ros.recording import replay
    from explainable_nav.ros.common import CHANGE_EXPLANATION_TOPIC, REQUESTS_TOPIC, Recording
    from explainable_nav.ros.explainer_node import ExplainerNode
    from explainable_nav.ros.plan_change import change_text
    from explainable_nav.ros.recording.recorder import McapRecorder
    from explainable_nav_msgs.msg import PlanChange

    recording = Recording(McapRecorder(tmp_path / "pushed.mcap"))
    planner = _lattice_planner(rclpy_context, recording)
    explainer = ExplainerNode(recording, record_inputs=False, context=rclpy_context)
    with closing(planner), closing(explainer):
        changes, texts, statuses = [], [], []
        planner.outputs.plan_pub.publish = explainer._on_plan
        planner.outputs.change_pub.publish = lambda m: (changes.append(m), explainer._on_change(m))
        planner.outputs.context_pub.publish = explainer._on_context
        planner.outputs.status_pub.publish = statuses.append
        explainer._text_pub.publish = lambda m: texts.append(m.data)
        _on_the_floor(planner)
        planner._on_goal(messages.goal_pose(*GOAL))
        planner._work()
        announced = planner.missions.solved
        assert announced.contrast.solution and "(4, 4)" not in route_locations(announced.problem,
                                                                               announced.contrast.solution)
        planner._on_pose(_amcl(3.0, 0.1))  # on its route
        planner._on_pose(_amcl(3.5, 0.0))  # between two route locations
        assert planner._requests.peek() is None and not changes
        # (on the upper corridor's free cells: a pose where the robot does not fit is refused, not joined)
        for _ in range(20):  # AMCL at 20 Hz while the re-plan waits for the solver: one request
            planner._on_pose(_amcl(4.1, 4.1))
        request = planner._requests.peek()
        assert request is not None and request.why is ReplanReason.POSE and request.start == (4.1, 4.1)
        assert request.plan_id == announced.plan_id + 1
        planner._work()
        assert planner.missions.solved.problem.mission.start == "(4, 4)" and planner.missions.solved.mission.goal == "(8, 0)"
        for _ in range(20):  # the re-plan's route starts here: the stream goes on, nothing re-plans
            planner._on_pose(_amcl(4.1, 4.1))
        planner._on_pose(_amcl(5.0, 4.0))  # and on along the new route
        assert planner._requests.peek() is None
        [change] = changes
        assert change.reason == PlanChange.REASON_POSE and not change.same_plan
        assert (change.previous_plan_id, change.new_plan_id) == (announced.plan_id, announced.plan_id + 1)
        assert [(c.kind, c.before, c.after) for c in change.changes] == [("start", "(0, 0)", "(4, 4)")]
        done = [s.message for s in statuses if s.state == PlannerStatus.DONE]
        assert done[-1].endswith("start: (4.10, 4.10) from /amcl_pose (re-planned: the start changed)")
        said = ("I changed my route from ((0, 0) -> (8, 0)) to ((4, 4) => (8, 4) => (8, 0)): I am now at (4, 4), "
                "off the route I announced. Compared with following my old plan from here, the new route is as good "
                "on every count.")  # not "instead of (0, 0)": the robot had driven on from there
        assert texts[-1] == said
        assert change_text(change, explainer._problem, "xplanning") == said  # xplanning has no such sentence
    rec = replay.read_recording(tmp_path / "pushed.mcap")
    requests = [json.loads(m.message().data) for m in rec.on(REQUESTS_TOPIC)]
    assert [(r["why"], r["start"]) for r in requests] == [("goal", [0.0, 0.0]), ("pose", [4.1, 4.1])]
    told = replay.explanations(rec)
    assert [e.topic for e in told][-1] == CHANGE_EXPLANATION_TOPIC and told[-1].text == said
    compared, differences = replay.replan_differences(rec)
    assert compared == 3 and differences == []


def test_a_pose_replans_nothing_in_transit_on_a_patrol_mid_solve_when_off_or_after_the_goal(rclpy_context):
    from explainable_nav.testing.ros_graph import GOAL

    from explainable_nav.navigation.change import ReplanReason

    with closing(_lattice_planner(rclpy_context)) as node:
        node.outputs.publish = lambda pub, msg, qos: None
        _on_the_floor(node)
        node._on_pose(_amcl(4.0, 4.0))  # no goal yet: only the next start
        assert node._requests.peek() is None and node.missions.start.where == (4.0, 4.0)
        node.set_parameters([Parameter("start", value="0,0")])
        node._work()
        node._on_goal(messages.goal_pose(*GOAL))
        node._on_pose(_amcl(4.0, 4.0))  # the goal is not solved yet: its route is not announced
        assert node._requests.peek().why is ReplanReason.GOAL
        node._work()
        node._on_pose(_amcl(4.5, 4.0))  # off the route but between two locations: in transit
        node._on_pose(_amcl(4.0, 4.3))  # 0.3 m from (4, 4): more than off_route_tolerance = 0.25
        assert node._requests.peek() is None
        node.set_parameters([Parameter("off_route_tolerance", value=0.0)])  # 0 = never
        node._on_pose(_amcl(4.0, 4.0))
        assert node._requests.peek() is None
        node.set_parameters([Parameter("off_route_tolerance", value=0.5)])
        node._on_pose(_amcl(4.0, 4.3))  # now within it
        assert node._requests.peek() is not None and node._requests.peek().why is ReplanReason.POSE
        node._work()
        node._on_pose(_amcl(8.0, 0.1))  # arrived at the goal: the mission is done
        node._on_pose(_amcl(0.0, 0.0))  # then driven away by hand: not a reason to go back
        assert node._requests.peek() is None
        node._on_goal(messages.goal_pose(8.0, 4.0))  # a new goal: its route counts again
        node._work()
        node._on_pose(_amcl(0.0, 4.0))  # its route: from (0, 0) along the lower corridor and up
        assert node._requests.peek() is not None and node._requests.peek().why is ReplanReason.POSE
        node._work()
        node.set_parameters([Parameter("patrol", value=["(0, 0)", "(8, 0)"])])
        node._work()
        assert node.missions.solved.is_patrol
        node._on_pose(_amcl(4.0, 4.0))  # a patrol is not re-planned on a pose
        assert node._requests.peek() is None


def test_a_pose_on_an_island_nothing_reaches_is_one_error_not_one_per_message(rclpy_context):
    from explainable_nav.testing.ros_graph import GOAL, ISLAND

    with closing(_lattice_planner(rclpy_context)) as node:
        statuses = []
        node.outputs.publish = lambda pub, msg, qos: statuses.append(msg) if isinstance(msg, PlannerStatus) else None
        _on_the_floor(node)
        node._on_goal(messages.goal_pose(*GOAL))
        node._work()
        for _ in range(3):
            node._on_pose(_amcl(*ISLAND))
            node._work()
        errors = [s.message for s in statuses if s.state == PlannerStatus.ERROR]
        assert len(errors) == 1 and "not reachable" in errors[0], errors
        assert node.missions.solved is None  # the stale plan is gone; the explainer clears its path on the ERROR
