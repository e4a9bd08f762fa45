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
  (:mod:`~explainable_nav.core.paths`) replaces HiGHS altogether;
- a MIP start: the cheapest feasible deterministic rounding of the LP optimum (or of a
  Lagrangian search), which also yields the incumbent for the reduced-cost bounds.

Every recovered policy is evaluated exactly with :func:`~explainable_nav.core.policy.evaluate`;
those values, not the MILP objective, are what a :class:`ConstrainedResult` reports.

:func:`solve_constrained` is the entry point, and HiGHS is one of its methods: for total cost
on stochastic models it runs the exact branch-and-bound of :mod:`~explainable_nav.core.branch`
over this module's occupation LP instead (no binaries, no big-M), which is what makes those
models practical; see its docstring for which method runs when.
"""

from __future__ import annotations

import itertools
import math
import time
import warnings
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import shortest_path
from scipy.sparse.linalg import MatrixRankWarning, splu

from explainable_nav.core import lp
from explainable_nav.core.branch import OccupationLP, branch_and_bound, mixed_states
from explainable_nav.core.graph import reachable_states
from explainable_nav.core.model import MDP, Criterion, ModelError
from explainable_nav.core.paths import Cut, constrained_path
from explainable_nav.core.policy import Policy, PolicyError, evaluate, reachable_under
from explainable_nav.core.results import (METHODS, ConstrainedResult, Constraint, Plan, SoftPenalty,
                                          SolveStatus)
from explainable_nav.core.solve import LP_IPM_ROWS, Weights, cached_proper_rows, memo, optimal_policy

# A big-M above this is numerically meaningless next to HiGHS's integrality tolerance;
# bounds are clipped there and the result's message says so.
M_CAP = 1e6
M_FLOOR = 1e-3
HEURISTIC_MAX_ROWS = 5000  # the Lagrangian search solves ~12 MDPs: only on models this small
FLOW_TOL = 1e-9


# --- soft-constraint penalties ----------------------------------------------------

def penalty_pieces(soft: SoftPenalty, vmax: float) -> tuple[np.ndarray, np.ndarray]:
    """(widths, slopes) of the convex piecewise-linear penalty of a soft constraint.

    ``linear``: one unbounded piece of slope ``scale``. ``quadratic``: ``pieces`` chords
    of scale * v**2 over [0, vmax]; the last chord continues beyond vmax (width inf).
    """
    if soft.kind == "linear":
        return np.array([math.inf]), np.array([float(soft.scale)])
    if soft.kind != "quadratic":
        raise ModelError(f"soft penalty kind '{soft.kind}': use 'linear' or 'quadratic'")
    k = int(soft.pieces)
    if k < 1:
        raise ModelError(f"soft penalty pieces {soft.pieces!r}: must be >= 1")
    vmax = max(float(vmax), 1e-12)
    b = np.linspace(0.0, vmax, k + 1)
    slopes = soft.scale * (b[1:] ** 2 - b[:-1] ** 2) / np.diff(b)
    widths = np.diff(b)
    widths[-1] = math.inf
    return widths, slopes


def penalty_value(soft: SoftPenalty, violation: float, vmax: float) -> float:
    """The exact penalty the MILP charges for ``violation`` (the piecewise-linear one)."""
    widths, slopes = penalty_pieces(soft, vmax)
    v = max(0.0, float(violation))
    out = 0.0
    for w, s in zip(widths, slopes):
        take = min(v, w)
        out += take * s
        v -= take
        if v <= 0:
            break
    return out


def max_violation(mdp: MDP, constraint: Constraint, weights: Weights = None,
                  constraints: Sequence[Constraint] = ()) -> float:
    """The range [0, vmax] over which a quadratic penalty is cut into ``pieces`` chords.

    ``max_violation`` if the penalty sets it; else the violation v0 of the policy that is
    optimal without the soft constraints (for the objective ``weights``). That range holds
    the optimum's violation: the optimum pi* has cost(pi*) >= cost(pi0), so its penalty is
    at most pi0's, and the penalty increases with the violation. With several soft
    constraints (``constraints``) the sum of penalties is bounded instead, giving
    v_i <= sqrt(sum_j scale_j v0_j^2 / scale_i). The penalty the MILP charges is
    :func:`penalty_value` with this vmax, for any violation (beyond vmax the last chord
    continues), so the choice only affects how close it is to scale * v^2.
    """
    soft = constraint.soft
    if soft is not None and soft.max_violation is not None:
        return max(float(soft.max_violation), 1e-9)
    others = [k for k in constraints if k.soft is not None] or [constraint]
    if constraint not in others:
        others.append(constraint)
    qa = evaluate(mdp, optimal_policy(mdp, mdp.cost(weights))).qa
    v0 = {k.qa: max(qa[mdp.qa(k.qa).name] - float(k.bound), 0.0) for k in others}
    if len(others) == 1:
        return max(v0[constraint.qa], 1e-9)
    total = sum(float(k.soft.scale) * v0[k.qa] ** 2 for k in others)
    return max(v0[constraint.qa], math.sqrt(total / max(float(soft.scale), 1e-12)), 1e-9)


def _chord_ranges(mdp: MDP, constraints: Sequence[Constraint], weights: Weights) -> dict[str, float]:
    """Per quadratic soft constraint, the range its chords cover (:func:`max_violation`)."""
    return {k.qa: max_violation(mdp, k, weights, constraints) for k in constraints
            if k.soft is not None and k.soft.kind == "quadratic"}


# --- the model --------------------------------------------------------------------

@dataclass
class _Model:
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


def _skeleton(mdp: MDP) -> tuple:
    """The weight-independent part of the model: kept rows, their states, and the flow
    blocks E (state of row) and E - P^T over kept states (goal / pruned columns dropped:
    flow that leaves)."""
    rows = memo(mdp, "milp_rows", lambda: _kept_rows(mdp))
    m = rows.size
    st = mdp.sa_state[rows]
    states = np.unique(st)
    pos = np.full(mdp.n_states, -1, dtype=np.int64)
    pos[states] = np.arange(states.size)
    Pk = mdp.P[rows][:, states]
    E = sp.csr_matrix((np.ones(m), (pos[st], np.arange(m))), shape=(states.size, m))
    D = (E - Pk.T).tocsr()
    return rows, st, states, pos, E, D


def build_model(mdp: MDP, constraints: Sequence[Constraint], c_obj: np.ndarray,
                incumbent: float | None = None,
                extra_bounds: tuple[np.ndarray, np.ndarray | None] | None = None,
                vmax_given: Mapping[str, float] | None = None) -> _Model:
    """Assemble the pruned MILP with sparse blocks (``vmax_given``: per quadratic soft
    constraint, the range of its chords, see :func:`max_violation`).

    ``incumbent``: the objective value U (cost + penalties) of a known feasible deterministic
    policy: a solution at least as good has c_r x_r <= U (costs >= 0), so x_r <= U / c_r.
    ``extra_bounds``: further valid upper bounds on x (and y) per kept row, from
    :func:`_reduced_cost_bounds`. A hard constraint gives x_r <= theta / QA(r).
    """
    total = mdp.criterion is Criterion.TOTAL
    rows, st, states, pos, E, D = memo(mdp, "milp_skeleton", lambda: _skeleton(mdp))
    m = rows.size
    ns = states.size
    alpha = mdp.initial[states]

    qa_idx = [mdp.qa_index(k.qa) for k in constraints]
    thetas = _bounds(constraints)

    # Deterministic moves from one start state (the navigation domain): a deterministic
    # proper policy's occupation is the 0/1 indicator of a simple path, so x itself is the
    # binary (Delta = x, M = 1). Far tighter for HiGHS: the QA rows become knapsacks on
    # binaries (cover cuts), and the model has half the columns.
    binary_x = memo(mdp, "binary_x", lambda: _is_binary_x(mdp, rows, states))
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
    return _Model(mdp, rows, n_x, bool(ny), d_pos, soft_cols, c, A, np.concatenate(lo),
                  np.concatenate(hi), col_lo, col_hi, integer, vmax, capped, binary_x,
                  n_flow_rows=ns * (1 if total else 2), n_qa_rows=len(constraints))


def _start_vector(model: _Model, policy: Policy) -> tuple[np.ndarray, np.ndarray] | None:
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


def _recover(model: _Model, x_all: np.ndarray, fallback: Policy | None = None) -> Policy:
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


# --- entry points -----------------------------------------------------------------

def _violations(mdp: MDP, constraints: Sequence[Constraint], qa: Mapping[str, float]) -> dict[str, float]:
    out = {}
    for k in constraints:
        v = qa[mdp.qa(k.qa).name] - float(k.bound)
        if k.soft is not None and v > 0:
            out[k.qa] = v
    return out


def _bounds(constraints: Sequence[Constraint]) -> np.ndarray:
    theta = np.array([float(k.bound) for k in constraints])
    if not np.all(np.isfinite(theta)):
        raise ModelError("constraints: every bound must be a finite number")
    return theta


def _feasible(mdp: MDP, constraints: Sequence[Constraint], qa: Mapping[str, float], tol: float = 1e-9) -> bool:
    return all(qa[mdp.qa(k.qa).name] <= float(k.bound) + tol * (1 + abs(float(k.bound)))
               for k in constraints if k.soft is None)


def heuristic_start(mdp: MDP, constraints: Sequence[Constraint], c_obj: np.ndarray,
                    first: Policy | None = None, max_solves: int = 12) -> Policy | None:
    """A feasible deterministic policy for the hard constraints, by Lagrangian pricing.

    Optimal policies of c + lam * sum_i QA_i / theta_i (over the violated hard constraints)
    for growing lam, then a few bisection steps; the cheapest feasible one found (by c)
    is returned, or None. It is only a MIP start and a big-M tightener: the MILP proves
    optimality (or infeasibility) on its own.
    """
    hard = [k for k in constraints if k.soft is None]
    pol = first if first is not None else optimal_policy(mdp, c_obj)
    try:
        ev = evaluate(mdp, pol)
    except PolicyError:
        ev = None
    if ev is not None and _feasible(mdp, hard, ev.qa):
        return pol
    if not hard:
        return pol if ev is not None else None
    idx = [mdp.qa_index(k.qa) for k in hard]
    th = np.array([max(float(k.bound), 1e-9) for k in hard])
    g = mdp.qa_values[:, idx] @ (1.0 / th)
    scale = float(np.mean(c_obj)) / max(float(np.mean(g)), 1e-12) if np.mean(c_obj) > 0 else 1.0
    lam, lo_lam = scale * 0.25, 0.0
    best: tuple[float, Policy] | None = None
    solves = 0
    while solves < max_solves:
        p = optimal_policy(mdp, c_obj + lam * g)
        solves += 1
        e = evaluate(mdp, p)
        if _feasible(mdp, hard, e.qa):
            cost = _cost_under(e, p, c_obj)
            if best is None or cost < best[0]:
                best = (cost, p)
            hi_lam = lam
            lam = 0.5 * (lo_lam + hi_lam)
            if hi_lam - lo_lam < 1e-3 * hi_lam:
                break
        else:
            lo_lam = lam
            lam = lam * 4.0 if best is None else 0.5 * (lam + hi_lam)
    return best[1] if best else None


def _cost_under(ev, policy: Policy, c_obj: np.ndarray) -> float:
    """The expected total (long-run average) of the per-row costs ``c_obj`` under ``policy``,
    from its evaluation ``ev``."""
    r = policy.rows
    active = (ev.occupation > 0) & (r >= 0)
    return float(ev.occupation[active] @ c_obj[r[active]])


def _objective_of(mdp: MDP, model: _Model, constraints: Sequence[Constraint], policy: Policy,
                  c_obj: np.ndarray, ev=None) -> float | None:
    """The MILP objective (cost under ``c_obj`` + soft penalties) of ``policy``, valued
    exactly; ``ev``: its evaluation, if already at hand."""
    if ev is None:
        try:
            ev = evaluate(mdp, policy)
        except PolicyError:
            return None
    return _penalised(model, constraints, ev.qa, _cost_under(ev, policy, c_obj))


def _pure_parts(model: _Model) -> tuple[np.ndarray, np.ndarray, sp.csr_matrix]:
    """The occupation LP inside the model: its columns (x, y, soft pieces: no binaries),
    its rows (flow and QA rows: no big-M rows) and that block of the matrix."""
    n_col, n_row = model.A.shape[1], model.A.shape[0]
    nd = model.d_pos.size
    cols = np.r_[np.arange(model.d0), np.arange(model.d0 + nd, n_col)]
    rows = np.r_[np.arange(model.n_flow_rows), np.arange(n_row - model.n_qa_rows, n_row)]
    return cols, rows, model.A.tocsr()[rows][:, cols]


def _pure_lp(model: _Model, time_limit: float | None = None) -> tuple[lp.LPResult, np.ndarray, np.ndarray]:
    """The occupation LP of the model without binaries (randomised policies), as a basic
    solution. Returns the result and the kept column / row indices into the MILP."""
    cols, rows, A = _pure_parts(model)
    big = model.n_x > LP_IPM_ROWS
    res = lp.solve(model.c[cols], A, model.row_lo[rows], model.row_hi[rows], model.col_lo[cols],
                   model.col_hi[cols], None, simplex=not big, ipm=big, time_limit=time_limit)
    return res, cols, rows


def _reduced_cost_bounds(model: _Model, res: lp.LPResult, cols: np.ndarray, incumbent: float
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


def _lp_roundings(model: _Model, x_lp: np.ndarray | None, cols: np.ndarray, max_mixed: int = 3) -> list[Policy]:
    """Deterministic roundings of the pure LP's (randomised) optimum: the largest row per
    state, and every choice among the positive rows at up to ``max_mixed`` mixing states
    (the most significant, :func:`~explainable_nav.core.branch.mixed_states`).
    With k constraints a vertex mixes at most k states, and along one state's mix E[QA] is
    monotone (a ratio of linear functions), so one rounding meets each bound."""
    if x_lp is None:
        return []
    full = np.zeros(model.A.shape[1])
    full[cols] = x_lp
    mdp = model.mdp
    rows = model.rows
    m = rows.size
    flow = full[:m] + (full[m:2 * m] if model.has_y else 0.0)
    base = _recover(model, full)
    st = mdp.sa_state[rows]
    pos_rows = np.flatnonzero(flow > FLOW_TOL * (1 + flow.max(initial=0.0)))
    mixed = mixed_states(full, st, m, model.has_y)[:max_mixed]
    out = [base]
    choices = [rows[pos_rows[st[pos_rows] == s]] for s in mixed]
    for combo in itertools.product(*choices):
        r = base.rows.copy()
        r[mixed] = combo
        out.append(Policy(r))
    return out


def _best_start(mdp: MDP, model: _Model, constraints: Sequence[Constraint], c_obj: np.ndarray,
                cands: list[Policy], mip_start: Policy | None) -> tuple[Policy | None, float | None]:
    """The cheapest feasible deterministic policy among the candidates and, if none is
    feasible, the Lagrangian heuristic's; with its objective (cost + penalties)."""
    best: tuple[float, Policy] | None = None
    for p in cands:
        try:
            qa = evaluate(mdp, p).qa
        except PolicyError:
            continue
        if not _feasible(mdp, constraints, qa):
            continue
        val = _objective_of(mdp, model, constraints, p, c_obj)
        if val is not None and (best is None or val < best[0]):
            best = (val, p)
    if best is None and mdp.n_rows <= HEURISTIC_MAX_ROWS:
        try:
            p = heuristic_start(mdp, constraints, c_obj, first=mip_start)
        except RuntimeError:  # an LP of the search failed: go without a start
            return None, None
        val = _objective_of(mdp, model, constraints, p, c_obj) if p is not None else None
        return (p, val) if val is not None else (None, None)
    return (best[1], best[0]) if best is not None else (None, None)


