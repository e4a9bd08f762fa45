"""The defects of issue 24's adversarial run that live in the nodes, each on an in-process node:
a Prefer priced against a plan whose priorities another Prefer already changed is refused as
stale; a pose off the roadmap is refused on its own topic and the start stays; prices, a patrol
and mask mappings that cannot give a plan are refused when set, naming the parameter; the
wrong-name report; bounded echoes; a parameter dump of every name; and the read-only
``prefer_apply`` switch. Each answer is checked against a plain recomputation where there is one.
"""

from __future__ import annotations

import networkx as nx
import pytest
from geometry_msgs.msg import PoseWithCovarianceStamped
from rclpy.parameter import Parameter

from explainable_nav.core.limits import limit
from explainable_nav.core.model import MAX_MAGNITUDE
from explainable_nav.navigation.builder import max_steps
from explainable_nav.navigation.domain import find_config
from explainable_nav.ros import messages
from explainable_nav.ros.planner_node import PlannerNode
from explainable_nav_msgs.msg import PlannerStatus
from explainable_nav_msgs.srv import Prefer

pytestmark = pytest.mark.timeout(180)
FLOOR = find_config("maps/default_floor.yaml")


@pytest.fixture
def planner(rclpy_context):
    """A planner on the default floor from 'lobby', its statuses collected in ``node.statuses``."""
    made = []

    def make(*overrides: Parameter) -> PlannerNode:
        node = PlannerNode(context=rclpy_context, parameter_overrides=[
            Parameter("map_file", value=str(FLOOR)), Parameter("start", value="lobby"), *overrides])
        node.statuses = []
        node.outputs.status_pub.publish = node.statuses.append
        made.append(node)
        return node

    yield make
    for node in made:
        node.close()
        node.destroy_node()


def _solve_goal(node: PlannerNode, loc: str):
    nav = node.maps.navmap
    node._on_goal(messages.goal_pose(nav.location(loc).x, nav.location(loc).y))
    node._work()
    assert node.missions.solved is not None, [s.message for s in node.statuses][-3:]
    return node.missions.solved


def _errors(node: PlannerNode) -> list[str]:
    return [s.message for s in node.statuses if s.state == PlannerStatus.ERROR]


def _set(node: PlannerNode, **values):
    return node.set_parameters([Parameter(k.replace("__", "."), value=v) for k, v in values.items()])


# --- 1. a change reported as applied is not silently undone ----------------------------------

def test_a_second_prefer_on_a_plan_whose_priorities_changed_is_refused_as_stale(planner):
    node = planner()
    solved = _solve_goal(node, "lab")
    assert solved.contrast.alternatives, "the test needs a plan with an alternative"
    first = node.queries.on_prefer(Prefer.Request(plan_id=solved.plan_id, alternative=1, apply=True), Prefer.Response())
    assert first.success and first.status == "changed", first.message
    # what the explainer does with a "changed" answer: set the prices on the planner
    results = node.set_parameters([Parameter(f"cost.{q}", value=float(p)) for q, p in zip(first.qa_names,
                                                                                       first.prices)])
    assert all(r.successful for r in results)
    second = node.queries.on_prefer(Prefer.Request(plan_id=solved.plan_id, alternative=1, apply=True), Prefer.Response())
    assert not second.success and "stale" in second.message, second.message
    # the message says what holds now: the first request's prices
    for q, p in zip(first.qa_names, first.prices):
        assert f"cost.{q} = {p:.6g}" in second.message
        assert node.get_parameter(f"cost.{q}").value == pytest.approx(p)


def test_prefer_apply_off_refuses_applying_and_still_answers_asking(planner):
    node = planner(Parameter("prefer_apply", value=False))
    assert node.describe_parameter("prefer_apply").read_only
    solved = _solve_goal(node, "lab")
    refused = node.queries.on_prefer(Prefer.Request(plan_id=solved.plan_id, alternative=1, apply=True), Prefer.Response())
    assert not refused.success and "prefer_apply" in refused.message
    asked = node.queries.on_prefer(Prefer.Request(plan_id=solved.plan_id, alternative=1, apply=False), Prefer.Response())
    assert asked.success, asked.message


