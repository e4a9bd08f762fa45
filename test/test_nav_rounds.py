"""Patrols on the round graph (navigation/rounds.py): the same answers as the clocked model on
small maps, a brute force over every round on a tiny one, and a 10,000-location patrol checked
against a Dijkstra per leg and a recomputation along each round."""

from __future__ import annotations

import itertools

import networkx as nx
import numpy as np
import pytest

from explainable_nav.core.alternatives import demoted_weights, why_not
from explainable_nav.navigation.builder import build, default_round_steps
from explainable_nav.navigation.domain import DomainConstants
from explainable_nav.navigation.explanation import explain, explanation_json
from explainable_nav.navigation.mission import Mission
from explainable_nav.navigation.map import Area, Corridor, Density, Location, NavMap
from explainable_nav.navigation.policy_io import plan_steps
from explainable_nav.navigation.profiles import Price, PriceProfile
from explainable_nav.navigation.rounds import round_of, round_why_not
from reference_builder import move_values

PRICES = PriceProfile({"travel_time": Price(1), "collision": Price(10, 0.1), "intrusiveness": Price(11)})


def grid_map(w: int, h: int, seed: int, holes: float = 0.0) -> NavMap:
    """A w x h lattice (1 m apart, some cells missing) with random areas, densities and lengths."""
    rng = np.random.default_rng(seed)
    keep = rng.random((w, h)) >= holes
    keep[0, :] = keep[:, 0] = True  # the waypoints' row and column stay connected
    areas, dens = list(Area), list(Density)
    locs = [Location(f"c{i}_{j}", float(i), float(j), areas[rng.integers(len(areas))])
            for i in range(w) for j in range(h) if keep[i, j]]
    cors = [Corridor(f"c{i}_{j}", f"c{i + di}_{j + dj}", float(rng.choice([1.0, 1.5, 2.0])),
                     dens[rng.integers(len(dens))])
            for i in range(w) for j in range(h) for di, dj in ((1, 0), (0, 1))
            if keep[i, j] and i + di < w and j + dj < h and keep[i + di, j + dj]]
    return NavMap.build(locs, cors)


def stated(problem, plan) -> dict[str, float]:
    return problem.values(plan)[0]


def summary(problem) -> tuple:
    ex = explain(problem)
    c = ex.contrast
    return (stated(problem, c.solution), problem.cost(c.solution),
            [(a.improves, stated(problem, a.plan), a.proven_optimal) for a in c.alternatives],
            [(s.qa, s.reason) for s in c.skipped])


@pytest.mark.parametrize("w, seed, wps", [(4, 0, ("c0_0", "c3_0", "c2_3")), (5, 3, ("c0_0", "c4_0")),
                                          (4, 7, ("c0_0", "c0_3", "c3_3", "c3_0"))])
def test_round_graph_gives_the_clocked_models_answers_and_values(w, seed, wps) -> None:
    nav = grid_map(w, w, seed)
    L = default_round_steps(nav, wps)  # the clocked model's bound, given to both
    mission = Mission("patrol", PRICES, wps[0], waypoints=wps, max_steps_per_round=L)
    clock, rounds = build(nav, mission, patrol_model="clock"), build(nav, mission, patrol_model="rounds")
    assert clock.rounds is None and rounds.rounds is not None
    a, b = summary(clock), summary(rounds)
    assert b[0] == pytest.approx(a[0], rel=1e-9, abs=1e-9)
    assert b[1] == pytest.approx(a[1], rel=1e-9)
    assert [(q, pytest.approx(v, rel=1e-9, abs=1e-9)) for q, v, _ in a[2]] == [(q, v) for q, v, _ in b[2]]
    assert all(p for _, _, p in b[2]) and b[3] == a[3]


