"""Patrol missions over ROS: the planner's ``patrol`` parameter (at start-up and at run time),
planned under the long-run average criterion and explained per patrol round, the same words as
the navigation domain's own explanation, the round as Path and markers, and ``replay --replan``.

Each patrol solve takes a few seconds (average-cost MILPs), so the tests are few."""

from __future__ import annotations

import pytest
import rclpy
from rclpy.parameter import Parameter

from explainable_nav.navigation.builder import build, per_round
from explainable_nav.navigation.domain import find_config
from explainable_nav.navigation.explanation import explain
from explainable_nav.navigation.formats import load_map
from explainable_nav.ros.recording import replay
from explainable_nav.ros.common import Recording
from explainable_nav.ros.explainer_node import ExplainerNode
from explainable_nav.ros.planner_node import PlannerNode
from explainable_nav.ros.recording.recorder import McapRecorder
from explainable_nav_msgs.msg import PlannerStatus
from explainable_nav.testing.ros_graph import Client, qa, start_node, stop_node

FLOOR = find_config("maps/default_floor.yaml")
ROUND = ["h2", "copy_room", "lab", "open_desks"]


def test_patrol_at_start_up_is_explained_per_round_with_the_round_as_path(rclpy_context, tmp_path):
    recording = Recording(McapRecorder(tmp_path / "patrol.mcap"))
    planner = PlannerNode(recording, context=rclpy_context, parameter_overrides=[
        Parameter("map_file", value=str(FLOOR)), Parameter("patrol", value=ROUND)])
    explainer = ExplainerNode(recording, record_inputs=False, context=rclpy_context)
    try:
        plans, statuses, paths = [], [], []
        planner.outputs.plan_pub.publish = plans.append
        planner.outputs.status_pub.publish = statuses.append
        planner.outputs.context_pub.publish = lambda m: explainer._on_context(m)
        explainer._path_pub.publish = paths.append
        planner._work()  # the patrol was queued at start-up: no goal needed
        [msg] = plans
        assert msg.criterion == "average" and (msg.start, msg.goal) == ("h2", "")
        explainer._on_plan(msg)
        text = explainer._latest.text

        # The navigation domain's own explanation of the same patrol (values per round, its route words).
        problem = build(load_map(FLOOR), planner.planning.patrol_mission(tuple(ROUND)), planner.planning.constants)
        contrast = planner.missions.solved.contrast
        assert text == explain(problem, contrast=contrast).text
        assert "Per patrol round, the expected travel time is" in text
        per_round_qa, _ = per_round(problem.mdp, contrast.solution)
        assert qa(msg.solution) == pytest.approx(per_round_qa)
        assert msg.solution.cost == pytest.approx(problem.cost(contrast.solution))
        # The Path is one round: from the first waypoint through the others in order, back to it.
        nav = load_map(FLOOR)
        xy = {loc.id: (loc.x, loc.y) for loc in nav.locations}
        route = [(p.pose.position.x, p.pose.position.y) for p in paths[0].poses]
        assert route[0] == route[-1] == xy["h2"]
        visits = [route.index(xy[w]) for w in ROUND[1:]]
        assert visits == sorted(visits)
        assert [s.state for s in statuses][-1] == PlannerStatus.DONE and "patrol h2 -> copy_room" in \
            statuses[-1].message
    finally:
        for node in (planner, explainer):
            node.close()
            node.destroy_node()
    # The recording re-plans to the same words (the patrol request is recorded like a goal).
    log = replay.read_recording(tmp_path / "patrol.mcap")
    assert [e.text for e in replay.explanations(log)] == [text]
    assert replay.replan_differences(log) == (1, [])


@pytest.mark.timeout(180)
def test_patrol_set_at_run_time_bad_waypoints_goals_refused_then_cleared(tmp_path, ros_env):
    logs = {"planner": tmp_path / "planner.log", "explainer": tmp_path / "explainer.log"}
    procs = {"planner": start_node("planner_node", logs["planner"], ros_env, f"map_file:={FLOOR}", "start:=lobby"),
             "explainer": start_node("explainer_node", logs["explainer"], ros_env)}
    context = rclpy.context.Context()
    rclpy.init(context=context)
    c = Client(context)
    try:
        c.wait_for_subscribers(grids=False)
        nav = load_map(FLOOR)
        lab = (nav.location("lab").x, nav.location("lab").y)
        c.send_goal(lab)
        goal = c.next_explanation(0)
        assert goal.criterion == "total"

        mark = len(c.statuses)
        bad = c.set_strings("patrol", ["h2", "nowhere"])
        assert not bad.successful and "patrol[1]: unknown" in bad.reason and "nowhere" in bad.reason
        err = c.next_error(mark)
        assert err.message == bad.reason

        assert c.set_strings("patrol", ROUND).successful
        patrol = c.next_explanation(goal.plan_id)
        assert patrol.criterion == "average" and patrol.start == "h2"
        assert "Per patrol round" in patrol.text and "per patrol round" in patrol.text
        c.spin_until(lambda: patrol.text in c.texts, 10, "the patrol's words on the String topic")

        mark = len(c.statuses)
        c.send_goal(lab)
        assert "on a patrol" in c.next_error(mark).message

        assert c.set_strings("patrol", []).successful  # back to goal missions: the last goal is re-planned
        back = c.next_explanation(patrol.plan_id)
        assert back.criterion == "total" and back.text == goal.text
    finally:
        codes = {name: stop_node(p) for name, p in procs.items()}
        c.node.destroy_node()
        rclpy.shutdown(context=context)
    assert codes == {"planner": 0, "explainer": 0}, logs["planner"].read_text()[-2000:]
    log = logs["planner"].read_text().splitlines()
    assert sum(bad.reason in line for line in log) == 1  # one clear log line for the bad waypoints
