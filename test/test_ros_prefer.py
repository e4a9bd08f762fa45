"""The Prefer service on real DDS (planner and explainer as separate processes, the run's isolated
domain): bad requests are refused and change nothing; a good one says what would change; applying
sets the planner's cost.* parameters (read back with get_parameters), which re-plans to the chosen
alternative and publishes its explanation; choosing the new plan's own route then changes nothing."""

from __future__ import annotations

import time

import pytest
import rclpy
from rcl_interfaces.srv import GetParameters

from explainable_nav.ros.prefer import PREFER_ANSWERS_TOPIC, PREFER_SERVICE
from explainable_nav_msgs.msg import PreferAnswer
from explainable_nav_msgs.srv import Prefer
from explainable_nav.testing.ros_graph import Client, kill, qa, start_node, stop_node

# The upper right corner: the plan creeps along the dense lower corridor at half speed; its one
# alternative (full speed on the last dense leg) is optimal once collisions are cheap enough.
# (To (8, 0) the alternative mixes speeds on identical legs: optimal for no weighting.)
CORNER = (8.0, 4.0)

pytestmark = pytest.mark.timeout(180)


@pytest.fixture(scope="module")
def graph(tmp_path_factory, ros_env):
    tmp = tmp_path_factory.mktemp("ros_prefer")
    # collisions at 200 (not the profile's 100): on this floor's roadmap the travel-time alternative is
    # then one that some priorities make the plan (at 100 none does: Prefer answers "impossible")
    procs = [start_node("planner_node", tmp / "planner.log", ros_env, "snap_tolerance:=0.75", "cost.collision:=200.0",
                        "alternatives.time_limit:=20.0", "roadmap.refine:=1"),  # floor()'s plain lattice
             start_node("explainer_node", tmp / "explainer.log", ros_env)]
    context = rclpy.context.Context()
    rclpy.init(context=context)
    client = Client(context)
    try:
        client.first_plan(CORNER)
        yield client
        assert [stop_node(p) for p in procs] == [0, 0]
    finally:
        kill(procs)
        client.close()


def prefer(c: Client, plan_id: int, alternative: int = 0, route=(), apply: bool = False, earlier: bool = False):
    cli = getattr(c, "_prefer", None) or c.node.create_client(Prefer, PREFER_SERVICE)
    c._prefer = cli
    return c.call(cli, Prefer.Request(plan_id=plan_id, alternative=alternative, route=list(route), apply=apply,
                                         earlier=earlier))


def planner_prices(c: Client) -> dict[str, float]:
    cli = getattr(c, "_get", None) or c.node.create_client(GetParameters, "/planner/get_parameters")
    c._get = cli
    names = ["cost.travel_time", "cost.collision", "cost.intrusiveness"]
    values = c.call(cli, GetParameters.Request(names=names)).values
    return {n.split(".", 1)[1]: v.double_value for n, v in zip(names, values)}


def no_new_plan(c: Client, plan_id: int, seconds: float = 1.5) -> bool:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        c.executor.spin_once(timeout_sec=0.05)
    return c.last_plan_id == plan_id


def test_bad_requests_are_refused_with_the_reason_and_change_nothing(graph):
    c = graph
    answers: list[PreferAnswer] = []
    c.node.create_subscription(PreferAnswer, PREFER_ANSWERS_TOPIC, answers.append, 10)
    ex = c.explanations[-1]
    before = planner_prices(c)
    cases = [
        (dict(plan_id=ex.plan_id - 1, alternative=1, apply=True), f"plan {ex.plan_id - 1} is stale"),
        (dict(plan_id=ex.plan_id + 5, alternative=1, apply=True), f"unknown plan {ex.plan_id + 5}"),
        (dict(plan_id=ex.plan_id, alternative=len(ex.alternatives) + 1, apply=True), "is out of range"),
        (dict(plan_id=ex.plan_id, alternative=0, apply=True), "needs a route"),
        (dict(plan_id=ex.plan_id, route=["(0, 0)", "nowhere"], apply=True), "unknown location 'nowhere'"),
    ]
    refusals = []
    for kwargs, reason in cases:
        res = prefer(c, **kwargs)
        refusals.append(res.message)
        assert not res.success and not res.applied, kwargs
        assert reason in res.message, res.message
    assert planner_prices(c) == before
    assert no_new_plan(c, ex.plan_id)
    # every answer, refusals too, went out on the answers topic (and so into a recording)
    assert [a.message for a in answers][-len(cases):] == refusals
    assert len({a.query_id for a in answers}) == len(answers)  # each pairs with its recorded request


def test_asking_without_applying_says_what_would_change(graph):
    c = graph
    ex = c.explanations[-1]
    assert [a.improves for a in ex.alternatives] == ["travel_time"]
    before = planner_prices(c)
    res = prefer(c, ex.plan_id, alternative=1)
    assert res.success and res.status == "changed" and not res.applied, res.message
    new = dict(zip(res.qa_names, res.prices))
    assert dict(zip(res.qa_names, res.previous_prices)) == pytest.approx(before)
    assert new["travel_time"] == before["travel_time"]  # the reference price is kept
    # the faster plan is worse in something: at least one of those QAs must get cheaper
    worse = [q for q, v in qa(ex.alternatives[0].plan).items() if v > qa(ex.solution)[q] + 1e-9]
    assert worse and any(new[q] < before[q] for q in worse)
    assert res.distance > 0
    assert res.text.startswith("If you apply this, I will treat 1 ")
    assert " would be my plan" in res.text and res.text.endswith("Nothing has changed yet.")
    assert planner_prices(c) == before
    assert no_new_plan(c, ex.plan_id)


def test_applying_sets_the_planner_parameters_and_replans_to_the_chosen_plan(graph):
    c = graph
    ex = c.explanations[-1]
    wanted = qa(ex.alternatives[0].plan)
    res = prefer(c, ex.plan_id, alternative=1, apply=True)
    assert res.success and res.applied, res.message
    assert planner_prices(c) == pytest.approx(dict(zip(res.qa_names, res.prices)))
    after = c.next_explanation(ex.plan_id)
    assert qa(after.solution) == pytest.approx(wanted)
    # and the same choice again is now the plan itself: nothing to change
    moves = [s for s in after.solution.policy if s.action_type == "moveTo"]
    again = prefer(c, after.plan_id, route=[moves[0].location] + [s.target for s in moves], earlier=True)
    assert again.success and again.status == "unchanged", again.message
    # asked about earlier plans: the first plan of this run is not what these prices choose
    assert list(again.changed_plans) == [ex.plan_id]
    assert again.text.endswith(f"With these priorities my earlier plan {ex.plan_id} would change.")