def _base_model(mdp: MDP, constraints: Sequence[Constraint], weights: Weights) -> tuple[_Model, np.ndarray]:
    """The untightened model both methods start from, and the objective's per-row costs."""
    for k in constraints:
        mdp.qa(k.qa)  # unknown QA -> ModelError naming it
    c_obj = mdp.cost(weights)
    return build_model(mdp, constraints, c_obj, vmax_given=_chord_ranges(mdp, constraints, weights)), c_obj


def _prepare(model: _Model, constraints: Sequence[Constraint], c_obj: np.ndarray, mip_start: Policy | None,
             time_limit: float | None = None, other_start: Policy | None = None
             ) -> tuple[_Model, Policy | None, bool]:
    """From the base model: the model to hand to HiGHS, a MIP start, and whether the
    relaxation already proved infeasibility (``other_start``: one more candidate start)."""
    mdp = model.mdp
    if model.binary_x:
        # No big-M to tighten, and HiGHS's own heuristics find feasible paths at once; the
        # usual start (the solution) violates theta, so offering it only costs time.
        return model, None, False
    # at most half the time limit on the relaxation that tightens the model
    res, cols, _ = _pure_lp(model, None if time_limit is None else 0.5 * time_limit)
    if res.status == "infeasible":
        return model, None, True  # no randomised policy, so no deterministic one
    if res.status != "optimal":  # out of time: solve the untightened model with the given start
        return model, mip_start, False
    cands = [p for p in (mip_start, other_start) if p is not None] + _lp_roundings(model, res.x, cols)
    start, inc = _best_start(mdp, model, constraints, c_obj, cands, mip_start)
    if start is None or inc is None:
        return model, start, False
    inc = inc * (1 + 1e-7) + 1e-9  # keeps the start itself inside the bounds despite round-off
    extra = _reduced_cost_bounds(model, res, cols, inc) if res.reduced_costs is not None else None
    model = build_model(mdp, constraints, c_obj, incumbent=inc if mdp.criterion is Criterion.TOTAL else None,
                        extra_bounds=extra, vmax_given=model.vmax)
    return model, start, False


