"""Soft-constraint penalties (paper eq. 3) and the constrained objective every method shares.

A soft constraint E[QA] <= theta charges a convex piecewise-linear penalty on its violation
instead of forbidding it. The MILP (:mod:`~explainable_nav.core.constrained.milp`), the branch-and-bound
driver (:mod:`~explainable_nav.core.constrained.branch_search`) and the MIP starts
(:mod:`~explainable_nav.core.constrained.starts`) all value a policy the same way, exactly: its cost under
the objective's weights plus these penalties (:func:`objective_of`), and they check hard
constraints with :func:`meets_hard`.
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np

from explainable_nav.core.model import MDP, ModelError
from explainable_nav.core.policy import Evaluation, Policy, PolicyError, evaluate
from explainable_nav.core.results import Constraint, SoftPenalty
from explainable_nav.core.solve import Weights, optimal_policy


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


def chord_ranges(mdp: MDP, constraints: Sequence[Constraint], weights: Weights) -> dict[str, float]:
    """Per quadratic soft constraint, the range its chords cover (:func:`max_violation`)."""
    return {k.qa: max_violation(mdp, k, weights, constraints) for k in constraints
            if k.soft is not None and k.soft.kind == "quadratic"}


def soft_violations(mdp: MDP, constraints: Sequence[Constraint], qa: Mapping[str, float]) -> dict[str, float]:
    """Per soft constraint that ``qa`` violates, by how much (E[QA] - bound > 0)."""
    out = {}
    for k in constraints:
        v = qa[mdp.qa(k.qa).name] - float(k.bound)
        if k.soft is not None and v > 0:
            out[k.qa] = v
    return out


def constraint_bounds(constraints: Sequence[Constraint]) -> np.ndarray:
    """The bounds theta of ``constraints`` as a vector; a bound that is not finite is refused."""
    theta = np.array([float(k.bound) for k in constraints])
    if not np.all(np.isfinite(theta)):
        raise ModelError("constraints: every bound must be a finite number")
    return theta


# A hard bound holds when E[QA] <= theta (1 + THETA_RTOL): purely relative, so a QA whose values
# are tiny (a badly scaled row: E[lost] ~ 1e-3) gets no absolute slack; the tolerance is
# above the round-off of two exact evaluations of one policy (~1e-15), far below any printed digit.
THETA_RTOL = 1e-12


def hard_excess(mdp: MDP, constraints: Sequence[Constraint], qa: Mapping[str, float]) -> dict[str, float]:
    """Per hard constraint that the exact QA values ``qa`` break (beyond :data:`THETA_RTOL`),
    E[QA] - theta > 0."""
    out = {}
    for k in constraints:
        name = mdp.qa(k.qa).name
        b = float(k.bound)
        if k.soft is None and qa[name] > b + THETA_RTOL * abs(b):
            out[name] = qa[name] - b
    return out


def meets_hard(mdp: MDP, constraints: Sequence[Constraint], qa: Mapping[str, float]) -> bool:
    """Whether the exact QA values ``qa`` meet every hard constraint (see :data:`THETA_RTOL`)."""
    return not hard_excess(mdp, constraints, qa)


def cost_under(ev: Evaluation, policy: Policy, c_obj: np.ndarray) -> float:
    """The expected total (long-run average) of the per-row costs ``c_obj`` under ``policy``,
    from its evaluation ``ev``."""
    r = policy.rows
    active = (ev.occupation > 0) & (r >= 0)
    return float(ev.occupation[active] @ c_obj[r[active]])


def penalised(mdp: MDP, vmax: Mapping[str, float], constraints: Sequence[Constraint],
              qa: Mapping[str, float], cost: float) -> float:
    """The constrained objective of a policy with exact QA values ``qa`` and cost ``cost``
    (under the objective's weights, offsets included): the cost plus the soft penalties, each
    cut into chords over its range in ``vmax`` (:func:`chord_ranges`)."""
    for k, v in soft_violations(mdp, constraints, qa).items():
        soft = next(c.soft for c in constraints if c.qa == k and c.soft is not None)
        cost += penalty_value(soft, v, vmax.get(k, v))
    return cost


def objective_of(mdp: MDP, vmax: Mapping[str, float], constraints: Sequence[Constraint], policy: Policy,
                 c_obj: np.ndarray, ev: Evaluation | None = None) -> float | None:
    """The constrained objective (cost under ``c_obj`` + soft penalties) of ``policy``, valued
    exactly; ``ev``: its evaluation, if already at hand; None if the policy is not valid."""
    if ev is None:
        try:
            ev = evaluate(mdp, policy)
        except PolicyError:
            return None
    return penalised(mdp, vmax, constraints, ev.qa, cost_under(ev, policy, c_obj))
