"""The constrained solve: the cheapest deterministic policy that meets QA constraints.

:func:`solve_constrained` is the entry point the alternatives (and the CLI's ``solve``) call,
and it chooses among three exact methods, two of which use no MILP: the label-setting path
search of :mod:`~explainable_nav.core.constrained.paths` (deterministic moves, hard constraints), the
branch-and-bound over the occupation LP (:mod:`~explainable_nav.core.constrained.branch_search`), and
HiGHS on eq. (1)/(2) (:mod:`~explainable_nav.core.constrained.milp`). Its docstring says which runs when.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Mapping, Sequence

import numpy as np

from explainable_nav.core import lp
from explainable_nav.core.constrained.branch import MIN_GAP
from explainable_nav.core.constrained.branch_search import branch_search
from explainable_nav.core.constrained.milp import base_model, is_binary_x, pure_lp, skeleton, solve_milp
from explainable_nav.core.model import MDP, Criterion
from explainable_nav.core.constrained.paths import Cut, constrained_path
from explainable_nav.core.constrained.penalties import constraint_bounds, meets_hard, objective_of, soft_violations
from explainable_nav.core.policy import Policy, PolicyError, evaluate, evaluate_path, path_of
from explainable_nav.core.results import METHODS, ConstrainedResult, Constraint, Plan, SolveStatus, relative_gap
from explainable_nav.core.solve import Weights
from explainable_nav.core.constrained.lagrange import lagrangian_branching, lagrangian_sweep
from explainable_nav.core.constrained.starts import prepare_milp
from explainable_nav.errors import OptionError

__all__ = ["AUTO_BRANCH_SHARE", "AVERAGE_NODE_BUDGET", "LAGRANGE_BRANCH_ROWS", "METHODS", "SWEEP_SHARE", "solve_constrained", "solve_relaxation"]

# Under ``average``, ``auto`` gives the search this many node LPs before handing the problem
# (and the search's incumbent, as a MIP start) to HiGHS. Measured on the benchmark's patrols
# (100-1,000 states): the search proves most problems within 1-45 nodes, 3-4x faster than
# HiGHS, whose answers there are unproven (clipped big-M); where recurrent classes can mix
# actions (resting at one of many docks) it needs hundreds and HiGHS's cuts do better. A node
# count, not a time, so the same model always takes the same path.
AVERAGE_NODE_BUDGET = 64


def solve_constrained(mdp: MDP, constraints: Sequence[Constraint], weights: Weights = None, *,
                      time_limit: float = 30.0, mip_start: Policy | None = None,
                      mip_gap: float = 1e-9, method: str = "auto") -> ConstrainedResult:
    """The cheapest deterministic policy (under ``weights``) meeting ``constraints``.

    Hard constraints must hold: E[qa] <= bound. Soft ones add their penalty on the
    violation. The returned plan is evaluated exactly under the MDP's own weights;
    ``objective`` is its exact value under ``weights`` (plus soft penalties). With zero
    weights, ties are broken towards a non-dominated policy (a second MILP over the optimal face). ``mip_gap``: the
    relative optimality gap at which the search stops (default: HiGHS exact up to round-off;
    the branch-and-bound never finer than :data:`~explainable_nav.core.constrained.branch.MIN_GAP`, 1e-6);
    OPTIMAL then means "within that gap".

    ``method``: ``"milp"`` hands eq. (1)/(2) to HiGHS; ``"branch"`` runs
    :func:`~explainable_nav.core.constrained.branch.branch_and_bound` on the occupation LP (no big-M,
    so always a proof); ``"auto"`` takes the exact path search where it applies (deterministic
    moves), else runs a portfolio within the time limit: the branch-and-bound (unless a weight
    is zero: HiGHS's tie-break is a second MILP) for :data:`AUTO_BRANCH_SHARE` of the time (under
    ``average`` at most :data:`AVERAGE_NODE_BUDGET` nodes), then HiGHS from the best incumbent
    (the search's, a Lagrangian heuristic's, the LP roundings), then, if HiGHS has no proof, the
    search again for the rest of the time with the best answer as incumbent. Why: on the
    benchmark's stochastic grids (100-1,000 states) the search takes a few times its LP where
    HiGHS spends seconds at the root or does not finish; on average-cost models its trees are
    small or grow to thousands of nodes, where HiGHS's cuts and heuristics do better, though a
    clipped big-M leaves HiGHS's answer unproven.

    Whatever the method, the answer is the cheapest policy found by any method run that meets
    every hard bound by exact evaluation (:data:`~explainable_nav.core.constrained.penalties.THETA_RTOL`),
    never one only a solver's tolerance lets through; ``objective`` is its exact objective,
    ``bound`` the best proven lower bound and ``gap`` the relative gap between them.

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
        raise OptionError(f"method '{method}': use one of {', '.join(METHODS)}")
    constraints = list(constraints)
    if method == "auto":
        fast = _path_search(mdp, constraints, weights, t0, mip_start, time_limit)
        if fast is not None:
            return fast
    base, c_obj = base_model(mdp, constraints, weights)
    runs: list[ConstrainedResult] = []  # every method's answer; the best exact one is returned
    bounds: list[float] = []  # every proven lower bound on the deterministic optimum
    starts: list[Policy] = []  # feasible policies found on the way (heuristics, MIP starts)
    found_start = None
    # auto leaves zero weights to HiGHS (its tie-break is a second MILP) and gives the search a
    # node budget under average cost (see AVERAGE_NODE_BUDGET)
    zero_weight = bool(np.any(mdp.weight_vector(weights) == 0))
    if method == "auto":
        # a feasible policy and a bound before any LP (the LP alone takes ~50 s on pow)
        sweep = lagrangian_sweep(mdp, constraints, c_obj, base.vmax, time_limit=SWEEP_SHARE * time_limit)
        if sweep.bound is not None:
            bounds.append(sweep.bound)
        if sweep.pair is not None and mdp.n_rows > LAGRANGE_BRANCH_ROWS:
            # a large model: the branching on the sweep's disjunctions, LP-free, until the search's share
            sweep = lagrangian_branching(mdp, constraints, c_obj, base.vmax, root=sweep, node_limit=10**6,
                                         time_limit=AUTO_BRANCH_SHARE * time_limit - (time.perf_counter() - t0))
            bounds.append(sweep.bound)
        if sweep.policy is not None:
            starts.append(sweep.policy)
            gap = relative_gap(sweep.value, sweep.bound)
            if not zero_weight and gap is not None and gap <= max(mip_gap, MIN_GAP):
                return _best(mdp, constraints, base.vmax, c_obj, [], bounds, starts, mip_gap, t0)
    if method == "branch" or (method == "auto" and not zero_weight):
        budget = AVERAGE_NODE_BUDGET if method == "auto" and mdp.criterion is Criterion.AVERAGE else None
        share = time_limit if method == "branch" else AUTO_BRANCH_SHARE * time_limit
        found, found_start, bound = branch_search(base, constraints, weights, c_obj, t0, share, mip_start,
                                                  mip_gap, node_limit=budget, incumbents=starts)
        if bound is not None:
            bounds.append(bound)
        if found is not None and (method == "branch" or found.status is not SolveStatus.TIME_LIMIT):
            return _best(mdp, constraints, base.vmax, c_obj, [found], bounds, starts, mip_gap, t0)
        if found is not None:
            runs.append(found)
            if found.plan is not None:
                found_start = found.plan.policy
    others = [p for p in (found_start, *starts) if p is not None]
    model, start, infeasible, lp_bound = prepare_milp(base, constraints, c_obj, mip_start, time_limit, others)
    if infeasible:
        return ConstrainedResult(SolveStatus.INFEASIBLE, seconds=time.perf_counter() - t0,
                                 message="no policy, even randomised, meets the constraints")
    if lp_bound is not None:
        bounds.append(lp_bound)
    if start is not None:
        starts.append(start)
    runs.append(solve_milp(model, constraints, weights, c_obj, start, mip_start or start, t0, time_limit, mip_gap))
    out = _best(mdp, constraints, base.vmax, c_obj, runs, bounds, starts, mip_gap, t0)
    if method == "auto" and not out.proven and out.status is not SolveStatus.INFEASIBLE and (
            time.perf_counter() - t0 < time_limit):
        # HiGHS stopped without a proof (a clipped big-M, or the budget handed over): the rest of
        # the time goes to the search, which needs no big-M, pruning with the best answer so far
        # (measured: the patrol's energy problem, 100 states, proven in 5 s by the search alone)
        incumbent = out.plan.policy if out.plan is not None else mip_start
        found, _, bound = branch_search(base, constraints, weights, c_obj, t0, time_limit, incumbent, mip_gap)
        if bound is not None:
            bounds.append(bound)
        if found is not None:
            if found.status is SolveStatus.INFEASIBLE and out.plan is None:
                return found
            runs.append(found)
        out = _best(mdp, constraints, base.vmax, c_obj, runs, bounds, starts, mip_gap, t0)
    return out


