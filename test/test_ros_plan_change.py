"""Re-planning explained over ROS (issue 11): a mask change while a goal is in flight makes the
planner re-plan, keep the announced plan, evaluate it in the new model and publish the contrast; the
explainer says it on the text topic, greys the old route in the markers; both are recorded, and
``replay --replan`` reproduces the words.

The floor of ros_graph with its lower corridor clear at first (the robot takes it at full speed),
then a density mask that makes the cells x in [3, 5) m of it dense: on the 1 m lattice that is the
three corridors (2, 0)-(3, 0), (3, 0)-(4, 0), (4, 0)-(5, 0). Kept, the old route would meet 3 x 0.4
expected collisions; the new one slows to 0.35 m/s over those 3 m (5/0.7 + 3/0.35 s)."""

from __future__ import annotations

import numpy as np
import pytest
import rclpy
from rclpy.parameter import Parameter
from visualization_msgs.msg import MarkerArray

from explainable_nav.navigation.roadmap import Grid
from explainable_nav.ros import messages, names
from explainable_nav.ros.recording import replay
from explainable_nav.ros.common import (CHANGE_EXPLANATION_TOPIC, MARKERS_TOPIC, PLAN_CHANGE_TOPIC, Recording)
from explainable_nav.ros.explainer_node import ExplainerNode
from explainable_nav.ros.plan_change import CHANGED_NS, OLD_ROUTE_NS
from explainable_nav.ros.planner_node import PlannerNode
from explainable_nav.ros.recording.recorder import McapRecorder
from explainable_nav_msgs.msg import PlanChange
from explainable_nav.testing.ros_graph import (GOAL, Client, assert_replan_reproduces, floor, hear_all, qa, recorded,
                       start_recording_nodes, stop_node, tear_down)

FAST, SLOW = 0.7, 0.35
DENSE_RUN = [("(2, 0)", "(3, 0)"), ("(3, 0)", "(4, 0)"), ("(4, 0)", "(5, 0)")]


def grids() -> tuple[Grid, Grid, Grid, Grid]:
    occ, area, dens = floor()
    clear = Grid(np.full(dens.data.shape, -1, dtype=np.int8), dens.resolution)
    patch = clear.data.copy()
    patch[0:2, 6:10] = 100  # the lower corridor, x in [3, 5)
    return occ, area, clear, Grid(patch, dens.resolution)


def check_change(change: PlanChange) -> None:
    assert change.reason == PlanChange.REASON_MASK and change.old_executable and not change.same_plan
    assert [(c.kind, tuple(c.ends), c.before, c.after) for c in change.changes] == \
        [("density", ends, "clear", "dense") for ends in DENSE_RUN]
    assert change.old_route == "(0, 0) => (8, 0)" and change.new_route == "(0, 0) => (2, 0) -> (5, 0) => (8, 0)"
    assert {v.name: v.value for v in change.old_before} == pytest.approx(
        {"travel_time": 8 / FAST, "collision": 0.0, "intrusiveness": 0.0})
    assert {v.name: v.value for v in change.old_after} == pytest.approx(
        {"travel_time": 8 / FAST, "collision": 1.2, "intrusiveness": 0.0})
    assert {v.name: v.value for v in change.new_values} == pytest.approx(
        {"travel_time": 5 / FAST + 3 / SLOW, "collision": 0.0, "intrusiveness": 0.0})


WORDS = ("I changed my route from ((0, 0) => (8, 0)) to ((0, 0) => (2, 0) -> (5, 0) => (8, 0)): the corridors from "
         "(2, 0) to (5, 0) are now dense with obstacles, so keeping my old route would raise the expected number of "
         "collisions from 0 to 1.2. Compared with keeping it, the new route reduces the expected number of collisions "
         "by 1.2 but increases the expected travel time by 4 seconds.")


