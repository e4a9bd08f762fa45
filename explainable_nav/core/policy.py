"""Deterministic stationary policies and their exact evaluation, under both criteria.

Every value the package reports comes from :func:`evaluate`, never from an LP or
MILP objective: those can differ from the recovered policy's true value.

>>> from explainable_nav.core.model import QA, build_mdp
>>> m = build_mdp("total", {"s": 1.0}, [QA("t", "standard", unit="second")], goals=["g"],
...     transitions=[("s", "a", {"s": 0.5, "g": 0.5}, {"t": 1.0})])
>>> ev = evaluate(m, Policy.from_actions(m, {"s": "a"}))
>>> round(ev.qa["t"], 9)   # a geometric number of steps with mean 2
2.0
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Mapping

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import breadth_first_order, connected_components

from explainable_nav.core.cache import memo
from explainable_nav.core.chain import solve_transient
from explainable_nav.core.graph import reach as reach_states
from explainable_nav.core.model import MDP, Criterion, ModelError
from explainable_nav.errors import ExplainableNavError


class PolicyError(ExplainableNavError, ValueError):
    """A policy that cannot be evaluated (missing action, improper under 'total')."""


@dataclass(frozen=True, eq=False)
class Policy:
    """One row index per state (``-1``: no action, for goals and unreached states)."""

    rows: np.ndarray

    @classmethod
    def from_actions(cls, mdp: MDP, actions: Mapping[str, str]) -> "Policy":
        rows = np.full(mdp.n_states, -1, dtype=np.int64)
        for state, action in actions.items():
            rows[mdp.state_index(state)] = mdp.row_of(state, action)
        return cls(rows)

    def action(self, mdp: MDP, state: int) -> str | None:
        r = int(self.rows[state])
        return None if r < 0 else mdp.actions[r].name

    def as_dict(self, mdp: MDP, only_reachable: bool = True) -> dict[str, str]:
        """``{state name: action name}``, by default only over states the policy reaches."""
        mask = reachable_under(mdp, self) if only_reachable else np.ones(mdp.n_states, dtype=bool)
        return {mdp.states[s].name: mdp.actions[r].name
                for s, r in enumerate(self.rows) if r >= 0 and mask[s]}

    def same_as(self, mdp: MDP, other: "Policy") -> bool:
        """Equal on every state either policy reaches (unreached states do not matter)."""
        a, b = self.as_dict(mdp), other.as_dict(mdp)
        return a == b


@dataclass(frozen=True)
class Evaluation:
    """Exact values of a policy: per QA, per nonstandard level, the scalarised cost.

    Under ``total`` they are expected totals until the goal; under ``average``,
    long-run averages per step. ``cost`` is the scalarised cost under the MDP's
    weights (offsets included). ``occupation`` is the expected number of visits
    (total) or the long-run frequency (average) of each state.
    """

    qa: dict[str, float]
    events: dict[str, dict[str, float]]
    cost: float
    occupation: np.ndarray


def _policy_matrix(mdp: MDP, policy: Policy, states: np.ndarray) -> sp.csr_matrix:
    return mdp.P[policy.rows[states]][:, states]


def chain_matrix(mdp: MDP, rows: np.ndarray) -> sp.csr_matrix:
    """The n x n transition matrix of a policy given as ``rows`` per state, an empty row where
    it is -1: one row gather of P, no column slice."""
    P_ext = memo(mdp, "P_empty_row", lambda: sp.csr_matrix(
        (mdp.P.data, mdp.P.indices, np.r_[mdp.P.indptr, mdp.P.indptr[-1]]), shape=(mdp.n_rows + 1, mdp.n_states)))
    return P_ext[np.where(rows >= 0, rows, mdp.n_rows)]


def reachable_under(mdp: MDP, policy: Policy) -> np.ndarray:
    """States reachable from the initial distribution when following ``policy``."""
    n = mdp.n_states
    has = policy.rows >= 0
    idx = np.flatnonzero(has)
    Pp = mdp.P[policy.rows[idx]]  # one row slice; the search runs in csgraph, not Python
    counts = np.zeros(n + 1, dtype=np.int64)
    counts[idx] = np.diff(Pp.indptr)
    init = np.flatnonzero(mdp.initial > 0)
    counts[n] = init.size  # a super-source pointing at the initial states
    G = sp.csr_matrix((np.ones(Pp.nnz + init.size), np.r_[Pp.indices, init],
                       np.r_[0, np.cumsum(counts)]), shape=(n + 1, n + 1))
    order = breadth_first_order(G, n, directed=True, return_predecessors=False)
    seen = np.zeros(n + 1, dtype=bool)
    seen[order] = True
    seen = seen[:n]
    bad = np.flatnonzero(seen & ~has & ~mdp.goal)
    if bad.size:
        raise PolicyError(f"policy: no action in reachable state '{mdp.states[bad[0]].name}'")
    return seen


def occupation(mdp: MDP, policy: Policy) -> np.ndarray:
    """Expected visits per state (total) or long-run state frequencies (average)."""
    reach = reachable_under(mdp, policy)
    if mdp.criterion is Criterion.TOTAL:
        return _visits_total(mdp, policy, reach)
    return _frequencies_average(mdp, policy, reach)


def _visits_total(mdp: MDP, policy: Policy, reach: np.ndarray) -> np.ndarray:
    T = np.flatnonzero(reach & ~mdp.goal)
    x = np.zeros(mdp.n_states)
    if not T.size:
        return x
    Q, to_goal = _sub_chain(mdp, policy.rows[T], T)
    # A finite chain reaches the goal w.p.1 iff every reachable state can reach it.
    can = reach_states(Q, np.arange(T.size), to_goal, backward=True)
    if not can.all():
        s = T[np.flatnonzero(~can)[0]]
        raise PolicyError(f"policy is improper: from state '{mdp.states[s].name}' it never reaches a goal")
    x[T] = solve_transient(Q, mdp.initial[T], transpose=True)
    return np.maximum(x, 0.0)


def _sub_chain(mdp: MDP, rows: np.ndarray, T: np.ndarray) -> tuple[sp.csr_matrix, np.ndarray]:
    """The chain of ``rows`` (one per state of ``T``) restricted to ``T``, and which of them can
    step into a goal; every successor must be in ``T`` or a goal. One row gather and a column
    map (a column slice of P costs O(n) per call, a lot when T is a 100-state path)."""
    R = mdp.P[rows]
    k = T.size
    col = np.full(mdp.n_states, -1, dtype=np.int64)
    col[T] = np.arange(k)
    c = col[R.indices]
    keep = c >= 0
    owner = np.repeat(np.arange(k), np.diff(R.indptr))
    to_goal = np.zeros(k, dtype=bool)
    to_goal[owner[mdp.goal[R.indices]]] = True
    indptr = np.r_[0, np.cumsum(np.bincount(owner[keep], minlength=k))]
    return sp.csr_matrix((R.data[keep], c[keep], indptr), shape=(k, k)), to_goal


def _frequencies_average(mdp: MDP, policy: Policy, reach: np.ndarray) -> np.ndarray:
    R = np.flatnonzero(reach)
    Pr = _policy_matrix(mdp, policy, R)
    n_comp, label = connected_components(Pr, directed=True, connection="strong")
    # A strongly connected component is recurrent iff no edge leaves it.
    coo = Pr.tocoo()
    leaves = np.zeros(n_comp, dtype=bool)
    leaves[label[coo.row][label[coo.row] != label[coo.col]]] = True
    recurrent = ~leaves
    trans = ~recurrent[label]
    freq = np.zeros(R.size)
    init = mdp.initial[R]
    # Probability mass that ends in each recurrent class.
    mass = np.bincount(label, weights=init * ~trans, minlength=n_comp)
    Ti = np.flatnonzero(trans)
    if Ti.size:
        Q = Pr[Ti][:, Ti]
        y = solve_transient(Q, init[Ti], transpose=True)
        flow = sp.csr_matrix(y.reshape(1, -1)) @ Pr[Ti]
        flow = np.asarray(flow.todense()).ravel()
        mass += np.bincount(label, weights=flow * ~trans, minlength=n_comp)
    for c in np.flatnonzero(recurrent & (mass > 0)):
        idx = np.flatnonzero(label == c)
        freq[idx] = mass[c] * stationary(Pr[idx][:, idx])
    out = np.zeros(mdp.n_states)
    out[R] = freq
    return out


def stationary(P: sp.csr_matrix) -> np.ndarray:
    """Stationary distribution of an irreducible chain.

    pi_ref is fixed to 1 and the balance equations of the other states solved,
    (I - Q^T) pi_rest = P[ref, rest] with Q = P without state ref (substochastic and, the chain
    being irreducible, transient: the system is nonsingular), then normalised. The usual
    "replace one equation by sum(pi) = 1" puts a dense row into the LU: O(k^2) fill, 16 ms
    on a 1,000-state ring against well under 1 ms this way.

    ref is state 0 first. Where state 0 is visited very rarely (pi_j / pi_0 ~ 1e16: a policy of
    the public pow model that lets the queue fill, found by the Lagrangian sweep) the system is
    singular in floating point and the solve returns garbage (it evaluated to all QAs 0), which the
    balance residual shows (:data:`STATIONARY_RESIDUAL`); then ref
    is the most visited state by a power-iteration estimate, and if that fails too the policy
    is refused (:class:`PolicyError`) rather than valued wrongly.
    """
    k = P.shape[0]
    if k == 1:
        return np.ones(1)
    P = sp.csr_matrix(P)
    pi = _pinned(P, 0)
    if pi is None:
        est = np.full(k, 1.0 / k)
        lazy = 0.5 * (P + sp.identity(k, format="csr"))  # aperiodic: the power iteration converges
        for _ in range(200):
            est = lazy.T @ est
        pi = _pinned(P, int(np.argmax(est)))
    if pi is None:
        raise PolicyError(f"the stationary distribution of a recurrent class of {k} states is numerically "
                          "singular (some states are visited ~1e16 times less than others)")
    return pi


def _pinned(P: sp.csr_matrix, ref: int) -> np.ndarray | None:
    """The stationary distribution with pi_ref pinned (see :func:`stationary`), or None when the
    system is singular in floating point."""
    k = P.shape[0]
    rest = np.r_[0:ref, ref + 1:k]
    Q = P[rest][:, rest]
    b = np.asarray(P[ref, rest].todense()).ravel()
    with warnings.catch_warnings():
        warnings.simplefilter("error", spla.MatrixRankWarning)
        try:
            x = solve_transient(Q, b, transpose=True)
        except (spla.MatrixRankWarning, RuntimeError):  # RuntimeError: splu's "exactly singular"
            return None
    x = np.atleast_1d(x)
    if not np.all(np.isfinite(x)):
        return None
    pi = np.maximum(np.insert(x, ref, 1.0), 0.0)
    pi /= pi.sum()
    # the solve does not always notice: the balance residual does (round-off is ~1e-15 per state)
    if np.abs(P.T @ pi - pi).sum() > STATIONARY_RESIDUAL:
        return None
    return pi


# The largest sum of |pi P - pi| accepted from a stationary solve: far above round-off (1e-16 per
# state), far below any digit a QA is printed with.
STATIONARY_RESIDUAL = 1e-9


def evaluate(mdp: MDP, policy: Policy, weights: Mapping[str, float] | None = None) -> Evaluation:
    """Exact QA values, event counts and scalarised cost of a deterministic policy."""
    return evaluation_of(mdp, policy, occupation(mdp, policy), weights)


def evaluate_path(mdp: MDP, policy: Policy, path: np.ndarray,
                  weights: Mapping[str, float] | None = None) -> Evaluation:
    """:func:`evaluate` for a policy that follows ``path`` (its rows in order) from the only
    start state to a goal, with one successor per row and no state twice: each path state is
    then visited once (the start's initial mass) and no other state ever, so the occupation needs
    no chain solve. Anything else (a repeated state, a second start, a stochastic row, a path
    that does not reach the goal or that the policy does not follow) gets :func:`evaluate`.

    >>> from explainable_nav.core.model import QA, build_mdp
    >>> m = build_mdp("total", {"a": 1.0}, [QA("t", "standard")], goals=["g"],
    ...     transitions=[("a", "go", {"b": 1.0}, {"t": 2.0}), ("b", "go", {"g": 1.0}, {"t": 3.0})])
    >>> p = Policy.from_actions(m, {"a": "go", "b": "go"})
    >>> e = evaluate_path(m, p, np.array([m.row_of("a", "go"), m.row_of("b", "go")]))
    >>> e.qa, e.qa == evaluate(m, p).qa
    ({'t': 5.0}, True)
    """
    path = np.asarray(path, dtype=np.int64)
    if _follows_once(mdp, policy, path):
        x = np.zeros(mdp.n_states)
        x[mdp.sa_state[path]] = mdp.initial[mdp.sa_state[path[0]]]
        return evaluation_of(mdp, policy, x, weights)
    return evaluate(mdp, policy, weights)


def path_of(mdp: MDP, policy: Policy) -> np.ndarray | None:
    """The rows ``policy`` takes from the only start to a goal when they are a simple chain of
    sure moves (what :func:`evaluate_path` takes), else None.

    >>> from explainable_nav.core.model import QA, build_mdp
    >>> m = build_mdp("total", {"a": 1.0}, [QA("t", "standard")], goals=["g"],
    ...     transitions=[("a", "go", {"b": 1.0}, {"t": 2.0}), ("b", "go", {"g": 1.0}, {"t": 3.0})])
    >>> path_of(m, Policy.from_actions(m, {"a": "go", "b": "go"})).tolist()
    [0, 1]
    """
    starts = np.flatnonzero(mdp.initial)
    if starts.size != 1 or policy.rows.size != mdp.n_states:
        return None
    P, goal, rows = mdp.P, mdp.goal, policy.rows
    v, out = int(starts[0]), []
    while not goal[v]:
        r = int(rows[v])
        if r < 0 or len(out) >= mdp.n_states or P.indptr[r + 1] - P.indptr[r] != 1 or P.data[P.indptr[r]] != 1.0:
            return None  # no row, a stochastic move, or a loop (more steps than states)
        out.append(r)
        v = int(P.indices[P.indptr[r]])
    # sure moves that reach a goal never meet a state twice (they would go round for ever)
    return np.array(out, dtype=np.int64) if out else None


def _follows_once(mdp: MDP, policy: Policy, path: np.ndarray) -> bool:
    """``path`` is what ``policy`` does from the only start: a simple chain of sure moves ending
    in a goal (:func:`path_of`'s walk, compared)."""
    taken = path_of(mdp, policy)
    return taken is not None and np.array_equal(taken, path)


def evaluation_of(mdp: MDP, policy: Policy, x: np.ndarray, weights: Mapping[str, float] | None) -> Evaluation:
    """QA values, event counts and cost from the occupation ``x`` of ``policy``."""
    active = np.flatnonzero((x > 0) & (policy.rows >= 0))
    rows = policy.rows[active]
    xs = x[active]
    qa_tot = xs @ mdp.qa_values[rows] if rows.size else np.zeros(len(mdp.qas))
    events = {}
    for q in mdp.qas:
        if q.name in mdp.events:
            e = xs @ mdp.events[q.name][rows] if rows.size else np.zeros(len(q.levels))
            events[q.name] = {lv: float(v) for lv, v in zip(q.level_names, e)}
    offset = float(xs @ mdp.offset[rows]) if rows.size else 0.0
    cost = mdp.cost_of(qa_tot, offset, weights)
    return Evaluation(qa={q.name: float(v) for q, v in zip(mdp.qas, qa_tot)},
                      events=events, cost=cost, occupation=x)


def check_policy_covers(mdp: MDP, policy: Policy) -> None:
    """Raise :class:`ModelError` if ``policy`` has the wrong shape or a row of another state."""
    if policy.rows.shape != (mdp.n_states,):
        raise ModelError(f"policy: expected {mdp.n_states} entries, got {policy.rows.shape}")
    ok = policy.rows < 0
    ok[~ok] = mdp.sa_state[policy.rows[~ok]] == np.flatnonzero(~ok)
    if not ok.all():
        s = int(np.flatnonzero(~ok)[0])
        raise ModelError(f"policy: row for state '{mdp.states[s].name}' belongs to another state")
