"""The branch-and-bound of :mod:`~explainable_nav.core.constrained.branch` applied to a constrained problem.

:mod:`~explainable_nav.core.constrained.branch` knows nothing about MDPs; this module hands it the
occupation LP inside the MILP model (no binaries, no big-M rows), turns each node's LP optimum
into deterministic candidates (:func:`~explainable_nav.core.constrained.starts.lp_roundings`), values
them exactly (a lean sparse solve under ``total``, else
:func:`~explainable_nav.core.policy.evaluate`), and breaks ties towards a non-dominated
policy when a weight is zero.
"""

from __future__ import annotations

import time
import warnings
from typing import Sequence

import numpy as np
from scipy.sparse.linalg import MatrixRankWarning, splu

from explainable_nav.core.constrained.branch import OccupationLP, branch_and_bound
from explainable_nav.core.constrained.milp import MILPModel, face_problem, pure_parts, skeleton
from explainable_nav.core.model import MDP, Criterion
from explainable_nav.core.constrained.penalties import cost_under, meets_hard, objective_of, penalised, soft_violations
from explainable_nav.core.policy import Policy, PolicyError, evaluate, reachable_under
from explainable_nav.core.results import ConstrainedResult, Constraint, Plan, SolveStatus
from explainable_nav.core.solve import Weights, memo
from explainable_nav.core.constrained.starts import lp_roundings


def branch_search(model: MILPModel, constraints: Sequence[Constraint], weights: Weights, c_obj: np.ndarray,
                  t0: float, time_limit: float, mip_start: Policy | None, mip_gap: float,
                  node_limit: int | None = None, incumbents: Sequence[Policy] = ()
                  ) -> tuple[ConstrainedResult | None, Policy | None, float | None]:
    """The branch-and-bound of :mod:`~explainable_nav.core.constrained.branch` over the model's occupation
    LP, for at most ``node_limit`` node LPs (None: to the end). The first incumbent is the
    cheapest of ``mip_start`` and ``incumbents`` that meets the hard bounds. A None result means "use the
    MILP" (the search used up its node budget, or the LP failed numerically), with the
    search's best policy if any. The third value is the search's lower bound on every
    deterministic policy's objective (None if it proved none)."""
    mdp = model.mdp
    w = mdp.weight_vector(weights)
    if model.rows.size == 0:
        return None, None, None
    cols, lp_rows, A = pure_parts(model)
    occ = OccupationLP(model.c[cols], A, model.row_lo[lp_rows], model.row_hi[lp_rows],
                       model.col_lo[cols], model.col_hi[cols], mdp.sa_state[model.rows], model.has_y)
    valued = _valuer(mdp, model, constraints, c_obj)
    given = [p for p in (mip_start, *incumbents) if p is not None]
    start = min(((v, p) for _, v, p in valued(given)), key=lambda vp: vp[0], default=None)
    # An LP vertex mixes at most one state per constraint; rounding more states only multiplies
    # the candidates (under eq. 2, y mixes at many states: 3x the time on the patrols).
    mixed = min(3, max(1, len(constraints)))
    found = branch_and_bound(occ, lambda z: ((v, p) for _, v, p in valued(lp_roundings(model, z, cols, mixed))),
                             incumbent=start, gap=mip_gap, node_limit=node_limit,
                             time_limit=max(time_limit - (time.perf_counter() - t0), 0.0))
    # the primary objective's bound (the tie-break's search bounds its secondary objective)
    bound = float(found.bound) if np.isfinite(found.bound) else None
    if found.status is SolveStatus.OPTIMAL and np.any(w == 0):
        found = _branch_tie_break(model, occ, cols, c_obj, constraints, found,
                                  max(time_limit - (time.perf_counter() - t0), 0.0)) or found
    seconds = time.perf_counter() - t0
    if found.status in (SolveStatus.ERROR, SolveStatus.NODE_LIMIT):
        return None, found.best, bound
    if found.status is SolveStatus.INFEASIBLE:
        return ConstrainedResult(SolveStatus.INFEASIBLE, seconds=seconds,
                                 message="no deterministic policy meets the constraints"), None, None
    if found.best is None:
        return ConstrainedResult(SolveStatus.TIME_LIMIT, seconds=seconds, bound=bound,
                                 message=f"no feasible policy found ({found.message})"), None, bound
    policy = found.best
    if mip_start is not None:  # states the plan never reaches keep the given policy's rows
        idle = ~reachable_under(mdp, policy) & (mip_start.rows >= 0)
        policy = Policy(np.where(idle, mip_start.rows, policy.rows))
    ev = evaluate(mdp, policy)
    status = SolveStatus.OPTIMAL if found.status is SolveStatus.OPTIMAL else SolveStatus.TIME_LIMIT
    msg = "" if status is SolveStatus.OPTIMAL else (
        f"{found.message}; best bound {found.bound:.10g}" if np.isfinite(found.bound) else found.message)
    return ConstrainedResult(status, Plan(policy, ev), objective_of(mdp, model.vmax, constraints, policy, c_obj, ev),
                             soft_violations(mdp, constraints, ev.qa), time.perf_counter() - t0, msg,
                             proven=status is SolveStatus.OPTIMAL, bound=bound), None, bound


def _valuer(mdp: MDP, model: MILPModel, constraints: Sequence[Constraint], c_obj: np.ndarray):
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
                got = ev.qa, cost_under(ev, p, c_obj)
            if meets_hard(mdp, constraints, got[0]):
                yield got[0], penalised(model.mdp, model.vmax, constraints, *got), p

    return valued


def _branch_tie_break(model: MILPModel, occ: OccupationLP, cols: np.ndarray, c_obj: np.ndarray,
                      constraints: Sequence[Constraint], found, time_limit: float):
    """As :func:`_tie_break` for the search: among the policies as cheap as the optimum z,
    the least sum of normalised QAs (so with a zero weight no dominated
    policy is returned); a second search on the occupation LP plus the row c.x <= z."""
    mdp = model.mdp
    sec, A2, lo2, hi2, face = face_problem(model, occ.c, occ.A, occ.row_lo, occ.row_hi, float(found.value))
    occ2 = OccupationLP(sec, A2, lo2, hi2, occ.col_lo, occ.col_hi, occ.state, occ.has_y)
    valued = _valuer(mdp, model, constraints, c_obj)
    secondary = lambda qa: sum(qa[q.name] / q.scale for q in mdp.qas)  # noqa: E731 - sec . x

    def on_face(policies):  # (tie-breaker, (policy, primary objective))
        return ((secondary(qa), (p, v)) for qa, v, p in valued(policies) if v <= face)

    start = next(on_face([found.best]), None)
    second = branch_and_bound(occ2, lambda x: on_face(lp_roundings(model, x, cols)), incumbent=start,
                              time_limit=time_limit)
    if second.status is not SolveStatus.OPTIMAL or second.best is None:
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
    rows, st, states, pos, E, D = skeleton(mdp)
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
