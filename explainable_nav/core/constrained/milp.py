"""Constrained deterministic policies as MILPs over occupation measures (paper eqs. 1-3).

Eq. (1), ``total``: variables x_sa = expected number of times (s, a) is taken,

    min  sum c_sa x_sa  (+ soft penalties)
    s.t. sum_a x_ja - sum_{s,a} P(j|s,a) x_sa = alpha_j      for every live non-goal j
         sum_a Delta_ja = 1,  x_ja <= M_ja Delta_ja,  Delta binary
         sum_sa QA_i(s,a) x_sa <= theta_i  (+ v_i if soft)

Eq. (2), ``average`` (Puterman's multichain x/y form): x_sa = long-run frequency,
y_sa = expected visits of the transient phase,

    (E - P^T) x = 0,   E x + (E - P^T) y = alpha,   x_ja <= Delta_ja,  y_ja <= M'_ja Delta_ja.

Why y is tied to Delta too (the fix of the paper's eq. 2): with Delta on x only, y may
route the transient flow of a state through another action than the one the policy
takes there, so x (and the MILP objective c.x) describes a chain that no deterministic
policy produces, and the recovered policy's true average cost differs. With x and y on
the same action everywhere, x = alpha P*_d for that one policy d (the second equation is
solvable in y only if (alpha - x) P*_d = 0), so the objective equals the true value.

Tightness, pruning and starts (a textbook big-M model is hopeless on HiGHS):

- rows that no feasible deterministic policy can use are pruned (improper rows, sure
  self-loops, states unreachable from the start) and binaries exist only where a state
  has a choice;
- big-M per row, each bound proven in its docstring: structural (:func:`_structural_bounds`,
  :func:`_frequency_bounds`: x <= 1/girth for deterministic moves under eq. 2), from a
  hard constraint (x_r <= theta / QA(r)), and from LP reduced costs and an incumbent
  (:func:`_reduced_cost_bounds`, which also bounds y);
- deterministic moves from one start under eq. (1): x is itself the 0/1 path indicator,
  and with hard constraints and positive weights an exact label-setting search
  (:mod:`~explainable_nav.core.constrained.paths`) replaces HiGHS altogether;
- a MIP start: the cheapest feasible deterministic rounding of the LP optimum (or of a
  Lagrangian search), which also yields the incumbent for the reduced-cost bounds.

Every recovered policy is evaluated exactly with :func:`~explainable_nav.core.policy.evaluate`;
those values, not the MILP objective, are what a
:class:`~explainable_nav.core.results.ConstrainedResult` reports.

This module is the model and the HiGHS driver (:func:`solve_milp`); the entry point that
chooses between HiGHS, the branch-and-bound and the path search is
:func:`~explainable_nav.core.constrained.methods.solve_constrained`. Penalties live in
:mod:`~explainable_nav.core.constrained.penalties`, MIP starts and the incumbent's bounds in
:mod:`~explainable_nav.core.constrained.starts`.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import Mapping, NamedTuple, Sequence

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import shortest_path

from explainable_nav.core import lp
from explainable_nav.core.graph import reachable_states
from explainable_nav.core.model import MDP, Criterion
from explainable_nav.core.constrained.penalties import (chord_ranges, constraint_bounds, hard_excess, meets_hard, objective_of,
                                            penalty_pieces, soft_violations)
from explainable_nav.core.policy import Policy, PolicyError, evaluate
from explainable_nav.core.results import ConstrainedResult, Constraint, Plan, SolveStatus
from explainable_nav.core.solve import LP_IPM_ROWS, Weights, cached_proper_rows, memo

# A big-M above this is numerically meaningless next to HiGHS's integrality tolerance;
# bounds are clipped there and the result's message says so.
M_CAP = 1e6


M_FLOOR = 1e-3


FLOW_TOL = 1e-9


@dataclass
class MILPModel:
    """The pruned MILP: columns [x | y (average) | Delta | soft pieces]."""

    mdp: MDP
    rows: np.ndarray  # MDP rows kept, sorted
    n_x: int
    has_y: bool
    d_pos: np.ndarray  # positions (into rows) of rows that carry a binary
    soft_cols: list[tuple[int, int]]  # per constraint: (first column, count); (0, 0) if hard
    c: np.ndarray
    A: sp.csc_matrix
    row_lo: np.ndarray
    row_hi: np.ndarray
    col_lo: np.ndarray
    col_hi: np.ndarray
    integer: np.ndarray
    vmax: dict[str, float] = field(default_factory=dict)
    capped: bool = False
    binary_x: bool = False
    n_flow_rows: int = 0
    n_qa_rows: int = 0

    @property
    def d0(self) -> int:
        return self.n_x * (2 if self.has_y else 1)


def _kept_rows(mdp: MDP) -> np.ndarray:
    """Rows that can lie on a feasible deterministic policy reached from the start.

    ``total``: proper rows (all successors can still reach the goal w.p. 1) of states
    reachable through proper rows, minus sure self-loops (a proper policy never takes
    them). ``average``: every row of a state reachable from the initial distribution
    (unreached states carry no x nor y: sum the second equation of eq. 2 over them).
    """
    if mdp.criterion is Criterion.TOTAL:
        rows = cached_proper_rows(mdp)
        self_p = np.asarray(mdp.P[rows, mdp.sa_state[rows]]).ravel()
        rows = rows[self_p < 1.0 - 1e-12]
        live = reachable_states(mdp, rows)
        return rows[live[mdp.sa_state[rows]] & ~mdp.goal[mdp.sa_state[rows]]]
    live = reachable_states(mdp)
    return np.flatnonzero(live[mdp.sa_state])


def _structural_bounds(mdp: MDP, rows: np.ndarray) -> np.ndarray:
    """Per kept row, an upper bound on x (total) / y (average) valid for EVERY deterministic
    policy using that row (for the minimal y of eq. 2), or inf when none is cheap.

    - Each row has at most one successor besides its own state ("deterministic skeleton",
      e.g. deterministic moves, or moves that may fail and stay put): the jump chain of a
      deterministic policy is deterministic, so a proper policy's path from each start is
      simple and enters each state at most once (total start mass 1); each entry lasts
      1/(1 - p_self) steps in expectation. For eq. 2 the same holds for transient states;
      on a jump-cycle the out-flows f_k = y_k (1 - p_k) satisfy f_k - f_{k-1} = in_k - x_k
      with in and x both of total mass <= 1, so the minimal y has f_k <= 1.
    - Otherwise, generic, with K states and p the smallest positive probability: under a
      proper (total) / any (average) deterministic policy, from every state a path of at
      most K steps leads to the goal (to a chosen reference state r of each recurrent
      class), followed with probability >= p^K, so the expected time H to get there is
      <= K/p^K; under ``total`` visits <= H. Under eq. 2, y = w + z is a nonnegative
      solution with w = visits before hitting a reference (sum <= H) and, per class C of
      mass m, z = m (c pi - v), v = visits before hitting r from pi (v (I - P) = pi - delta_r),
      c = max_j v_j / pi_j <= 1 / (pi_r P_r(hit j before returning)) <= (H + 1) / p^K.
      So the minimal y is <= H + (H + 1) / p^K.
    """
    P = mdp.P[rows]
    st = mdp.sa_state[rows]
    self_p = np.asarray(P[np.arange(rows.size), st]).ravel()
    nnz = np.diff(P.indptr)
    others = nnz - (self_p > 0)
    with np.errstate(divide="ignore"):
        skel = 1.0 / np.maximum(1.0 - self_p, 0.0)
    if mdp.criterion is Criterion.AVERAGE:
        skel[self_p >= 1.0 - 1e-12] = 1.0  # an absorbing self-loop needs no transient y
    if rows.size and (others <= 1).all():
        return skel
    K = np.unique(st).size
    p = float(P.data[P.data > 0].min()) if P.nnz else 1.0
    log_h = math.log(K) - K * math.log(p)
    if mdp.criterion is Criterion.AVERAGE:  # H + (H + 1) / p^K <= (H + 1) (1 + p^-K)
        log_h = math.log1p(math.exp(min(log_h, 700))) + math.log1p(math.exp(min(-K * math.log(p), 700)))
    generic = math.exp(log_h) if log_h < 700 else math.inf
    return np.full(rows.size, generic)


GIRTH_MAX_STATES = 2000  # all-pairs hop distances (n^2 floats) beyond this cost more than they save


def _frequency_bounds(mdp: MDP, rows: np.ndarray) -> np.ndarray:
    """Per kept row, an upper bound on its long-run frequency x_r (eq. 2).

    Frequencies sum to 1. With deterministic moves, more: a deterministic policy's
    recurrent class through row r = (s, a) is a simple cycle, at least as long as the
    shortest cycle through r (1 + hop distance from r's successor back to s), and each of
    its states has frequency (mass of the class) / (cycle length) <= 1 / that length.
    """
    out = np.ones(rows.size)
    P = mdp.P[rows]
    if mdp.n_states > GIRTH_MAX_STATES or not np.all(np.diff(P.indptr) == 1):
        return out
    st = mdp.sa_state[rows]
    G = sp.csr_matrix((np.ones(rows.size), (st, P.indices)), shape=(mdp.n_states, mdp.n_states))
    dist = shortest_path(G, directed=True, unweighted=True)
    back = dist[P.indices, st]
    girth = np.where(P.indices == st, 1.0, 1.0 + back)
    return np.where(np.isfinite(girth), 1.0 / np.maximum(girth, 1.0), 0.0)


class Skeleton(NamedTuple):
    """The weight-independent part of the model, shared by every method on one MDP."""

    rows: np.ndarray  # MDP rows kept (:func:`_kept_rows`), sorted
    st: np.ndarray  # the state of each kept row
    states: np.ndarray  # the kept states, sorted
    pos: np.ndarray  # per MDP state, its position in ``states`` (-1 if not kept)
    E: sp.csr_matrix  # kept state x kept row: 1 where the row is the state's
    D: sp.csr_matrix  # E - P^T over kept states: the flow block of eqs. (1)/(2)


def _build_skeleton(mdp: MDP) -> Skeleton:
    """The kept rows, their states, and the flow blocks E (state of row) and E - P^T over
    kept states (goal / pruned columns dropped: flow that leaves)."""
    rows = memo(mdp, "milp_rows", lambda: _kept_rows(mdp))
    m = rows.size
    st = mdp.sa_state[rows]
    states = np.unique(st)
    pos = np.full(mdp.n_states, -1, dtype=np.int64)
    pos[states] = np.arange(states.size)
    Pk = mdp.P[rows][:, states]
    E = sp.csr_matrix((np.ones(m), (pos[st], np.arange(m))), shape=(states.size, m))
    D = (E - Pk.T).tocsr()
    return Skeleton(rows, st, states, pos, E, D)


def skeleton(mdp: MDP) -> Skeleton:
    """:class:`Skeleton` of ``mdp``, built once per MDP."""
    return memo(mdp, "milp_skeleton", lambda: _build_skeleton(mdp))


def is_binary_x(mdp: MDP) -> bool:
    """Deterministic moves from one start state under eq. (1): a deterministic proper
    policy's occupation is then the 0/1 indicator of a simple path (x is its own binary)."""
    def compute() -> bool:
        sk = skeleton(mdp)
        return bool(mdp.criterion is Criterion.TOTAL and sk.rows.size
                    and np.count_nonzero(mdp.initial[sk.states]) == 1
                    and np.isclose(mdp.initial[sk.states].sum(), 1.0)
                    and np.all(np.diff(mdp.P[sk.rows].indptr) == 1))

    return memo(mdp, "binary_x", compute)


def build_model(mdp: MDP, constraints: Sequence[Constraint], c_obj: np.ndarray,
                incumbent: float | None = None,
                extra_bounds: tuple[np.ndarray, np.ndarray | None] | None = None,
                vmax_given: Mapping[str, float] | None = None) -> MILPModel:
    """Assemble the pruned MILP with sparse blocks (``vmax_given``: per quadratic soft
    constraint, the range of its chords, see :func:`max_violation`).

    ``incumbent``: the objective value U (cost + penalties) of a known feasible deterministic
    policy: a solution at least as good has c_r x_r <= U (costs >= 0), so x_r <= U / c_r.
    ``extra_bounds``: further valid upper bounds on x (and y) per kept row, from
    :func:`reduced_cost_bounds`. A hard constraint gives x_r <= theta / QA(r).
    """
    total = mdp.criterion is Criterion.TOTAL
    rows, st, states, pos, E, D = skeleton(mdp)
    m = rows.size
    ns = states.size
    alpha = mdp.initial[states]

    qa_idx = [mdp.qa_index(k.qa) for k in constraints]
    thetas = constraint_bounds(constraints)

    # Deterministic moves from one start state (the navigation domain): a deterministic
    # proper policy's occupation is the 0/1 indicator of a simple path, so x itself is the
    # binary (Delta = x, M = 1). Far tighter for HiGHS: the QA rows become knapsacks on
    # binaries (cover cuts), and the model has half the columns.
    binary_x = is_binary_x(mdp)
    # big-M per kept row
    bound = memo(mdp, "milp_bounds", lambda: _structural_bounds(mdp, rows))
    if binary_x:
        M = np.ones(m)
        My = None
    elif total:
        M = bound.copy()
        cr = c_obj[rows]
        if incumbent is not None and math.isfinite(incumbent):
            with np.errstate(divide="ignore"):
                M = np.minimum(M, np.where(cr > 0, incumbent / np.where(cr > 0, cr, 1), np.inf))
        for i, k in zip(qa_idx, constraints):
            if k.soft is None:
                q = mdp.qa_values[rows, i]
                th = max(float(k.bound), 0.0)
                M = np.minimum(M, np.where(q > 0, th / np.where(q > 0, q, 1), np.inf))
        My = None
    else:
        M = memo(mdp, "frequency_bounds", lambda: _frequency_bounds(mdp, rows))
        My = bound
    if extra_bounds is not None and not binary_x:
        M = np.minimum(M, extra_bounds[0])
        if My is not None and extra_bounds[1] is not None:
            My = np.minimum(My, extra_bounds[1])
    # Loosening an upper bound keeps it valid; tiny coefficients only hurt HiGHS numerics.
    M = np.maximum(M, M_FLOOR)
    if My is not None:
        My = np.maximum(My, M_FLOOR)
    capped = bool(np.any(M > M_CAP) or (My is not None and np.any(My > M_CAP)))
    M = np.minimum(M, M_CAP)
    if My is not None:
        My = np.minimum(My, M_CAP)

    # binaries only where a state has a choice
    cnt = np.bincount(pos[st], minlength=ns)
    d_pos = np.flatnonzero(cnt[pos[st]] >= 2) if not binary_x else np.zeros(0, dtype=np.int64)
    nd = d_pos.size
    multi = np.flatnonzero(cnt >= 2)
    mpos = np.full(ns, -1)
    mpos[multi] = np.arange(multi.size)

    n_x = m
    ny = m if not total else 0
    d0 = n_x + ny
    # soft columns
    soft_cols: list[tuple[int, int]] = []
    soft_c: list[np.ndarray] = []
    soft_hi: list[np.ndarray] = []
    vmax: dict[str, float] = {}
    col = d0 + nd
    for i, k in zip(qa_idx, constraints):
        if k.soft is None:
            soft_cols.append((0, 0))
            continue
        vm = (vmax_given or {}).get(k.qa, 1.0)
        vmax[k.qa] = vm
        w, s = penalty_pieces(k.soft, vm)
        soft_cols.append((col, w.size))
        soft_c.append(s)
        soft_hi.append(w)
        col += w.size
    n_soft = col - d0 - nd
    n_col = col

    # Assembled as one set of (row, column, value) triplets: a block per constraint family.
    ti: list[np.ndarray] = []
    tj: list[np.ndarray] = []
    tv: list[np.ndarray] = []
    lo: list[np.ndarray] = []
    hi: list[np.ndarray] = []
    n_row = 0

    def block(mat: sp.spmatrix, col0: int, row0: int) -> None:
        coo = mat.tocoo()
        ti.append(coo.row + row0)
        tj.append(coo.col + col0)
        tv.append(coo.data)

    def family(nrow: int, low: np.ndarray, high: np.ndarray) -> int:
        nonlocal n_row
        lo.append(low)
        hi.append(high)
        n_row += nrow
        return n_row - nrow

    if total:
        block(D, 0, family(ns, alpha, alpha))
    else:
        block(D, 0, family(ns, np.zeros(ns), np.zeros(ns)))
        r0 = family(ns, alpha, alpha)
        block(E, 0, r0)
        block(D, n_x, r0)
    if binary_x and multi.size:
        on = np.flatnonzero(cnt[pos[st]] >= 2)
        r0 = family(multi.size, np.full(multi.size, -lp.INF), np.ones(multi.size))
        ti.append(mpos[pos[st[on]]] + r0)
        tj.append(on)
        tv.append(np.ones(on.size))
    if nd:
        r0 = family(multi.size, np.ones(multi.size), np.ones(multi.size))
        ti.append(mpos[pos[st[d_pos]]] + r0)
        tj.append(d0 + np.arange(nd))
        tv.append(np.ones(nd))
        for c0, bound_m in ((0, M), (n_x, My)) if ny else ((0, M),):
            r0 = family(nd, np.full(nd, -lp.INF), np.zeros(nd))
            ti += [r0 + np.arange(nd), r0 + np.arange(nd)]
            tj += [c0 + d_pos, d0 + np.arange(nd)]
            tv += [np.ones(nd), -bound_m[d_pos]]
    if constraints:
        r0 = family(len(constraints), np.full(len(constraints), -lp.INF), thetas)
        block(sp.csr_matrix(mdp.qa_values[rows][:, qa_idx].T), 0, r0)
        for j, (c0, cnt_s) in enumerate(soft_cols):
            ti.append(np.full(cnt_s, r0 + j))
            tj.append(c0 + np.arange(cnt_s))
            tv.append(-np.ones(cnt_s))
    A = sp.csc_matrix((np.concatenate(tv), (np.concatenate(ti), np.concatenate(tj))), shape=(n_row, n_col))
    c = np.zeros(n_col)
    c[:n_x] = c_obj[rows]
    if n_soft:
        c[d0 + nd:] = np.concatenate(soft_c)
    col_lo = np.zeros(n_col)
    col_hi = np.full(n_col, lp.INF)
    col_hi[d0:d0 + nd] = 1.0
    if n_soft:
        col_hi[d0 + nd:] = np.concatenate(soft_hi)
    col_hi[~np.isfinite(col_hi)] = lp.INF
    integer = np.zeros(n_col, dtype=bool)
    integer[d0:d0 + nd] = True
    if binary_x:
        col_hi[:n_x] = 1.0
        integer[:n_x] = True
        capped = False
    return MILPModel(mdp, rows, n_x, bool(ny), d_pos, soft_cols, c, A, np.concatenate(lo),
                     np.concatenate(hi), col_lo, col_hi, integer, vmax, capped, binary_x,
                     n_flow_rows=ns * (1 if total else 2), n_qa_rows=len(constraints))


def base_model(mdp: MDP, constraints: Sequence[Constraint], weights: Weights) -> tuple[MILPModel, np.ndarray]:
    """The untightened model both methods start from, and the objective's per-row costs."""
    for k in constraints:
        mdp.qa(k.qa)  # unknown QA -> ModelError naming it
    c_obj = mdp.cost(weights)
    return build_model(mdp, constraints, c_obj, vmax_given=chord_ranges(mdp, constraints, weights)), c_obj


def _start_vector(model: MILPModel, policy: Policy) -> tuple[np.ndarray, np.ndarray] | None:
    """A (sparse) MIP start from a deterministic policy: its binaries, and for eq. 1 its
    occupation; HiGHS completes the continuous part itself when only binaries are given."""
    mdp = model.mdp
    rows = model.rows
    where = np.full(mdp.n_rows, -1, dtype=np.int64)
    where[rows] = np.arange(rows.size)
    chosen = policy.rows[mdp.sa_state[rows]] == rows  # per kept row: is it the policy's
    d_val = chosen[model.d_pos].astype(float)
    idx = [model.d0 + np.arange(model.d_pos.size)]
    val = [d_val]
    if not model.has_y:
        try:
            occ = evaluate(mdp, policy).occupation
        except PolicyError:
            return None
        x = np.where(chosen, occ[mdp.sa_state[rows]], 0.0)
        used = policy.rows[occ > 0]
        if np.any(where[used[used >= 0]] < 0):
            return None  # the policy takes a pruned row
        idx.append(np.arange(rows.size))
        val.append(x)
    return np.concatenate(idx).astype(np.int32), np.concatenate(val)


def recover_policy(model: MILPModel, x_all: np.ndarray, fallback: Policy | None = None) -> Policy:
    """Policy from a MILP solution: x's row where the state has x-flow, else (eq. 2) y's
    row (transient states), else the binary's row (or, without one, ``fallback``'s row if
    kept); states without rows get -1. States without flow are never reached."""
    mdp = model.mdp
    rows = model.rows
    m = rows.size
    x = x_all[:m]
    y = x_all[m:2 * m] if model.has_y else np.zeros(m)
    d = np.ones(m)
    d[model.d_pos] = x_all[model.d0:model.d0 + model.d_pos.size]
    st = mdp.sa_state[rows]
    policy = np.full(mdp.n_states, -1, dtype=np.int64)
    xs = np.bincount(st, weights=x, minlength=mdp.n_states)
    ys = np.bincount(st, weights=y, minlength=mdp.n_states)
    # per state take the row with the largest key: x first, then y, then Delta
    key = np.where(xs[st] > FLOW_TOL, x, np.where(ys[st] > FLOW_TOL, y, d))
    order = np.lexsort((-key, st))
    first = np.r_[True, st[order[1:]] != st[order[:-1]]]
    policy[st[order[first]]] = rows[order[first]]
    if fallback is not None:
        idle = (xs <= FLOW_TOL) & (ys <= FLOW_TOL)
        kept = np.zeros(mdp.n_rows, dtype=bool)
        kept[rows] = True
        fb = fallback.rows
        use = idle & (fb >= 0) & (policy >= 0)
        use[use] = kept[fb[use]]
        policy[use] = fb[use]
    return Policy(policy)


def pure_parts(model: MILPModel) -> tuple[np.ndarray, np.ndarray, sp.csr_matrix]:
    """The occupation LP inside the model: its columns (x, y, soft pieces: no binaries),
    its rows (flow and QA rows: no big-M rows) and that block of the matrix."""
    n_col, n_row = model.A.shape[1], model.A.shape[0]
    nd = model.d_pos.size
    cols = np.r_[np.arange(model.d0), np.arange(model.d0 + nd, n_col)]
    rows = np.r_[np.arange(model.n_flow_rows), np.arange(n_row - model.n_qa_rows, n_row)]
    return cols, rows, model.A.tocsr()[rows][:, cols]


def pure_lp(model: MILPModel, time_limit: float | None = None) -> tuple[lp.LPResult, np.ndarray, np.ndarray]:
    """The occupation LP of the model without binaries (randomised policies), as a basic
    solution. Returns the result and the kept column / row indices into the MILP."""
    cols, rows, A = pure_parts(model)
    big = model.n_x > LP_IPM_ROWS
    res = lp.solve(model.c[cols], A, model.row_lo[rows], model.row_hi[rows], model.col_lo[cols],
                   model.col_hi[cols], None, simplex=not big, ipm=big, time_limit=time_limit)
    return res, cols, rows


def reduced_cost_bounds(model: MILPModel, res: lp.LPResult, cols: np.ndarray, incumbent: float
                        ) -> tuple[np.ndarray, np.ndarray | None]:
    """Upper bounds on x (and y) from the pure LP's reduced costs and an incumbent U.

    With row duals u and reduced costs rc = c - A^T u, every x satisfies
    c.x = u.(A x) + rc.x. For a feasible x, u.(A x) >= u.b* (equalities give alpha, and a
    <= row's dual is <= 0) and rc_j x_j >= rc_j ub_j on columns with rc_j < 0 (at their
    upper bound), so c.x >= L* + sum_{rc_j > 0} rc_j x_j with L* the LP optimum. A solution
    at least as good as the incumbent therefore has x_j <= (U - L*) / rc_j: no optimum is
    cut off, and the bound is tight exactly where the deterministic problem is hard (U - L*
    is the integrality gap). y of eq. (2) has zero cost but may have rc > 0: bounded too.
    """
    rc = np.zeros(model.A.shape[1])
    rc[cols] = res.reduced_costs
    slack = max(incumbent - float(res.objective), 0.0) + 1e-7 * (1.0 + abs(incumbent))
    m = model.n_x
    tol = 1e-9 * (1.0 + np.abs(model.c))
    with np.errstate(divide="ignore", invalid="ignore"):
        bound = np.where(rc > tol, slack / np.where(rc > tol, rc, 1.0), np.inf)
    return bound[:m], (bound[m:2 * m] if model.has_y else None)


def face_problem(model: MILPModel, c: np.ndarray, A: sp.spmatrix, row_lo: np.ndarray, row_hi: np.ndarray,
                 z: float) -> tuple[np.ndarray, sp.csc_matrix, np.ndarray, np.ndarray, float]:
    """The tie-break over the optimal face of a problem (c, A, rows) whose first columns are
    the kept rows' x: the objective "sum of all normalised QAs" on x, and the row
    c.x <= face, the optimum z's own cost level. Returns (objective, A, row_lo, row_hi, face)."""
    mdp = model.mdp
    sec = np.zeros(c.size)
    sec[:model.n_x] = (mdp.qa_values[model.rows] / mdp.scales).sum(axis=1)
    face = z + 1e-9 * (1.0 + abs(z))
    A2 = sp.vstack([A, sp.csr_matrix(np.asarray(c).reshape(1, -1))], format="csc")
    return sec, A2, np.r_[row_lo, -lp.INF], np.r_[row_hi, face], face


def _integrality_tol(strict: bool = False) -> float:
    """HiGHS accepts Delta within this of 0/1, and x <= M Delta then leaks up to M x tol
    through a row the policy does not take. HiGHS's default (1e-6) is kept for speed (3x
    on the benchmark's patrol) because every answer is verified (constraints met, MILP
    objective = the recovered policy's exact objective); on a mismatch the model is solved
    again with 1e-9 (``strict``; HiGHS itself fails below that)."""
    return 1e-9 if strict else 1e-6


def _run(model: MILPModel, start: Policy | None, time_limit: float, mip_gap: float = 1e-9,
         strict: bool = False) -> lp.LPResult:
    sv = _start_vector(model, start) if start is not None else None
    return lp.solve(model.c, model.A, model.row_lo, model.row_hi, model.col_lo, model.col_hi,
                    model.integer, time_limit=max(time_limit, 0.01), start_sparse=sv, mip_gap=mip_gap,
                    integrality_tol=_integrality_tol(strict))


def _tie_break(model: MILPModel, res: lp.LPResult, time_limit: float) -> lp.LPResult | None:
    """Among optimal solutions, minimise the sum of all normalised QAs: a policy that some
    other policy dominates cannot then be returned (that one would be optimal too and
    strictly better in this second objective)."""
    c2, A, lo2, hi2, _ = face_problem(model, model.c, model.A, model.row_lo, model.row_hi, float(res.objective))
    r2 = lp.solve(c2, A, lo2, hi2, model.col_lo, model.col_hi, model.integer, time_limit=max(time_limit, 0.01),
                  start=res.x, integrality_tol=_integrality_tol())
    if r2.status is not SolveStatus.OPTIMAL or r2.x is None:
        return None
    r2.objective = float(model.c @ r2.x)  # report the primary objective, not the tie-breaker
    return r2


def _result(mdp: MDP, model: MILPModel, constraints: Sequence[Constraint], res: lp.LPResult,
            t0: float, fallback: Policy | None = None) -> ConstrainedResult:
    note = "big-M clipped at %g (optimality not proven)" % M_CAP if model.capped else ""
    # HiGHS's dual bound holds only for the model it was given: not with clipped big-Ms
    bound = res.bound if res.bound is not None and not model.capped else None
    if res.status is SolveStatus.INFEASIBLE:
        return ConstrainedResult(SolveStatus.INFEASIBLE, seconds=time.perf_counter() - t0,
                                 message="no deterministic policy meets the constraints" + ("; " + note if note else ""),
                                 proven=not model.capped)
    if res.x is None:
        status = SolveStatus.TIME_LIMIT if res.status is SolveStatus.TIME_LIMIT else SolveStatus.ERROR
        return ConstrainedResult(status, seconds=time.perf_counter() - t0,
                                 message=(res.message or res.status) + ("; " + note if note else ""), bound=bound)
    policy = recover_policy(model, res.x, fallback)
    try:
        ev = evaluate(mdp, policy)
    except PolicyError as exc:
        return ConstrainedResult(SolveStatus.ERROR, seconds=time.perf_counter() - t0,
                                 message=f"recovered policy is not valid: {exc}", bound=bound)
    status = SolveStatus.OPTIMAL if res.status is SolveStatus.OPTIMAL else SolveStatus.TIME_LIMIT
    excess = hard_excess(mdp, constraints, ev.qa)
    if excess:  # every status: a time-limited answer is no more exempt than an optimal one
        status = SolveStatus.ERROR
        note = "HiGHS's answer breaks " + ", ".join(f"E[{q}] <= theta by {v:.3g}" for q, v in excess.items()) + (
            " (its feasibility tolerance)")
    msg = "; ".join(s for s in (res.message if status is not SolveStatus.OPTIMAL else "", note) if s)
    return ConstrainedResult(status, Plan(policy, ev), res.objective, soft_violations(mdp, constraints, ev.qa),
                             time.perf_counter() - t0, msg, proven=status is SolveStatus.OPTIMAL and not model.capped,
                             bound=bound)


def _gap(mdp: MDP, model: MILPModel, constraints: Sequence[Constraint], out: ConstrainedResult,
         c_obj: np.ndarray) -> bool:
    """The MILP objective and the recovered policy's exact objective disagree."""
    if out.plan is None or out.objective is None:
        return False
    true = objective_of(mdp, model.vmax, constraints, out.plan.policy, c_obj)
    return true is None or abs(true - out.objective) > 1e-6 * (1.0 + abs(true))


def _tightened(model: MILPModel, constraints: Sequence[Constraint], qa: Mapping[str, float]) -> MILPModel:
    """``model`` with each hard QA row that ``qa`` breaks lowered by twice the excess (a row
    of tiny coefficients: HiGHS's absolute tolerance is a large relative one there)."""
    mdp = model.mdp
    hi = model.row_hi.copy()
    r0 = model.A.shape[0] - model.n_qa_rows
    for j, k in enumerate(constraints):
        excess = qa[mdp.qa(k.qa).name] - float(k.bound)
        if k.soft is None and excess > 0:
            hi[r0 + j] -= 2.0 * excess + 1e-9 * abs(float(k.bound))
    return dataclasses.replace(model, row_hi=hi)


# How many times a HiGHS answer that breaks a hard bound is re-solved with the row tightened.
TIGHTEN_ROUNDS = 3


def solve_milp(model: MILPModel, constraints: Sequence[Constraint], weights: Weights, c_obj: np.ndarray,
               start: Policy | None, fallback: Policy | None, t0: float, time_limit: float,
               mip_gap: float) -> ConstrainedResult:
    """HiGHS on ``model`` (from :func:`~explainable_nav.core.constrained.starts.prepare_milp`) with the MIP
    start ``start``, the tie-break where a weight is zero, and every answer verified; states
    without flow take ``fallback``'s rows. ``t0``: when the constrained solve began (the time
    limit counts from there). An answer that breaks a hard bound by exact evaluation is never
    returned as a plan: the model is solved again with the row tightened (up to
    :data:`TIGHTEN_ROUNDS` times), else the result is an ERROR without a plan."""
    mdp = model.mdp
    w = mdp.weight_vector(weights)

    def run(m: MILPModel, begin: Policy | None, strict: bool = False) -> ConstrainedResult:
        res = _run(m, begin, time_limit - (time.perf_counter() - t0), mip_gap, strict)
        if res.status is SolveStatus.OPTIMAL and np.any(w == 0) and res.x is not None:
            res = _tie_break(m, res, time_limit - (time.perf_counter() - t0)) or res
        return _result(mdp, m, constraints, res, t0, fallback)

    out = run(model, start)
    left = lambda: time_limit - (time.perf_counter() - t0)  # noqa: E731
    if left() > 0 and (out.status is SolveStatus.ERROR or _gap(mdp, model, constraints, out, c_obj)):
        # A binary within HiGHS's tolerance of 0 times a big M let flow leak through a row
        # the policy does not take (the recovered policy then misses a bound or its value
        # differs from the objective), or HiGHS failed: once more, integrality to 1e-9 and
        # no MIP start (HiGHS is fragile with both).
        out = run(model, None, strict=True)
    bound = out.bound
    for _ in range(TIGHTEN_ROUNDS):
        if out.plan is None or meets_hard(mdp, constraints, out.plan.qa) or left() <= 0:
            break
        # the tightened model may cut off the optimum: its answer is no longer a proof, but the
        # original model's bound still bounds it
        model = _tightened(model, constraints, out.plan.qa)
        out = dataclasses.replace(run(model, start, strict=True), proven=False, bound=bound)
        if out.status is SolveStatus.OPTIMAL:
            out = dataclasses.replace(out, status=SolveStatus.TIME_LIMIT,
                                      message="solved with the bound tightened below theta (HiGHS's tolerance)")
    if out.plan is not None and not meets_hard(mdp, constraints, out.plan.qa):
        out = dataclasses.replace(out, status=SolveStatus.ERROR, plan=None, objective=None, violation={}, proven=False)
    return out