# --- 2. a far-off localisation pose is refused when it arrives ----------------------------

@pytest.mark.parametrize("x, y", [(200.0, 200.0), (1e308, 1e308)])
def test_an_amcl_pose_off_the_roadmap_is_refused_on_its_topic_and_the_start_stays(planner, x, y):
    node = planner()
    before = node.missions.start
    msg = PoseWithCovarianceStamped()
    msg.header.frame_id = "map"
    msg.pose.pose.position.x, msg.pose.pose.position.y = x, y
    node._on_pose(msg)
    [error] = _errors(node)
    assert error.startswith("amcl_pose:") and "snap_tolerance" in error
    assert node.missions.start == before
    solved = _solve_goal(node, "lab")  # the next goal plans from the start that stayed
    assert solved.mission.start == "lobby"


# --- 3. in-range values that break every plan are refused when set -------------------------

def _move_cost_bound(node: PlannerNode, prices: dict[str, float]) -> float:
    """Independently: the costliest move is at most sum(price x max step value) on this map."""
    hi = max_steps(node.maps.navmap, node.planning.constants)
    return sum(prices[q] * hi[q] for q in prices)


def test_prices_that_overflow_every_plan_are_refused_naming_the_parameter(planner):
    node = planner()
    prices = {"travel_time": 1e12, "collision": 5e-324, "intrusiveness": node.get_parameter("cost.intrusiveness").value}
    assert _move_cost_bound(node, prices) > MAX_MAGNITUDE  # the case is the issue's
    result = node.set_parameters_atomically([Parameter(f"cost.{q}", value=v) for q, v in prices.items()])
    assert not result.successful
    assert result.reason.startswith("cost.travel_time: ") and "give travel_time a value in 0 .. " in result.reason
    most = float(result.reason.split("value in 0 .. ")[1].split()[0])
    ok = dict(prices, travel_time=most * 0.999)
    assert _move_cost_bound(node, ok) <= MAX_MAGNITUDE  # the range it names does work
    result = node.set_parameters_atomically([Parameter(f"cost.{q}", value=v) for q, v in ok.items()])
    assert result.successful, result.reason
    assert node.get_parameter("cost.travel_time").value == pytest.approx(ok["travel_time"])
    solved = _solve_goal(node, "lab")  # and it plans
    assert solved.contrast.solution.qa["travel_time"] > 0


def test_prices_that_overflow_every_plan_stop_the_planner_at_start_up_naming_the_parameter(rclpy_context):
    from explainable_nav.errors import ModelError

    with pytest.raises(ModelError, match=r"^cost\.travel_time: 1e\+12 makes one move cost"):
        PlannerNode(context=rclpy_context, parameter_overrides=[Parameter("map_file", value=str(FLOOR)),
                                                                Parameter("cost.travel_time", value=1e12)])


