"""`prefer` on navigation maps, checked against plans enumerated without the planner (issue 27).

On small random grid floors every plan is enumerated as a simple path of the MDP's state graph
(networkx, no solver); its QA totals and offset are summed along the path, so its cost under any
weights is a dot product. For each alternative of the explanation: a "changed" answer makes the
chosen plan the unique cheapest of all enumerated plans under the returned weights, and no weights
on a fine grid closer to the mission's do; an "impossible" one leaves it never the cheapest on that
grid, and its rival beats it at every grid weighting under which it beats the robot's plan.
On a hand-made floor with three ways to the goal, the middle one (a dent of the trade-off curve)
gets the "no" that names the plan beating it and offers the nearest one that can be chosen.
"""

from __future__ import annotations

import itertools

import networkx as nx
import numpy as np
import pytest

from explainable_nav.core.inverse.infer import relative_distance
from explainable_nav.core.solve import optimal_plan
from explainable_nav.navigation.builder import build
from explainable_nav.navigation.correction import _legs, choose, correct, correction_json, route_policy
from explainable_nav.navigation.explanation import contrast_for
from explainable_nav.navigation.mission import Mission
from explainable_nav.navigation.map import Area, Corridor, Density, Location, NavMap
from explainable_nav.navigation.policy_io import plan_steps
from explainable_nav.navigation.profiles import Price, PriceProfile

PROFILE = PriceProfile({"travel_time": Price(1), "collision": Price(1, 0.1), "intrusiveness": Price(1)})
FACTORS = [0.0, *(2.0 ** (j / 4) for j in range(-16, 17))]


def grid_floor(side: int, seed: int) -> NavMap:
    rng = np.random.default_rng(seed)
    areas, dens = list(Area), list(Density)
    locs = [Location(f"l{r}_{c}", 2.0 * c, 2.0 * r, areas[rng.choice([0, 0, 1, 2])])
            for r in range(side) for c in range(side)]
    cors = []
    for r, c in itertools.product(range(side), range(side)):
        for dr, dc in ((0, 1), (1, 0)):
            if r + dr < side and c + dc < side and (rng.random() < 0.85 or (r, c) == (0, 0)):
                cors.append(Corridor(f"l{r}_{c}", f"l{r + dr}_{c + dc}", 2.0, dens[rng.choice([0, 0, 1, 2])]))
    return NavMap.build(locs, cors)


def plan_vectors(mdp):
    """Every simple path from the start to a goal: (rows, QA totals / scale, offset total)."""
    g = nx.MultiDiGraph()
    for r in range(mdp.n_rows):
        for t in mdp.P[r].indices:
            g.add_edge(int(mdp.sa_state[r]), int(t), key=r)
    start = int(np.argmax(mdp.initial))
    out = []
    for goal in np.flatnonzero(mdp.goal):
        if goal not in g or start not in g:
            continue
        for path in nx.all_simple_edge_paths(g, start, int(goal)):
            rows = [k for _, _, k in path]
            out.append((frozenset(rows), mdp.qa_values[rows].sum(axis=0) / mdp.scales, float(mdp.offset[rows].sum())))
    return out


def path_rows(mdp, policy) -> frozenset:
    s, rows = int(np.argmax(mdp.initial)), []
    while not mdp.goal[s]:
        r = int(policy.rows[s])
        rows.append(r)
        s = int(mdp.P[r].indices[0])
    return frozenset(rows)


def costs(vectors, w):
    return np.array([e @ w + off for _, e, off in vectors])


def gap(vectors, mine, w):
    """Cheapest other plan's cost minus the chosen one's under w (> 0: uniquely cheapest)."""
    c = costs(vectors, w)
    own = [i for i, (rows, _, _) in enumerate(vectors) if rows == mine]
    assert len(own) == 1
    return np.delete(c, own[0]).min() - c[own[0]]


def grid_weights(w0, ref):
    free = [i for i in range(w0.size) if i != ref]
    for combo in itertools.product(FACTORS, repeat=len(free)):
        w = w0.copy()
        for i, f in zip(free, combo):
            w[i] = f * (w0[i] if w0[i] > 0 else w0[w0 > 0].min())
        yield w