def test_in_process_a_mask_change_is_explained_recorded_and_replanned(rclpy_context, tmp_path):
    recording = Recording(McapRecorder(tmp_path / "change.mcap"))
    planner = PlannerNode(recording, context=rclpy_context, parameter_overrides=[
        Parameter("start", value="0,0"), Parameter("snap_tolerance", value=0.75), Parameter("roadmap.refine", value=1)])
    explainer = ExplainerNode(recording, record_inputs=False, context=rclpy_context)
    try:
        changes, texts = [], []
        planner.outputs.plan_pub.publish = explainer._on_plan
        planner.outputs.change_pub.publish = lambda m: (changes.append(m), explainer._on_change(m))
        planner.outputs.context_pub.publish = explainer._on_context
        explainer._text_pub.publish = lambda m: texts.append(m.data)
        occ, area, clear, dense = grids()
        for key, topic, g in (("map", "/map", occ), ("area_mask", "/explainable_nav/area_mask", area),
                              ("density_mask", "/explainable_nav/density_mask", clear)):
            planner._grid_callback(key, topic)(messages.grid_msg(g))
        planner._work()
        planner._on_goal(messages.goal_pose(*GOAL))
        planner._work()
        assert not changes  # a new goal is explained as a plan, not as a change
        planner._grid_callback("density_mask", "/explainable_nav/density_mask")(messages.grid_msg(clear))
        planner._work()
        assert not changes  # the same mask again: the roadmap did not change, no re-plan
        planner._grid_callback("density_mask", "/explainable_nav/density_mask")(messages.grid_msg(dense))
        planner._work()
        [change] = changes
        check_change(change)
        assert (change.previous_plan_id, change.new_plan_id) == (1, 2)
        assert texts[-1] == WORDS and texts[-2].startswith("I'm planning to follow this policy")
    finally:
        planner.close()
        explainer.close()
        planner.destroy_node()
        explainer.destroy_node()
    rec = replay.read_recording(tmp_path / "change.mcap")
    told = replay.explanations(rec)
    assert [(e.topic, e.plan_id) for e in told] == [("/explainable_nav/explanation", 1),
                                                     ("/explainable_nav/explanation", 2),
                                                     (CHANGE_EXPLANATION_TOPIC, 2)]
    assert told[-1].text == WORDS
    [typed] = [m.message() for m in rec.on(PLAN_CHANGE_TOPIC)]
    check_change(typed)
    compared, differences = replay.replan_differences(rec)
    assert compared == 3 and differences == []


@pytest.mark.timeout(120)
def test_over_dds_a_mask_change_on_a_goal_in_flight_gives_the_change_explanation(tmp_path, ros_env):
    procs = start_recording_nodes(tmp_path, ros_env)
    context = rclpy.context.Context()
    rclpy.init(context=context)
    client = Client(context)
    changes: list[PlanChange] = hear_all(client.node, PlanChange, CHANGE_EXPLANATION_TOPIC)
    markers: list[MarkerArray] = hear_all(client.node, MarkerArray, MARKERS_TOPIC)
    try:
        occ, area, clear, dense = grids()
        first = client.first_plan(GOAL, (occ, area, clear))
        assert qa(first.solution)["travel_time"] == pytest.approx(8 / FAST)  # full speed on the clear corridor
        mark = len(client.statuses)
        client.grid_pubs[names.DENSITY_MASK].publish(messages.grid_msg(dense))
        client.wait_roadmap(mark)
        change = client.spin_until(lambda: next((c for c in changes if c.text), None), 60, "the change explanation")
        check_change(change)
        assert change.previous_plan_id == first.plan_id and change.style == "paper"
        assert change.text == WORDS
        client.spin_until(lambda: WORDS in client.texts, 10, "the change on the text topic")
        second = client.next_explanation(first.plan_id)
        assert second.plan_id == change.new_plan_id
        last = client.spin_until(lambda: markers and {m.ns for m in markers[-1].markers} >= {OLD_ROUTE_NS, CHANGED_NS}
                                 and markers[-1], 10, "markers with the old route")
        old, = [m for m in last.markers if m.ns == OLD_ROUTE_NS]
        hot, = [m for m in last.markers if m.ns == CHANGED_NS]
        assert [(p.x, p.y) for p in old.points] == [(float(x), 0.0) for x in range(9)]  # the old straight run
        assert [(p.x, p.y) for p in hot.points] == [(2.0, 0.0), (3.0, 0.0), (3.0, 0.0), (4.0, 0.0), (4.0, 0.0),
                                                    (5.0, 0.0)]
        assert all(stop_node(p) == 0 for p in procs.values())
    finally:
        tear_down(procs, client)
    rec = recorded(tmp_path)
    assert WORDS in [e.text for e in replay.explanations(rec)]
    assert_replan_reproduces(rec, 3)