def solve_constrained(mdp: MDP, constraints: Sequence[Constraint], weights: Weights = None, *,
                      time_limit: float = 30.0, mip_start: Policy | None = None,
                      mip_gap: float = 1e-9, method: str = "auto") -> ConstrainedResult:
    """The cheapest deterministic policy (under ``weights``) meeting ``constraints``.

    Hard constraints must hold: E[qa] <= bound. Soft ones add their penalty on the
    violation. The returned plan is evaluated exactly under the MDP's own weights;
    ``objective`` is the MILP's value under ``weights``. With zero weights, ties are broken
    towards a non-dominated policy (a second MILP over the optimal face). ``mip_gap``: the
    relative optimality gap at which the search stops (default: HiGHS exact up to round-off;
    the branch-and-bound never finer than :data:`~explainable_nav.core.branch.MIN_GAP`, 1e-6);
    OPTIMAL then means "within that gap".

    ``method``: ``"milp"`` hands eq. (1)/(2) to HiGHS; ``"branch"`` runs
    :func:`~explainable_nav.core.branch.branch_and_bound` on the occupation LP (no big-M,
    so always a proof); ``"auto"`` takes the exact path search where it applies (deterministic
    moves), HiGHS where a weight is zero (its tie-break is a second MILP), else the
    branch-and-bound: to the end under ``total``, for :data:`AVERAGE_NODE_BUDGET` nodes under
    ``average`` before HiGHS takes over from its incumbent. Why: on the benchmark's stochastic
    grids (100-1,000 states) the branch-and-bound takes a few times its LP where HiGHS
    spends seconds at the root or does not finish; on average-cost models its trees are
    small or grow to thousands of nodes, where HiGHS's cuts do better (though a clipped
    big-M leaves HiGHS's answer unproven: ask for ``"branch"`` for a proof).

    >>> from explainable_nav.core.model import QA, build_mdp
    >>> m = build_mdp("total", {"s": 1.0}, [QA("t", "standard"), QA("r", "count")], goals=["g"],
    ...     transitions=[("s", "fast", {"g": 1.0}, {"t": 2.0, "r": 1.0}),
    ...                  ("s", "safe", {"g": 1.0}, {"t": 5.0})])
    >>> res = solve_constrained(m, [Constraint("r", 0.5)])
    >>> res.status.value, res.plan.policy.as_dict(m), res.plan.qa
    ('optimal', {'s': 'safe'}, {'t': 5.0, 'r': 0.0})
    """
    t0 = time.perf_counter()
    if method not in METHODS:
        raise ModelError(f"method '{method}': use one of {', '.join(METHODS)}")
    constraints = list(constraints)
    if method == "auto":
        fast = _path_search(mdp, constraints, weights, t0, mip_start, time_limit)
        if fast is not None:
            return fast
    base, c_obj = _base_model(mdp, constraints, weights)
    found_start = None
    if method != "milp":
        found, found_start = _branch_search(base, constraints, weights, c_obj, t0, time_limit, mip_start,
                                            mip_gap, forced=method == "branch")
        if found is not None:
            return found
    model, start, infeasible = _prepare(base, constraints, c_obj, mip_start, time_limit, found_start)
    if infeasible:
        return ConstrainedResult(SolveStatus.INFEASIBLE, seconds=time.perf_counter() - t0,
                                 message="no policy, even randomised, meets the constraints")
    res = _run(model, start, time_limit - (time.perf_counter() - t0), mip_gap)
    w = mdp.weight_vector(weights)
    if res.status == "optimal" and np.any(w == 0) and res.x is not None:
        res = _tie_break(model, res, time_limit - (time.perf_counter() - t0)) or res
    out = _result(mdp, model, constraints, res, t0, mip_start or start)
    if out.status is SolveStatus.ERROR or _gap(mdp, model, constraints, out, c_obj):
        # A binary within HiGHS's tolerance of 0 times a big M let flow leak through a row
        # the policy does not take (the recovered policy then misses a bound or its value
        # differs from the objective), or HiGHS failed: once more, integrality to 1e-9 and
        # no MIP start (HiGHS is fragile with both).
        res = _run(model, None, time_limit - (time.perf_counter() - t0), mip_gap, strict=True)
        if res.status == "optimal" and np.any(w == 0) and res.x is not None:
            res = _tie_break(model, res, time_limit - (time.perf_counter() - t0)) or res
        out = _result(mdp, model, constraints, res, t0, mip_start or start)
    return out


