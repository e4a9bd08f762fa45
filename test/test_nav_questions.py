"""The questions beyond the paper's (issue 25): "why not through X / avoiding Y / this route?"
and "what are my options?", checked against brute force over every simple route of the
model's state graph on small random maps, and on the study floor by hand."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from explainable_nav.core.model import Criterion
from explainable_nav.core.pareto import FrontError, pareto_front
from explainable_nav.core.restrict import RestrictionError, via_product, without_rows
from explainable_nav.core.solve import optimal_plan
from explainable_nav.navigation.builder import build
from explainable_nav.navigation.explanation import contrast_for
from explainable_nav.navigation.mission import Mission, load_mission_and_map
from explainable_nav.navigation.map import Area, Corridor, Density, Location, NavMap
from explainable_nav.navigation.profiles import Price, PriceProfile
from explainable_nav.navigation.questions import (Question, QuestionError, answer_json, answer_text, ask,
                                                  matching_options, options)

PROFILE = PriceProfile({"travel_time": Price(1), "collision": Price(10, 0.1), "intrusiveness": Price(11)})


def random_map(n: int, seed: int) -> NavMap:
    rng = np.random.default_rng(seed)
    locs = [Location(f"L{i}", float(rng.uniform(0, 30)), float(rng.uniform(0, 30)),
                     list(Area)[int(rng.integers(3))]) for i in range(n)]
    pairs = {(i, i + 1) for i in range(n - 1)} | {tuple(sorted(rng.choice(n, 2, replace=False))) for _ in range(n)}
    cors = [Corridor(f"L{a}", f"L{b}", float(rng.uniform(1, 10)), list(Density)[int(rng.integers(3))])
            for a, b in sorted(pairs)]
    return NavMap.build(locs, cors)


def simple_routes(mdp, via=()):
    """Every path from the start to a goal that is simple in (state, places of ``via`` passed so
    far): a plan asked to pass a dead end goes there and comes back. (rows, QA sums, cost), by
    depth-first search over the model's rows alone (no solver)."""
    start = int(np.flatnonzero(mdp.initial > 0)[0])
    cost = mdp.cost()
    succ = mdp.P.indices.tolist()  # one successor per row: the moves are deterministic
    assert len(succ) == mdp.n_rows
    locs = [s.attrs["location"] for s in mdp.states]
    out = []

    def passed(s, b):
        return b | frozenset(v for v in via if v == locs[s])

    def walk(s, b, seen, rows):
        if mdp.goal[s]:
            out.append((tuple(rows), mdp.qa_values[list(rows)].sum(axis=0), float(cost[list(rows)].sum())))
            return
        for r in mdp.rows(s):
            t = succ[r]
            nb = passed(t, b)
            if (t, nb) not in seen:
                walk(t, nb, seen | {(t, nb)}, rows + [r])

    b0 = passed(start, frozenset())
    walk(start, b0, {(start, b0)}, [])
    return out


def product_dijkstra(mdp, q: Question) -> float | None:
    """The cheapest start-to-goal walk that passes every place of ``q.via`` and enters none of
    ``q.avoid`` (locations): networkx's Dijkstra over (state, places passed), built here from the
    model's rows alone."""
    import networkx as nx

    locs = [s.attrs["location"] for s in mdp.states]
    succ = mdp.P.indices.tolist()
    cost = mdp.cost()
    via, avoid = frozenset(q.via), frozenset(q.avoid)
    start = int(np.flatnonzero(mdp.initial > 0)[0])
    if locs[start] in avoid:
        return None
    G = nx.DiGraph()
    b0 = frozenset([locs[start]]) & via
    todo, seen = [(start, b0)], {(start, b0)}
    while todo:
        s, b = todo.pop()
        for r in mdp.rows(s):
            t = succ[r]
            if locs[t] in avoid:
                continue
            nb = b | (frozenset([locs[t]]) & via)
            w = float(cost[r])
            if not G.has_edge((s, b), (t, nb)) or G[(s, b)][(t, nb)]["weight"] > w:
                G.add_edge((s, b), (t, nb), weight=w)
            if (t, nb) not in seen and not mdp.goal[t]:
                seen.add((t, nb))
                todo.append((t, nb))
    goals = [v for v in G if mdp.goal[v[0]] and v[1] == via]
    if not goals or (start, b0) not in G:
        return None
    dist = nx.single_source_dijkstra_path_length(G, (start, b0))
    reached = [dist[g] for g in goals if g in dist]
    return min(reached) if reached else None


