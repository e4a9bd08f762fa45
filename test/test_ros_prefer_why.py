"""The Prefer service's typed "no" (issue 27): the planner's half of the service, in-process on the
hand-made floor of test_nav_prefer_exact (three ways to the goal; the middle one is optimal for no
weighting). The answer carries the chosen plan's strengths, the plan beating it and the nearest
plan that can be chosen, with values and prices, the same as the CLI's JSON says."""

from __future__ import annotations

import pytest

from explainable_nav.core.policy import evaluate
from explainable_nav.core.results import Plan
from explainable_nav.core.solve import optimal_plan
from explainable_nav.navigation.builder import build
from explainable_nav.navigation.correction import correct, route_policy
from explainable_nav.navigation.explanation import contrast_for
from explainable_nav.navigation.mission import Mission
from explainable_nav.ros.planning import Solved
from explainable_nav.ros.prefer import ANSWER_FIELDS, answer
from explainable_nav_msgs.msg import PreferAnswer
from explainable_nav_msgs.srv import Prefer
from test_nav_prefer_exact import PROFILE, three_ways


def test_an_impossible_choice_is_answered_in_typed_fields():
    problem = build(three_ways(), Mission("goal", PROFILE, "start", "goal"))
    solved = Solved(7, problem, contrast_for(problem), 0.0)
    res = answer(solved, Prefer.Request(plan_id=7, route=["start", "lab", "goal"]), Prefer.Response())
    assert res.success and res.status == "impossible", res.message
    names = list(res.qa_names)
    assert not res.dominated and list(res.strengths) == ["intrusiveness"]
    assert list(res.rivals) == ["the route that leaves yours after start and rejoins it at goal, "
                                "through hall instead of lab"]
    hall = route_policy(problem.mdp, ["start", "hall", "goal"])
    want, _ = problem.values(optimal_plan(problem.mdp, {"intrusiveness": 100.0}))  # the hall, by the planner
    assert list(res.rival_values) == pytest.approx([want[q] for q in names])
    assert res.nearest == res.rivals[0] and list(res.nearest_values) == pytest.approx(list(res.rival_values))
    # the nearest prices make the hall the planner's plan (prices are weight / scale)
    weights = {q: p * problem.mdp.qa(q).scale for q, p in zip(names, res.nearest_prices)}
    assert optimal_plan(problem.mdp, weights).policy.same_as(problem.mdp, hall)
    assert res.text == correct(problem, route_policy(problem.mdp, ["start", "lab", "goal"])).text
    # and the recorded answer message has every field of the response
    assert set(ANSWER_FIELDS) <= set(PreferAnswer.get_fields_and_field_types())


def test_a_possible_choice_leaves_the_why_fields_empty():
    problem = build(three_ways(), Mission("goal", PROFILE, "start", "goal"))
    solved = Solved(1, problem, contrast_for(problem), 0.0)
    res = answer(solved, Prefer.Request(plan_id=1, route=["start", "hall", "goal"]), Prefer.Response())
    assert res.success and res.status == "changed", res.message
    assert (list(res.strengths), list(res.rivals), res.nearest, list(res.nearest_prices)) == ([], [], "", [])


def test_on_a_map_told_by_positions_the_typed_rival_is_the_detour_in_words():
    from test_nav_prefer_exact import long_ways

    nav, ways = long_ways()
    problem = build(nav, Mission("goal", PROFILE, ways["s"][0], ways["s"][-1]))
    solved = Solved(3, problem, contrast_for(problem), 0.0)
    res = answer(solved, Prefer.Request(plan_id=3, route=ways["s"]), Prefer.Response())
    assert res.success and res.status == "impossible", res.message
    assert len(res.rivals) == 1 and res.rivals[0].startswith("the route that leaves yours at (0, 0), keeps about ")
    assert res.rivals[0].endswith("rejoins it at (20, 0)") and "(4, 15)" not in res.rivals[0]
    hall = route_policy(problem.mdp, ways["h"])
    want, _ = problem.values(Plan(hall, evaluate(problem.mdp, hall)))
    assert list(res.rival_values) == pytest.approx([want[q] for q in res.qa_names])
    assert res.text == correct(problem, route_policy(problem.mdp, ways["s"])).text
