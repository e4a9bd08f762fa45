"""Exact branch-and-bound over deterministic policies, on the occupation LP itself.

The constrained problems of eqs. (1)-(2) ask for the cheapest *deterministic* policy.
The paper hands them to a MILP solver with one binary per (state, action) and big-M
rows ``x <= M Delta``. Measured on the benchmark's slippery grids, HiGHS spends seconds
on cuts and sub-MIP heuristics at the root of those models (100 states: 2.4-3.8 s against
a 10 ms LP), and at 1,000 states it does not close the gap in minutes. On stochastic
models the big-M can also only be bounded generically, so it may have to be clipped,
and the MILP then proves nothing.

This search needs no binaries and no big-M. A node forbids some rows (state-action pairs):
their columns get upper bound 0 in the occupation LP (randomised policies over the
remaining actions), whose optimum is a valid lower bound for every deterministic policy
of the node. Where the LP optimum uses one row per state it *is* a deterministic policy
(for eq. 2: x and y on the same row, as the MILP demands), and the node is solved. Else
the search branches on a state that mixes rows: one child keeps only the row with the
most flow there, the other forbids it. With k constraints an LP vertex mixes at most k
states, so the trees stay small. Deterministic roundings of every node's LP optimum,
valued exactly by the caller, supply incumbents, and a node is closed as soon as one
of them attains its bound.

The search itself knows nothing about MDPs beyond "these columns are the rows of that
state"; the caller turns an LP solution into candidate policies and their exact values.
"""

from __future__ import annotations

import heapq
import time
from dataclasses import dataclass
from typing import Callable, Generic, Iterable, TypeVar

import numpy as np
import scipy.sparse as sp

from explainable_nav.core import lp
from explainable_nav.core.results import SolveStatus

T = TypeVar("T")

# The search stops when the incumbent is within this (relative) of the bound. HiGHS's
# feasibility tolerances (1e-7) make each node's LP bound good to about 1e-7, and stochastic
# models have many policies within 1e-6 of each other: on the benchmark's 1,000-state grid a
# 1e-9 gap did not close in minutes (11,000 nodes for a 2e-8 gap), 1e-7 took 170 nodes / 3.9 s,
# 1e-6 took 29 nodes / 0.6 s. 1e-6 is far below what any explanation prints, and finer than
# the usual MIP default (1e-4); values are then exact, only the optimality is to 1e-6.
MIN_GAP = 1e-6


@dataclass
class OccupationLP:
    """The LP to branch on: minimise ``c @ z`` s.t. ``row_lo <= A z <= row_hi``,
    ``col_lo <= z <= col_hi``. The first ``n_x`` columns are the rows' x, and with
    ``has_y`` the next ``n_x`` are their y (eq. 2); ``state[j]`` is the state of x column j.
    Further columns (soft-constraint pieces) are never branched on."""

    c: np.ndarray
    A: sp.spmatrix
    row_lo: np.ndarray
    row_hi: np.ndarray
    col_lo: np.ndarray
    col_hi: np.ndarray
    state: np.ndarray
    has_y: bool = False

    @property
    def n_x(self) -> int:
        return int(self.state.size)


@dataclass
class BranchResult(Generic[T]):
    status: SolveStatus  # OPTIMAL, INFEASIBLE, TIME_LIMIT, NODE_LIMIT or ERROR
    best: T | None  # the best candidate found
    value: float | None  # its exact value, as the caller gave it
    bound: float  # a lower bound on every deterministic policy's value (-inf if none proven)
    nodes: int
    seconds: float
    message: str = ""


Candidates = Callable[[np.ndarray], Iterable[tuple[float, T]]]