# Under ``average``, ``auto`` gives the search this many node LPs before handing the problem
# (and the search's incumbent, as a MIP start) to HiGHS. Measured on the benchmark's patrols
# (100-1,000 states): the search proves most problems within 1-45 nodes, 3-4x faster than
# HiGHS, whose answers there are unproven (clipped big-M); where recurrent classes can mix
# actions (resting at one of many docks) it needs hundreds and HiGHS's cuts do better. A node
# count, not a time, so the same model always takes the same path.
AVERAGE_NODE_BUDGET = 64


def _branch_search(model: _Model, constraints: Sequence[Constraint], weights: Weights, c_obj: np.ndarray,
                   t0: float, time_limit: float, mip_start: Policy | None, mip_gap: float, forced: bool
                   ) -> tuple[ConstrainedResult | None, Policy | None]:
    """The branch-and-bound of :mod:`~explainable_nav.core.branch` over the model's occupation
    LP. A None result means "use the MILP" (``auto`` declined the search or it used up its
    node budget, or the LP failed numerically), with the search's best policy if any."""
    mdp = model.mdp
    w = mdp.weight_vector(weights)
    if not forced and np.any(w == 0):
        return None, None
    budget = AVERAGE_NODE_BUDGET if not forced and mdp.criterion is Criterion.AVERAGE else None
    if model.rows.size == 0:
        return None, None
    cols, lp_rows, A = _pure_parts(model)
    occ = OccupationLP(model.c[cols], A, model.row_lo[lp_rows], model.row_hi[lp_rows],
                       model.col_lo[cols], model.col_hi[cols], mdp.sa_state[model.rows], model.has_y)
    valued = _valuer(mdp, model, constraints, c_obj)
    start = next(((v, p) for _, v, p in valued([mip_start])), None) if mip_start is not None else None
    # An LP vertex mixes at most one state per constraint; rounding more states only multiplies
    # the candidates (under eq. 2, y mixes at many states: 3x the time on the patrols).
    mixed = min(3, max(1, len(constraints)))
    found = branch_and_bound(occ, lambda z: ((v, p) for _, v, p in valued(_lp_roundings(model, z, cols, mixed))),
                             incumbent=start, gap=mip_gap, node_limit=budget,
                             time_limit=max(time_limit - (time.perf_counter() - t0), 0.0))
    if found.status == "optimal" and np.any(w == 0):
        found = _branch_tie_break(model, occ, cols, c_obj, constraints, found,
                                  max(time_limit - (time.perf_counter() - t0), 0.0)) or found
    seconds = time.perf_counter() - t0
    if found.status in ("error", "node_limit"):
        return None, found.best
    if found.status == "infeasible":
        return ConstrainedResult(SolveStatus.INFEASIBLE, seconds=seconds,
                                 message="no deterministic policy meets the constraints"), None
    if found.best is None:
        return ConstrainedResult(SolveStatus.TIME_LIMIT, seconds=seconds,
                                 message=f"no feasible policy found ({found.message})"), None
    policy = found.best
    if mip_start is not None:  # states the plan never reaches keep the given policy's rows
        idle = ~reachable_under(mdp, policy) & (mip_start.rows >= 0)
        policy = Policy(np.where(idle, mip_start.rows, policy.rows))
    ev = evaluate(mdp, policy)
    status = SolveStatus.OPTIMAL if found.status == "optimal" else SolveStatus.TIME_LIMIT
    msg = "" if status is SolveStatus.OPTIMAL else (
        f"{found.message}; best bound {found.bound:.10g}" if np.isfinite(found.bound) else found.message)
    return ConstrainedResult(status, Plan(policy, ev), _objective_of(mdp, model, constraints, policy, c_obj, ev),
                             _violations(mdp, constraints, ev.qa), time.perf_counter() - t0, msg,
                             proven=status is SolveStatus.OPTIMAL), None