def route_locations(mdp, rows):
    start = int(np.flatnonzero(mdp.initial > 0)[0])
    locs = [mdp.states[start].attrs["location"]]
    succ = mdp.P.indices  # one successor per row (deterministic moves)
    for r in rows:
        loc = mdp.states[int(succ[r])].attrs["location"]
        if loc != locs[-1]:
            locs.append(loc)
    return locs


def satisfies(mdp, rows, q: Question, nav: NavMap) -> bool:
    locs = route_locations(mdp, rows)
    for name in q.avoid:
        if "-" in name and name not in nav.graph:
            a, b = name.split("-")
            if any({x, y} == {a, b} for x, y in zip(locs, locs[1:])):
                return False
        elif name in locs:
            return False
    if any(v not in locs for v in q.via):
        return False
    return not q.route or tuple(locs) == q.route


def problems():
    for seed in range(8):
        nav = random_map(6 + seed % 3, seed)
        yield seed, nav, build(nav, Mission("goal", PROFILE, "L0", f"L{5 + seed % 3}"))


QUESTIONS = [Question(via=("L2",)), Question(via=("L1", "L3")), Question(avoid=("L1",)), Question(avoid=("L2", "L4")),
             Question(via=("L4",), avoid=("L1",)), Question(avoid=("L0-L1",))]


@pytest.mark.parametrize("seed,nav,problem", list(problems()), ids=lambda x: str(x) if isinstance(x, int) else "")
def test_restricted_optimum_equals_brute_force_over_routes(seed, nav, problem) -> None:
    routes = simple_routes(problem.mdp)
    best_all = min(c for _, _, c in routes)
    assert optimal_plan(problem.mdp).cost == pytest.approx(best_all, rel=1e-9)
    for q in QUESTIONS:
        if any(p not in nav.graph for p in q.via + q.avoid if "-" not in p):
            continue
        if any("-" in p and not nav.graph.has_edge(*p.split("-")) for p in q.avoid):
            continue
        if q.via:  # paths may come back through a place once more is passed: a Dijkstra, not every path
            best = product_dijkstra(problem.mdp, q)
            ok = [] if best is None else [best]
        else:
            ok = [c for rows, _, c in routes if satisfies(problem.mdp, rows, q, nav)]
        a = ask(problem, q)
        if not ok:
            assert a.status == "impossible", (seed, q)
            assert a.reason
            continue
        assert a.status in ("answered", "already"), (seed, q, a.reason)
        got = a.plan.cost if a.status == "answered" else a.solution.cost
        assert got == pytest.approx(min(ok), rel=1e-9, abs=1e-12), (seed, q)
        assert got >= best_all - 1e-9
        if a.status == "answered":
            # the answer's own route does what was asked, and its figures are the sums along it
            path = [int(a.plan.policy.rows[s]) for s in _walk(a.problem.mdp, a.plan.policy.rows)]
            locs = route_locations(a.problem.mdp, path)
            assert all(v in locs for v in q.via)
            assert not any(v in locs for v in q.avoid if "-" not in v)
            sums = a.problem.mdp.qa_values[path].sum(axis=0)
            for i, name in enumerate(problem.mdp.qa_names):
                assert a.plan.qa[name] == pytest.approx(sums[i], rel=1e-9, abs=1e-12)


def _walk(mdp, rows):
    s = int(np.flatnonzero(mdp.initial > 0)[0])
    out = []
    while not mdp.goal[s]:
        out.append(s)
        s = int(mdp.P.indices[int(rows[s])])
    return out


def non_dominated(vectors):
    keep = []
    for i, v in enumerate(vectors):
        if not any(np.all(w <= v + 1e-9) and np.any(w < v - 1e-9) for j, w in enumerate(vectors) if j != i):
            keep.append(tuple(np.round(v, 9)))
    return set(keep)


@pytest.mark.parametrize("seed,nav,problem", list(problems()), ids=lambda x: str(x) if isinstance(x, int) else "")
def test_front_is_the_brute_force_front_and_holds_the_plan_and_alternatives(seed, nav, problem) -> None:
    routes = simple_routes(problem.mdp)
    want = non_dominated([v for _, v, _ in routes])
    front = pareto_front(problem.mdp)
    got = {tuple(np.round(p.values, 9)) for p in front}
    assert got == want
    assert len(front) == len(got)  # one route per point
    opts = options(problem, max_points=None)
    assert sum(o.is_plan for o in opts) == 1
    contrast = contrast_for(problem)
    for o in matching_options(problem, opts, [contrast.solution] + [a.plan for a in contrast.alternatives]):
        assert o is not None  # the plan and each alternative are points of the front
    for o in opts:  # each option's figures are those of its own route
        assert o.values == pytest.approx(problem.values(o.plan)[0])


