"""Plans on maps of 10k and 100k locations checked against the map itself (issue 19: past
~46k states, n * n > 2^31, an int32 key in the path search wrapped and a plan jumped along a
corridor that does not exist).

Each map is a random 4-connected grid (explainable_nav/testing/scale_maps.py); the solution and every alternative
are walked on the map, their QAs recomputed from its lengths, densities and areas, and the
solution's cost compared with a plain csgraph Dijkstra over the (location, speed) graph built
from the map's arrays, not from the MDP. The same check covers the solver's other size-dependent
paths, at real size where affordable, else with the threshold lowered: LABEL_CAP's MILP fallback,
policy iteration's two re-solves (REVALUE_SHARE) on a stochastic map, the portfolio's large-model
ways (LAGRANGE_BRANCH_ROWS, HEURISTIC_MAX_ROWS, LP_IPM_ROWS, GIRTH_MAX_STATES), and patrols past
ITERATE_ROWS and LP_IPM_ROWS against a hop-limited Bellman-Ford.
"""

from __future__ import annotations

import dataclasses
from unittest import mock

import numpy as np
import pytest
import scipy.sparse as sp
import yaml
from scipy.sparse.csgraph import dijkstra

from explainable_nav.core import solve

from explainable_nav.core.constrained import methods as constrained, milp, paths, starts
from explainable_nav.core.alternatives import find_alternatives
from explainable_nav.core.constrained.paths import ReverseGraph, to_goal
from explainable_nav.core.solve import REVALUE_SHARE
from explainable_nav.navigation.domain import Bump, DomainConstants
from explainable_nav.navigation.builder import build, default_round_steps
from explainable_nav.navigation.formats import dump_yaml_map, load_map
from explainable_nav.navigation.mission import Mission
from explainable_nav.navigation.map import Density, NavMap
from explainable_nav.navigation.policy_io import plan_steps
from explainable_nav.navigation.profiles import Price, PriceProfile
from explainable_nav.testing.scale_maps import check_contrast, check_patrol, grid_map, route_values, shortest_cost, state_graph


def random_graph(n: int, degree: int, seed: int):
    rng = np.random.default_rng(seed)
    src = np.repeat(np.arange(n, dtype=np.int64), degree)
    dst = rng.integers(0, n, size=src.size)
    keep = src != dst
    return src[keep], dst[keep], rng.random(int(keep.sum())) + 0.01


