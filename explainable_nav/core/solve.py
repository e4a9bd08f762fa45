"""Optimal deterministic policies for the scalarised cost, under both criteria.

- ``total`` (SSP): policy iteration over the rows a proper policy can use
  (:func:`~explainable_nav.core.graph.proper_rows`), started from a proper policy.
  An action is switched only on a strict improvement, which keeps every iterate
  proper even with zero-cost cycles (see :func:`_policy_iteration_total`).
- ``average``: Puterman's multichain dual LP (Puterman 1994, section 9.3) solved by
  simplex, with the policy recovered from the basic solution, transient states included.

Reported values always come from :func:`~explainable_nav.core.policy.evaluate`.

>>> from explainable_nav.core.model import QA, build_mdp
>>> m = build_mdp("total", {"s": 1.0}, [QA("t", "standard", unit="second")], goals=["g"],
...     transitions=[("s", "slow", {"g": 1.0}, {"t": 5.0}),
...                  ("s", "fast", {"g": 1.0}, {"t": 2.0})])
>>> plan = optimal_plan(m)
>>> plan.policy.as_dict(m), plan.cost
({'s': 'fast'}, 2.0)
>>> best_value(m, "t")
2.0
"""

from __future__ import annotations

import time
from typing import Mapping, Sequence

import numpy as np
import scipy.sparse as sp

from explainable_nav.core import lp
from explainable_nav.core.average import optimal_average
from explainable_nav.core.cache import memo
from explainable_nav.core.chain import solve_transient
from explainable_nav.core.graph import hop_distances, proper_rows, reach
from explainable_nav.core.model import MDP, Criterion, ModelError
from explainable_nav.errors import ExplainableNavError
from explainable_nav.core.constrained.paths import ReverseGraph
from explainable_nav.core.policy import Policy, chain_matrix, evaluate
from explainable_nav.core.results import Plan

Weights = Mapping[str, float] | Sequence[float] | None

def cached_proper_rows(mdp: MDP) -> np.ndarray:
    return memo(mdp, "proper_rows", lambda: proper_rows(mdp))

# Relative margin a Q-value must beat the current value by before policy iteration
# switches action: far below any cost difference that matters (the original's tie-
# breaking offset is 1e-4 per action), far above the round-off of a sparse solve.
IMPROVE_TOL = 1e-9
LP_IPM_ROWS = 2000  # state-action rows above which the multichain LP uses IPM + crossover
# Rows above which the average criterion is first tried by iteration with an exact optimality
# check (core/average.py; the LP when it cannot certify within half the time). Below, the LP as
# always: its second stage searches the whole optimal face for the tie-break, the iteration only
# the rows conserving for one (g*, h*). Measured on the pow benchmark (31,620 rows): HiGHS did not
# finish in 9 minutes, the iteration certifies the optimum in ~1-2 s.
ITERATE_ROWS = 10_000
# Share of the states above which re-solving a policy's values from scratch is cheaper than
# finding and solving the ancestors of its changed states (see :func:`revalue`).
REVALUE_SHARE = 0.5


class TimeLimitReached(ExplainableNavError, RuntimeError):
    """An unconstrained solve (the average-cost LP) did not finish within its time limit: the
    input may be fine, the time was not (the CLI reports it in one line, as every
    :class:`~explainable_nav.errors.ExplainableNavError`)."""


def optimal_plan(mdp: MDP, weights: Weights = None, time_limit: float | None = None) -> Plan:
    """The optimal deterministic stationary policy for the cost under ``weights``
    (default: the MDP's), evaluated exactly (its ``cost`` is under the same weights).
    ``time_limit`` (seconds) bounds the average-cost LP: :class:`TimeLimitReached` past it."""
    w = mdp.weight_vector(weights)
    # With a zero weight, policies that differ only in that QA tie; among the optimal ones
    # take one minimising the sum of all normalised QAs, so no dominated policy is returned.
    secondary = (mdp.qa_values / mdp.scales).sum(axis=1) if np.any(w == 0) else None
    policy = optimal_policy(mdp, mdp.cost(weights), secondary, time_limit=time_limit)
    return Plan(policy, evaluate(mdp, policy, weights))


def best_value(mdp: MDP, qa: str, time_limit: float | None = None) -> float:
    """The minimum achievable E[qa] over deterministic policies (proper ones for ``total``),
    offsets and other QAs ignored; :class:`TimeLimitReached` past ``time_limit`` seconds (not
    cached: a later call with more time tries again)."""
    i = mdp.qa_index(qa)

    def compute() -> float:
        policy = optimal_policy(mdp, mdp.qa_values[:, i].astype(float), time_limit=time_limit)
        return evaluate(mdp, policy).qa[mdp.qas[i].name]

    return memo(mdp, f"best_value_{i}", compute)  # weight-independent


