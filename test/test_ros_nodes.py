"""The planner and explainer as separate processes on real DDS (the run's isolated domain, see
conftest.py): a floor published like map_server, goals like RViz, the services, a run-time cost
change, bad input, and the MCAP files read back with rosbags.

The tests share one pair of node processes and run in file order (the last one stops the nodes).
"""

from __future__ import annotations

import json
import math

import pytest
import rclpy
from rosbags.highlevel import AnyReader

from explainable_nav.ros import messages
from explainable_nav_msgs.msg import PlannerStatus
from explainable_nav_msgs.srv import CheckPreference, Explain
from explainable_nav.testing.ros_graph import GOAL, ISLAND, START, Client, floor, qa, start_node, stop_node, tear_down

pytestmark = pytest.mark.timeout(120)


@pytest.fixture(scope="module")
def graph(tmp_path_factory, ros_env):
    tmp = tmp_path_factory.mktemp("ros_nodes")
    logs = {"planner": tmp / "planner.log", "explainer": tmp / "explainer.log"}
    procs = {
        "planner": start_node("planner_node", logs["planner"], ros_env, "record:=true", f"record_dir:={tmp / 'mcap'}",
                              "snap_tolerance:=0.75", "alternatives.time_limit:=20.0",
                              "roadmap.refine:=1"),  # the routes and figures of floor()'s plain lattice
        "explainer": start_node("explainer_node", logs["explainer"], ros_env, "record:=true",
                                f"record_dir:={tmp / 'mcap'}"),
    }
    context = rclpy.context.Context()
    rclpy.init(context=context)
    client = Client(context)
    state = {"tmp": tmp, "logs": logs, "procs": procs, "client": client, "errors": []}
    try:
        client.ready_on_the_floor()
        yield state
    finally:
        tear_down(procs, client)


def test_goal_like_rviz_gives_typed_explanation_and_text(graph):
    c = graph["client"]
    ready = c.wait_roadmap()
    assert ready.state == PlannerStatus.IDLE and "locations" in ready.message
    c.send_goal(GOAL)
    ex = c.next_explanation(0)
    assert ex.header.frame_id == "map" and ex.style == "paper"
    assert (ex.start, ex.goal) == ("(0, 0)", "(8, 0)")  # the lattice locations the poses snap to
    sol = qa(ex.solution)
    # half speed along the dense lower corridor: 8 m at 0.35 m/s, no collision, nothing intrusive
    assert sol["travel_time"] == pytest.approx(8 / 0.35)
    assert sol["collision"] == pytest.approx(0.0) and sol["intrusiveness"] == pytest.approx(0.0)
    assert [a.improves for a in ex.alternatives] == ["travel_time"]
    alt = ex.alternatives[0]
    assert {g.name for g in alt.gains} == {"travel_time"} and {lo.name for lo in alt.losses} == {"collision"}
    assert set(ex.already_best) == {"collision", "intrusiveness"}
    assert "travel time" in ex.text and "collisions" in ex.text
    c.spin_until(lambda: ex.text in c.texts, 10, "the text on the String topic")
    done = c.spin_until(lambda: next((s for s in c.statuses if s.state == PlannerStatus.DONE
                                      and s.plan_id == ex.plan_id), None), 10, "the done status")
    assert done.progress == pytest.approx(1.0)
    assert any(s.state == PlannerStatus.SOLVING and s.plan_id == ex.plan_id and 0 < s.progress < 1 for s in c.statuses)


def test_explain_service_plain_restyled_and_why_not(graph):
    c = graph["client"]
    current = c.explanations[-1]
    plain = c.call(c.explain, Explain.Request())
    assert plain.success and plain.explanation.plan_id == current.plan_id
    assert plain.explanation.text == current.text
    x = c.call(c.explain, Explain.Request(style="xplanning"))
    assert x.success and x.explanation.style == "xplanning" and "[solnPolicy.json]" in x.explanation.text

    why = c.call(c.explain, Explain.Request(why_not_qa="travel_time", why_not_amount=5.0))
    assert why.success, why.message
    [alt] = why.explanation.alternatives
    assert alt.improves == "travel_time"
    assert qa(why.explanation.solution)["travel_time"] - qa(alt.plan)["travel_time"] >= 5.0 - 1e-6
    assert qa(alt.plan)["collision"] > 0  # the price of hurrying on the dense corridor
    assert "reduce the expected travel time" in why.explanation.text

    never = c.call(c.explain, Explain.Request(why_not_qa="collision", why_not_amount=1.0))
    assert never.success and not never.explanation.alternatives
    assert [(s.qa, s.reason) for s in never.explanation.skipped] == [("collision", "infeasible")]

    bad = c.call(c.explain, Explain.Request(why_not_qa="speed", why_not_amount=1.0))
    assert not bad.success and "unknown QA 'speed'" in bad.message