@pytest.mark.parametrize("seed", range(6))
def test_each_alternative_on_a_small_floor_is_exact_against_every_plan(seed):
    nav = grid_floor(3, seed)
    problem = build(nav, Mission("goal", PROFILE, "l0_0", "l2_2"))
    mdp = problem.mdp
    vectors = plan_vectors(mdp)
    w0 = mdp.weight_vector(None)
    contrast = contrast_for(problem)
    for k in range(1, len(contrast.alternatives) + 1):
        pi = choose(contrast, k).policy
        mine = path_rows(mdp, pi)
        # the route words' walk is plan_steps' moves
        moves = [st for st in plan_steps(mdp, pi) if st["action"] == "moveTo"]
        assert [(a, b) for a, b, _ in _legs(mdp, pi)] == [(st["location"], st["target"]) for st in moves]
        c = correct(problem, pi).correction
        ref = mdp.qa_index(c.reference)
        if c.ok:
            w = mdp.weight_vector(c.weights)
            assert gap(vectors, mine, w) > 0  # the unique cheapest of every plan, without the planner
            assert optimal_plan(mdp, w).policy.same_as(mdp, pi) and c.planner_agrees
            for wg in grid_weights(w0, ref):  # nothing closer does it
                if relative_distance(w0, wg) < c.distance - 1e-4 * (1 + c.distance):
                    assert gap(vectors, mine, wg) <= 0, wg
        else:
            cur = path_rows(mdp, c.current.policy)
            for wg in grid_weights(w0, ref):
                assert gap(vectors, mine, wg) <= 1e-9
                cs = costs(vectors, wg)
                at = {rows: x for (rows, _, _), x in zip(vectors, cs)}
                if at[mine] < at[cur] and len(c.rivals) == 1:  # a weighting favouring the chosen plan
                    assert at[path_rows(mdp, c.rivals[0].policy)] <= at[mine] + 1e-9


def three_ways() -> NavMap:
    """Start to goal by a private room (short), a semi-private one (middle) or a public hall (long):
    times 20, 30 and 32 m of corridor, intrusiveness 3, 1 and 0. The middle way lies above the
    line from the short to the long one (at intrusiveness 1 that line is at 28 m): no weighting
    makes it the cheapest, though nothing beats it in both."""
    locs = [Location("start", 0, 0), Location("goal", 20, 0), Location("office", 10, 5, Area.PRIVATE),
            Location("lab", 10, 10, Area.SEMI_PRIVATE), Location("hall", 10, 15)]
    cors = [Corridor("start", "office", 10.0), Corridor("office", "goal", 10.0),
            Corridor("start", "lab", 15.0), Corridor("lab", "goal", 15.0),
            Corridor("start", "hall", 16.0), Corridor("hall", "goal", 16.0)]
    return NavMap.build(locs, cors)


def test_the_middle_way_gets_a_no_that_names_the_plan_beating_it_and_the_nearest_choice():
    problem = build(three_ways(), Mission("goal", PROFILE, "start", "goal"))
    mdp = problem.mdp
    pi = route_policy(mdp, ["start", "lab", "goal"])
    nc = correct(problem, pi)
    c = nc.correction
    assert c.status == "impossible" and not c.dominated
    assert c.current.policy.same_as(mdp, optimal_plan(mdp).policy)  # through the office
    assert c.strengths == ("intrusiveness",)
    hall = route_policy(mdp, ["start", "hall", "goal"])
    assert len(c.rivals) == 1 and c.rivals[0].policy.same_as(mdp, hall)
    assert nc.text.startswith(
        "No priorities make the route you chose my plan: any priorities that make you prefer its lower "
        "expected intrusiveness penalty also prefer the route that leaves yours after start and rejoins it "
        "at goal, through hall instead of lab, with 3 seconds more travel time, 1 fewer point of "
        "intrusiveness and as many expected collisions.")
    # the nearest plan that can be chosen is the hall, with its figures and the prices that choose it
    assert c.nearest.policy.same_as(mdp, hall)
    assert "I can make that route my plan (46 seconds of travel time, 0 expected collisions and 0 points " \
           "of intrusiveness) if I treat 1 point of intrusiveness as worth" in nc.text
    assert optimal_plan(mdp, c.nearest_weights).policy.same_as(mdp, hall)
    # independently: every plan enumerated, the chosen one is never the cheapest on the grid, and
    # wherever it beats the office route the hall beats it
    vectors = plan_vectors(mdp)
    mine, office, hall_rows = path_rows(mdp, pi), path_rows(mdp, c.current.policy), path_rows(mdp, hall)
    w0 = mdp.weight_vector(None)
    favoured = 0
    for w in grid_weights(w0, mdp.qa_index("travel_time")):
        at = {rows: x for (rows, _, _), x in zip(vectors, costs(vectors, w))}
        assert gap(vectors, mine, w) < 0
        if at[mine] < at[office]:
            favoured += 1
            assert at[hall_rows] < at[mine]
    assert favoured > 0


def twin_ways() -> NavMap:
    """Start to goal by two public rooms with the same corridors: two routes with the same totals."""
    locs = [Location("start", 0, 0), Location("goal", 20, 0), Location("left", 10, 5), Location("right", 10, -5)]
    cors = [Corridor("start", "left", 10.0), Corridor("left", "goal", 10.0),
            Corridor("start", "right", 10.0), Corridor("right", "goal", 10.0)]
    return NavMap.build(locs, cors)


