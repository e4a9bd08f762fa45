"""Random grid maps of any size and a check of a plan on them that does not use the engine
(the oracle of test_engine_scale.py and of bench/bench_scale.py's scale rows).

The map: ``side`` x ``side`` locations ``l{row}_{col}`` 2 m apart, each 4-connected corridor
kept with probability 0.85, random areas and densities (seeded). The start is one corner, the
goal the opposite one (the seed is advanced until they are connected).

The check (:func:`check_contrast`) reads each plan as the user sees it
(:func:`~explainable_nav.navigation.policy_io.plan_steps`), walks it on the map itself, sums
its QAs from the map's lengths, densities and areas and the domain's constants, and compares
the cost with a plain ``scipy.sparse.csgraph.dijkstra`` over the (location, speed) graph built
here from the map's arrays, not from the MDP. With the domain's bump (a move along a corridor of
its density gets bumped with probability p and spends its seconds more in a ``recover`` step, then
goes on from where it was going) every policy's expected totals are those of the deterministic
graph whose bumpable moves cost p x (the bump's seconds and the recover step's offset) more, so the
same Dijkstra checks policy iteration on the stochastic MDP.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components, dijkstra

from explainable_nav.core.alternatives import demoted_weights
from explainable_nav.core.results import Contrast, Plan
from explainable_nav.navigation.builder import NavProblem
from explainable_nav.navigation.map import Area, Density, MapError, NavMap
from explainable_nav.navigation.policy_io import plan_steps

SPACING = 2.0
KEEP = 0.85


def grid_map(side: int, seed: int = 0, keep: float = KEEP) -> NavMap:
    """A ``side`` x ``side`` random 4-connected grid whose corners (start, goal) are connected."""
    for attempt in range(100):
        rng = np.random.default_rng(seed + attempt)
        idx = np.arange(side * side, dtype=np.int64).reshape(side, side)
        a = np.r_[idx[:, :-1].ravel(), idx[:-1, :].ravel()]
        b = np.r_[idx[:, 1:].ravel(), idx[1:, :].ravel()]
        kept = rng.random(a.size) < keep
        a, b = a[kept], b[kept]
        g = sp.csr_matrix((np.ones(a.size), (a, b)), shape=(side * side,) * 2)
        _, comp = connected_components(g, directed=False)
        if comp[0] == comp[-1]:
            break
    else:  # pragma: no cover - p = 0.85 is far above the percolation threshold
        raise RuntimeError(f"no connected {side} x {side} map in 100 seeds")
    area = rng.choice(3, size=side * side, p=[0.6, 0.25, 0.15])
    density = rng.choice(3, size=a.size, p=[0.5, 0.3, 0.2])
    rows, cols = np.divmod(np.arange(side * side), side)
    ids = [f"l{r}_{c}" for r, c in zip(rows.tolist(), cols.tolist())]
    return NavMap.from_arrays(ids, cols * SPACING, rows * SPACING, area, a, b, np.full(a.size, SPACING),
                              density, name=f"grid{side}")


@dataclass(frozen=True)
class StateGraph:
    """The goal mission's deterministic (location, speed) graph, from the map's arrays: state
    ``loc * S + k``; moves keep the speed, speed changes keep the location."""

    n_loc: int
    speeds: tuple[float, ...]
    src: np.ndarray
    dst: np.ndarray
    qa: np.ndarray  # (3, edges): travel time, collision, intrusiveness
    offset: np.ndarray


def state_graph(problem: NavProblem) -> StateGraph:
    nav, dom, mission = problem.nav, problem.domain, problem.mission
    arr = nav.arrays()
    n, speeds = len(arr.ids), tuple(dom.speeds)
    S = len(speeds)
    where = {v: i for i, v in enumerate(arr.ids)}
    goal = where[mission.goal]
    u = np.repeat(np.arange(n, dtype=np.int64), np.diff(arr.ptr))
    v = np.asarray(arr.dst, dtype=np.int64)
    keep = u != goal  # the goal is absorbing
    u, v, length, dens = u[keep], v[keep], arr.length[keep], arr.density[keep]
    p_coll = np.array([dom.collision_probability[d] for d in Density])
    penalty = np.array([dom.levels[a][1] for a in Area])
    bumped = bump_probability(dom) * (dens == list(Density).index(dom.bump.density))
    move_src, move_dst, move_qa = [], [], []
    for k, speed in enumerate(speeds):
        move_src.append(u * S + k)
        move_dst.append(v * S + k)
        move_qa.append(np.array([length / speed + bumped * dom.bump.seconds,
                                 p_coll[dens] * (speed > dom.collision_above), penalty[arr.area[v]]]))
    others = np.flatnonzero(np.arange(n) != goal)
    ch_src, ch_dst = [], []
    for k in range(S):
        for k2 in range(S):
            if k2 != k:
                ch_src.append(others * S + k)
                ch_dst.append(others * S + k2)
    n_ch = sum(x.size for x in ch_src)
    move_offset = dom.step_offset + problem.profile.moveto_offset() + np.tile(bumped, S) * dom.step_offset
    offset = np.r_[move_offset, np.full(n_ch, dom.step_offset)]
    return StateGraph(n, speeds, np.concatenate(move_src + ch_src), np.concatenate(move_dst + ch_dst),
                      np.c_[np.concatenate(move_qa, axis=1), np.zeros((3, n_ch))], offset)


def bump_probability(dom) -> float:
    return dom.bump.probability if dom.bump.active else 0.0


def shortest_cost(problem: NavProblem, graph: StateGraph, weights: np.ndarray) -> float:
    """The least cost start -> goal under ``weights`` (per QA, over the MDP's scales): one csgraph
    Dijkstra from the start state."""
    mdp, dom, mission = problem.mdp, problem.domain, problem.mission
    w = np.asarray(weights, dtype=float) / mdp.scales
    cost = w @ graph.qa + graph.offset
    S = len(graph.speeds)
    N = graph.n_loc * S
    G = sp.csr_matrix((cost, (graph.src, graph.dst)), shape=(N, N))
    ids = nav_ids(problem)
    s0 = ids[mission.start] * S + graph.speeds.index(dom.start_speed)
    dist = dijkstra(G, directed=True, indices=s0)
    return float(dist[ids[mission.goal] * S:(ids[mission.goal] + 1) * S].min())


def nav_ids(problem: NavProblem) -> dict[str, int]:
    return {v: i for i, v in enumerate(problem.nav.arrays().ids)}


def route_values(problem: NavProblem, plan: Plan) -> tuple[dict[str, float], float, int]:
    """(QA totals, cost, moves) of ``plan`` recomputed along its route from the map; asserts that
    the route starts at the start at the start speed, every move is a corridor, every step starts
    where the last ended, and it ends at the goal."""
    nav, dom, mission, mdp = problem.nav, problem.domain, problem.mission, problem.mdp
    steps = plan_steps(mdp, plan.policy, limit=10 * nav.n_locations)
    assert steps, "an empty plan"
    p_bump = bump_probability(dom)
    assert p_bump < 0.5, "the walk follows the most likely outcome: a bump must be the less likely one"
    loc, speed = mission.start, dom.start_speed
    qa = {"travel_time": 0.0, "collision": 0.0, "intrusiveness": 0.0}
    offsets, moves = 0.0, 0
    for i, st in enumerate(steps):
        assert (st["location"], st["speed"]) == (loc, speed), f"step {i} {st} does not start at {loc}@{speed}"
        offsets += dom.step_offset
        if st["action"] == "moveTo":
            try:
                c = nav.corridor(loc, st["target"])
            except MapError:
                raise AssertionError(f"step {i}: no corridor {loc} - {st['target']} in the map") from None
            qa["travel_time"] += c.length / speed
            if p_bump and c.density is dom.bump.density:  # expected: the recover step's seconds and offset
                qa["travel_time"] += p_bump * dom.bump.seconds
                offsets += p_bump * dom.step_offset
            qa["collision"] += dom.collision_probability[c.density] if speed > dom.collision_above else 0.0
            qa["intrusiveness"] += dom.levels[nav.location(st["target"]).area][1]
            offsets += problem.profile.moveto_offset()
            loc, moves = st["target"], moves + 1
        else:
            assert st["action"] == "setSpeed" and st["target"] in dom.speeds, f"step {i}: {st}"
            speed = st["target"]
    assert loc == mission.goal, f"the route ends at {loc}, not at the goal {mission.goal}"
    w = mdp.weights / mdp.scales
    return qa, float(sum(w[mdp.qa_index(q)] * x for q, x in qa.items()) + offsets), moves


def _close(a: float, b: float, rel: float = 1e-9) -> bool:
    return abs(a - b) <= rel * max(1.0, abs(a), abs(b))


def check_contrast(problem: NavProblem, contrast: Contrast) -> dict:
    """Assert the solution and every alternative against the map (see the module's doc); returns
    the figures checked, for printing."""
    mdp = problem.mdp
    graph = state_graph(problem)
    best = shortest_cost(problem, graph, mdp.weights)
    qa, cost, moves = route_values(problem, contrast.solution)
    for q, x in qa.items():
        assert _close(x, contrast.solution.qa[q]), f"solution {q}: reported {contrast.solution.qa[q]!r}, route {x!r}"
    assert _close(cost, contrast.solution.cost), f"solution cost: reported {contrast.solution.cost!r}, route {cost!r}"
    assert _close(cost, best), f"solution cost {cost!r} != the shortest path's {best!r}"
    out = {"optimum": best, "moves": moves, "alternatives": {}}
    for alt in contrast.alternatives:
        aqa, acost, amoves = route_values(problem, alt.plan)
        for q, x in aqa.items():
            assert _close(x, alt.plan.qa[q]), f"{alt.improves} alternative {q}: reported {alt.plan.qa[q]!r}, route {x!r}"
        assert aqa[alt.improves] <= alt.threshold + 1e-9 * max(1.0, abs(alt.threshold)), \
            f"{alt.improves} alternative: {aqa[alt.improves]!r} breaks its bound {alt.threshold!r}"
        assert acost >= best - 1e-9 * max(1.0, best), f"{alt.improves} alternative costs {acost!r} < the optimum {best!r}"
        demoted = demoted_weights(mdp, alt.improves, contrast.settings.demote)
        floor = shortest_cost(problem, graph, demoted)
        w = demoted / mdp.scales
        dcost = float(sum(w[mdp.qa_index(q)] * x for q, x in aqa.items())) + (acost - float(
            sum((mdp.weights / mdp.scales)[mdp.qa_index(q)] * x for q, x in aqa.items())))
        assert dcost >= floor - 1e-9 * max(1.0, floor), \
            f"{alt.improves} alternative's demoted cost {dcost!r} < its unconstrained optimum {floor!r}"
        out["alternatives"][alt.improves] = {"cost": acost, "moves": amoves, alt.improves: aqa[alt.improves],
                                             "threshold": alt.threshold}
    return out


# --- patrols (long-run average cost) -------------------------------------------------------------

def _move_costs(problem: NavProblem) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(from, to, cost) per directed corridor: a patrol move picks its speed, so the cheaper one."""
    nav, dom, mdp = problem.nav, problem.domain, problem.mdp
    arr = nav.arrays()
    u = np.repeat(np.arange(len(arr.ids), dtype=np.int64), np.diff(arr.ptr))
    v = np.asarray(arr.dst, dtype=np.int64)
    p_coll = np.array([dom.collision_probability[d] for d in Density])[arr.density]
    penalty = np.array([dom.levels[a][1] for a in Area])[arr.area[v]]
    w = {q: mdp.weights[mdp.qa_index(q)] / mdp.scales[mdp.qa_index(q)] for q in mdp.qa_names}
    per_speed = [w["travel_time"] * arr.length / s + w["collision"] * p_coll * (s > dom.collision_above)
                 + w["intrusiveness"] * penalty for s in dom.speeds]
    return u, v, np.min(per_speed, axis=0) + dom.step_offset + problem.profile.moveto_offset()


def patrol_round_cost(problem: NavProblem, max_moves: int) -> float:
    """The least cost of one round start -> waypoints in order -> start in at most ``max_moves``
    moves: a hop-limited Bellman-Ford over (location, leg), numpy over all corridors per move."""
    ids = nav_ids(problem)
    wps = [ids[w] for w in problem.mission.waypoints]
    u, v, c = _move_costs(problem)
    n, legs = len(ids), len(wps)
    f = np.full((legs, n), np.inf)  # f[t, x]: cheapest walk at x heading for waypoint t (t = 0: home)
    f[1 % legs, wps[0]] = 0.0
    best = np.inf
    for _ in range(max_moves):
        g = np.full((legs, n), np.inf)
        for t in range(legs):
            cand = f[t, u] + c
            arrive = v == wps[t]
            if t == 0:  # home: the round is complete
                best = min(best, float(cand[arrive].min(initial=np.inf)))
                np.minimum.at(g[0], v[~arrive], cand[~arrive])
            else:
                np.minimum.at(g[(t + 1) % legs], v[arrive], cand[arrive])
                np.minimum.at(g[t], v[~arrive], cand[~arrive])
        f = g
    return best


def check_patrol(problem: NavProblem, plan: Plan, max_moves: int) -> float:
    """Assert a patrol plan's round against the map: every move a corridor, the waypoints in
    order and back, its cost per round recomputed along it = the engine's = the hop-limited
    optimum. Returns that cost."""
    nav, mission = problem.nav, problem.mission
    steps = plan_steps(problem.mdp, plan.policy, limit=10 * max_moves)
    u, v, c = _move_costs(problem)
    ids = nav_ids(problem)
    cost_of = {(int(a), int(b)): float(x) for a, b, x in zip(u, v, c)}
    loc, legs, total, moves = mission.waypoints[0], list(mission.waypoints[1:]) + [mission.waypoints[0]], 0.0, 0
    for i, st in enumerate(steps):
        if st["action"] != "moveTo":
            continue
        assert st["location"] == loc, f"step {i} {st} does not start at {loc}"
        assert nav.graph.has_edge(loc, st["target"]), f"step {i}: no corridor {loc} - {st['target']} in the map"
        total += cost_of[ids[loc], ids[st["target"]]]
        loc, moves = st["target"], moves + 1
        if legs and loc == legs[0]:
            legs.pop(0)
    assert not legs, f"the round misses the waypoints {legs}"
    assert moves <= max_moves
    best = patrol_round_cost(problem, max_moves)
    assert _close(problem.cost(plan), total), f"round cost: reported {problem.cost(plan)!r}, route {total!r}"
    assert _close(total, best), f"round cost {total!r} != the hop-limited optimum {best!r}"
    return best