# Under ``auto`` the Lagrangian sweep (:func:`~explainable_nav.core.constrained.lagrange.lagrangian_sweep`) runs
# first, for at most this share of the time limit: its policies are the search's first incumbents
# and HiGHS's starts, its bound joins the others. Why: an LP-free answer with a gap on models
# whose occupation LP alone outlasts the limit (pow, 10,812 states: ~1.5 s against ~50 s); on
# small models its dozen MDP solves take milliseconds.
SWEEP_SHARE = 0.25

# Above this many rows ``auto`` follows the sweep with the Lagrangian branching
# (:func:`~explainable_nav.core.constrained.lagrange.lagrangian_branching`) until AUTO_BRANCH_SHARE of the
# time, then the LP methods as usual. Measured (bench/bench_bounds.py, one run): on pow (31,620
# rows) 60 s of it find 0.13578 for `power` against the LP search's 0.13900 in 120 s, whose
# root LP alone takes ~50 s; on the generated grids (<= 4,000 rows) the LP search proves in a
# few nodes what the branching's sweeps only approach.
LAGRANGE_BRANCH_ROWS = 5000

# Under ``auto`` (no zero weight) the branch-and-bound has this share of the time limit; if it
# has not finished, HiGHS gets the rest, starting from the search's incumbent, and the better
# answer of the two (with the better bound) is returned. Why: on stochastic models the search
# proves most problems in a few node LPs, but where its roundings find poor incumbents HiGHS's
# heuristics and cuts often find far better policies (the issue-14 `pow` model: 640 against
# 1971 after 30 s of search alone).
AUTO_BRANCH_SHARE = 0.5