def test_a_patrol_whose_round_exceeds_the_limit_is_refused_when_set(planner):
    node = planner()
    nav = node.maps.navmap
    # a round visiting every location there and back: far more moves than the limit allows
    wps = sorted(nav.ids)
    hops = sum(nx.shortest_path_length(nav.graph, wps[i], wps[(i + 1) % len(wps)]) for i in range(len(wps)))
    if hops + 4 <= limit("max_steps_per_round"):
        wps = wps * (limit("max_steps_per_round") // max(hops, 1) + 1)
        wps = [w for i, w in enumerate(wps) if i == 0 or w != wps[i - 1]]
    [result] = _set(node, patrol=wps)
    assert not result.successful and result.reason.startswith("patrol: ")
    assert "more than the limit of 200" in result.reason


@pytest.mark.parametrize("kinds, values, field", [
    (["public", "semi-private", "private"], [0, 0, 0], "roadmap.area_values"),
    (["public", "public", "private"], [0, 50, 100], "roadmap.area_kinds"),
    (["a", "b", "c"], [0, 50, 100], "roadmap.area_kinds[0]"),  # 4. the right name
])
def test_mask_mappings_that_cannot_classify_are_refused_naming_the_field(planner, kinds, values, field):
    node = planner()
    result = node.set_parameters_atomically([Parameter("roadmap.area_kinds", value=kinds),
                                               Parameter("roadmap.area_values", value=values)])
    assert not result.successful
    assert result.reason.startswith(field + ":"), result.reason


# --- 8. unbounded echoes ------------------------------------------------------------------

def test_a_megabyte_frame_id_comes_back_cut_with_its_length(planner):
    node = planner()
    frame = "f" * 1_000_000
    node._on_goal(_pose_in(frame))
    [error] = _errors(node)
    assert len(error) < 600 and "(1000000 characters in all)" in error


def _pose_in(frame: str):
    msg = messages.goal_pose(0.0, 0.0)
    msg.header.frame_id = frame
    return msg


def test_a_megabyte_qa_name_in_why_not_is_cut(planner):
    from explainable_nav_msgs.srv import Explain

    node = planner()
    _solve_goal(node, "lab")
    out = node.queries.on_why_not(Explain.Request(why_not_qa="q" * 1_000_000, why_not_amount=1.0), Explain.Response())
    assert not out.success and len(out.message) < 600 and "(1000000 characters in all)" in out.message


# --- 9. every parameter has a value a dump can return -----------------------------------

def test_every_planner_parameter_has_a_value(planner):
    node = planner()
    names = list(node._parameters)
    values = node.get_parameters(names)  # raises ParameterUninitializedException for an unset one
    assert len(values) == len(names)
    assert node.get_parameter("profile_dirs").type_ == Parameter.Type.STRING_ARRAY



@pytest.mark.parametrize("args", [[], ["--params-file", "config/planner.yaml"]])
def test_a_get_parameters_dump_of_every_name_gets_every_value(args):
    # as `bringup --params-file config/planner.yaml` starts it: its `profile_dirs: []` is an
    # override rcl gives no value; GetParameters of every name (or of that one alone) answered nothing
    import rclpy
    from rcl_interfaces.srv import GetParameters

    from nav_helpers import REPO

    context = rclpy.context.Context()
    rclpy.init(args=["planner", "--ros-args", *[str(REPO / a) if a.endswith(".yaml") else a for a in args]],
               context=context)
    node = PlannerNode(context=context)
    try:
        handler = node._parameter_service._get_parameters_callback  # what the GetParameters service runs
        names = list(node._parameters)
        assert len(handler(GetParameters.Request(names=names), GetParameters.Response()).values) == len(names)
        [alone] = handler(GetParameters.Request(names=["profile_dirs"]), GetParameters.Response()).values
        assert alone.string_array_value  # the package's config/profiles
    finally:
        node.close()
        node.destroy_node()
        rclpy.shutdown(context=context)


# --- a restarted planner: its plan ids begin at 1 again ------------------------------------

def test_a_restarted_planner_s_plans_are_not_hidden_by_the_last_run_s_failure(rclpy_context, make_explanation):
    from explainable_nav.ros.explainer_node import ExplainerNode

    node = ExplainerNode(context=rclpy_context)
    try:
        node._publish = lambda *a, **k: None
        node._latest = make_explanation(plan_id=39)  # shown: plan 39 of the planner's first run
        node._on_status(PlannerStatus(state=PlannerStatus.ERROR, plan_id=40, message="plan 40 failed"))
        assert node._failed_id == 40  # a plan 1..39 of this planner would be stale now
        node._on_status(PlannerStatus(state=PlannerStatus.IDLE, plan_id=0, message="waiting for a goal"))
        assert node._failed_id == 0  # a planner with no request yet: a new run; its plan 1 is shown
    finally:
        node.close()
        node.destroy_node()