def _valuer(mdp: MDP, model: _Model, constraints: Sequence[Constraint], c_obj: np.ndarray):
    """policies -> (exact QA values, objective, policy) for those that meet the hard
    constraints, each distinct policy once (neighbouring nodes round to the same ones)."""
    tried: set[bytes] = set()
    quick = _occupation_solver(mdp, c_obj) if mdp.criterion is Criterion.TOTAL else None

    def valued(policies: Sequence[Policy]):
        for p in policies:
            key = p.rows.tobytes()
            if key in tried:
                continue
            tried.add(key)
            got = quick(p) if quick is not None else None
            if got is None:
                try:
                    ev = evaluate(mdp, p)
                except PolicyError:
                    continue
                got = ev.qa, _cost_under(ev, p, c_obj)
            if _feasible(mdp, constraints, got[0]):
                yield got[0], _penalised(model, constraints, *got), p

    return valued


def _branch_tie_break(model: _Model, occ: OccupationLP, cols: np.ndarray, c_obj: np.ndarray,
                      constraints: Sequence[Constraint], found, time_limit: float):
    """As :func:`_tie_break` for the search: among the policies as cheap as the optimum z,
    the least sum of normalised QAs (so with a zero weight no dominated
    policy is returned); a second search on the occupation LP plus the row c.x <= z."""
    mdp = model.mdp
    sec, A2, lo2, hi2, face = _face_problem(model, occ.c, occ.A, occ.row_lo, occ.row_hi, float(found.value))
    occ2 = OccupationLP(sec, A2, lo2, hi2, occ.col_lo, occ.col_hi, occ.state, occ.has_y)
    valued = _valuer(mdp, model, constraints, c_obj)
    secondary = lambda qa: sum(qa[q.name] / q.scale for q in mdp.qas)  # noqa: E731 - sec . x

    def on_face(policies):  # (tie-breaker, (policy, primary objective))
        return ((secondary(qa), (p, v)) for qa, v, p in valued(policies) if v <= face)

    start = next(on_face([found.best]), None)
    second = branch_and_bound(occ2, lambda x: on_face(_lp_roundings(model, x, cols)), incumbent=start,
                              time_limit=time_limit)
    if second.status != "optimal" or second.best is None:
        return None
    second.best, second.value = second.best  # report the primary objective, not the tie-breaker
    return second


