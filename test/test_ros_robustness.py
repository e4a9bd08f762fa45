"""No process dies of an input (issue 13): the issue's absurd messages, parameter values and
service requests over DDS to the planner and explainer as separate processes; each is refused
with a reason (an ERROR status, a failed parameter result or a service refusal), and afterwards
both nodes are alive and answer a valid goal. In-process: the parameter ranges are in the
descriptors, and a goal that replaces an unpublished plan says so in its status.

The DDS tests share one pair of node processes and run in file order (the last one stops them).
"""

from __future__ import annotations

import math
import os
import shutil

import numpy as np
import pytest
import rclpy
import yaml
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from geometry_msgs.msg import PoseWithCovarianceStamped
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter

from explainable_nav.cli import main as cli_main
from explainable_nav.core.limits import check_number
from explainable_nav.errors import ModelError
from explainable_nav.navigation.domain import find_config
from explainable_nav.navigation.formats import load_map
from explainable_nav.navigation.roadmap import Grid, RoadmapParams
from explainable_nav.ros import messages
from explainable_nav.ros.params import FLOAT_RANGES, INTEGER_RANGES, range_error
from explainable_nav.ros.planner_node import PlannerNode
from explainable_nav_msgs.msg import PlannerStatus
from explainable_nav_msgs.srv import CheckPreference, Explain
from explainable_nav.testing.ros_graph import GOAL, Client, floor, kill, qa, start_node, stop_node

pytestmark = pytest.mark.timeout(180)
QAS = ["travel_time", "collision", "intrusiveness"]


@pytest.fixture(scope="module")
def graph(tmp_path_factory, ros_env):
    tmp = tmp_path_factory.mktemp("robustness")
    profiles = tmp / "profiles"
    profiles.mkdir()
    logs = {"planner": tmp / "planner.log", "explainer": tmp / "explainer.log"}
    procs = {
        "planner": start_node("planner_node", logs["planner"], ros_env, "snap_tolerance:=0.75",
                              f"profile_dirs:=['{profiles}']", "profile_max_bytes:=2000"),
        "explainer": start_node("explainer_node", logs["explainer"], ros_env),
    }
    context = rclpy.context.Context()
    rclpy.init(context=context)
    client = Client(context)
    client.set_explainer = client.node.create_client(SetParameters, "/explainer/set_parameters")
    state = {"tmp": tmp, "profiles": profiles, "logs": logs, "procs": procs, "client": client}
    try:
        state["first"] = client.first_plan(GOAL)
        yield state
    finally:
        kill(procs.values())
        client.close()


def _double(client, service, name: str, value: float):
    p = ParameterMsg(name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value))
    return client.call(service, SetParameters.Request(parameters=[p])).results[0]


def _still_serving(graph) -> None:
    """Both processes alive; a valid goal is planned and explained; the explainer answers."""
    c = graph["client"]
    for name, proc in graph["procs"].items():
        assert proc.poll() is None, f"{name} died: {graph['logs'][name].read_text()[-2000:]}"
    last = c.last_plan_id
    c.send_goal(GOAL)
    ex = c.next_explanation(last)
    assert qa(ex.solution)["travel_time"] == pytest.approx(qa(graph["first"].solution)["travel_time"])
    assert c.call(c.explain, Explain.Request()).success


def test_a_map_of_resolution_1e30_is_an_error_status_and_the_planner_lives(graph):
    c = graph["client"]
    mark = len(c.statuses)
    c.publish_map(messages.grid_msg(Grid(np.zeros((10, 10), dtype=np.int8), 1e30)))
    err = c.next_error(mark)
    assert err.message.startswith("roadmap: ") or "resolution" in err.message
    c.publish_floor(floor())  # the good map again
    c.wait_roadmap(mark)
    _still_serving(graph)


@pytest.mark.parametrize("name,value", [("snap_tolerance", math.inf), ("snap_tolerance", 0.0),
                                        ("cost.collision", 1e308), ("cost.travel_time", math.nan),
                                        ("alternatives.time_limit", -1.0), ("roadmap.spacing", 1e-9)])
def test_planner_parameters_out_of_range_are_refused_with_an_error_status(graph, name, value):
    c = graph["client"]
    mark = len(c.statuses)
    result = _double(c, c.set_parameters, name, value)
    assert not result.successful and name in result.reason
    err = c.next_error(mark)
    assert err.message.startswith(f"{name}: ") and "must be a finite number >=" in err.message


@pytest.mark.parametrize("name,value", [("service_timeout", -1.0), ("service_timeout", 0.0),
                                        ("service_timeout", math.nan), ("service_timeout", math.inf),
                                        ("markers.line_width", math.nan), ("markers.line_width", -1.0),
                                        ("markers.location_size", math.inf)])
