"""`explainable-nav prefer` offline: the new weights make the chosen alternative the robot's plan."""

from __future__ import annotations

import json

import pytest

from explainable_nav.cli import main
from explainable_nav.core.solve import optimal_plan
from explainable_nav.navigation.builder import build
from explainable_nav.navigation.correction import choose, route_policy
from explainable_nav.navigation.domain import DomainConstants
from explainable_nav.navigation.explanation import contrast_for
from explainable_nav.navigation.mission import load_mission_and_map
from explainable_nav.navigation.policy_io import plan_steps
from explainable_nav.errors import PreferenceError
from nav_helpers import XPLANNING, needs_shared


def run(capsys, *args: str) -> tuple[int, str, str]:
    code = main(["prefer", *args])
    out, err = capsys.readouterr()
    return code, out, err


def default_problem():
    mission, nav = load_mission_and_map(None)
    return build(nav, mission, DomainConstants.load(None))


def test_json_weights_make_the_chosen_alternative_the_plan(capsys):
    code, out, _ = run(capsys, "--choose", "intrusiveness", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["status"] == "changed" and data["planner_agrees"]
    assert data["weights"][data["reference"]] == data["previous"][data["reference"]]
    problem = default_problem()
    wanted = choose(contrast_for(problem), "intrusiveness")
    assert data["chosen"]["policy"] == plan_steps(problem.mdp, wanted.policy)
    new = optimal_plan(problem.mdp, data["weights"])
    assert new.policy.same_as(problem.mdp, wanted.policy)
    assert data["text"].startswith("From now on I will treat ")
    for q, w in data["weights"].items():
        assert data["prices"][q] == pytest.approx(w / problem.mdp.qa(q).scale)


def test_by_number_and_text_output(capsys):
    code, out, _ = run(capsys, "--choose", "1")  # the default mission's first alternative: faster, riskier
    assert code == 0
    text, weights = out.strip().splitlines()
    assert text.startswith("From now on I will treat 1 expected collision as worth ")
    assert text.endswith("(it was 100 seconds); with these priorities the route you chose is my plan.")
    assert weights.startswith("weights: travel_time 28.5714 -> 28.5714, collision 100 -> ")
    assert weights.endswith(", intrusiveness 33 -> 33 (travel_time kept; relative change 0.6429)")


@needs_shared
def test_an_alternative_no_weighting_prefers_exits_1_and_names_the_plan_that_beats_it(capsys):
    # study mission 9: its one alternative (4 s faster, 2 points more intrusive) is Pareto-optimal
    # but optimal for no weighting (also checked on a grid of 2,304 weightings while writing this)
    mission = XPLANNING / "study" / "question-mission9" / "mission9.json"
    code, out, _ = run(capsys, "--mission", str(mission), "--choose", "1", "--json")
    data = json.loads(out)
    assert code == 1 and data["status"] == "impossible" and not data["dominated"]
    assert data["weights"] == data["previous"] and data["blocker"] is not None
    # why, in the explanation's terms: whoever prefers it for its shorter travel time prefers another
    # route still, named by where it leaves the chosen one; and that route can be the plan
    assert data["text"].startswith("No priorities make the route you chose my plan: any priorities that make "
                                   "you prefer its lower expected travel time also prefer the route that leaves "
                                   "yours after ")
    assert "8 seconds less travel time, 1 more point of intrusiveness" in data["text"]
    assert "I can make that route my plan (152 seconds of travel time" in data["text"]
    assert data["strengths"] == ["travel_time"] and len(data["rivals"]) == 1
    assert data["nearest"]["policy"] == data["rivals"][0]["policy"]
    assert data["blocker"]["policy"] != data["chosen"]["policy"]
    # the blocker is at least as cheap as the chosen plan where that one comes closest
    from explainable_nav.core.inverse.infer import infer_weights
    from explainable_nav.core.policy import evaluate
    from explainable_nav.navigation.formats import load_map
    from explainable_nav.navigation.mission import load_mission
    m = load_mission(mission)
    problem = build(load_map(m.map_path), m)
    corr = infer_weights(problem.mdp, choose(contrast_for(problem), 1).policy)
    at = problem.mdp.weight_vector(corr.closest)
    assert evaluate(problem.mdp, corr.blocker.policy, at).cost <= evaluate(problem.mdp, corr.plan.policy, at).cost


def test_a_bad_choice_is_one_line_naming_the_valid_ones(capsys):
    code, out, err = run(capsys, "--choose", "9")
    assert code == 2 and out == ""
    assert err.strip().count("\n") == 0
    assert "--choose: alternative 9 does not exist; give 1.." in err
    code, _, err = run(capsys, "--choose", "speed")
    assert code == 2 and "no alternative improves 'speed'" in err


def test_a_route_names_the_cheapest_plan_along_it():
    problem = default_problem()
    alt = choose(contrast_for(problem), 1)
    steps = [s for s in plan_steps(problem.mdp, alt.policy) if s["action"] == "moveTo"]
    route = [steps[0]["location"], *(s["target"] for s in steps)]
    got = route_policy(problem.mdp, route)
    got_steps = [s for s in plan_steps(problem.mdp, got) if s["action"] == "moveTo"]
    assert [got_steps[0]["location"], *(s["target"] for s in got_steps)] == route
    with pytest.raises(PreferenceError, match="route: unknown location 'nowhere'"):
        route_policy(problem.mdp, [route[0], "nowhere"])
    with pytest.raises(PreferenceError, match="is not a way from the start to the goal"):
        route_policy(problem.mdp, route[:-1])


def test_a_route_instead_of_an_alternative(capsys):
    problem = default_problem()
    alt = choose(contrast_for(problem), "intrusiveness")
    moves = [s for s in plan_steps(problem.mdp, alt.policy) if s["action"] == "moveTo"]
    route = ",".join([moves[0]["location"], *(s["target"] for s in moves)])
    code, out, _ = run(capsys, "--route", route, "--json")
    assert code == 0
    data = json.loads(out)
    assert data["chosen"]["policy"] == plan_steps(problem.mdp, alt.policy)
    assert data["status"] == "changed" and data["planner_agrees"]
    code, out, err = run(capsys, "--route", moves[0]["location"] + ",nowhere")
    assert code == 2 and "--route: unknown location 'nowhere'" in err