def _occupation_solver(mdp: MDP, c_obj: np.ndarray):
    """A lean exact evaluator for ``total``: policy -> ({qa: expected total}, expected total
    of ``c_obj``), or None when the policy leaves the kept rows or is improper (the caller
    then uses ``evaluate``).

    The search values thousands of candidates; ``evaluate`` (events, reachability, checks)
    costs ~2 ms each on 100 states, mostly sparse-matrix overhead. With one kept row per
    kept state, the flow block E - P^T restricted to those columns is I - P_pi^T over the
    kept states, and solving it for the start distribution gives the visits directly; it is
    singular exactly when some kept states form a class that never reaches the goal."""
    rows, st, states, pos, E, D = memo(mdp, "milp_skeleton", lambda: _skeleton(mdp))
    Dc = memo(mdp, "milp_flow_csc", lambda: D.tocsc())
    where = np.full(mdp.n_rows, -1, dtype=np.int64)
    where[rows] = np.arange(rows.size)
    alpha = mdp.initial[states]
    names = mdp.qa_names

    def values(policy: Policy) -> tuple[dict[str, float], float] | None:
        r = policy.rows[states]
        sel = where[np.where(r >= 0, r, 0)]
        if np.any(r < 0) or np.any(sel < 0):
            return None
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error")  # a singular factor warns; treat it as "improper"
                x = splu(Dc[:, sel].tocsc()).solve(alpha)
        except (RuntimeError, MatrixRankWarning):
            return None
        if not np.all(np.isfinite(x)) or np.any(x < -1e-9):
            return None
        q = mdp.qa_values[rows[sel]].T @ x
        return dict(zip(names, map(float, q))), float(c_obj[rows[sel]] @ x)

    return values