def test_explainer_parameters_out_of_range_are_refused(graph, name, value):
    c = graph["client"]
    result = _double(c, c.set_explainer, name, value)
    assert not result.successful and name in result.reason and "out of range" in result.reason
    why = c.call(c.explain, Explain.Request(why_not_qa="travel_time", why_not_amount=5.0))
    assert why.success, why.message  # service_timeout is still the good one


def test_an_initial_pose_at_1e308_is_refused_and_the_start_is_kept(graph):
    c = graph["client"]
    mark = len(c.statuses)
    m = PoseWithCovarianceStamped()
    m.header.frame_id = "map"
    m.pose.pose.position.x = m.pose.pose.position.y = 1e308
    c.initial_pub.publish(m)
    err = c.next_error(mark)
    assert err.message.startswith("initialpose: ") and "snap_tolerance" in err.message
    _still_serving(graph)  # planned from the start set before


@pytest.mark.parametrize("case", ["all weights 0", "NaN weight", "outside the profile dirs", "dot-dot",
                                  "FIFO", "device", "symlink out", "directory", "too big", "missing"])
def test_check_preference_refuses_with_a_reason(graph, case):
    c = graph["client"]
    profiles = graph["profiles"]
    request = CheckPreference.Request()
    if case == "all weights 0":
        request.qa_names, request.weights = QAS, [0.0, 0.0, 0.0]
        expected = "every weight is 0"
    elif case == "NaN weight":
        request.qa_names, request.weights = QAS, [math.nan, 1.0, 1.0]
        expected = "must be a finite number >= 0"
    elif case == "outside the profile dirs":
        request.profile_file, expected = "/etc/passwd", "is not in a profile directory"
    elif case == "dot-dot":
        request.profile_file, expected = "../../../../etc/passwd", "is not in a profile directory"
    elif case == "FIFO":
        os.mkfifo(profiles / "pipe.yaml")
        request.profile_file, expected = "pipe.yaml", "is not a regular file"
    elif case == "device":
        request.profile_file, expected = "/dev/zero", "is not in a profile directory"
    elif case == "symlink out":
        (profiles / "zero.yaml").symlink_to("/dev/zero")
        request.profile_file, expected = "zero.yaml", "is not in a profile directory"
    elif case == "directory":
        (profiles / "sub.yaml").mkdir()
        request.profile_file, expected = str(profiles / "sub.yaml"), "is not a regular file"
    elif case == "too big":
        (profiles / "big.yaml").write_text("#" * 5000)
        request.profile_file, expected = "big.yaml", "more than the limit profile_max_bytes = 2000"
    else:
        request.profile_file, expected = "nope.yaml", "does not exist in a profile directory"
    answer = c.call(c.check, request, timeout=30)
    assert not answer.success and expected in answer.message, answer.message


def test_check_preference_reads_a_profile_from_config_profiles_and_from_profile_dirs(graph):
    c = graph["client"]
    packaged = c.call(c.check, CheckPreference.Request(profile_file="time_is_money.yaml"))
    assert packaged.success, packaged.message
    shutil.copyfile(find_config("profiles/safety_first.yaml"), graph["profiles"] / "mine.yaml")
    mine = c.call(c.check, CheckPreference.Request(profile_file=str(graph["profiles"] / "mine.yaml")))
    assert mine.success, mine.message


@pytest.mark.parametrize("request_kwargs,expected", [
    (dict(why_not_qa="travel_time", why_not_amount=math.nan), None),
    (dict(why_not_qa="travel_time", why_not_amount=1e308), None),
    (dict(why_not_qa="x" * 10000, why_not_amount=1.0), "unknown QA"),
    (dict(style="nonsense"), "style"),
])
def test_absurd_explain_requests_are_answered_or_refused(graph, request_kwargs, expected):
    c = graph["client"]
    answer = c.call(c.explain, Explain.Request(**request_kwargs), timeout=60)
    assert answer.message  # answered with a message either way
    if expected:
        assert not answer.success and expected in answer.message


def test_goals_at_1e308_and_nan_are_error_statuses(graph):
    c = graph["client"]
    for xy, expected in (((1e308, 1e308), "snap_tolerance"), ((math.inf, 0.0), "not finite")):
        mark = c.send_goal(xy)
        assert expected in c.next_error(mark).message


def test_after_all_that_both_nodes_serve_and_stop_cleanly(graph):
    _still_serving(graph)
    for name, proc in graph["procs"].items():
        assert stop_node(proc) == 0, graph["logs"][name].read_text()[-2000:]
        assert "Traceback" not in graph["logs"][name].read_text()