def test_a_route_that_only_ties_with_the_plan_gets_a_no_that_says_it_ties():
    problem = build(twin_ways(), Mission("goal", PROFILE, "start", "goal"))
    mdp = problem.mdp
    mine = optimal_plan(mdp).policy
    via = "left" if route_policy(mdp, ["start", "right", "goal"]).same_as(mdp, mine) else "right"
    other = "right" if via == "left" else "left"
    pi = route_policy(mdp, ["start", via, "goal"])
    nc = correct(problem, pi)
    c = nc.correction
    assert c.status == "impossible" and c.tied and not c.dominated
    assert c.blocker.policy.same_as(mdp, mine)
    assert correction_json(problem, nc)["tied"] is True
    assert nc.text.startswith(f"No priorities make the route you chose my only plan: at best it ties with the route "
                              f"that leaves yours after start and rejoins it at goal, through {other} instead of "
                              f"{via}, which I would take instead.")
    # independently: the two routes cost the same at every grid weighting, so neither is ever the only optimum
    vectors = plan_vectors(mdp)
    a, b = path_rows(mdp, pi), path_rows(mdp, mine)
    for w in grid_weights(mdp.weight_vector(None), mdp.qa_index("travel_time")):
        at = {rows: x for (rows, _, _), x in zip(vectors, costs(vectors, w))}
        assert at[a] == pytest.approx(at[b], rel=1e-12) and gap(vectors, a, w) <= 1e-9


def long_ways() -> tuple[NavMap, dict[str, list[str]]]:
    """three_ways with each way a chain of four rooms, the locations named by their positions as on a
    lattice roadmap (whose routes are told by positions): the rival differs in more than three."""
    from explainable_nav.navigation.roadmap import location_id

    start, goal = location_id(0, 0), location_id(20, 0)
    locs, cors, ways = [Location(start, 0, 0), Location(goal, 20, 0)], [], {}
    for name, area, y, step in (("p", Area.PRIVATE, 5, 2.5), ("s", Area.SEMI_PRIVATE, 10, 3.75),
                                ("h", Area.PUBLIC, 15, 4.0)):
        ids = [location_id(4.0 * (i + 1), y) for i in range(4)]
        locs += [Location(n, 4.0 * (i + 1), y, area) for i, n in enumerate(ids)]
        ways[name] = chain = [start, *ids, goal]
        cors += [Corridor(u, v, step * (2 if u == start or v == goal else 1)) for u, v in zip(chain, chain[1:])]
    return NavMap.build(locs, cors), ways


def test_a_rival_that_differs_in_many_locations_is_told_by_where_it_leaves_and_rejoins():
    nav, ways = long_ways()
    problem = build(nav, Mission("goal", PROFILE, ways["s"][0], ways["s"][-1]))
    mdp = problem.mdp
    pi = route_policy(mdp, ways["s"])
    nc = correct(problem, pi)
    c = nc.correction
    assert c.status == "impossible" and c.strengths == ("intrusiveness",) and len(c.rivals) == 1
    assert c.rivals[0].policy.same_as(mdp, route_policy(mdp, ways["h"]))
    # the hall way keeps north of the chosen one, from the start (0, 0) to the goal (20, 0)
    assert nc.rival_names[0].startswith("the route that leaves yours at (0, 0), keeps about ")
    assert " north of it for " in nc.rival_names[0] and nc.rival_names[0].endswith("rejoins it at (20, 0)")
    assert f"also prefer {nc.rival_names[0]}, with " in nc.text


@pytest.mark.parametrize("seed", range(3))
def test_the_explanations_plan_passed_on_is_not_solved_again_and_changes_no_answer(seed, monkeypatch):
    from explainable_nav.core.inverse import cuts

    problem = build(grid_floor(3, seed), Mission("goal", PROFILE, "l0_0", "l2_2"))
    contrast = contrast_for(problem)
    solves = []
    real = cuts.optimal_policy
    monkeypatch.setattr(cuts, "optimal_policy", lambda mdp, cost, *a, **k: solves.append(1) or real(mdp, cost, *a, **k))
    for k in range(1, len(contrast.alternatives) + 1):
        pi = choose(contrast, k).policy
        solves.clear()
        alone = correct(problem, pi)
        n_alone = len(solves)
        solves.clear()
        passed = correct(problem, pi, planned=contrast.solution.policy)
        assert len(solves) == n_alone - 1  # the planner's run at the current weights is the explanation's
        a, b = alone.correction, passed.correction
        assert (a.status, a.weights, a.distance, a.planner_agrees, a.closest, a.nearest_weights) == \
               (b.status, b.weights, b.distance, b.planner_agrees, b.closest, b.nearest_weights)
        assert alone.text == passed.text
