"""Time per question of issue 25 beside one plain explanation of the same mission.

Usage: python bench/bench_questions.py [--side N] [--max-points K]

Two maps: the study floor (config/missions/hurry.yaml, 32 locations) and a lattice of N x N
locations (default 100 x 100 = 10,000, a free grid at 1 m cells and a 1 m lattice with the
roadmap's default moves, start at one corner, goal at the opposite one, the diagonal band between them
private so that the QAs trade off). On each, one plain explanation
(``explain``: the plan, every QA's alternative and the words) is the baseline; beside it the
time of one why-not via, one why-not avoid, one options (at most K points, default 20) and one
why-unreachable question, each with its ratio to the baseline. why-unreachable on the floor
takes the floor with the corridor s2-lab closed and s3 gone (config/maps/floor_lab_cut_off.yaml)
against the floor before; on the lattice a one-cell wall is drawn across the grid and the fewest
cells to clear are searched for (``why_unreachable_grid``). On each map the why-not --via and
--avoid answers are checked against an independent computation: their extra cost equals that of
plain Dijkstras over the model's state graph (scipy): without the place, or to it and on to the
goal, less the plain optimum (the bench stops if not). Every figure is from one run: the answers are exact, only the times vary between runs.
The last row on each map is the same why-not --avoid through the Ask service's planner half (the
answer and its messages, in process; the DDS round trip is not timed here, test_ros_questions.py
checks it).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Callable

import numpy as np

from explainable_nav.core.solve import optimal_plan
from explainable_nav.navigation.builder import NavProblem, build
from explainable_nav.navigation.domain import find_config
from explainable_nav.navigation.explanation import contrast_for, explain
from explainable_nav.navigation.formats import load_map
from explainable_nav.navigation.mission import Mission, load_mission_and_map
from explainable_nav.navigation.policy_io import plan_steps
from explainable_nav.navigation.questions import Question, ask, options
from explainable_nav.navigation.roadmap import Grid, RoadmapParams, build_roadmap, location_id
from explainable_nav.navigation.unreachable_answer import why_unreachable_change, why_unreachable_grid

REPO = Path(__file__).resolve().parents[1]


def timed(fn: Callable[[], object]) -> tuple[float, object]:
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def over_ask(problem: NavProblem, contrast: object, place: str) -> Callable[[], object] | None:
    """The same why-not --avoid through the Ask service's planner half (the answer and its
    translation into messages, in process: no DDS), or None without the ROS messages."""
    try:
        from explainable_nav.ros.planning import Planning, Solved
        from explainable_nav.ros.questions import PlannerView, answer
        from explainable_nav_msgs.srv import Ask
    except ImportError:
        return None
    view = PlannerView(Solved(1, problem, contrast, 0.0), {}, None, Planning(), 1.0)

    def run() -> object:
        out = answer(view, Ask.Request(kind="why_not", avoid=[place]), Ask.Response())
        if not out.success:
            raise RuntimeError(out.message)
        return out.answer
    return run


def report(title: str, problem: NavProblem, questions: list[tuple[str, Callable[[], object] | None]]) -> None:
    base, _ = timed(lambda: explain(problem))
    print(f"\n{title}: {len(problem.nav.ids):,} locations, {problem.mdp.n_rows:,} state-action rows")
    print(f"  {'plain explanation (baseline)':<48} {base * 1000:10.1f} ms   1.00x")
    for name, fn in questions:
        if fn is None:
            print(f"  {name:<48} {'-':>10}      (no ROS messages installed)")
            continue
        try:
            t, out = timed(fn)
        except Exception as exc:  # a question the map cannot answer is reported, not fatal
            print(f"  {name:<48} {'-':>10}      ({type(exc).__name__}: {exc})")
            continue
        print(f"  {name:<48} {t * 1000:10.1f} ms {t / base:6.2f}x   {summary(out)}")


def state_graph(problem: NavProblem, banned: frozenset[str] = frozenset()):
    """The model's state graph (one edge per row: the moves are deterministic, the cheapest of
    parallel rows kept) without moves into or out of ``banned``; with each state's location."""
    from scipy.sparse import csr_matrix

    mdp = problem.mdp
    loc = np.array([str(s.attrs.get("location", s.name)) for s in mdp.states], dtype=object)
    succ = mdp.P.indices
    frm = mdp.sa_state
    ok = ~(np.isin(loc[frm], list(banned)) | np.isin(loc[succ], list(banned)))
    cost = mdp.cost()[ok] + 1e-12  # a 0-cost edge would vanish from the sparse matrix
    order = np.lexsort((cost, succ[ok], frm[ok]))
    f, t, c = frm[ok][order], succ[ok][order], cost[order]
    first = np.ones(f.size, dtype=bool)
    first[1:] = (f[1:] != f[:-1]) | (t[1:] != t[:-1])
    return csr_matrix((c[first], (f[first], t[first])), shape=(mdp.n_states, mdp.n_states)), loc