def branch_and_bound(model: OccupationLP, candidates: Candidates, *,
                     incumbent: tuple[float, T] | None = None, time_limit: float = 30.0,
                     gap: float = 1e-9, node_limit: int | None = None) -> BranchResult[T]:
    """The cheapest deterministic policy of ``model``, by best-first branch-and-bound.

    ``candidates(z)``: for an LP optimum z of a node, deterministic policies that meet the
    hard constraints, each with its exact value (the caller evaluates them; an LP
    optimum that is itself deterministic must be among them). ``incumbent``: a known
    (value, policy) to prune with. Stops when the bound is within ``gap`` (relative; at
    least :data:`MIN_GAP`) of the best value, or at ``time_limit`` seconds (TIME_LIMIT,
    with the best so far), or after ``node_limit`` LPs (NODE_LIMIT, likewise).

    >>> import numpy as np, scipy.sparse as sp
    >>> # one state, two actions to the goal; a randomised mix would meet q <= 0.5 for less
    >>> c, q = np.array([1.0, 3.0]), np.array([1.0, 0.0])
    >>> occ = OccupationLP(c, sp.csc_matrix([[1.0, 1.0], q]), np.array([1.0, -lp.INF]),
    ...                    np.array([1.0, 0.5]), np.zeros(2), np.full(2, lp.INF), np.zeros(2, int))
    >>> def det(z):  # the pure policies among the LP's support that meet q <= 0.5
    ...     return [(float(c[j]), int(j)) for j in np.flatnonzero(z > 1e-9) if q[j] <= 0.5]
    >>> r = branch_and_bound(occ, det)
    >>> r.status.value, r.best, r.value
    ('optimal', 1, 3.0)
    """
    t0 = time.perf_counter()
    m = model.n_x
    state = np.asarray(model.state)
    base_hi = np.asarray(model.col_hi, dtype=float).copy()
    warm = lp.WarmLP(model.c, model.A, model.row_lo, model.row_hi, model.col_lo, base_hi)
    order = np.argsort(state, kind="stable")
    bounds = np.searchsorted(state[order], np.arange(int(state.max(initial=-1)) + 2))
    group = lambda s: order[bounds[s]:bounds[s + 1]]  # noqa: E731 - the x columns of state s

    best_val, best = (incumbent if incumbent is not None else (np.inf, None))
    tol = lambda u: max(gap, MIN_GAP) * max(1.0, abs(u))  # noqa: E731
    # (bound, -depth, tie, forbidden columns): best bound first, deeper first on ties so
    # a dive reaches a deterministic leaf (an incumbent) early
    heap: list[tuple[float, int, int, np.ndarray]] = [(-np.inf, 0, 0, np.zeros(0, dtype=np.int64))]
    tie = 0
    nodes = 0
    lowest = np.inf  # the least bound among nodes closed because they could not improve
    while heap:
        node = heapq.heappop(heap)
        bound, neg_depth, _, forbid = node
        if bound >= best_val - tol(best_val):
            lowest = min(lowest, bound)
            continue
        left = time_limit - (time.perf_counter() - t0)
        if left <= 0 or (node_limit is not None and nodes >= node_limit):
            heapq.heappush(heap, node)
            return _stopped(SolveStatus.TIME_LIMIT if left <= 0 else SolveStatus.NODE_LIMIT, heap, best, best_val, nodes, t0)
        hi = base_hi.copy()
        hi[forbid] = 0.0
        if model.has_y:
            hi[m + forbid] = 0.0
        warm.set_upper(hi)
        cutoff = best_val - tol(best_val) if np.isfinite(best_val) else None
        res = warm.solve(left, cutoff)
        nodes += 1
        if res.status is SolveStatus.INFEASIBLE:
            continue
        if res.status is SolveStatus.CUTOFF:  # the node's bound reaches the incumbent's value
            lowest = min(lowest, cutoff)
            continue
        if res.status is not SolveStatus.OPTIMAL:
            heapq.heappush(heap, node)
            return _stopped(res.status, heap, best, best_val, nodes, t0, res.message)
        z = res.x
        obj = max(float(res.objective), bound)  # a child's LP is never below its parent's
        for val, cand in candidates(z):
            if val < best_val:
                best_val, best = val, cand
        if obj >= best_val - tol(best_val):
            lowest = min(lowest, obj)
            continue
        s = _branch_state(z, state, m, model.has_y)
        if s is None:
            # deterministic, yet no candidate attained the bound: the policy meets a hard bound
            # only within the LP's tolerance (a badly scaled row), or the bound is round-off.
            # Branch on its busiest state that still has a choice; none left: the node is done.
            s = _choice_state(z, state, hi, m, model.has_y)
            if s is None:
                lowest = min(lowest, obj)
                continue
        g = group(s)
        g = g[hi[g] > 0]
        flow = z[g] + (z[m + g] if model.has_y else 0.0)
        keep = g[np.argmax(flow)]
        for child in (np.union1d(forbid, g[g != keep]), np.union1d(forbid, [keep])):
            tie += 1
            heapq.heappush(heap, (obj, neg_depth - 1, tie, child))
    if best is None:
        return BranchResult(SolveStatus.INFEASIBLE, None, None, np.inf, nodes, time.perf_counter() - t0)
    return BranchResult(SolveStatus.OPTIMAL, best, best_val, min(lowest, best_val), nodes, time.perf_counter() - t0)


