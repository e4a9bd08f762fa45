"""A Lagrangian sweep: feasible deterministic policies early, and a lower bound, without an LP.

Each step solves the unconstrained MDP for the cost c + lam * g, with g = sum_i QA_i / theta_i
over the hard constraints, exactly and deterministically (:func:`~explainable_nav.core.solve.optimal_policy`:
policy iteration, or the average-cost iteration with its exact check), and evaluates the
policy exactly. Two things come out:

- **a bound**: for every policy pi meeting the hard constraints, G(pi) = sum_i QA_i(pi) / theta_i
  <= k (k hard constraints), so its objective (cost + soft penalties >= cost) is
  >= C(pi) + lam (G(pi) - k) >= min_pi' [C + lam G](pi') - lam k = L(lam), for any lam >= 0;
- **feasible policies**: the solves whose policy meets every hard bound, and the state-wise
  mixtures of the last infeasible and feasible policies (see :func:`_crossing`), each kept only
  if its exact evaluation meets every hard bound.

lam moves as in the breakpoint method for the Lagrangian dual of a resource-constrained
problem: from an infeasible policy (C_lo, G_lo) and a feasible one (C_hi, G_hi), the next lam
is where their lines C + lam (G - k) cross; when the solve at that lam is no better than the
lines, lam maximises L (for one hard constraint, L there equals the randomised LP optimum:
linear-programming duality). Why: on the public ``pow`` model (10,812 states, average cost)
the occupation LP takes ~50 s, an unconstrained solve ~0.3 s (measured, bench/bench_scip.py).
"""

from __future__ import annotations

import heapq
import time
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from explainable_nav.core.model import MDP
from explainable_nav.core.constrained.penalties import cost_under, meets_hard, objective_of
from explainable_nav.core.policy import Evaluation, Policy, PolicyError, evaluate
from explainable_nav.core.results import Constraint
from explainable_nav.core.solve import TimeLimitReached, optimal_policy

__all__ = ["LagrangeResult", "lagrangian_branching", "lagrangian_sweep"]

# Solves made whatever the time limit: a limit shorter than one MDP solve still gets the
# unconstrained optimum and a few multiples of lam (a feasible policy where one is easy to find),
# as HiGHS gets at least 0.01 s (core.constrained.milp).
MIN_SOLVES = 4

# The unconstrained solves are exact to the policy iteration's switching margin (relative 1e-9,
# core.solve.IMPROVE_TOL) and the average-cost check's (core.average.TOL); the bound is lowered
# by this relative amount so that round-off never makes it exceed the true Lagrangian minimum.
BOUND_SLACK = 1e-8


@dataclass
class LagrangeResult:
    """What a sweep found: the cheapest policy meeting every hard bound by exact evaluation
    (None if none), its objective (cost + soft penalties), its evaluation, and the best
    Lagrangian lower bound on every such policy's objective (None if no solve finished)."""

    policy: Policy | None
    value: float | None
    evaluation: Evaluation | None
    bound: float | None
    solves: int
    evaluations: int
    seconds: float
    stopped: str = ""  # why the sweep ended early ("time limit", "solve limit"), else ""
    # the last policy past a bound and the last one within every bound, with their evaluations
    # (where the Lagrangian optimum jumps across theta: :func:`lagrangian_branching` branches there)
    pair: tuple[Policy, Evaluation, Policy, Evaluation] | None = None


