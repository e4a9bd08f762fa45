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


# --- check-preference on a patrol solved on the round graph (navigation/rounds.py) -------------

ROBOT_PRICES = {"travel_time": {"cost": 1, "per": 1}, "collision": {"cost": 10, "per": 0.1},
                "intrusiveness": {"cost": 11, "per": 1}}
# collisions free, so the fastest round is best for this user, whatever it passes
USER_PRICES = {"travel_time": {"cost": 1, "per": 1}, "collision": {"cost": 0, "per": 0.1},
               "intrusiveness": {"cost": 0.1, "per": 1}}


def patrol_files(tmp_path, side: int):
    """A side x side grid floor (random areas, densities and corridor lengths) in the compact
    layout, a patrol between two far corners on it, and a user profile."""
    import numpy as np
    import yaml

    from explainable_nav.navigation.formats import dump_yaml_map
    from explainable_nav.navigation.map import NavMap

    rng = np.random.default_rng(5)
    idx = np.arange(side * side).reshape(side, side)
    a = np.r_[idx[:, :-1].ravel(), idx[:-1, :].ravel()]
    b = np.r_[idx[:, 1:].ravel(), idx[1:, :].ravel()]
    rows, cols = np.divmod(np.arange(side * side), side)
    nav = NavMap.from_arrays([f"l{r}_{c}" for r, c in zip(rows, cols)], cols * 2.0, rows * 2.0,
                             rng.choice([0, 0, 1, 2], size=side * side), a, b,
                             rng.uniform(2.0, 3.0, size=a.size), rng.choice([0, 0, 1, 2], size=a.size), name="grid")
    (tmp_path / "map.yaml").write_text(dump_yaml_map(nav))
    far = f"l{side - 1}_{side - 1}"
    (tmp_path / "patrol.yaml").write_text(yaml.safe_dump(
        {"mission": "patrol", "map": "map.yaml", "waypoints": ["l0_0", far], "profile": {"prices": ROBOT_PRICES}}))
    (tmp_path / "user.yaml").write_text(yaml.safe_dump({"prices": USER_PRICES}))
    return tmp_path / "patrol.yaml", tmp_path / "user.yaml"


def cheapest_round(problem) -> float:
    """The cheapest round's cost by networkx's Dijkstra on the round graph's states (a move's
    cheapest row per pair of states), from the round's start to its end: no engine solver."""
    import networkx as nx
    import numpy as np

    paths = problem.rounds.paths
    cost = paths.cost()
    g = nx.DiGraph()
    for r in range(paths.n_rows):
        s, t = int(paths.sa_state[r]), int(paths.P.indices[paths.P.indptr[r]])
        if not g.has_edge(s, t) or g[s][t]["weight"] > cost[r]:
            g.add_edge(s, t, weight=float(cost[r]))
    start = int(np.argmax(paths.initial))
    d = nx.single_source_dijkstra_path_length(g, start)
    return min(d[int(t)] for t in np.flatnonzero(paths.goal) if int(t) in d)


def test_check_preference_on_a_round_graph_patrol_answers_with_the_cheapest_round(tmp_path, capsys):
    from explainable_nav.navigation.mission import load_profile
    from explainable_nav.navigation.preference import user_problem

    mission_file, user_file = patrol_files(tmp_path, 60)  # 3,600 locations: past the clocked model's 20,000 states
    code = main(["check-preference", "--mission", str(mission_file), "--profile", str(user_file), "--json"])
    out, _ = capsys.readouterr()
    assert code == 0
    data = json.loads(out)
    m, nav = load_mission_and_map(mission_file)
    robot = build(nav, m)
    assert robot.rounds is not None and robot.mission.is_patrol
    user = user_problem(robot, load_profile(str(user_file)))
    assert user.rounds is not None
    best = cheapest_round(user)  # per round, under the user's prices
    assert data["best"]["cost"] == pytest.approx(best, rel=1e-9)
    # the robot's plan is its own cheapest round; under the user's prices it costs no less than the best
    assert data["robot"]["cost"] >= best - 1e-9
    assert data["score"] == pytest.approx(best / data["robot"]["cost"], rel=1e-12)
    assert data["aligned"] == (abs(data["robot"]["cost"] - best) <= 1e-5)
    assert not data["aligned"], "collisions free: a faster round is best for this user"
    assert data["gain"]["cost"] == pytest.approx(data["robot"]["cost"] - best, rel=1e-9)
    code = main(["check-preference", "--mission", str(mission_file), "--profile", str(user_file)])
    out, _ = capsys.readouterr()
    assert code == 0 and out.startswith("Not aligned: the robot's plan costs you $") and " per patrol round" in out


def test_check_preference_on_the_round_graph_agrees_with_the_clocked_model():
    from explainable_nav.navigation.builder import default_round_steps
    from explainable_nav.navigation.map import Area, Corridor, Density, Location, NavMap
    from explainable_nav.navigation.mission import Mission
    from explainable_nav.navigation.preference import check_preference
    from explainable_nav.navigation.profiles import Price, PriceProfile

    import numpy as np
    rng = np.random.default_rng(3)
    locs = [Location(f"c{i}_{j}", float(i), float(j), list(Area)[rng.integers(3)]) for i in range(4) for j in range(4)]
    cors = [Corridor(f"c{i}_{j}", f"c{i + di}_{j + dj}", float(rng.choice([1.0, 1.5, 2.0])), list(Density)[rng.integers(3)])
            for i in range(4) for j in range(4) for di, dj in ((1, 0), (0, 1)) if i + di < 4 and j + dj < 4]
    nav = NavMap.build(locs, cors)
    wps = ("c0_0", "c3_0", "c2_3")
    robot = PriceProfile({"travel_time": Price(1), "collision": Price(10, 0.1), "intrusiveness": Price(11)})
    mission = Mission("patrol", robot, wps[0], waypoints=wps, max_steps_per_round=default_round_steps(nav, wps))
    for user in (robot, PriceProfile({"travel_time": Price(1), "collision": Price(0, 0.1), "intrusiveness": Price(0.1)})):
        clock = check_preference(build(nav, mission, patrol_model="clock"), user)
        rounds = check_preference(build(nav, mission, patrol_model="rounds"), user)
        assert rounds.user.rounds is not None and clock.user.rounds is None
        assert rounds.aligned == clock.aligned and rounds.score == pytest.approx(clock.score, rel=1e-9)
        for a, b in ((rounds.robot, clock.robot), (rounds.best, clock.best)):
            assert rounds.user.cost(a) == pytest.approx(clock.user.cost(b), rel=1e-9)
        assert rounds.gain == pytest.approx(clock.gain, rel=1e-9, abs=1e-9)
    assert not rounds.aligned  # the last user's best round differs