def test_front_stops_at_max_points_and_refuses_a_patrol() -> None:
    mission, nav = load_mission_and_map("config/missions/hurry.yaml")
    problem = build(nav, mission)
    assert len(pareto_front(problem.mdp, max_points=3)) <= 3
    mission, nav = load_mission_and_map("config/missions/patrol.yaml")
    with pytest.raises(FrontError, match="patrol"):
        pareto_front(build(nav, mission).mdp)
    with pytest.raises(FrontError, match="partial routes"):
        pareto_front(problem.mdp, label_cap=5)


# --- the study floor, by hand -------------------------------------------------------------------

@pytest.fixture(scope="module")
def hurry():
    mission, nav = load_mission_and_map("config/missions/hurry.yaml")
    return build(nav, mission)


def test_study_floor_via_h3_is_the_papers_intrusiveness_alternative(hurry) -> None:
    # The README's intrusiveness alternative goes h2 => h3 => h4 => s2: asking for h3 gives it back.
    a = ask(hurry, Question(via=("h3",)))
    assert a.status == "answered"
    assert a.route == "elevator => meeting_a => n1 => h2 => h3 => h4 => s2 => lab"
    assert set(a.gains) == {"intrusiveness"} and set(a.losses) == {"collision"}
    text = answer_text(hurry, a)
    assert text.startswith("Going through h3 (elevator => meeting_a")
    assert "reduce the expected intrusiveness penalty by 1" in text
    assert "increase the expected number of collisions by 0.4" in text
    assert "I decided not to do that because the decrease in the expected intrusiveness penalty" in text


def test_study_floor_already_impossible_and_which_part(hurry) -> None:
    assert ask(hurry, Question(via=("copy_room",))).status == "already"
    assert answer_text(hurry, ask(hurry, Question(avoid=("private",)))).startswith("My plan already avoids private")
    a = ask(hurry, Question(avoid=("lab",)))
    assert a.status == "impossible" and answer_text(hurry, a) == "I cannot avoid lab: lab is my goal."
    # s2 and s3 are the only ways into the lab: avoiding both cuts the goal off
    a = ask(hurry, Question(avoid=("s2", "s3")))
    assert a.status == "impossible"
    assert a.reason == "avoiding s2 and s3 leaves no way to lab"
    a = ask(hurry, Question(via=("h3",), avoid=("h2", "h4")))
    assert a.status in ("answered", "impossible")
    with pytest.raises(QuestionError, match="unknown place 'nowhere'"):
        ask(hurry, Question(via=("nowhere",)))
    with pytest.raises(QuestionError, match="no corridor between 'lobby' and 'lab'"):
        ask(hurry, Question(avoid=("lobby-lab",)))
    a = ask(hurry, Question(route=("elevator", "lab")))
    assert a.status == "impossible" and "no corridor between elevator and lab" in a.reason
    with pytest.raises(QuestionError, match="name a place"):
        Question()


def test_study_floor_route_question_and_json(hurry) -> None:
    route = ("elevator", "lobby", "reception", "h1", "h2", "s1", "copy_room", "s2", "lab")
    a = ask(hurry, Question(route=route))
    assert a.status == "answered"
    assert [s for s in a.route.replace("->", "=>").split(" => ")] == list(route)
    d = answer_json(hurry, a)
    assert d["status"] == "answered" and d["question"]["route"] == list(route)
    json.dumps(d, allow_nan=False)
    # the figures in the JSON are the plan's, and the gains/losses their differences
    for q, v in d["losses"].items():
        assert d["plan"]["qa"][q] - d["solution"]["qa"][q] == pytest.approx(v)
    assert d["extra_cost"] == pytest.approx(d["plan"]["cost"] - d["solution"]["cost"])
    assert d["extra_cost"] >= 0