def lagrangian_sweep(mdp: MDP, constraints: Sequence[Constraint], c_obj: np.ndarray,
                     vmax: Mapping[str, float] | None = None, *, time_limit: float = 10.0,
                     max_solves: int = 30, first: Policy | None = None,
                     forbid: np.ndarray | None = None) -> LagrangeResult:
    """The Lagrangian sweep of the module docstring for the objective's per-row costs ``c_obj``
    (>= 0) and ``constraints``, within ``time_limit`` seconds (beyond it by at most
    :data:`MIN_SOLVES` solves) and ``max_solves`` MDP solves.
    ``first``: the unconstrained optimum for ``c_obj`` if already at hand (saves one solve).
    ``vmax``: the soft constraints' chord ranges (:func:`~explainable_nav.core.constrained.penalties.chord_ranges`).
    ``forbid``: rows (a mask) that the bound is for policies without; each solve charges them a
    large cost M, and the bound stays valid for any M >= 0 (a policy avoiding them pays none,
    a row it never reaches carries no occupation), so it is a bound on those policies only.

    >>> from explainable_nav.core.model import QA, build_mdp
    >>> m = build_mdp("total", {"s": 1.0}, [QA("t", "standard"), QA("r", "count")], goals=["g"],
    ...     transitions=[("s", "fast", {"g": 1.0}, {"t": 2.0, "r": 1.0}),
    ...                  ("s", "safe", {"g": 1.0}, {"t": 5.0})])
    >>> got = lagrangian_sweep(m, [Constraint("r", 0.5)], m.cost({"t": 1.0, "r": 0.0}))
    >>> got.policy.as_dict(m), got.value, round(got.bound, 6)  # the bound: half fast, half safe
    ({'s': 'safe'}, 5.0, 3.5)
    """
    t0 = time.perf_counter()
    vmax = dict(vmax or {})
    hard = [k for k in constraints if k.soft is None]
    left = lambda: time_limit - (time.perf_counter() - t0)  # noqa: E731
    out = LagrangeResult(None, None, None, None, 0, 0, 0.0)
    if hard:
        idx = [mdp.qa_index(k.qa) for k in hard]
        theta = np.array([max(float(k.bound), 1e-9) for k in hard])
        g = mdp.qa_values[:, idx].astype(float) @ (1.0 / theta)
    else:
        g = np.zeros(mdp.n_rows)
    k = float(len(hard))
    barred = np.zeros(mdp.n_rows, dtype=bool) if forbid is None else np.asarray(forbid, dtype=bool)

    def consider(p: Policy) -> tuple[Evaluation, bool] | None:
        """Evaluate ``p`` exactly; keep it if it meets every hard bound and is the cheapest.
        (its evaluation, whether it meets every hard bound), or None if it is not valid."""
        out.evaluations += 1
        try:
            ev = evaluate(mdp, p)
        except PolicyError:
            return None
        ok = meets_hard(mdp, constraints, ev.qa)
        if ok:
            v = objective_of(mdp, vmax, constraints, p, c_obj, ev)
            if v is not None and (out.value is None or v < out.value):
                out.policy, out.value, out.evaluation = p, v, ev
        return ev, ok

    def penalty(lam: float) -> np.ndarray:
        if not barred.any():
            return np.zeros(mdp.n_rows)
        return np.where(barred, 1e3 * (1.0 + float(c_obj.max()) + lam * float(g.max())), 0.0)

    def solve(lam: float, given: Policy | None = None) -> tuple[Policy, float, float, bool, Evaluation] | None:
        """The optimum for c + lam g: (policy, C, G, meets every hard bound, evaluation); L(lam) recorded."""
        if given is None:
            if out.solves >= max_solves:
                out.stopped = "solve limit"
                return None
            if left() <= 0 and out.solves >= MIN_SOLVES:
                out.stopped = "time limit"
                return None
            try:
                limit = None if out.solves < MIN_SOLVES else max(left(), 0.01)
                given = optimal_policy(mdp, c_obj + lam * g + penalty(lam), time_limit=limit)
            except (TimeLimitReached, RuntimeError):
                out.stopped = "time limit"
                return None
            out.solves += 1
        got = consider(given)
        if got is None:  # an optimal policy is always valid; a given one may not be
            return None
        ev, ok = got
        # C: the cost with the charge on forbidden rows (0 for a policy avoiding them)
        C, G = cost_under(ev, given, c_obj + penalty(lam)), cost_under(ev, given, g)
        L = C + lam * (G - k) - BOUND_SLACK * (1.0 + abs(C) + lam * (abs(G) + k))
        out.bound = L if out.bound is None else max(out.bound, L)
        return given, C, G, ok, ev

    try:
        lo = solve(0.0, first) if first is not None else None
        if lo is None:
            lo = solve(0.0)
        if lo is None or lo[3] or not hard:
            return out  # the unconstrained optimum meets every bound (its cost is the bound), or no solve
        # grow lam until a policy meets every bound: from the scale of c against g
        mean_g, mean_c = float(np.mean(g)), float(np.mean(c_obj))
        lam = mean_c / mean_g if mean_g > 0 and mean_c > 0 else 1.0
        hi = None
        while hi is None:
            got = solve(lam)
            if got is None:
                return out
            if got[3]:
                hi = got
            elif got[2] >= lo[2] * (1.0 - 1e-12) and lam > 8.0 * mean_c / max(mean_g, 1e-300):
                out.stopped = "no policy within the bounds found"  # g stopped falling: likely infeasible
                return out
            else:
                lo = got
                lam *= 8.0
        # the breakpoint steps: lam where the lines of lo and hi cross
        while lo[2] > hi[2]:
            lam = max((hi[1] - lo[1]) / (lo[2] - hi[2]), 0.0)
            got = solve(lam)
            if got is None:
                break
            line = lo[1] + lam * lo[2]  # = hi[1] + lam * hi[2]
            if got[1] + lam * got[2] >= line - 1e-9 * (1.0 + abs(line)):
                break  # no policy lies below both lines: lam maximises L (one hard constraint)
            if got[3]:
                hi = got
            else:
                lo = got
        out.pair = (lo[0], lo[4], hi[0], hi[4])
        _crossing(lo[0], hi[0], lo[4], c_obj, g, consider, left)
    finally:
        out.seconds = time.perf_counter() - t0
    return out