def _stopped(status: SolveStatus, heap: list, best: T | None, best_val: float, nodes: int, t0: float,
             message: str = "") -> BranchResult[T]:
    bound = min(b for b, *_ in heap)
    return BranchResult(status, best, None if best is None else best_val,
                        bound if np.isfinite(bound) else -np.inf, nodes, time.perf_counter() - t0,
                        message or f"stopped after {nodes} nodes")


def _branch_state(z: np.ndarray, state: np.ndarray, m: int, has_y: bool) -> int | None:
    """The state to branch on, or None when the LP optimum is deterministic."""
    ranked = mixed_states(z, state, m, has_y)
    return int(ranked[0]) if ranked.size else None


def _choice_state(z: np.ndarray, state: np.ndarray, hi: np.ndarray, m: int, has_y: bool) -> int | None:
    """The state with the most flow in ``z`` among those with two allowed rows (upper bound
    ``hi`` > 0), or None."""
    flow = z[:m] + (z[m:2 * m] if has_y else 0.0)
    n = int(state.max(initial=-1)) + 1
    allowed = np.bincount(state[hi[:m] > 0], minlength=n)
    total = np.bincount(state, weights=flow, minlength=n)
    total[allowed < 2] = -1.0
    s = int(np.argmax(total)) if n else -1
    return s if n and total[s] > 0 else None


def mixed_states(z: np.ndarray, state: np.ndarray, m: int, has_y: bool) -> np.ndarray:
    """The states where the LP solution ``z`` mixes rows, most significant first.

    A state mixes when two of its rows carry flow (x, or y under eq. 2). Under eq. 2 the
    y of a state that is recurrent in x is not unique, and rows it uses beside x's row often
    change nothing; so states mixing in x come first, then recurrent states whose y leaves
    x's row, then transient ones; within each rank, by flow.

    >>> import numpy as np
    >>> mixed_states(np.array([0.5, 0.5, 1.0]), np.array([0, 0, 1]), 3, False)
    array([0])
    """
    x = z[:m]
    flow = x + (z[m:2 * m] if has_y else 0.0)
    tol = 1e-9 * (1.0 + float(flow.max(initial=0.0)))
    n = int(state.max(initial=-1)) + 1
    used = np.bincount(state[flow > tol], minlength=n)
    mixed = np.flatnonzero(used >= 2)
    total = np.bincount(state, weights=flow, minlength=n)[mixed]
    rank = np.zeros(mixed.size)
    if has_y:
        in_x = np.bincount(state[x > tol], minlength=n)[mixed]
        rank = np.where(in_x >= 2, 2, np.where(in_x >= 1, 1, 0))
    return mixed[np.lexsort((-total, -rank))]