def dijkstra_cost(problem: NavProblem, banned: frozenset[str] = frozenset(), via: str | None = None) -> float:
    """The cheapest start-to-goal cost over the state graph (scipy's Dijkstra), avoiding ``banned``
    or passing a state at ``via`` (from the start to it, then from it to a goal): the independent
    check of a why-not answer."""
    from scipy.sparse.csgraph import dijkstra

    mdp = problem.mdp
    g, loc = state_graph(problem, banned)
    start = int(np.flatnonzero(mdp.initial > 0)[0])
    goal = np.asarray(mdp.goal, dtype=bool)
    to = dijkstra(g, indices=start)
    if via is None:
        return float(to[goal].min())
    back = dijkstra(g.T.tocsr(), indices=np.flatnonzero(goal)).min(axis=0)  # from each state to a goal
    at = loc == via
    return float((to[at] + back[at]).min())


def check(problem: NavProblem, question: Question, want_cost: float) -> None:
    """A why-not answer's extra cost against the Dijkstras' (the bench stops if they differ)."""
    got = ask(problem, question)
    want = want_cost - dijkstra_cost(problem)
    ok = abs(got.extra_cost - want) <= 1e-6 * (1 + abs(want))
    print(f"  check: why-not {question.words()}: extra cost {got.extra_cost:.6g}, Dijkstra {want:.6g} "
          f"({'agrees' if ok else 'DIFFERS'})")
    if not ok:
        raise SystemExit(f"why-not {question.words()}: the answer is not the restricted optimum")


def check_both(problem: NavProblem, via: str, avoid: str) -> None:
    check(problem, Question(via=(via,)), dijkstra_cost(problem, via=via))
    check(problem, Question(avoid=(avoid,)), dijkstra_cost(problem, frozenset([avoid])))


def summary(out: object) -> str:
    status = getattr(out, "status", None)
    if status is not None:
        n = len(getattr(out, "elements", ()))
        return f"status {status}" + (f", {n} element(s)" if hasattr(out, "elements") else "")
    if isinstance(out, list):
        return f"{len(out)} point(s)"
    return ""


def floor(max_points: int) -> None:
    mission, nav = load_mission_and_map(find_config("missions/hurry.yaml"))
    problem = build(nav, mission)
    cut = load_map(REPO / "config" / "maps" / "floor_lab_cut_off.yaml")
    report("study floor (hurry: elevator -> lab)", problem, [
        ("why-not --via h3", lambda: ask(problem, Question(via=("h3",)))),
        ("why-not --avoid s2", lambda: ask(problem, Question(avoid=("s2",)))),
        (f"options (at most {max_points})", lambda: options(problem, max_points=max_points)),
        ("why-unreachable (s2-lab closed, s3 gone)", lambda: why_unreachable_change(nav, cut, mission)),
        ("Ask why_not avoid s2 (planner half, no DDS)", over_ask(problem, contrast_for(problem), "s2")),
    ])
    check_both(problem, "h3", "s2")


def lattice(side: int, max_points: int) -> None:
    free = Grid(np.zeros((side, side), dtype=np.int8), 1.0)
    rr, cc = np.mgrid[0:side, 0:side]
    # the straight way (the diagonal band) is private, so the QAs trade off against each other
    areas = Grid(np.where(np.abs(rr - cc) <= 2, 100, 0).astype(np.int8), 1.0)
    params = RoadmapParams(spacing=1.0)
    nav = build_roadmap(free, params, areas)
    start, goal = location_id(0, 0), location_id(side - 1, side - 1)
    mid = location_id(side - 1, 0)  # the far corner: a real detour
    mission = Mission("goal", load_mission_and_map(find_config("missions/hurry.yaml"))[0].profile, start, goal)
    problem = build(nav, mission)
    steps = plan_steps(problem.mdp, optimal_plan(problem.mdp).policy)  # outside the timing: to pick a place
    moves = [st["target"] for st in steps if st["action"] == "moveTo"]
    avoid = moves[len(moves) // 2]  # a location the plan passes
    walled = np.zeros((side, side), dtype=np.int8)
    walled[:, side // 2] = 100
    wall = Grid(walled, 1.0)
    report(f"{side} x {side} lattice ({start} -> {goal})", problem, [
        (f"why-not --via {mid}", lambda: ask(problem, Question(via=(mid,)))),
        (f"why-not --avoid {avoid}", lambda: ask(problem, Question(avoid=(avoid,)))),
        (f"options (at most {max_points})", lambda: options(problem, max_points=max_points)),
        ("why-unreachable (a wall across the grid)", lambda: why_unreachable_grid(wall, params, mission, areas)),
        (f"Ask why_not avoid {avoid} (planner half, no DDS)", over_ask(problem, contrast_for(problem), avoid)),
    ])
    check_both(problem, mid, avoid)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--side", type=int, default=100, help="lattice side in locations (default 100: 10,000)")
    ap.add_argument("--max-points", type=int, default=20, help="options: at most this many points (default 20)")
    args = ap.parse_args()
    print("Time per question beside one plain explanation of the same mission (one run).")
    floor(args.max_points)
    lattice(args.side, args.max_points)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