def test_check_preference(graph):
    c = graph["client"]
    # a user who only minds time: the robot's careful plan is not the best for them
    hurry = c.call(c.check, CheckPreference.Request(qa_names=["travel_time", "collision", "intrusiveness"],
                                                    weights=[10.0, 0.0, 0.0]))
    assert hurry.success, hurry.message
    assert not hurry.aligned and hurry.gain > 0
    assert qa(hurry.best)["travel_time"] < qa(hurry.robot)["travel_time"]
    assert hurry.score == pytest.approx(hurry.best.cost + hurry.gain)
    careful = c.call(c.check, CheckPreference.Request(qa_names=["travel_time", "collision", "intrusiveness"],
                                                      weights=[1.0, 1000.0, 1000.0]))
    assert careful.success and careful.aligned and careful.gain == pytest.approx(0.0, abs=1e-6)
    bad = c.call(c.check, CheckPreference.Request(qa_names=["travel_time"], weights=[1.0, 2.0]))
    assert not bad.success and "weights" in bad.message
    graph["preferences"] = [(["travel_time", "collision", "intrusiveness"], [10.0, 0.0, 0.0]),
                            (["travel_time", "collision", "intrusiveness"], [1.0, 1000.0, 1000.0]),
                            (["travel_time"], [1.0, 2.0])]  # what the recording must hold, in order


def test_setting_a_cost_parameter_replans(graph):
    c = graph["client"]
    before = c.explanations[-1]
    result = c.set_double("cost.collision", 0.0)
    assert result.successful, result.reason
    after = c.next_explanation(before.plan_id)
    # collisions are free now: full speed along the short corridor
    assert qa(after.solution)["travel_time"] == pytest.approx(8 / 0.7)
    assert qa(after.solution)["collision"] > 0
    assert c.set_double("cost.collision", 100.0).successful
    back = c.next_explanation(after.plan_id)
    assert qa(back.solution)["travel_time"] == pytest.approx(8 / 0.35)


@pytest.mark.parametrize("case", ["malformed grid", "goal outside the map", "unreachable goal", "NaN pose",
                                  "unknown frame", "invalid parameter"])
def test_bad_input_gives_error_status_and_the_nodes_keep_serving(graph, case):
    c = graph["client"]
    mark, paths = len(c.statuses), len(c.paths)
    if case == "malformed grid":
        bad = messages.grid_msg(floor()[0])
        bad.data = bad.data[:-3]
        c.publish_map(bad)
        expected = "map: data has 177 cells"
    elif case == "goal outside the map":
        c.send_goal((50.0, 50.0))
        expected = "more than snap_tolerance"
    elif case == "unreachable goal":
        c.send_goal(ISLAND)
        expected = "is not reachable from"
    elif case == "NaN pose":
        c.send_goal((math.nan, 0.0))
        expected = "is not finite"
    elif case == "unknown frame":
        c.send_goal(GOAL, frame="odom")
        expected = "frame 'odom' is not 'map'"
    else:
        result = c.set_double("cost.collision", -1.0)
        assert not result.successful and "cost.collision" in result.reason
        expected = "cost.collision: -1.0 must be a finite number >= 0"
    err = c.next_error(mark)
    assert expected in err.message
    graph["errors"].append(err.message)
    if case in ("goal outside the map", "unreachable goal"):
        # a failed goal after a plan: that plan's path is cleared (waited for here, so that the next
        # goal's plan cannot overtake the clear: a failure older than the plan shown clears nothing)
        c.next_cleared_path(paths)
    if case == "malformed grid":
        c.publish_floor(floor())  # the good map again, as the latched sample for later subscribers
        c.wait_roadmap(mark)
    # ... and the next good goal is planned and explained
    last = c.last_plan_id
    c.send_goal(GOAL)
    ex = c.next_explanation(last)
    assert qa(ex.solution)["travel_time"] == pytest.approx(8 / 0.35)


