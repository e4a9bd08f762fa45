"""Patrols at building scale: a round as a path, solved by the goal missions' exact path search.

Every move of a patrol is deterministic, so a deterministic patrol policy repeats one round:
a walk from the first waypoint through the others in order and back. The clocked model of
:func:`~explainable_nav.navigation.builder._patrol_mdp` pads each round to exactly
``max_steps_per_round`` (L) steps, so its long-run average per step is the round's sum / L and
its values per round are the round's sums; the constrained alternatives are deterministic
too (one round each). Minimising the average per step under ``E[q] <= theta`` is then the
resource-constrained shortest path over the **round graph**: states (location, leg), a leg's
waypoint reached moves on to the next leg, the first waypoint reached on the last leg ends
the round, and a round has at most L moves (one more resource). Its states are locations x
waypoints, not x L as well, so the round's length no longer grows the model.

The hop bound is handled as a relaxation: the search first runs without it; an answer of at
most L moves is then optimal for the bounded problem too (it is feasible there and the bounded
problem has fewer rounds); otherwise it is searched again with the moves as a second resource.
The relaxation's lower bounds hold for the bounded problem as well.

Two MDPs share the round graph's states and rows: ``paths`` (total criterion, the round's end
a goal) for the search, and ``mdp`` (average criterion, the round's end waits one zero-cost step
and starts the next round) for the explanation: a plan's occupation is 1 / (moves + 1) on its
round, so :func:`~explainable_nav.navigation.builder.per_round` states exactly the round's sums,
the clocked model's per-round values. Only the raw per-step averages (``per_step`` in JSON)
differ: the clocked model divides by L.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import breadth_first_order

from explainable_nav.core.alternatives import demoted_weights, differences
from explainable_nav.core.model import MDP, Action, Criterion, State, check_structure
from explainable_nav.core.constrained.paths import Cut, constrained_path
from explainable_nav.core.policy import Policy, evaluation_of
from explainable_nav.core.results import (Alternative, AlternativeSettings, ConstrainedResult, Contrast, Plan,
                                          SkipReason, Skipped, SolveStatus, relative_gap)
from explainable_nav.core.solve import TimeLimitReached
from explainable_nav.navigation.domain import DomainConstants
from explainable_nav.navigation.map import Area, Density, NavMap
from explainable_nav.navigation.profiles import CostProfile

# The clocked model has about (locations x L) states; above this many the round graph is used.
# Why: the study floor's patrols (a few thousand) keep the model they were validated on, and a
# 900-location patrol (~29,000) took 31 s in the clocked model's MILP where the search takes ms.
CLOCKED_STATES = 20_000


@dataclass(frozen=True)
class RoundModel:
    """The round graph of a patrol: ``paths`` for the search, ``mdp`` for the explanation (same
    states and rows; ``mdp`` has one more row, the end's wait), ``steps`` = L, the most moves of a
    round (None: no bound, the mission named none)."""

    paths: MDP
    mdp: MDP
    steps: int | None

    @property
    def moves(self) -> np.ndarray:
        """Rows of ``paths`` (all of them are moves)."""
        return np.arange(self.paths.n_rows)


def round_model(nav: NavMap, waypoints: tuple[str, ...], steps: int | None, qas: tuple, profile: CostProfile,
                domain: DomainConstants) -> RoundModel:
    """The round graph of a patrol of ``waypoints`` with at most ``steps`` moves a round (None:
    any number), built from the map's arrays (one numpy pass per field)."""
    arr = nav.arrays()
    n_all = len(arr.ids)
    where = {v: i for i, v in enumerate(arr.ids)}
    G = sp.csr_matrix((np.ones(arr.dst.size), arr.dst, arr.ptr), shape=(n_all, n_all))
    comp = np.sort(breadth_first_order(G, where[waypoints[0]], directed=False, return_predecessors=False))
    N = comp.size
    new_of = np.full(n_all, -1, dtype=np.int64)
    new_of[comp] = np.arange(N)
    locs = [arr.ids[i] for i in comp.tolist()]
    wp = np.array([new_of[where[w]] for w in waypoints], dtype=np.int64)
    n = wp.size
    speeds = np.array(domain.speeds, dtype=float)
    S = speeds.size
    end = n * N  # state index of the round's end; state (leg t, location v) is t * N + v

    deg = np.diff(arr.ptr)[comp]
    e_first = arr.ptr[comp]
    # one row per (state, corridor, speed): states in order, corridors in map order, speeds inside
    e_loc = np.repeat(np.arange(N), deg)
    e_idx = np.repeat(e_first - np.r_[0, np.cumsum(deg)[:-1]], deg) + np.arange(int(deg.sum()))
    e_dst = new_of[arr.dst[e_idx]]
    E = e_idx.size
    legs = np.repeat(np.arange(n), E * S)
    e_of = np.tile(np.repeat(np.arange(E), S), n)
    v_of = np.tile(np.arange(S), n * E)
    src = legs * N + e_loc[e_of]
    nb = e_dst[e_of]
    reach = nb == wp[legs]
    nxt_leg = np.where(reach, (legs + 1) % n, legs)
    dst = np.where(reach & (legs == 0), end, nxt_leg * N + nb)
    m = src.size

    level_names = tuple(domain.level_penalties())
    pen = np.array(list(domain.level_penalties().values()), dtype=float)
    area_level = np.array([level_names.index(domain.levels[a][0]) for a in Area])[arr.area[comp]]
    p_coll = np.array([domain.collision_probability[d] for d in Density], dtype=float)[arr.density[e_idx]]
    w = speeds[v_of]
    qa = np.zeros((m + 1, 3))
    qa[:m, 0] = arr.length[e_idx][e_of] / w
    qa[:m, 1] = np.where(w > domain.collision_above, p_coll[e_of], 0.0)
    ev = np.zeros((m + 1, len(level_names)))
    ev[np.arange(m), area_level[nb]] = 1.0
    qa[:, 2] = ev @ pen
    offset = np.r_[np.full(m, domain.step_offset + profile.moveto_offset()), 0.0]  # the wait pays nothing

    def name(t: int, v: int) -> str:
        return f"{locs[v]}>{waypoints[t]}.{t}"

    states = tuple(State(name(t, v), {"location": locs[v], "speed": None, "next": waypoints[t], "leg": t,
                                      "clock": 0 if (t == 1 % n and v == wp[0]) else None})
                   for t in range(n) for v in range(N)) + (
        State(f"{waypoints[0]}wait", {"location": waypoints[0], "speed": None, "next": None, "leg": None,
                                      "clock": None}),)
    pool = [Action(f"moveTo({locs[v]})@{w_:g}", {"type": "moveTo", "target": locs[v], "speed": float(w_)})
            for v in range(N) for w_ in domain.speeds]
    acts = [pool[i] for i in (nb * S + v_of).tolist()]
    start = (1 % n) * N + int(wp[0])
    n_states = n * N + 1
    initial = np.zeros(n_states)
    initial[start] = 1.0
    index = {st.name: i for i, st in enumerate(states)}
    sa_state = np.r_[src, end]
    P = sp.csr_matrix((np.ones(m + 1), np.r_[dst, start], np.arange(m + 2)), shape=(m + 1, n_states))
    common = dict(states=states, qas=qas, initial=initial, _index=index)
    cyc = MDP(criterion=Criterion.AVERAGE, goal=np.zeros(n_states, dtype=bool), sa_state=sa_state,
              sa_start=np.searchsorted(sa_state, np.arange(n_states + 1)), actions=tuple(acts) + (
                  Action("wait", {"type": "wait"}),), P=P, qa_values=qa, events={"intrusiveness": ev},
              offset=offset, **common)
    goal = np.zeros(n_states, dtype=bool)
    goal[end] = True
    paths = MDP(criterion=Criterion.TOTAL, goal=goal, sa_state=src,
                sa_start=np.searchsorted(src, np.arange(n_states + 1)), actions=tuple(acts), P=P[:m],
                qa_values=qa[:m], events={"intrusiveness": ev[:m]}, offset=offset[:m], **common)
    check_structure(cyc)
    check_structure(paths)
    return RoundModel(paths, cyc, steps)


# --- solving ------------------------------------------------------------------------
@dataclass(frozen=True)
class _Found:
    rows: np.ndarray | None  # the round (rows in order), None if none was found
    proven: bool
    bound: float | None


def _search(rm: RoundModel, cost: np.ndarray, res: np.ndarray, theta: np.ndarray, time_limit: float,
            known: list[np.ndarray]) -> _Found | str:
    """The cheapest round under ``cost`` with ``res`` sums <= ``theta`` and at most L moves
    (module docstring: the relaxation first), or :data:`INFEASIBLE`."""
    t0 = time.perf_counter()
    rows = rm.moves
    found = constrained_path(rm.paths, rows, cost, res, theta, time_limit=time_limit, known=known)
    bound = None
    if isinstance(found, Cut):
        bound = found.bound
        found = found.rows
        if found is not None and _within(rm, found):
            return _Found(found, False, bound)
    elif isinstance(found, str):
        return found
    elif found is not None and _within(rm, found):
        return _Found(found, True, float(cost[found].sum()))
    if rm.steps is None:  # the label cap
        return _Found(None, False, bound)
    # too many moves (or the label cap): the moves as one more resource
    left = max(time_limit - (time.perf_counter() - t0), 0.01)
    hops = np.ones((1, rows.size))
    again = constrained_path(rm.paths, rows, cost, np.r_[res.reshape(-1, rows.size), hops],
                             np.r_[theta, rm.steps], time_limit=left,
                             known=[k for k in known if _within(rm, k)])
    if isinstance(again, str):
        return again
    if again is None:
        return _Found(None, False, bound)
    if isinstance(again, Cut):
        b = again.bound if bound is None else max(bound, again.bound)
        return _Found(again.rows, False, b)
    return _Found(again, True, float(cost[again].sum()))


def _within(rm: RoundModel, rows: np.ndarray) -> bool:
    return rm.steps is None or rows.size <= rm.steps


def round_plan(rm: RoundModel, path: np.ndarray) -> Plan:
    """The average-criterion plan that repeats the round ``path``: its rows, the end's wait, and
    on the states it never visits their first row (never reached, so never evaluated)."""
    mdp = rm.mdp
    st = mdp.sa_state[path]
    nxt = mdp.P[path].indices
    if not (np.array_equal(nxt[:-1], st[1:]) and rm.paths.goal[nxt[-1]] and rm.paths.initial[st[0]] > 0
            and np.unique(st).size == st.size):  # a wrong path would be stated as a round: refuse it
        raise RuntimeError("patrol: the path search returned a walk that is not one round; please report it")
    rows = mdp.sa_start[:-1].copy()
    rows[mdp.sa_state[path]] = path
    x = np.zeros(mdp.n_states)
    x[mdp.sa_state[path]] = 1.0
    x[-1] = 1.0  # the end's wait
    x /= path.size + 1  # one visit per state a round, a round is moves + 1 steps
    policy = Policy(rows)
    return Plan(policy, evaluation_of(mdp, policy, x, None))


def round_contrast(rm: RoundModel, settings: AlternativeSettings) -> Contrast:
    """:func:`~explainable_nav.core.alternatives.find_alternatives` for a patrol on the round graph:
    the same rules, thresholds and tolerances on the clocked model's per-step values (a
    round's sums / L; without a bound L, per round), so the same alternatives; each search gets
    ``settings.time_limit``."""
    paths, mdp, L = rm.paths, rm.mdp, float(rm.steps or 1)
    qa_cols = paths.qa_values.T
    names = mdp.qa_names
    tol = settings.tolerance
    hops = np.ones((1, paths.n_rows))
    found = _search(rm, paths.cost(), hops[:0], np.zeros(0), settings.time_limit, [])
    if isinstance(found, str) or found.rows is None or not found.proven:
        raise TimeLimitReached(f"the patrol's best round was not found within {settings.time_limit:g} s; "
                               "raise the time limit (--time-limit, alternatives.time_limit)")
    sol_rows = found.rows
    solution = round_plan(rm, sol_rows)

    def per_step(rows: np.ndarray) -> dict[str, float]:  # the clocked model's values
        return {q: float(qa_cols[i, rows].sum()) / L for i, q in enumerate(names)}

    sol = per_step(sol_rows)
    order = settings.order or names
    alternatives: list[Alternative] = []
    skipped: list[Skipped] = []
    for qa in order:
        i = mdp.qa_index(qa)
        qa = names[i]
        earlier = next((a for a in alternatives if qa in a.gains), None)
        if earlier is not None:
            skipped.append(Skipped(qa, SkipReason.IMPROVED_BY_EARLIER, earlier.improves))
            continue
        t0 = time.perf_counter()
        best = _search(rm, qa_cols[i], hops[:0], np.zeros(0), 0.5 * settings.time_limit, [])
        if not isinstance(best, str) and best.proven and sol[qa] <= float(qa_cols[i, best.rows].sum()) / L + tol:
            skipped.append(Skipped(qa, SkipReason.ALREADY_BEST))
            continue
        theta = settings.improvement_for(qa).threshold(sol[qa]) * L
        cost = paths.cost(demoted_weights(mdp, qa, settings.demote))
        left = max(settings.time_limit - (time.perf_counter() - t0), 0.01)
        got = _search(rm, cost, qa_cols[i][None], np.array([theta]), left, [np.asarray(sol_rows)])
        if isinstance(got, str):
            skipped.append(Skipped(qa, SkipReason.INFEASIBLE, "no deterministic policy meets the constraints"))
            continue
        if got.rows is None:
            skipped.append(Skipped(qa, SkipReason.TIME_LIMIT, "path search stopped at the time limit with no "
                                   f"feasible round; lower bound {got.bound}"))
            continue
        alt = per_step(got.rows)
        gains, losses = differences(sol, alt, names, tol)
        if qa not in gains:
            skipped.append(Skipped(qa, SkipReason.INFEASIBLE,
                                   f"no policy improves {qa} by more than the tolerance {tol:g}"))
            continue
        value = float(cost[got.rows].sum())
        gap = 0.0 if got.proven else relative_gap(value, got.bound)
        alternatives.append(Alternative(qa, round_plan(rm, got.rows), theta / (sol_rows.size + 1), gains, losses,
                                        proven_optimal=got.proven, gap=gap))
    return Contrast(mdp, solution, tuple(alternatives), tuple(skipped), settings)



def round_of(rm: RoundModel, plan: Plan) -> np.ndarray:
    """The round (rows of ``paths`` in order) that a plan of :func:`round_plan` repeats."""
    P, rows = rm.paths.P, plan.policy.rows
    v, out = int(np.flatnonzero(rm.paths.initial)[0]), []
    while not rm.paths.goal[v] and len(out) <= rm.paths.n_states:
        out.append(int(rows[v]))
        v = int(P.indices[P.indptr[rows[v]]])
    return np.array(out, dtype=np.int64)


def round_why_not(rm: RoundModel, solution: Plan, qa: str, amount: float,
                  settings: AlternativeSettings) -> ConstrainedResult:
    """"Why not improve ``qa`` by ``amount`` per round?" on the round graph: the cheapest round
    under the MDP's weights with ``qa`` per round <= the solution's - ``amount`` (as
    :func:`~explainable_nav.core.alternatives.why_not` on the clocked model)."""
    t0 = time.perf_counter()
    i = rm.mdp.qa_index(qa)
    sol = round_of(rm, solution)
    col = rm.paths.qa_values[:, i]
    theta = float(col[sol].sum()) - float(amount)
    cost = rm.paths.cost()
    got = _search(rm, cost, col[None], np.array([theta]), settings.time_limit, [sol])
    seconds = time.perf_counter() - t0
    if isinstance(got, str):
        return ConstrainedResult(SolveStatus.INFEASIBLE, seconds=seconds,
                                 message="no deterministic policy meets the constraints")
    if got.rows is None:
        return ConstrainedResult(SolveStatus.TIME_LIMIT, seconds=seconds, proven=False, bound=got.bound,
                                 message="path search stopped at the time limit with no feasible round")
    value = float(cost[got.rows].sum())
    status = SolveStatus.OPTIMAL if got.proven else SolveStatus.TIME_LIMIT
    return ConstrainedResult(status, round_plan(rm, got.rows), value, {}, seconds, proven=got.proven,
                             bound=value if got.proven else got.bound,
                             gap=0.0 if got.proven else relative_gap(value, got.bound))


def best_plan(problem) -> Plan:
    """The problem's optimal plan: the cheapest round on a round graph (the engine's average-cost
    optimum would minimise the round's cost per move, not per round), else the engine's."""
    if problem.rounds is None:
        from explainable_nav.core.solve import optimal_plan

        return optimal_plan(problem.mdp)
    rm = problem.rounds
    found = _search(rm, rm.paths.cost(), np.ones((0, rm.paths.n_rows)), np.zeros(0), 30.0, [])
    if isinstance(found, str) or found.rows is None or not found.proven:
        raise TimeLimitReached("the patrol's best round was not found within 30 s")
    return round_plan(rm, found.rows)


def round_why_not_contrast(rm: RoundModel, contrast: Contrast, qa: str, amount: float,
                           detail: str = "") -> tuple[Contrast, ConstrainedResult]:
    """:func:`~explainable_nav.core.alternatives.why_not_contrast` on the round graph; ``amount``
    per round. Gains and losses compare the rounds' sums (the plans' per-step averages divide by
    different round lengths here)."""
    import dataclasses

    name = rm.mdp.qa(qa).name
    res = round_why_not(rm, contrast.solution, name, amount, contrast.settings)
    sol_rows = round_of(rm, contrast.solution)
    cols = rm.paths.qa_values.T
    names = rm.mdp.qa_names

    def sums(rows: np.ndarray) -> dict[str, float]:
        return {q: float(cols[i, rows].sum()) for i, q in enumerate(names)}

    theta = sums(sol_rows)[name] - float(amount)
    raw_theta = theta / (sol_rows.size + 1)  # in the solution plan's per-step units, as Skipped/Alternative keep
    if res.status in (SolveStatus.OPTIMAL, SolveStatus.TIME_LIMIT) and res.plan is not None:
        gains, losses = differences(sums(sol_rows), sums(round_of(rm, res.plan)), names, contrast.settings.tolerance)
        proven = res.status is SolveStatus.OPTIMAL and res.proven
        alt = Alternative(name, res.plan, raw_theta, gains, losses, proven_optimal=proven,
                          gap=0.0 if proven else res.gap)
        return dataclasses.replace(contrast, alternatives=(alt,), skipped=()), res
    reason = SkipReason.TIME_LIMIT if res.status is SolveStatus.TIME_LIMIT else SkipReason.INFEASIBLE
    skip = Skipped(name, reason, detail or f"no plan has an expected {name} <= {theta:.6g} per round",
                   raw_theta if reason is SkipReason.INFEASIBLE else None)
    return dataclasses.replace(contrast, alternatives=(), skipped=(skip,)), res