def test_next_edges_are_the_tree_edges_past_the_int32_key_range():
    """n = 60,000 states: the (next, state) key reaches 3.6e9 > 2^31. Every live state's edge
    must leave that state and enter its tree successor, and cost what the Dijkstra says."""
    n = 60_000
    src, dst, w = random_graph(n, 3, 0)
    src, dst, w = np.r_[src, src[:500]], np.r_[dst, dst[:500]], np.r_[w, w[:500] * 0.5]  # parallel edges too
    goals = np.array([n - 1, n // 2])
    g = ReverseGraph(n, goals, src, dst)
    dist, pred = g.dijkstra(w)
    assert pred.dtype == np.int64
    live = np.flatnonzero((pred >= 0) & (pred < n))
    assert live.size > 0.9 * n and int(live.max()) > 46_341  # states whose keys overflowed int32
    e = g.next_edges(w, live, pred[live].astype(np.int32))  # a caller's int32 too
    assert np.array_equal(src[e], live) and np.array_equal(dst[e], pred[live])
    assert np.allclose(dist[live], w[e] + np.where(pred[live] == n, 0.0, dist[np.minimum(pred[live], n - 1)]))
    # the distances themselves: one plain Dijkstra from the goals on the reversed matrix, the
    # cheapest of each pair of parallel edges (csr_matrix would add them up)
    o = np.lexsort((w, src, dst))
    first = np.r_[True, (dst[o][1:] != dst[o][:-1]) | (src[o][1:] != src[o][:-1])]
    o = o[first]
    G = sp.csr_matrix((w[o], (dst[o], src[o])), shape=(n, n))
    want = dijkstra(G, directed=True, indices=goals, min_only=True)
    assert np.allclose(dist, want)


def test_to_goal_predecessors_are_int64():
    n = 50_000
    src, dst, w = random_graph(n, 2, 1)

    class Line:  # the two fields to_goal reads
        n_states = n
        goal = np.zeros(n, dtype=bool)
    Line.goal[-1] = True
    dist, pred = to_goal(Line, src, dst, w, return_predecessors=True)
    assert pred.dtype == np.int64


# --- whole plans on random grid maps (explainable_nav/testing/scale_maps.py) ---------------------------------------

PROFILE = PriceProfile({"travel_time": Price(1), "collision": Price(10, 0.1), "intrusiveness": Price(11)})


def solve_grid(nav: NavMap):
    """(problem, contrast, which path-search steps ran) for the corner-to-corner mission."""
    ids = nav.arrays().ids
    problem = build(nav, Mission("goal", PROFILE, ids[0], ids[-1]))
    ran: list[str] = []

    def spy(name: str):
        inner = getattr(paths, name)

        def wrapper(*args, **kwargs):
            ran.append(name)
            return inner(*args, **kwargs)
        return mock.patch.object(paths, name, wrapper)

    with spy("_splices"), spy("_hull"), spy("_labels_one"):
        contrast = find_alternatives(problem.mdp, problem.settings())
    return problem, contrast, ran


def route(problem, plan) -> list[tuple]:
    return [tuple(s.values()) for s in plan_steps(problem.mdp, plan.policy, limit=10**6)]


def test_10k_locations_from_both_yaml_layouts(tmp_path):
    """100 x 100 locations, ~20k states: written in the compact layout and in the list layout,
    loaded, solved; both give the same plans, and every one checks out on the map."""
    nav = grid_map(100, seed=3)
    compact = tmp_path / "compact.yaml"
    compact.write_text(dump_yaml_map(nav))
    assert "locations: |" in compact.read_text()
    listed = tmp_path / "list.yaml"
    listed.write_text(yaml.dump({  # libyaml's emitter: the pure-Python one takes ~5 s here
        "name": nav.name,
        "locations": [{"id": v.id, "x": v.x, "y": v.y, "area": v.area.value} for v in nav.locations],
        "corridors": [{"from": c.a, "to": c.b, "length": c.length, "density": c.density.value} for c in nav.corridors]},
        Dumper=yaml.CSafeDumper, sort_keys=False))
    results = [solve_grid(load_map(p)) for p in (compact, listed)]
    for problem, contrast, ran in results:
        check_contrast(problem, contrast)
        assert [a.improves for a in contrast.alternatives] == ["travel_time", "intrusiveness"]
        assert {"_splices", "_hull", "_labels_one"} <= set(ran)  # the exact search's every step ran
    (p1, c1, _), (p2, c2, _) = results
    assert route(p1, c1.solution) == route(p2, c2.solution)
    assert [route(p1, a.plan) for a in c1.alternatives] == [route(p2, a.plan) for a in c2.alternatives]


def test_100k_locations():
    """316 x 316 locations, ~200k states: (n + 1)^2 > 2^35, far past where the int32 key wrapped
    (46k states); the solution, both alternatives and every step of the exact search at that size."""
    problem, contrast, ran = solve_grid(grid_map(316, seed=0))
    assert problem.mdp.n_states > 150_000
    checked = check_contrast(problem, contrast)
    assert [a.improves for a in contrast.alternatives] == ["travel_time", "intrusiveness"]
    assert {"_splices", "_hull", "_labels_one"} <= set(ran)
    assert checked["moves"] >= 2 * 315  # corner to corner: at least the Manhattan distance


# --- the paths the solver takes by size, each on a grid map --------------------------------------

def test_past_label_cap_the_milp_gives_the_same_alternative(monkeypatch):
    """LABEL_CAP (200,000 labels) is where the exact path search gives up and the MILP portfolio
    takes over; lowered to 3 on a 12 x 12 map, the fallback runs and finds the same optimum."""
    nav = grid_map(12, seed=5)
    problem, labelled, _ = solve_grid(nav)
    check_contrast(problem, labelled)
    returned = []
    inner = constrained.constrained_path

    def spy(*args, **kwargs):
        returned.append(inner(*args, **kwargs))
        return returned[-1]
    monkeypatch.setattr(paths, "LABEL_CAP", 3)
    monkeypatch.setattr(constrained, "constrained_path", spy)
    problem, fallback, _ = solve_grid(nav)
    assert returned and all(r is None for r in returned)  # every search gave up: the MILP answered
    check_contrast(problem, fallback)
    assert [(a.improves, a.proven_optimal) for a in fallback.alternatives] == \
        [(a.improves, True) for a in labelled.alternatives]
    for a, b in zip(fallback.alternatives, labelled.alternatives):
        assert a.plan.cost == pytest.approx(b.plan.cost, rel=1e-9)


BUMP = DomainConstants(bump=Bump(0.2, 5.0, Density.DENSE))


def test_policy_iteration_at_10k_locations_with_bumps(monkeypatch):
    """With the bump the moves are stochastic (~30k states): the solution is policy iteration's,
    whose re-solves take both of revalue's ways (ancestors only, and past REVALUE_SHARE the whole
    chain); its expected cost equals the Dijkstra over the expected-cost graph."""
    nav = grid_map(100, seed=7)
    ids = nav.arrays().ids
    problem = build(nav, Mission("goal", PROFILE, ids[0], ids[-1]), BUMP)
    assert problem.mdp.n_states > 25_000
    whole, inner = [], solve.solve_transient
    monkeypatch.setattr(solve, "solve_transient", lambda Q, b, **kw: whole.append(Q.shape[0]) or inner(Q, b, **kw))
    plan = solve.optimal_plan(problem.mdp)
    n = problem.mdp.n_states
    assert any(k == n for k in whole) and any(k < REVALUE_SHARE * n for k in whole)
    qa, cost, _ = route_values(problem, plan)
    assert all(qa[q] == pytest.approx(plan.qa[q], rel=1e-9, abs=1e-9) for q in qa)
    assert cost == pytest.approx(plan.cost, rel=1e-9)
    assert cost == pytest.approx(shortest_cost(problem, state_graph(problem), problem.mdp.weights), rel=1e-9)


@pytest.mark.parametrize("large", [False, True], ids=["small-model paths", "large-model paths"])
def test_stochastic_alternatives_by_size_thresholds(monkeypatch, large):
    """A 6 x 6 map with bumps takes the small-model ways of the MILP portfolio; with the size
    thresholds at 0 it takes the large-model ones (Lagrangian branching past LAGRANGE_BRANCH_ROWS,
    no Lagrangian start heuristic past HEURISTIC_MAX_ROWS, IPM past LP_IPM_ROWS, no girth cuts past
    GIRTH_MAX_STATES). Both meet the checks and agree on every alternative's cost."""
    nav = grid_map(6, seed=2)  # 7 x 7 already outlasts the 30 s limit unproven (seed 2)
    ids = nav.arrays().ids
    problem = build(nav, Mission("goal", PROFILE, ids[0], ids[-1]), BUMP)
    small = find_alternatives(problem.mdp, problem.settings())
    check_contrast(problem, small)
    if large:
        for mod, name in ((constrained, "LAGRANGE_BRANCH_ROWS"), (starts, "HEURISTIC_MAX_ROWS"),
                          (milp, "LP_IPM_ROWS"), (milp, "GIRTH_MAX_STATES")):
            monkeypatch.setattr(mod, name, 0)
        branched, inner = [], constrained.lagrangian_branching
        monkeypatch.setattr(constrained, "lagrangian_branching", lambda *a, **k: branched.append(1) or inner(*a, **k))
        problem = build(nav, Mission("goal", PROFILE, ids[0], ids[-1]), BUMP)  # no memo from the first run
        # the Lagrangian branching runs until half the limit: 4 s, not 30, keep the test short
        other = find_alternatives(problem.mdp, dataclasses.replace(problem.settings(), time_limit=4.0))
        check_contrast(problem, other)
        assert [a.improves for a in other.alternatives] == [a.improves for a in small.alternatives]
        assert branched  # the large-model way ran
        # proofs within the limit depend on the machine's speed: costs compared where both proved
        for a, b in zip(other.alternatives, small.alternatives):
            if a.proven_optimal and b.proven_optimal:
                assert a.plan.cost == pytest.approx(b.plan.cost, rel=1e-7)
            else:
                assert a.plan.cost >= b.plan.cost * (1 - 1e-9) or not b.proven_optimal
    assert small.alternatives  # the map was chosen so that there is something to check


def test_an_lp_past_highs_32_bit_indices_is_refused_in_one_line(monkeypatch):
    """HiGHS takes int32 starts and indices; a model past them is refused, not wrapped (the
    limit lowered to 3 so that a 2 x 2 LP is past it)."""
    from explainable_nav.core import lp
    from explainable_nav.core.model import ModelError

    monkeypatch.setattr(lp, "HIGHS_MAX_INDEX", 3)
    A = sp.csr_matrix(np.ones((2, 2)))
    with pytest.raises(ModelError, match=r"4 nonzeros; HiGHS indexes at most 3: use a smaller model"):
        lp.solve(np.ones(2), A, np.zeros(2), np.ones(2), np.zeros(2), np.ones(2))


def patrol(side: int, seed: int = 4):
    nav = grid_map(side, seed=seed)
    ids = nav.arrays().ids
    wps = (ids[0], ids[-1])
    # the clocked model, whose average-cost solvers these tests take past their size thresholds
    # (past 20,000 clocked states a patrol is planned on the round graph by default)
    return (build(nav, Mission("patrol", PROFILE, ids[0], waypoints=wps), patrol_model="clock"),
            default_round_steps(nav, wps))


def test_patrol_past_iterate_rows_is_the_hop_limited_optimum(monkeypatch):
    """A corner-to-corner patrol of a 30 x 30 map (~21k rows, past ITERATE_ROWS = 10,000): the
    average-cost iteration's round equals a hop-limited Bellman-Ford over the map."""
    problem, max_moves = patrol(30)
    assert problem.mdp.n_rows > solve.ITERATE_ROWS
    certified, inner = [], solve.optimal_average
    monkeypatch.setattr(solve, "optimal_average", lambda *a, **k: certified.append(r := inner(*a, **k)) or r)
    check_patrol(problem, solve.optimal_plan(problem.mdp, time_limit=60), max_moves)
    assert certified and certified[0] is not None  # the iteration's answer, not the LP's


@pytest.mark.parametrize("ipm", [True, False], ids=["IPM past LP_IPM_ROWS", "simplex below it"])
def test_patrol_by_the_multichain_lp(monkeypatch, ipm):
    """The multichain LP (ITERATE_ROWS raised so that it runs) on a 15 x 15 patrol, ~4,400 rows:
    past LP_IPM_ROWS = 2,000 by IPM + crossover, and by simplex with that threshold raised."""
    problem, max_moves = patrol(15)
    assert problem.mdp.n_rows > solve.LP_IPM_ROWS
    monkeypatch.setattr(solve, "ITERATE_ROWS", 10**9)
    if not ipm:
        monkeypatch.setattr(solve, "LP_IPM_ROWS", 10**9)
    check_patrol(problem, solve.optimal_plan(problem.mdp, time_limit=60), max_moves)
