"""MIP starts and incumbents for the constrained solve: a feasible deterministic policy early.

A start helps twice: HiGHS begins from it, and its objective U bounds every better solution,
which tightens the big-M of the MILP (:func:`~explainable_nav.core.constrained.milp.reduced_cost_bounds`).
Candidates are the deterministic roundings of the occupation LP's optimum
(:func:`lp_roundings`, also the branch-and-bound's incumbents), the caller's policy, and, when
none is feasible, a Lagrangian search (:func:`heuristic_start`).
"""

from __future__ import annotations

import itertools
from typing import Sequence

import numpy as np

from explainable_nav.core.constrained.branch import mixed_states
from explainable_nav.core.constrained.milp import (FLOW_TOL, MILPModel, build_model, pure_lp, recover_policy,
                                       reduced_cost_bounds)
from explainable_nav.core.model import MDP, Criterion
from explainable_nav.core.constrained.penalties import cost_under, meets_hard, objective_of
from explainable_nav.core.policy import Policy, PolicyError, evaluate
from explainable_nav.core.results import Constraint, SolveStatus
from explainable_nav.core.solve import optimal_policy

HEURISTIC_MAX_ROWS = 5000  # the Lagrangian search solves ~12 MDPs: only on models this small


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
    if ev is not None and meets_hard(mdp, hard, ev.qa):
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
        if meets_hard(mdp, hard, e.qa):
            cost = cost_under(e, p, c_obj)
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


def lp_roundings(model: MILPModel, x_lp: np.ndarray | None, cols: np.ndarray, max_mixed: int = 3) -> list[Policy]:
    """Deterministic roundings of the pure LP's (randomised) optimum: the largest row per
    state, and every choice among the positive rows at up to ``max_mixed`` mixing states
    (the most significant, :func:`~explainable_nav.core.constrained.branch.mixed_states`).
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
    base = recover_policy(model, full)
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


def best_start(mdp: MDP, model: MILPModel, constraints: Sequence[Constraint], c_obj: np.ndarray,
               cands: list[Policy], mip_start: Policy | None) -> tuple[Policy | None, float | None]:
    """The cheapest feasible deterministic policy among the candidates and, if none is
    feasible, the Lagrangian heuristic's; with its objective (cost + penalties)."""
    best: tuple[float, Policy] | None = None
    for p in cands:
        try:
            qa = evaluate(mdp, p).qa
        except PolicyError:
            continue
        if not meets_hard(mdp, constraints, qa):
            continue
        val = objective_of(mdp, model.vmax, constraints, p, c_obj)
        if val is not None and (best is None or val < best[0]):
            best = (val, p)
    if best is None and mdp.n_rows <= HEURISTIC_MAX_ROWS:
        try:
            p = heuristic_start(mdp, constraints, c_obj, first=mip_start)
        except RuntimeError:  # an LP of the search failed: go without a start
            return None, None
        val = objective_of(mdp, model.vmax, constraints, p, c_obj) if p is not None else None
        return (p, val) if val is not None else (None, None)
    return (best[1], best[0]) if best is not None else (None, None)


def prepare_milp(model: MILPModel, constraints: Sequence[Constraint], c_obj: np.ndarray,
                 mip_start: Policy | None, time_limit: float | None = None, others: Sequence[Policy] = ()
                 ) -> tuple[MILPModel, Policy | None, bool, float | None]:
    """From the base model: the model to hand to HiGHS, a MIP start, whether the
    relaxation already proved infeasibility (``others``: more candidate starts), and
    the relaxation's optimum (the randomised LP bound; None when it was not solved)."""
    mdp = model.mdp
    if model.binary_x:
        # No big-M to tighten, and HiGHS's own heuristics find feasible paths at once; the
        # usual start (the solution) violates theta, so offering it only costs time.
        return model, None, False, None
    # at most half the time limit on the relaxation that tightens the model
    res, cols, _ = pure_lp(model, None if time_limit is None else 0.5 * time_limit)
    if res.status is SolveStatus.INFEASIBLE:
        return model, None, True, None  # no randomised policy, so no deterministic one
    if res.status is not SolveStatus.OPTIMAL:  # out of time: solve the untightened model with the given start
        return model, mip_start, False, None
    lp_bound = float(res.objective)
    cands = [p for p in (mip_start, *others) if p is not None] + lp_roundings(model, res.x, cols)
    start, inc = best_start(mdp, model, constraints, c_obj, cands, mip_start)
    if start is None or inc is None:
        return model, start, False, lp_bound
    inc = inc * (1 + 1e-7) + 1e-9  # keeps the start itself inside the bounds despite round-off
    extra = reduced_cost_bounds(model, res, cols, inc) if res.reduced_costs is not None else None
    model = build_model(mdp, constraints, c_obj, incumbent=inc if mdp.criterion is Criterion.TOTAL else None,
                        extra_bounds=extra, vmax_given=model.vmax)
    return model, start, False, lp_bound