def _rounds(nav: NavMap, wps: tuple[str, ...], L: int):
    """Every round as a list of moves (from, to): the waypoints in order, back to the first, <= L moves."""
    def walk(at: str, leg: int, path: list):
        if len(path) > L:
            return
        for nb in nav.neighbours(at):
            step = path + [(at, nb)]
            if nb == wps[leg]:
                if leg == 0:
                    if len(step) <= L:
                        yield step
                    continue
                yield from walk(nb, (leg + 1) % len(wps), step)
            else:
                yield from walk(nb, leg, step)
    yield from walk(wps[0], 1 % len(wps), [])


def test_round_graph_matches_a_brute_force_over_every_round_and_speed() -> None:
    nav = grid_map(3, 2, seed=5)
    wps = ("c0_0", "c2_1")
    dom = DomainConstants()
    L = default_round_steps(nav, wps)
    problem = build(nav, Mission("patrol", PRICES, wps[0], waypoints=wps, max_steps_per_round=L),
                    patrol_model="rounds")
    mdp = problem.mdp
    names = mdp.qa_names
    k = mdp.weights / mdp.scales
    offset = dom.step_offset + problem.profile.moveto_offset()
    cands = []  # (QA sums per round, number of moves) of every round at every choice of speeds
    pen = dict(dom.level_penalties())
    for r in _rounds(nav, wps, L):
        per = np.array([[[v["travel_time"], v["collision"], pen[next(iter(v["intrusiveness"]))]]
                         for v in (move_values(nav, a, b, s, dom) for s in dom.speeds)] for a, b in r])
        pick = np.array(list(itertools.product(range(len(dom.speeds)), repeat=len(r))))  # every speed choice
        cands.append((per[np.arange(len(r)), pick].sum(axis=1), np.full(len(pick), len(r))))
    qs = np.concatenate([q for q, _ in cands])
    moves = np.concatenate([m for _, m in cands])
    cost = qs @ k + offset * moves
    c = explain(problem).contrast
    sol = np.array([stated(problem, c.solution)[n] for n in names])
    assert problem.cost(c.solution) == pytest.approx(cost.min(), rel=1e-12)
    assert np.allclose(sol, qs[np.argmin(cost)])
    assert c.alternatives, "the tiny floor has a trade-off"
    for alt in c.alternatives:
        i = names.index(alt.improves)
        theta = 0.99 * sol[i]
        ok = qs[:, i] <= theta + 1e-9
        demoted = qs @ (demoted_weights(mdp, alt.improves) / mdp.scales) + offset * moves
        got = np.array([stated(problem, alt.plan)[n] for n in names])
        assert got[i] <= theta + 1e-9 and alt.proven_optimal
        assert got @ (demoted_weights(mdp, alt.improves) / mdp.scales) == pytest.approx(
            demoted[ok].min() - offset * moves[ok][np.argmin(demoted[ok])], rel=1e-9)
    for s in c.skipped:
        i = names.index(s.qa)
        assert s.reason.value != "already_best" or qs[:, i].min() >= sol[i] - 1e-6


def test_why_not_on_the_round_graph_is_the_clocked_models() -> None:
    nav = grid_map(4, 4, seed=0)
    wps = ("c0_0", "c3_0", "c2_3")
    mission = Mission("patrol", PRICES, wps[0], waypoints=wps, max_steps_per_round=default_round_steps(nav, wps))
    clock, rounds = build(nav, mission, patrol_model="clock"), build(nav, mission, patrol_model="rounds")
    cc, rc = explain(clock).contrast, explain(rounds).contrast
    amount = 0.05 * stated(rounds, rc.solution)["travel_time"]
    from explainable_nav.navigation.builder import rounds_per_step
    a = why_not(clock.mdp, "travel_time", amount * rounds_per_step(clock.mdp, cc.solution), cc.settings,
                solution=cc.solution)
    b = round_why_not(rounds.rounds, rc.solution, "travel_time", amount, rc.settings)
    assert a.status == b.status
    assert stated(rounds, b.plan) == pytest.approx(stated(clock, a.plan), rel=1e-9, abs=1e-9)