def test_patrol_avoid_is_answered_per_round_and_via_is_refused() -> None:
    mission, nav = load_mission_and_map("config/missions/patrol.yaml")
    problem = build(nav, mission)
    a = ask(problem, Question(avoid=("h4",)))
    assert a.status == "answered" and problem.mdp.criterion is Criterion.AVERAGE
    assert "h4" not in a.route.replace("->", "=>").split(" => ")
    assert "per patrol round" in answer_text(problem, a)
    # the restricted patrol's cost per round is at least the plan's (the plan is optimal)
    assert a.extra_cost >= -1e-9
    assert ask(problem, Question(avoid=("h2",))).status == "impossible"  # the start
    not_on = next(v for v in nav.ids if v not in a.route and v not in mission.waypoints)
    with pytest.raises(RestrictionError, match="patrol"):
        ask(problem, Question(via=(not_on,)))


def test_without_rows_drops_states_left_without_a_way_on() -> None:
    mission, nav = load_mission_and_map("config/missions/hurry.yaml")
    mdp = build(nav, mission).mdp
    to = np.array([a.attrs.get("target") for a in mdp.actions], dtype=object)
    sub = without_rows(mdp, to == "lab")
    assert sub is not None
    assert not any(s.attrs["location"] == "lab" for s in sub.states if not sub.goal[sub.state_index(s.name)])
    assert sub.n_rows < mdp.n_rows
    # every remaining non-goal state keeps a row
    assert np.all((np.diff(sub.sa_start) > 0) | sub.goal)


def test_via_product_limits_and_names() -> None:
    mission, nav = load_mission_and_map("config/missions/hurry.yaml")
    mdp = build(nav, mission).mdp
    loc = np.array([s.attrs["location"] for s in mdp.states], dtype=object)
    with pytest.raises(RestrictionError, match="at most 4"):
        via_product(mdp, [loc == x for x in ("h1", "h2", "h3", "h4", "h5")])
    prod = via_product(mdp, [loc == "h3"])
    assert all("|" in s.name for s in prod.states)
    assert math.isclose(optimal_plan(prod).qa["travel_time"], ask(build(nav, mission), Question(via=("h3",))).plan.qa["travel_time"])


def test_cli_why_not_and_options(tmp_path, capsys) -> None:
    from explainable_nav.cli import main

    def run(*a):
        code = main(list(a))
        out = capsys.readouterr()
        return code, out.out, out.err

    code, out, _ = run("why-not", "--mission", "config/missions/hurry.yaml", "--via", "h3", "--json")
    assert code == 0 and json.loads(out)["status"] == "answered"
    code, out, _ = run("why-not", "--mission", "config/missions/hurry.yaml", "--avoid", "s2,s3")
    assert code == 1 and out.startswith("I cannot avoid s2 and s3: avoiding s2 and s3 leaves no way")
    code, _, err = run("why-not", "--mission", "config/missions/hurry.yaml", "--via", "nowhere")
    assert code == 2 and err.count("\n") == 1 and "unknown place 'nowhere'" in err
    svg = tmp_path / "front.svg"
    code, out, _ = run("options", "--mission", "config/missions/hurry.yaml", "--out", str(svg), "--json")
    assert code == 0
    d = json.loads(out)
    assert sum(p["is_plan"] for p in d["points"]) == 1 and len(d["points"]) >= 3
    text = svg.read_text()
    assert "<svg" in text and "my plan" in text and "an alternative I explain" in text
    code, out, _ = run("options", "--mission", "config/missions/hurry.yaml")
    assert code == 0 and out.count("<- my plan") == 1
    code, _, err = run("options", "--mission", "config/missions/hurry.yaml", "--qa", "travel_time")
    assert code == 2 and "name two different QAs" in err


def test_a_region_of_a_regions_file_is_a_place(tmp_path, hurry, capsys) -> None:
    from explainable_nav.cli import main
    from explainable_nav.navigation.questions import region_locations
    from explainable_nav.navigation.regions import load_regions

    f = tmp_path / "regions.yaml"
    f.write_text("regions:\n  - {name: middle corridor, polygon: [[13, 8], [22, 8], [22, 12], [13, 12]]}\n")
    places = region_locations(hurry.nav, load_regions(f))
    assert places == {"middle corridor": ["h3", "h4"]}
    a = ask(hurry, Question(via=("middle corridor",)), places)
    # passing the region is passing any one of its locations: the cheaper of the two questions
    one_by_one = [ask(hurry, Question(via=(v,))) for v in ("h3", "h4")]
    assert a.status == "answered"
    assert a.extra_cost == pytest.approx(min(b.extra_cost for b in one_by_one))
    assert main(["why-not", "--mission", "config/missions/hurry.yaml", "--regions", str(f),
                 "--via", "middle corridor"]) == 0
    assert capsys.readouterr().out.startswith("Going through middle corridor (elevator => ")