def _crossing(lo: Policy, hi: Policy, lo_ev: Evaluation, c_obj: np.ndarray, g: np.ndarray, consider, left) -> None:
    """Between an infeasible policy ``lo`` and a feasible one ``hi`` (both optimal for the last
    Lagrangian costs, or nearly), mixtures: ``hi``'s row at the first j of the states where they
    differ, ``lo``'s elsewhere, bisected on j for the last feasible one before an infeasible one.
    It is cheaper than ``hi`` where it keeps ``lo``'s cheaper rows. Three orders of the states:
    the states' own (measured on pow's ``lost``, where a row's own QA says nothing: the loss
    comes later, from a full queue), and twice those where ``lo``'s row saves least cost per
    unit of g it adds (immediate costs) first, ties by ``lo``'s occupation ascending, then
    descending (which of two equally good states to keep depends on how much of the bound
    each uses). Each
    mixture is evaluated exactly (``consider`` keeps the feasible ones); an invalid one
    (improper under ``total``) counts as infeasible."""
    diff = np.flatnonzero(lo.rows != hi.rows)
    if diff.size == 0:
        return
    r_lo, r_hi = lo.rows[diff], hi.rows[diff]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = (c_obj[r_hi] - c_obj[r_lo]) / np.maximum(g[r_lo] - g[r_hi], 1e-300)
    occ = lo_ev.occupation[diff]
    for order in (diff, diff[np.lexsort((occ, ratio))], diff[np.lexsort((-occ, ratio))]):
        a, b = 0, order.size  # mixture a is infeasible (lo), b is feasible (hi)
        while b - a > 1 and left() > 0:
            j = (a + b) // 2
            r = lo.rows.copy()
            r[order[:j]] = hi.rows[order[:j]]
            got = consider(Policy(r))
            if got is not None and got[1]:
                b = j
            else:
                a = j


def lagrangian_branching(mdp: MDP, constraints: Sequence[Constraint], c_obj: np.ndarray,
                         vmax: Mapping[str, float] | None = None, *, time_limit: float = 30.0,
                         node_limit: int = 15, root: LagrangeResult | None = None) -> LagrangeResult:
    """A bound for deterministic policies above the randomised one: best-first branching on the
    disjunction "state s takes row r, or not", each node bounded by a Lagrangian sweep over the
    policies of its side (``forbid``), no LP.

    A deterministic policy takes one row at s, so it lies on one side, and the least bound of
    the open nodes (closed ones: their own bound, or the incumbent's value when pruned) bounds
    every feasible policy. A child's bound is at least its parent's (the parent's holds on its
    subset). Where the Lagrangian optimum jumps across theta from policy lo to hi (the root's
    bound is the randomised optimum, which mixes them), s is the state where they differ that lo
    visits most, r lo's row there. The best policy of any node is the incumbent (evaluated
    exactly). ``root``: the sweep without restrictions, if already done. At most ``node_limit``
    sweeps after the root."""
    t0 = time.perf_counter()
    left = lambda: time_limit - (time.perf_counter() - t0)  # noqa: E731
    best = root if root is not None else lagrangian_sweep(mdp, constraints, c_obj, vmax, time_limit=left())
    if best.bound is None:
        return best
    out = LagrangeResult(best.policy, best.value, best.evaluation, None, best.solves, best.evaluations, 0.0,
                         best.stopped, best.pair)
    tie = 0
    heap: list = [(best.bound, tie, np.zeros(mdp.n_rows, dtype=bool), best.pair)]
    closed = np.inf  # the least bound of the nodes that are done (leaves, pruned)
    nodes = 0
    while heap and nodes < node_limit and left() > 0:
        bound, _, forbid, pair = heapq.heappop(heap)
        if pair is None or (out.value is not None and bound >= out.value):
            closed = min(closed, bound)
            continue
        lo, lo_ev, hi, hi_ev = pair
        differ = np.flatnonzero((lo.rows != hi.rows) & (lo.rows >= 0))
        if differ.size == 0:
            closed = min(closed, bound)
            continue
        s = int(differ[np.argmax(lo_ev.occupation[differ] + hi_ev.occupation[differ])])
        r = int(lo.rows[s])
        at_s = np.zeros(mdp.n_rows, dtype=bool)
        at_s[mdp.sa_start[s]:mdp.sa_start[s + 1]] = True
        for side in (forbid | (at_s & (np.arange(mdp.n_rows) != r)), forbid | (np.arange(mdp.n_rows) == r)):
            if left() <= 0:
                tie += 1
                heapq.heappush(heap, (bound, tie, side, None))  # not bounded yet: the parent's bound
                continue
            child = lagrangian_sweep(mdp, constraints, c_obj, vmax, time_limit=left(), forbid=side)
            nodes += 1
            out.solves += child.solves
            out.evaluations += child.evaluations
            if child.value is not None and (out.value is None or child.value < out.value):
                out.policy, out.value, out.evaluation = child.policy, child.value, child.evaluation
            tie += 1
            heapq.heappush(heap, (max(bound, child.bound if child.bound is not None else -np.inf), tie, side,
                                  child.pair))
    low = min([closed] + [b for b, *_ in heap])
    if out.value is not None:
        low = min(low, out.value)
    out.bound = float(low) if np.isfinite(low) else best.bound
    out.seconds = time.perf_counter() - t0
    out.stopped = "" if not heap else ("time limit" if left() <= 0 else "node limit")
    return out