def optimal_policy(mdp: MDP, cost: np.ndarray, secondary: np.ndarray | None = None,
                   time_limit: float | None = None) -> Policy:
    """The optimal deterministic policy for an arbitrary per-row cost vector (>= 0);
    with ``secondary``, the one among the optimal policies that minimises that cost.
    ``time_limit`` bounds the average-cost LP (policy iteration for ``total`` always ends)."""
    cost = np.asarray(cost, dtype=float)
    if cost.shape != (mdp.n_rows,):
        raise ModelError(f"cost: expected {mdp.n_rows} values, got {cost.shape}")
    if mdp.criterion is Criterion.TOTAL:
        if secondary is None and memo(mdp, "deterministic", lambda: _is_deterministic(mdp)):
            return _shortest_paths_total(mdp, cost)
        policy, J = _policy_iteration_total(mdp, cost)
        if secondary is None:
            return policy
        # The optimal proper policies are the proper ones using only rows greedy for J*.
        rows = cached_proper_rows(mdp)
        q = cost[rows] + row_matrix(mdp, rows) @ J
        tight = q <= J[mdp.sa_state[rows]] + IMPROVE_TOL * (1.0 + np.abs(J[mdp.sa_state[rows]]))
        return _policy_iteration_total(mdp, np.asarray(secondary, dtype=float), rows[tight])[0]
    return _multichain_lp(mdp, cost, secondary, time_limit)


# --- total cost (SSP) -------------------------------------------------------------

def proper_start(mdp: MDP, rows: np.ndarray, cost: np.ndarray | None = None) -> np.ndarray:
    """A proper policy over ``rows`` (rows per state, -1 elsewhere), by attractor layers.

    Layer 0 is the goal; a state joins the next layer with a row (from ``rows``, whose
    successors all lie in the almost-sure set) that reaches an earlier layer with positive
    probability, the cheapest such row if ``cost`` is given. Every state then moves to a
    lower layer with positive probability and never leaves the set, so the goal is
    reached with probability 1.
    """
    n = mdp.n_states
    S = row_matrix(mdp, rows)
    row_state = mdp.sa_state[rows]
    order_key = cost[rows] if cost is not None else np.zeros(rows.size)
    # A state's layer is its hop distance to the goal over (state -> successor) edges of ``rows``:
    # one breadth-first Dijkstra on the reversed graph instead of one matrix product per layer.
    succ_state = np.repeat(row_state, np.diff(S.indptr))
    ri = np.r_[S.indices, np.full(int(mdp.goal.sum()), n)]
    rj = np.r_[succ_state, np.flatnonzero(mdp.goal)]
    G = sp.csr_matrix((np.ones(ri.size), (ri, rj)), shape=(n + 1, n + 1))
    layer = hop_distances(G, n)[:n] - 1
    policy = np.full(n, -1, dtype=np.int64)
    # candidate rows: a successor one layer down (the earlier layers are reached by then)
    hit = np.zeros(rows.size, dtype=bool)
    step = layer[S.indices] <= layer[succ_state] - 1
    hit[np.repeat(np.arange(rows.size), np.diff(S.indptr))[step]] = True
    cand = np.flatnonzero(hit & np.isfinite(layer[row_state]) & ~mdp.goal[row_state])
    if cand.size:  # cheapest per state, ties: the first row (candidates are grouped by state)
        chosen = cand[first_minima(row_state[cand], order_key[cand])]
        policy[row_state[chosen]] = rows[chosen]
    return policy


def first_minima(group: np.ndarray, key: np.ndarray) -> np.ndarray:
    """Per run of equal ``group`` values (grouped, nonempty), the index of its first smallest
    ``key``; one index per run, in order."""
    seg = np.flatnonzero(np.r_[True, group[1:] != group[:-1]])
    best = np.minimum.reduceat(key, seg)
    idx = np.flatnonzero(key <= np.repeat(best, np.diff(np.r_[seg, key.size])))
    return idx[np.r_[True, group[idx[1:]] != group[idx[:-1]]]]


def row_matrix(mdp: MDP, rows: np.ndarray) -> sp.csr_matrix:
    """``mdp.P[rows]``, without the copy when ``rows`` are all rows in order (often: every row
    of a model can be part of a proper policy)."""
    if rows.size == mdp.n_rows and np.array_equal(rows, np.arange(rows.size)):
        return mdp.P
    return mdp.P[rows]


def _is_deterministic(mdp: MDP) -> bool:
    rows = cached_proper_rows(mdp)
    return bool(rows.size) and bool(np.all(np.diff(row_matrix(mdp, rows).indptr) == 1))