def _best(mdp: MDP, constraints: Sequence[Constraint], vmax: Mapping[str, float], c_obj: np.ndarray,
          runs: Sequence[ConstrainedResult], bounds: Sequence[float], starts: Sequence[Policy],
          mip_gap: float, t0: float) -> ConstrainedResult:
    """The answer of a constrained solve: the cheapest policy that any method returned or met
    on the way and that meets every hard bound by exact evaluation (never one that only a
    solver's tolerance lets through), with the best proven bound and its gap.

    OPTIMAL when a method proved it (and the policy is that method's) or the gap is below
    ``mip_gap`` (at least :data:`~explainable_nav.core.constrained.branch.MIN_GAP`). Without any such
    policy: the proof of infeasibility if a method has one, else the first method's failure."""
    best: tuple[float, int, ConstrainedResult] | None = None
    for i, r in enumerate(runs):
        if r.plan is not None and meets_hard(mdp, constraints, r.plan.qa):
            v = objective_of(mdp, vmax, constraints, r.plan.policy, c_obj, r.plan.evaluation)
            if v is None:
                continue
            # ties (to round-off) go to a proven answer: the search re-proving HiGHS's policy
            better = best is None or v < best[0] - 1e-12 * abs(v) or (
                v <= best[0] + 1e-12 * abs(v) and r.proven and r.status is SolveStatus.OPTIMAL and not best[2].proven)
            if better:
                best = (v, i, r)
    for p in starts:
        try:
            ev = evaluate(mdp, p)
        except PolicyError:
            continue
        v = objective_of(mdp, vmax, constraints, p, c_obj, ev) if meets_hard(mdp, constraints, ev.qa) else None
        if v is not None and (best is None or v < best[0] - 1e-9 * max(1.0, abs(v))):
            best = (v, -1, ConstrainedResult(SolveStatus.TIME_LIMIT, Plan(p, ev), v,
                                             soft_violations(mdp, constraints, ev.qa), proven=False,
                                             message="the best policy found by the heuristics"))
    seconds = time.perf_counter() - t0
    if best is None:
        failed = next((r for r in runs if r.status is SolveStatus.INFEASIBLE), runs[0] if runs else None)
        if failed is None:
            return ConstrainedResult(SolveStatus.TIME_LIMIT, seconds=seconds, message="no method found a policy")
        # only a proof of infeasibility is a proof; a method out of time proved nothing
        return dataclasses.replace(failed, plan=None, objective=None, violation={}, seconds=seconds,
                                   bound=max(bounds, default=None),
                                   proven=failed.proven and failed.status is SolveStatus.INFEASIBLE)
    value, _, r = best
    bound = min(max(bounds), value) if bounds else None
    gap = relative_gap(value, bound)
    proven = r.status is SolveStatus.OPTIMAL and r.proven
    if not proven and gap is not None and gap <= max(mip_gap, MIN_GAP) * (1 + 1e-6):  # (round-off of the gap)
        proven = True
    if proven:  # optimal to the method's gap: the best possible is the value itself
        return dataclasses.replace(r, status=SolveStatus.OPTIMAL, objective=value, seconds=seconds, proven=True,
                                   bound=value, gap=0.0, message="")
    status = SolveStatus.OPTIMAL if r.status is SolveStatus.OPTIMAL else SolveStatus.TIME_LIMIT
    return dataclasses.replace(r, status=status, objective=value, seconds=seconds, proven=False, bound=bound, gap=gap)