def test_descriptors_carry_the_ranges(rclpy_context):
    from explainable_nav.ros.explainer_node import ExplainerNode

    planner = PlannerNode(context=rclpy_context)
    explainer = ExplainerNode(context=rclpy_context)
    try:
        checked = set()  # a range may be on both nodes (path_resolution)
        for node in (planner, explainer):
            for name, (lo, hi) in FLOAT_RANGES.items():
                if node.has_parameter(name):
                    [r] = node.describe_parameter(name).floating_point_range
                    assert (r.from_value, r.to_value) == (lo, hi)
                    checked.add(name)
            for name, (lo, hi) in INTEGER_RANGES.items():
                if node.has_parameter(name):
                    [r] = node.describe_parameter(name).integer_range
                    assert (r.from_value, r.to_value) == (lo, hi)
                    checked.add(name)
        assert checked == set(FLOAT_RANGES) | set(INTEGER_RANGES)
    finally:
        for n in (planner, explainer):
            n.close()
            n.destroy_node()


def test_the_threshold_range_in_the_descriptor_is_the_one_the_roadmap_build_applies():
    # A value the descriptor lets through must not be refused later by the roadmap build (then
    # bringup starts and only a map fails), and one it refuses must be one the build refuses too.
    lo, hi = INTEGER_RANGES["roadmap.occupied_threshold"]
    for value in (lo, hi):
        assert range_error("roadmap.occupied_threshold", value) is None
        RoadmapParams(occupied_threshold=value)
    for value in (lo - 1, hi + 1):
        assert range_error("roadmap.occupied_threshold", value)
        with pytest.raises(ModelError, match="roadmap.occupied_threshold"):
            RoadmapParams(occupied_threshold=value)


def test_a_profile_the_cli_explains_is_one_the_planner_starts_with(tmp_path, capsys, rclpy_context):
    # The same price rule in the CLI and the node: a mission priced at $1e9 per expected collision
    # is explained by `explainable-nav explain` and sets the planner's cost.collision when loaded
    # as its profile_file.
    floor_file = find_config("maps/default_floor.yaml")
    mission = tmp_path / "dear_collisions.yaml"
    mission.write_text(yaml.safe_dump({
        "mission": "goal", "map": str(floor_file), "start": "lobby", "goal": "h2",
        "profile": {"prices": {"travel_time": {"cost": 1, "per": 1}, "collision": {"cost": 1e9, "per": 1},
                               "intrusiveness": {"cost": 11, "per": 1}}}}))
    assert cli_main(["explain", "--mission", str(mission)]) == 0, capsys.readouterr().err
    node = PlannerNode(context=rclpy_context, parameter_overrides=[Parameter("map_file", value=str(floor_file)),
                                                                   Parameter("profile_file", value=str(mission))])
    try:
        assert node.get_parameter("cost.collision").value == pytest.approx(1e9)
        lo, hi = FLOAT_RANGES["cost.collision"]
        assert check_number("price", hi, "cost.collision") == hi
        with pytest.raises(ModelError):
            check_number("price", math.nextafter(hi, math.inf), "cost.collision")
    finally:
        node.close()
        node.destroy_node()


def test_a_goal_replacing_an_unpublished_plan_says_so(rclpy_context):
    floor_file = find_config("maps/default_floor.yaml")
    nav = load_map(floor_file)
    node = PlannerNode(context=rclpy_context, parameter_overrides=[Parameter("map_file", value=str(floor_file)),
                                                                   Parameter("start", value="lobby")])
    try:
        statuses = []
        node.outputs.status_pub.publish = statuses.append
        for loc in ("server_room", "lab", "lab"):  # three goals before the solver runs once
            node._on_goal(messages.goal_pose(nav.location(loc).x, nav.location(loc).y))
        received = [s.message for s in statuses if s.message.startswith("received")]
        assert "supersedes" not in received[0]
        assert received[1].endswith("; supersedes plan 1 (not published)")
        assert received[2].endswith("; supersedes plan 2 (not published)")
        node._work()
        assert [s.plan_id for s in statuses if s.state == PlannerStatus.DONE] == [3]
        node._on_goal(messages.goal_pose(nav.location("server_room").x, nav.location("server_room").y))
        last = [s.message for s in statuses if s.message.startswith("received")][-1]
        assert "supersedes" not in last  # plan 3 was published: nothing replaced
    finally:
        node.close()
        node.destroy_node()


@pytest.mark.parametrize("param", ["cost.collision:=1e308", "snap_tolerance:=.inf", "service_timeout:=0.0",
                                   "roadmap.occupied_threshold:=500", "roadmap.occupied_threshold:=0"])
def test_bringup_with_a_start_up_value_out_of_range_is_one_line_and_exit_2(ros_env, param):
    import subprocess
    import sys

    run = subprocess.run([sys.executable, "-c", "import sys; from explainable_nav.cli import main; sys.exit(main())",
                          "bringup", "--ros-args", "-p", param], env=ros_env, capture_output=True, text=True,
                         timeout=60)
    lines = run.stderr.strip().splitlines()
    name = param.split(":=")[0]
    assert run.returncode == 2 and len(lines) == 1, run.stderr
    assert lines[0].startswith(f"explainable-nav bringup: error: {name}: ") and "give a number in" in lines[0]