def _penalised(model: _Model, constraints: Sequence[Constraint], qa: Mapping[str, float], cost: float) -> float:
    """The MILP objective of a policy with exact QA values ``qa`` and cost ``cost`` (under the
    objective's weights, offsets included): the cost plus the soft penalties."""
    for k, v in _violations(model.mdp, constraints, qa).items():
        soft = next(c.soft for c in constraints if c.qa == k and c.soft is not None)
        cost += penalty_value(soft, v, model.vmax.get(k, v))
    return cost


def _path_search(mdp: MDP, constraints: Sequence[Constraint], weights: Weights, t0: float,
                 fallback: Policy | None, time_limit: float | None = None) -> ConstrainedResult | None:
    """The exact label-setting search of :mod:`~explainable_nav.core.paths` where the MILP
    would be its 0/1-path form (deterministic moves, one start), the constraints are hard
    and no weight is zero (no tie-break needed); None means "use the MILP"."""
    if mdp.criterion is not Criterion.TOTAL or any(k.soft is not None for k in constraints):
        return None
    w = mdp.weight_vector(weights)
    if np.any(w == 0):
        return None
    rows, st, states, *_ = memo(mdp, "milp_skeleton", lambda: _skeleton(mdp))
    if not memo(mdp, "binary_x", lambda: _is_binary_x(mdp, rows, states)):
        return None
    c_obj = mdp.cost(weights)
    idx = [mdp.qa_index(k.qa) for k in constraints]
    theta = _bounds(constraints)
    left = None if time_limit is None else max(time_limit - (time.perf_counter() - t0), 0.0)
    found = constrained_path(mdp, rows, c_obj[rows], mdp.qa_values[rows][:, idx].T.reshape(len(idx), -1),
                             theta, time_limit=left)
    if found is None:
        return None
    if isinstance(found, str):
        return ConstrainedResult(SolveStatus.INFEASIBLE, seconds=time.perf_counter() - t0,
                                 message="no deterministic policy meets the constraints")
    cut = found if isinstance(found, Cut) else None
    if cut is not None:
        if cut.rows is None:
            return ConstrainedResult(SolveStatus.TIME_LIMIT, seconds=time.perf_counter() - t0, proven=False,
                                     message=f"path search stopped at the time limit with no feasible path; "
                                             f"lower bound {cut.bound:.10g}")
        found = cut.rows
    policy = (fallback.rows.copy() if fallback is not None
              else np.full(mdp.n_states, -1, dtype=np.int64))
    if fallback is None:  # states off the path are never reached: any row of theirs will do
        has = np.diff(mdp.sa_start) > 0
        policy[has] = mdp.sa_start[:-1][has]
    policy[mdp.sa_state[found]] = found
    ev = evaluate(mdp, Policy(policy))
    if cut is not None:
        return ConstrainedResult(SolveStatus.TIME_LIMIT, Plan(Policy(policy), ev), float(c_obj[found].sum()), {},
                                 time.perf_counter() - t0, f"path search stopped at the time limit; lower bound "
                                 f"{cut.bound:.10g}", proven=False)
    return ConstrainedResult(SolveStatus.OPTIMAL, Plan(Policy(policy), ev), float(c_obj[found].sum()),
                             {}, time.perf_counter() - t0)


def _is_binary_x(mdp: MDP, rows: np.ndarray, states: np.ndarray) -> bool:
    return bool(mdp.criterion is Criterion.TOTAL and rows.size
                and np.count_nonzero(mdp.initial[states]) == 1
                and np.isclose(mdp.initial[states].sum(), 1.0)
                and np.all(np.diff(mdp.P[rows].indptr) == 1))


