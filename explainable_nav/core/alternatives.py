"""Which alternatives to compute, in what order, and why a QA gets none (paper, "Alternatives
Selection for Contrastive Explanations"; the original's default rules).

For each QA q in ``settings.order`` (default: the MDP's order):

1. an earlier alternative already improves q (gain > tolerance) -> ``IMPROVED_BY_EARLIER``;
2. the solution already has q's best achievable value -> ``ALREADY_BEST``;
3. otherwise minimise the cost with q's weight demoted to demote x min(1, min_{j != q} k_j)
   subject to E[q] <= theta = the improvement rule applied to the solution's E[q]:
   a plan -> an :class:`Alternative`; none -> ``INFEASIBLE``; the time limit without an
   incumbent -> ``TIME_LIMIT`` (with one: an alternative with ``proven_optimal=False``).

>>> from explainable_nav.core.model import QA, build_mdp
>>> m = build_mdp("total", {"s": 1.0}, [QA("t", "standard", weight=1.0), QA("r", "count", weight=5.0)],
...     goals=["g"], transitions=[("s", "fast", {"g": 1.0}, {"t": 2.0, "r": 0.1}),
...                               ("s", "safe", {"g": 1.0}, {"t": 5.0})])
>>> c = find_alternatives(m)
>>> [(a.improves, a.plan.policy.as_dict(m), a.gains, a.losses) for a in c.alternatives]
[('r', {'s': 'safe'}, {'r': 0.1}, {'t': 3.0})]
>>> [(s.qa, s.reason.value) for s in c.skipped]
[('t', 'already_best')]
"""

from __future__ import annotations

import dataclasses
import time
from typing import Iterable, Mapping

import numpy as np

from explainable_nav.core.constrained.methods import solve_constrained
from explainable_nav.core.model import MDP, ModelError
from explainable_nav.core.results import (Alternative, AlternativeSettings, ConstrainedResult, Constraint,
                                          Contrast, Plan, SkipReason, Skipped, SolveStatus)
from explainable_nav.core.solve import TimeLimitReached, best_value, optimal_plan


def demoted_weights(mdp: MDP, qa: str, demote: float = 0.1) -> np.ndarray:
    """The MDP's weights with ``qa``'s replaced by demote x min(1, min of the others)."""
    w = mdp.weights.copy()
    i = mdp.qa_index(qa)
    others = np.delete(w, i)
    w[i] = demote * min(1.0, float(others.min()) if others.size else 1.0)
    return w


def differences(solution: Mapping[str, float], other: Mapping[str, float], names: Iterable[str],
                tolerance: float) -> tuple[dict[str, float], dict[str, float]]:
    """(gains, losses) of ``other`` against ``solution`` (QA values, e.g. ``Plan.qa``, or the
    values an explanation states): per QA of ``names``, the positive difference where it is
    better / worse by more than ``tolerance``.

    >>> differences({"time": 10.0, "risk": 0.0}, {"time": 8.0, "risk": 0.5}, ("time", "risk"), 1e-6)
    ({'time': 2.0}, {'risk': 0.5})
    """
    gains, losses = {}, {}
    for n in names:
        d = solution[n] - other[n]
        if d > tolerance:
            gains[n] = d
        elif -d > tolerance:
            losses[n] = -d
    return gains, losses


def _order(mdp: MDP, settings: AlternativeSettings) -> tuple[str, ...]:
    if settings.order is None:
        return mdp.qa_names
    order = tuple(mdp.qa(q).name for q in settings.order)  # unknown QA -> ModelError naming it
    if len(set(order)) != len(order):
        raise ModelError(f"alternatives.order: QAs repeat in {list(order)}")
    return order