def _shortest_paths_total(mdp: MDP, cost: np.ndarray) -> Policy:
    """Deterministic moves: an optimal proper policy is a shortest-path tree to the goals
    (Dijkstra from a super-goal on the reversed graph; zero-cost edges are kept as explicit
    zeros, and the tree cannot close a zero-cost cycle, unlike picking any greedy row)."""
    rows = cached_proper_rows(mdp)
    src = mdp.sa_state[rows]
    dst = mdp.P[rows].indices.astype(np.int64)
    g = memo(mdp, "reverse_graph", lambda: ReverseGraph(mdp.n_states, np.flatnonzero(mdp.goal), src, dst))
    w = cost[rows]
    _, pred = g.dijkstra(w)
    policy = np.full(mdp.n_states, -1, dtype=np.int64)
    live = np.flatnonzero((pred >= 0) & (pred < mdp.n_states) & ~mdp.goal)
    if live.size:
        policy[live] = rows[g.next_edges(w, live, pred[live])]
    return Policy(policy)


def policy_values(mdp: MDP, policy: np.ndarray, cost: np.ndarray) -> np.ndarray:
    """Exact expected total ``cost`` per state under a proper ``policy`` (rows per state, -1 on
    goals and on states it does not cover, whose successors it never reaches): 0 off the policy."""
    # all n states, the value 0 where the policy has no row
    return solve_transient(chain_matrix(mdp, policy), np.where(policy >= 0, cost[policy], 0.0))


def _policy_iteration_total(mdp: MDP, cost: np.ndarray, rows: np.ndarray | None = None
                            ) -> tuple[Policy, np.ndarray]:
    """Policy iteration over proper rows from a proper policy.

    Why it stays proper: let mu be proper with values J and mu' switch only where
    Q(s, mu'(s)) < J(s) strictly. If mu' had a closed class C avoiding the goal, then
    summing J >= c + P J over C with mu''s stationary distribution pi on C gives
    pi.c <= 0 with strict inequality if any state of C switched; costs are >= 0, so no
    state of C switched, i.e. C is closed under mu too: impossible as mu is proper.
    The usual monotonicity argument then gives termination at an optimal proper policy.
    ``rows`` (default: all proper rows) must keep every successor among states they cover.
    Returns the policy and its values J (0 on goals).
    """
    if rows is None:
        rows = cached_proper_rows(mdp)
    policy = proper_start(mdp, rows, cost)
    live = np.flatnonzero(policy >= 0)
    n = mdp.n_states
    if not live.size:
        return Policy(policy), np.zeros(n)
    row_state = mdp.sa_state[rows]
    # rows grouped by state (proper_rows keeps the MDP's order): segment starts
    seg = np.flatnonzero(np.r_[True, row_state[1:] != row_state[:-1]])
    seg_state = row_state[seg]
    P_rows = row_matrix(mdp, rows)
    c_rows = cost[rows]
    J = policy_values(mdp, policy, cost)
    for _ in range(10 * n + 10):
        q = c_rows + P_rows @ J
        best = np.minimum.reduceat(q, seg)
        better = best < J[seg_state] - IMPROVE_TOL * (1.0 + np.abs(J[seg_state]))
        if not better.any():
            return Policy(policy), J
        # the best row of each improving state: first row reaching the segment minimum
        changed = seg_state[better]
        policy[changed] = rows[first_minima(row_state, q)[better]]
        J = revalue(mdp, policy, cost, J, changed)
    raise RuntimeError("policy iteration did not converge")  # pragma: no cover


def revalue(mdp: MDP, policy: np.ndarray, cost: np.ndarray, J: np.ndarray, changed: np.ndarray) -> np.ndarray:
    """:func:`policy_values` of ``policy``, given the values ``J`` of a policy that differs from
    it only on the states ``changed``.

    A state whose chain never reaches a changed state follows the same chain as before, so its
    value is still ``J``; only the ancestors of ``changed`` (themselves included) are solved for,
    with the others' values as constants. Policy iteration's later steps often change a few states
    near the goal, so this is a solve on a few hundred states instead of all of them (wlan2:
    393 and 2 of 28,480). When more than :data:`REVALUE_SHARE` of the states are ancestors, the
    whole solve is the cheaper one.
    """
    Q = chain_matrix(mdp, policy)
    b = np.where(policy >= 0, cost[policy], 0.0)
    mask = np.zeros(mdp.n_states, dtype=bool)
    mask[changed] = True
    up = reach(Q, np.arange(mdp.n_states), mask, backward=True)
    if np.count_nonzero(up) > REVALUE_SHARE * mdp.n_states:
        return solve_transient(Q, b)  # policy_values, with the chain already built
    idx = np.flatnonzero(up)
    Q_up = Q[idx]
    rhs = b[idx] + Q_up @ np.where(up, 0.0, J)
    out = J.copy()
    out[idx] = solve_transient(Q_up[:, idx], rhs)
    return out