def test_stop_with_ctrl_c_and_read_every_recorded_topic(graph):
    for name, proc in graph["procs"].items():
        assert stop_node(proc) == 0, graph["logs"][name].read_text()[-2000:]
    files = sorted((graph["tmp"] / "mcap").glob("*.mcap"))
    assert [f.name.split("_")[0] for f in files] == ["explainer", "planner"]
    with AnyReader(files) as reader:
        topics = {}
        for conn, _, raw in reader.messages():
            topics.setdefault(conn.topic, []).append(reader.deserialize(raw, conn.msgtype))
        types = {conn.topic: conn.msgtype for conn in reader.connections}
    expected_types = {
        "/map": "nav_msgs/msg/OccupancyGrid", "/explainable_nav/area_mask": "nav_msgs/msg/OccupancyGrid",
        "/explainable_nav/density_mask": "nav_msgs/msg/OccupancyGrid", "/goal_pose": "geometry_msgs/msg/PoseStamped",
        "/initialpose": "geometry_msgs/msg/PoseWithCovarianceStamped",
        "/planner/parameter_changes": "std_msgs/msg/String", "/planner/requests": "std_msgs/msg/String",
        "/explainable_nav/status": "explainable_nav_msgs/msg/PlannerStatus",
        "/explainable_nav/plan": "explainable_nav_msgs/msg/Explanation",
        "/explainable_nav/context": "explainable_nav_msgs/msg/Context",
        "/explainable_nav/explanation": "explainable_nav_msgs/msg/Explanation",
        "/explainable_nav/explanation_text": "std_msgs/msg/String", "/explainable_nav/path": "nav_msgs/msg/Path",
        "/explainable_nav/path_speeds": "explainable_nav_msgs/msg/LegSpeeds",
        "/explainable_nav/markers": "visualization_msgs/msg/MarkerArray",
        "/explainable_nav/answers": "explainable_nav_msgs/msg/Explanation",
        "/explainable_nav/preference_requests": "explainable_nav_msgs/msg/PreferenceQuery",
        "/explainable_nav/preference_answers": "explainable_nav_msgs/msg/PreferenceAnswer",
        # the two cost changes re-plan the goal: why the plan changed, the planner's and the explainer's (issue 11)
        "/explainable_nav/plan_change": "explainable_nav_msgs/msg/PlanChange",
        "/explainable_nav/change_explanation": "explainable_nav_msgs/msg/PlanChange",
    }
    assert types == expected_types
    c = graph["client"]
    # every explanation the client saw was recorded, text and all, in order
    recorded = [e.text for e in topics["/explainable_nav/explanation"]]
    assert recorded == [e.text for e in c.explanations]
    # each change of plan is said right after its new plan's explanation
    said = {m.new_plan_id: m.text for m in topics["/explainable_nav/change_explanation"] if m.text}
    changes = topics["/explainable_nav/plan_change"]  # planner's output + explainer's input
    assert [m.reason for m in changes] == ["prices"] * 4 and len({m.new_plan_id for m in changes}) == 2
    assert len(said) == 2
    told = [t for e in topics["/explainable_nav/explanation"] for t in [e.text, said.get(e.plan_id)] if t]
    assert [m.data for m in topics["/explainable_nav/explanation_text"]] == told
    assert len(topics["/explainable_nav/plan"]) == len(recorded) * 2  # planner's output + explainer's input
    # a path per explanation, and an empty one (markers deleted) for each goal that failed after
    # a plan: "goal outside the map" and "unreachable goal" leave no stale path behind
    paths, markers = topics["/explainable_nav/path"], topics["/explainable_nav/markers"]
    assert len(paths) == len(recorded) + 2
    assert len([p for p in paths if p.poses]) == len(recorded)
    # markers with each path, and again when a plan's change arrives after it (the old route greyed)
    assert len(paths) <= len(markers) <= len(paths) + len(said)
    cleared = [m for m in markers if [k.action for k in m.markers] == [3]]  # visualization_msgs DELETEALL only
    assert len(cleared) == len([p for p in paths if not p.poses])
    path = paths[0]
    assert [(p.pose.position.x, p.pose.position.y) for p in (path.poses[0], path.poses[-1])] == [START, GOAL]
    marker_ns = {m.ns for m in topics["/explainable_nav/markers"][0].markers}
    assert {"solution", "alternative_travel_time", "areas"} <= marker_ns
    maps = topics["/map"]
    assert len(maps) == 3 and len(maps[1].data) == len(maps[0].data) - 3  # good, malformed, good
    goals = topics["/goal_pose"]
    assert math.isnan(goals[[i for i, g in enumerate(goals) if math.isnan(g.pose.position.x)][0]].pose.position.x)
    assert {g.header.frame_id for g in goals} == {"map", "odom"}
    params = [json.loads(m.data) for m in topics["/planner/parameter_changes"]]
    assert params[0]["initial"] and params[0]["parameters"]["cost.collision"] == 100.0
    assert [p["parameters"] for p in params[1:]] == [{"cost.collision": 0.0}, {"cost.collision": 100.0}]
    statuses = topics["/explainable_nav/status"]
    assert {s.message for s in statuses if s.state == PlannerStatus.ERROR} >= set(graph["errors"])
    assert len(topics["/explainable_nav/answers"]) == 4  # plain, restyled, two "why not"
    # each CheckPreference request and its answer (the refused one too), in the order they were asked
    asked = topics["/explainable_nav/preference_requests"]
    assert [(list(r.qa_names), list(r.weights)) for r in asked] == graph["preferences"]
    answered = topics["/explainable_nav/preference_answers"]
    assert [a.query_id for a in answered] == [r.query_id for r in asked] == [1, 2, 3]
    assert [(a.success, a.aligned) for a in answered] == [(True, False), (True, True), (False, False)]
    hurry = answered[0]
    assert hurry.gain > 0 and hurry.score == pytest.approx(hurry.best.cost + hurry.gain)
    travel = [{v.name: v.value for v in getattr(hurry, p).qa}["travel_time"] for p in ("best", "robot")]
    assert travel[0] < travel[1] and hurry.robot.policy[0].location == "(0, 0)"
    assert "weights" in answered[2].message
    # the typed context: the QA vocabulary and the roadmap the words and markers were drawn from
    [context] = topics["/explainable_nav/context"][:1]
    assert [q.name for q in context.qas] == ["travel_time", "collision", "intrusiveness"]
    assert context.header.frame_id == "map" and context.lattice and len(context.locations) > 10
    # one clear log line per error
    log = graph["logs"]["planner"].read_text()
    for message in graph["errors"]:
        assert sum(message in line for line in log.splitlines()) == 1, message


def test_replay_replans_the_two_files_of_separately_started_nodes(graph, capsys):
    from explainable_nav.cli import main
    from explainable_nav.ros.recording import replay
    files = sorted((graph["tmp"] / "mcap").glob("*.mcap"))  # explainer_..., planner_... (nodes stopped above)
    planner_file = next(str(f) for f in files if f.name.startswith("planner"))
    # The planner's file alone has the inputs but not the explainer's words: every re-plan is "extra".
    assert main(["replay", planner_file, "--replan", "--quiet"]) == 1
    out = capsys.readouterr().out
    assert "(not in the recording)" in out and "give the explainer's file too" in out
    assert main(["replay", *map(str, files), "--replan", "--quiet"]) == 0
    n = len(graph["client"].explanations)
    # and the two changes of plan the cost changes caused (issue 11), each after its plan's explanation
    assert capsys.readouterr().out.strip() == f"re-plan: all {n + 2} explanation(s) identical to the recording"
    # Merged, each message once: the typed plan the planner sent and the explainer received is one message.
    merged = replay.merge([replay.read_recording(f) for f in files])
    assert len(merged.on("/explainable_nav/plan")) == n
    assert [m.stamp_ns for m in merged.messages] == sorted(m.stamp_ns for m in merged.messages)