def _path_search(mdp: MDP, constraints: Sequence[Constraint], weights: Weights, t0: float,
                 fallback: Policy | None, time_limit: float | None = None) -> ConstrainedResult | None:
    """The exact label-setting search of :mod:`~explainable_nav.core.constrained.paths` where the MILP
    would be its 0/1-path form (deterministic moves, one start), the constraints are hard
    and no weight is zero (no tie-break needed); None means "use the MILP"."""
    if mdp.criterion is not Criterion.TOTAL or any(k.soft is not None for k in constraints):
        return None
    w = mdp.weight_vector(weights)
    if np.any(w == 0):
        return None
    if not is_binary_x(mdp):
        return None
    rows = skeleton(mdp).rows
    c_obj = mdp.cost(weights)
    idx = [mdp.qa_index(k.qa) for k in constraints]
    theta = constraint_bounds(constraints)
    left = None if time_limit is None else max(time_limit - (time.perf_counter() - t0), 0.0)
    known = []  # the plan to improve, usually the unconstrained optimum: a first line for the hull
    if fallback is not None and (p := path_of(mdp, fallback)) is not None:
        at = np.full(mdp.n_rows, -1)
        at[rows] = np.arange(rows.size)
        if np.all(at[p] >= 0):
            known.append(at[p])
    found = constrained_path(mdp, rows, c_obj[rows], mdp.qa_values.T[idx][:, rows],  # the QA's columns, then rows
                             theta, time_limit=left, known=known)
    if found is None:
        return None
    if isinstance(found, str):
        return ConstrainedResult(SolveStatus.INFEASIBLE, seconds=time.perf_counter() - t0,
                                 message="no deterministic policy meets the constraints")
    cut = found if isinstance(found, Cut) else None
    if cut is not None:
        if cut.rows is None:
            return ConstrainedResult(SolveStatus.TIME_LIMIT, seconds=time.perf_counter() - t0, proven=False,
                                     bound=cut.bound, message=f"path search stopped at the time limit with no feasible path; "
                                             f"lower bound {cut.bound:.10g}")
        found = cut.rows
    policy = (fallback.rows.copy() if fallback is not None
              else np.full(mdp.n_states, -1, dtype=np.int64))
    if fallback is None:  # states off the path are never reached: any row of theirs will do
        has = np.diff(mdp.sa_start) > 0
        policy[has] = mdp.sa_start[:-1][has]
    policy[mdp.sa_state[found]] = found
    ev = evaluate_path(mdp, Policy(policy), found)
    value = float(c_obj[found].sum())
    if cut is not None:
        return ConstrainedResult(SolveStatus.TIME_LIMIT, Plan(Policy(policy), ev), value, {}, time.perf_counter() - t0,
                                 f"path search stopped at the time limit; lower bound {cut.bound:.10g}",
                                 proven=False, bound=cut.bound, gap=relative_gap(value, cut.bound))
    return ConstrainedResult(SolveStatus.OPTIMAL, Plan(Policy(policy), ev), value, {}, time.perf_counter() - t0,
                             bound=value, gap=0.0)


def solve_relaxation(mdp: MDP, constraints: Sequence[Constraint], weights: Weights = None, *,
                     time_limit: float = 30.0, method: str = "branch") -> lp.LPResult:
    """The LP relaxation a method starts from (benchmark): ``"branch"``, the occupation LP
    over randomised policies, solved cold; ``"milp"``, the relaxation of exactly the
    (tightened) model that HiGHS is given. Both bound the deterministic optimum from below."""
    constraints = list(constraints)
    base, c_obj = base_model(mdp, constraints, weights)
    if method == "branch":
        return pure_lp(base, time_limit)[0]
    model, _, _, _ = prepare_milp(base, constraints, c_obj, None, time_limit)
    return lp.solve(model.c, model.A, model.row_lo, model.row_hi, model.col_lo, model.col_hi,
                    None, time_limit=time_limit)