# --- long-run average cost (multichain) ------------------------------------------

def multichain_matrices(mdp: MDP) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """``E`` (n x m) state-of-row indicator and ``E - P^T``, the blocks of eq. (2)."""
    n, m = mdp.n_states, mdp.n_rows
    E = sp.csr_matrix((np.ones(m), (mdp.sa_state, np.arange(m))), shape=(n, m))
    return E, (E - mdp.P.T).tocsr()


def _multichain_lp(mdp: MDP, cost: np.ndarray, secondary: np.ndarray | None = None,
                   time_limit: float | None = None) -> Policy:
    """Puterman's multichain dual LP, with a strictly positive start weight.

    min c.x  s.t.  (E - P^T) x = 0,  E x + (E - P^T) y = alpha',  x, y >= 0.
    With alpha' > 0 on every state, Puterman's Theorem 9.3.8 recovers an optimal
    deterministic policy from a basic optimal solution: x's action on states with
    x_s > 0, y's action on the others. A policy optimal for such an alpha' is optimal
    from every state (a uniformly optimal deterministic policy exists, and alpha' > 0
    forces the gain to be the pointwise minimum), hence from the real initial
    distribution; using the real alpha, which is 0 on most states, would leave the
    theorem's premise unmet.
    """
    n, m = mdp.n_states, mdp.n_rows
    t0 = time.perf_counter()
    if m > ITERATE_ROWS:
        rows = optimal_average(mdp, cost, None if time_limit is None else 0.5 * time_limit, secondary)
        if rows is not None:
            return Policy(rows)
        if time_limit is not None:
            time_limit = max(time_limit - (time.perf_counter() - t0), 0.01)
    E, D = multichain_matrices(mdp)
    alpha = 0.5 * mdp.initial + 0.5 / n
    Z = sp.csr_matrix((n, m))
    A = sp.bmat([[D, Z], [E, D]], format="csc")
    rhs = np.r_[np.zeros(n), alpha]
    c = np.r_[cost, np.zeros(m)]
    lo, hi = np.zeros(2 * m), np.full(2 * m, lp.INF)
    big = m > LP_IPM_ROWS  # crossover still returns a basic solution, as recovery needs
    t0 = time.perf_counter()

    def left() -> float | None:
        return None if time_limit is None else max(time_limit - (time.perf_counter() - t0), 0.01)

    res = lp.solve(c, A, rhs, rhs, lo, hi, simplex=not big, ipm=big, time_limit=left())
    if res.status not in ("optimal", "time_limit") and big:  # IPM trouble (badly scaled costs): simplex then
        big = False
        res = lp.solve(c, A, rhs, rhs, lo, hi, simplex=True, time_limit=left())
    if res.status == "time_limit" or (time_limit is not None and time.perf_counter() - t0 > time_limit):
        raise TimeLimitReached(f"the average-cost LP ({n} states, {m} rows) did not finish within "
                               f"{time_limit:g} s; raise the time limit (--time-limit, alternatives.time_limit)")
    if res.status != "optimal":
        raise RuntimeError(f"multichain LP: HiGHS status {res.status} {res.message}")
    if secondary is not None and res.reduced_costs is not None:
        # Second stage over the optimal face. By complementary slackness with the optimal
        # dual, the optimal face is exactly {feasible, zero on columns of positive reduced
        # cost}: a face given by bounds, so its basic solutions are vertices of the
        # polytope and Theorem 9.3.8's recovery still applies.
        hi2 = hi.copy()
        hi2[res.reduced_costs > IMPROVE_TOL * (1.0 + np.abs(c))] = 0.0
        res2 = lp.solve(np.r_[np.asarray(secondary, dtype=float), np.zeros(m)], A, rhs, rhs, lo, hi2,
                        simplex=not big, ipm=big, time_limit=left())
        if res2.status == "optimal":
            res = res2
    x, y = res.x[:m], res.x[m:]
    return Policy(recover_multichain(mdp, x, y))


def recover_multichain(mdp: MDP, x: np.ndarray, y: np.ndarray, tol: float = 1e-10) -> np.ndarray:
    """Rows of a deterministic policy from (x, y): x's largest row where the state has
    x-mass, else y's largest, else the state's first row (such states carry no flow)."""
    n = mdp.n_states
    st = mdp.sa_state
    xs = np.bincount(st, weights=x, minlength=n)
    ys = np.bincount(st, weights=y, minlength=n)
    key = np.where(xs[st] > tol, x, np.where(ys[st] > tol, y, 0.0))
    order = np.lexsort((-key, st))  # per state, largest key first; ties: the first row
    first = np.r_[True, st[order[1:]] != st[order[:-1]]]
    policy = np.full(n, -1, dtype=np.int64)
    policy[st[order[first]]] = order[first]
    return policy