def _leg_dijkstra_cost(problem) -> float:
    """The cheapest round without a bound on its moves: a Dijkstra per leg (networkx) on the
    map, each corridor weighted by its cheapest speed's scalarised cost."""
    nav, dom, mdp = problem.nav, problem.domain, problem.mdp
    k = mdp.weights / mdp.scales
    pen = dict(dom.level_penalties())
    extra = dom.step_offset + problem.profile.moveto_offset()

    def w(a: str, b: str, _d=None) -> float:
        best = np.inf
        for s in dom.speeds:
            v = move_values(nav, a, b, s, dom)
            best = min(best, k[0] * v["travel_time"] + k[1] * v["collision"]
                       + k[2] * pen[next(iter(v["intrusiveness"]))] + extra)
        return best

    G = nx.DiGraph()
    for a, b in nav.graph.edges:
        G.add_edge(a, b, weight=w(a, b))
        G.add_edge(b, a, weight=w(b, a))
    wps = problem.mission.waypoints
    return sum(nx.dijkstra_path_length(G, wps[i], wps[(i + 1) % len(wps)]) for i in range(len(wps)))


def _along(problem, plan) -> dict[str, float]:
    """The QA sums recomputed along the plan's round, move by move, from the map."""
    rows = round_of(problem.rounds, plan)
    mdp, dom = problem.mdp, problem.domain
    pen = dict(dom.level_penalties())
    out = {"travel_time": 0.0, "collision": 0.0, "intrusiveness": 0.0}
    for r in rows:
        a = mdp.states[mdp.sa_state[r]].attrs["location"]
        act = mdp.actions[r].attrs
        v = move_values(problem.nav, a, act["target"], act["speed"], dom)
        out["travel_time"] += v["travel_time"]
        out["collision"] += v["collision"]
        out["intrusiveness"] += pen[next(iter(v["intrusiveness"]))]
    return out


def test_a_patrol_on_10000_locations_is_not_refused_and_checks_out() -> None:
    nav = grid_map(100, 100, seed=1)
    wps = ("c0_0", "c99_0", "c50_50", "c0_99")
    problem = build(nav, Mission("patrol", PRICES, wps[0], waypoints=wps))  # default limits
    assert problem.rounds is not None and problem.rounds.steps is None
    ex = explain(problem)
    c = ex.contrast
    assert problem.cost(c.solution) == pytest.approx(_leg_dijkstra_cost(problem), rel=1e-9)
    sol = stated(problem, c.solution)
    assert sol == pytest.approx(_along(problem, c.solution), rel=1e-9)
    steps = plan_steps(problem.mdp, c.solution.policy)
    assert [s["location"] for s in steps if s["action"] == "moveTo"][0] == wps[0]
    assert c.alternatives, "the random floor has trade-offs"
    for alt in c.alternatives:
        got = _along(problem, alt.plan)
        assert stated(problem, alt.plan) == pytest.approx(got, rel=1e-9)
        assert got[alt.improves] <= 0.99 * sol[alt.improves] + 1e-9
        assert alt.proven_optimal or alt.gap is not None
        assert problem.cost(alt.plan) >= problem.cost(c.solution) - 1e-9
    assert "Per patrol round" in ex.text
    j = explanation_json(ex)
    assert j["mission"]["criterion"] == "average" and j["solution"]["per"] == "patrol round"


def test_best_plan_on_the_round_graph_is_the_explained_solution_and_the_clocked_optimum() -> None:
    from explainable_nav.navigation.rounds import best_plan

    nav = grid_map(4, 4, seed=0)
    wps = ("c0_0", "c3_0", "c2_3")
    mission = Mission("patrol", PRICES, wps[0], waypoints=wps, max_steps_per_round=default_round_steps(nav, wps))
    clock, rounds = build(nav, mission, patrol_model="clock"), build(nav, mission, patrol_model="rounds")
    got = best_plan(rounds)
    assert rounds.cost(got) == pytest.approx(rounds.cost(explain(rounds).contrast.solution), rel=1e-12)
    assert rounds.cost(got) == pytest.approx(clock.cost(best_plan(clock)), rel=1e-9)