def _gap(mdp: MDP, model: _Model, constraints: Sequence[Constraint], out: ConstrainedResult,
         c_obj: np.ndarray) -> bool:
    """The MILP objective and the recovered policy's exact objective disagree."""
    if out.plan is None or out.objective is None:
        return False
    true = _objective_of(mdp, model, constraints, out.plan.policy, c_obj)
    return true is None or abs(true - out.objective) > 1e-6 * (1.0 + abs(true))


def _integrality_tol(strict: bool = False) -> float:
    """HiGHS accepts Delta within this of 0/1, and x <= M Delta then leaks up to M x tol
    through a row the policy does not take. HiGHS's default (1e-6) is kept for speed (3x
    on the benchmark's patrol) because every answer is verified (constraints met, MILP
    objective = the recovered policy's exact objective); on a mismatch the model is solved
    again with 1e-9 (``strict``; HiGHS itself fails below that)."""
    return 1e-9 if strict else 1e-6


def _run(model: _Model, start: Policy | None, time_limit: float, mip_gap: float = 1e-9,
         strict: bool = False) -> lp.LPResult:
    sv = _start_vector(model, start) if start is not None else None
    return lp.solve(model.c, model.A, model.row_lo, model.row_hi, model.col_lo, model.col_hi,
                    model.integer, time_limit=max(time_limit, 0.01), start_sparse=sv, mip_gap=mip_gap,
                    integrality_tol=_integrality_tol(strict))


def _face_problem(model: _Model, c: np.ndarray, A: sp.spmatrix, row_lo: np.ndarray, row_hi: np.ndarray,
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


def _tie_break(model: _Model, res: lp.LPResult, time_limit: float) -> lp.LPResult | None:
    """Among optimal solutions, minimise the sum of all normalised QAs: a policy that some
    other policy dominates cannot then be returned (that one would be optimal too and
    strictly better in this second objective)."""
    c2, A, lo2, hi2, _ = _face_problem(model, model.c, model.A, model.row_lo, model.row_hi, float(res.objective))
    r2 = lp.solve(c2, A, lo2, hi2, model.col_lo, model.col_hi, model.integer, time_limit=max(time_limit, 0.01),
                  start=res.x, integrality_tol=_integrality_tol())
    if r2.status != "optimal" or r2.x is None:
        return None
    r2.objective = float(model.c @ r2.x)  # report the primary objective, not the tie-breaker
    return r2


def _result(mdp: MDP, model: _Model, constraints: Sequence[Constraint], res: lp.LPResult,
            t0: float, fallback: Policy | None = None) -> ConstrainedResult:
    note = "big-M clipped at %g (optimality not proven)" % M_CAP if model.capped else ""
    if res.status == "infeasible":
        return ConstrainedResult(SolveStatus.INFEASIBLE, seconds=time.perf_counter() - t0,
                                 message="no deterministic policy meets the constraints" + ("; " + note if note else ""),
                                 proven=not model.capped)
    if res.x is None:
        status = SolveStatus.TIME_LIMIT if res.status == "time_limit" else SolveStatus.ERROR
        return ConstrainedResult(status, seconds=time.perf_counter() - t0,
                                 message=(res.message or res.status) + ("; " + note if note else ""))
    policy = _recover(model, res.x, fallback)
    try:
        ev = evaluate(mdp, policy)
    except PolicyError as exc:
        return ConstrainedResult(SolveStatus.ERROR, seconds=time.perf_counter() - t0,
                                 message=f"recovered policy is not valid: {exc}")
    status = SolveStatus.OPTIMAL if res.status == "optimal" else SolveStatus.TIME_LIMIT
    if status is SolveStatus.OPTIMAL and not _feasible(mdp, constraints, ev.qa, tol=1e-6):
        status = SolveStatus.ERROR
        note = "recovered policy violates a hard constraint (numerical trouble)"
    msg = "; ".join(s for s in (res.message if status is not SolveStatus.OPTIMAL else "", note) if s)
    return ConstrainedResult(status, Plan(policy, ev), res.objective, _violations(mdp, constraints, ev.qa),
                             time.perf_counter() - t0, msg, proven=status is SolveStatus.OPTIMAL and not model.capped)


def solve_relaxation(mdp: MDP, constraints: Sequence[Constraint], weights: Weights = None, *,
                     time_limit: float = 30.0, method: str = "branch") -> lp.LPResult:
    """The LP relaxation a method starts from (benchmark): ``"branch"``, the occupation LP
    over randomised policies, solved cold; ``"milp"``, the relaxation of exactly the
    (tightened) model that HiGHS is given. Both bound the deterministic optimum from below."""
    constraints = list(constraints)
    base, c_obj = _base_model(mdp, constraints, weights)
    if method == "branch":
        return _pure_lp(base, time_limit)[0]
    model, _, _ = _prepare(base, constraints, c_obj, None, time_limit)
    return lp.solve(model.c, model.A, model.row_lo, model.row_hi, model.col_lo, model.col_hi,
                    None, time_limit=time_limit)