def find_alternatives(mdp: MDP, settings: AlternativeSettings = AlternativeSettings(),
                      solution: Plan | None = None) -> Contrast:
    """The solution, one alternative per QA that can be improved, and why the others got none.

    Time: the solution's average-cost LP gets ``settings.time_limit`` (past it
    :class:`~explainable_nav.core.solve.TimeLimitReached`: there is nothing to explain), and each
    QA one ``settings.time_limit`` for its best-value LP (at most half of it; when that is cut
    short the constrained solve decides) and its constrained solve together. So the whole call
    ends within (1 + number of QAs) x time_limit plus round-off."""
    if solution is None:
        solution = optimal_plan(mdp, time_limit=settings.time_limit)
    alternatives: list[Alternative] = []
    skipped: list[Skipped] = []
    tol = settings.tolerance
    for qa in _order(mdp, settings):
        earlier = next((a for a in alternatives if qa in a.gains), None)
        if earlier is not None:
            skipped.append(Skipped(qa, SkipReason.IMPROVED_BY_EARLIER, earlier.improves))
            continue
        value = solution.qa[qa]
        t0 = time.perf_counter()
        try:
            if value <= best_value(mdp, qa, time_limit=0.5 * settings.time_limit) + tol:
                skipped.append(Skipped(qa, SkipReason.ALREADY_BEST))
                continue
        except TimeLimitReached:
            pass  # the best value is unknown: the constrained solve finds out whether q can improve
        theta = settings.improvement_for(qa).threshold(value)
        res = solve_constrained(mdp, [Constraint(qa, theta)], demoted_weights(mdp, qa, settings.demote),
                                time_limit=max(settings.time_limit - (time.perf_counter() - t0), 0.01),
                                mip_start=solution.policy, method=settings.method)
        if res.plan is None or res.status is SolveStatus.ERROR:
            reason = {SolveStatus.INFEASIBLE: SkipReason.INFEASIBLE,
                      SolveStatus.TIME_LIMIT: SkipReason.TIME_LIMIT}.get(res.status, SkipReason.ERROR)
            skipped.append(Skipped(qa, reason, res.message, theta if reason is SkipReason.INFEASIBLE else None))
            continue
        alt = alternative_of(mdp, solution, qa, theta, res, tol)
        if qa not in alt.gains:  # theta did not ask for more than the tolerance
            skipped.append(Skipped(qa, SkipReason.INFEASIBLE,
                                   f"no policy improves {qa} by more than the tolerance {tol:g}", theta))
            continue
        alternatives.append(alt)
    return Contrast(mdp, solution, tuple(alternatives), tuple(skipped), settings)


def alternative_of(mdp: MDP, solution: Plan, qa: str, theta: float, res: ConstrainedResult,
                   tolerance: float) -> Alternative:
    """The :class:`Alternative` a constrained solve with a plan found for E[qa] <= theta."""
    assert res.plan is not None
    gains, losses = differences(solution.qa, res.plan.qa, mdp.qa_names, tolerance)
    proven = res.status is SolveStatus.OPTIMAL and res.proven
    return Alternative(qa, res.plan, theta, gains, losses, proven_optimal=proven, gap=0.0 if proven else res.gap)


def why_not_contrast(contrast: Contrast, qa: str, amount: float,
                     detail: str = "") -> tuple[Contrast, ConstrainedResult]:
    """"Why not improve ``qa`` by ``amount`` (raw units)?" as a contrast of the solution with that
    one alternative, or with the reason there is none (``detail``: its words, default θ's)."""
    res = why_not(contrast.mdp, qa, amount, contrast.settings, solution=contrast.solution)
    name = contrast.mdp.qa(qa).name
    theta = contrast.solution.qa[name] - float(amount)
    if res.status in (SolveStatus.OPTIMAL, SolveStatus.TIME_LIMIT) and res.plan is not None:
        alt = alternative_of(contrast.mdp, contrast.solution, name, theta, res, contrast.settings.tolerance)
        return dataclasses.replace(contrast, alternatives=(alt,), skipped=()), res
    reason = SkipReason.TIME_LIMIT if res.status is SolveStatus.TIME_LIMIT else SkipReason.INFEASIBLE
    skip = Skipped(name, reason, detail or f"no plan has an expected {name} <= {theta:.6g}",
                   theta if reason is SkipReason.INFEASIBLE else None)
    return dataclasses.replace(contrast, alternatives=(), skipped=(skip,)), res


def why_not(mdp: MDP, qa: str, amount: float, settings: AlternativeSettings = AlternativeSettings(),
            solution: Plan | None = None) -> ConstrainedResult:
    """"Why not improve ``qa`` by ``amount``?": the cheapest policy under the original weights
    with E[qa] <= the solution's E[qa] - amount (its plan shows what that would cost)."""
    if solution is None:
        solution = optimal_plan(mdp)
    name = mdp.qa(qa).name
    theta = solution.qa[name] - float(amount)
    return solve_constrained(mdp, [Constraint(name, theta)], time_limit=settings.time_limit, method=settings.method,
                             mip_start=solution.policy)
