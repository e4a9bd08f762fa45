"""The constrained solve: the cheapest deterministic policy that meets QA constraints.

:func:`solve_constrained` is the entry point the alternatives (and the CLI's ``solve``) call,
and it chooses among three exact methods, two of which use no MILP: the label-setting path
search of :mod:`~explainable_nav.core.paths` (deterministic moves, hard constraints), the
branch-and-bound over the occupation LP (:mod:`~explainable_nav.core.branch_search`), and
HiGHS on eq. (1)/(2) (:mod:`~explainable_nav.core.milp`). Its docstring says which runs when.
"""

from __future__ import annotations

import time
from typing import Sequence

import numpy as np

from explainable_nav.core import lp
from explainable_nav.core.branch_search import branch_search
from explainable_nav.core.milp import base_model, is_binary_x, pure_lp, skeleton, solve_milp
from explainable_nav.core.model import MDP, Criterion, ModelError
from explainable_nav.core.paths import constrained_path
from explainable_nav.core.penalties import constraint_bounds
from explainable_nav.core.policy import Policy, evaluate
from explainable_nav.core.results import METHODS, ConstrainedResult, Constraint, Plan, SolveStatus
from explainable_nav.core.solve import Weights
from explainable_nav.core.starts import prepare_milp

__all__ = ["AVERAGE_NODE_BUDGET", "METHODS", "solve_constrained", "solve_relaxation"]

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
    ``objective`` is the solver's value (cost + penalties) under ``weights``. With zero weights, ties are broken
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
        fast = _path_search(mdp, constraints, weights, t0, mip_start)
        if fast is not None:
            return fast
    base, c_obj = base_model(mdp, constraints, weights)
    found_start = None
    # auto leaves zero weights to HiGHS (its tie-break is a second MILP) and gives the search a
    # node budget under average cost (see AVERAGE_NODE_BUDGET)
    zero_weight = bool(np.any(mdp.weight_vector(weights) == 0))
    if method == "branch" or (method == "auto" and not zero_weight):
        budget = AVERAGE_NODE_BUDGET if method == "auto" and mdp.criterion is Criterion.AVERAGE else None
        found, found_start = branch_search(base, constraints, weights, c_obj, t0, time_limit, mip_start,
                                           mip_gap, node_limit=budget)
        if found is not None:
            return found
    model, start, infeasible = prepare_milp(base, constraints, c_obj, mip_start, time_limit, found_start)
    if infeasible:
        return ConstrainedResult(SolveStatus.INFEASIBLE, seconds=time.perf_counter() - t0,
                                 message="no policy, even randomised, meets the constraints")
    return solve_milp(model, constraints, weights, c_obj, start, mip_start or start, t0, time_limit, mip_gap)


def _path_search(mdp: MDP, constraints: Sequence[Constraint], weights: Weights, t0: float,
                 fallback: Policy | None) -> ConstrainedResult | None:
    """The exact label-setting search of :mod:`~explainable_nav.core.paths` where the MILP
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
    found = constrained_path(mdp, rows, c_obj[rows], mdp.qa_values[rows][:, idx].T.reshape(len(idx), -1),
                             theta)
    if found is None:
        return None
    if isinstance(found, str):
        return ConstrainedResult(SolveStatus.INFEASIBLE, seconds=time.perf_counter() - t0,
                                 message="no deterministic policy meets the constraints")
    policy = (fallback.rows.copy() if fallback is not None
              else np.full(mdp.n_states, -1, dtype=np.int64))
    if fallback is None:  # states off the path are never reached: any row of theirs will do
        has = np.diff(mdp.sa_start) > 0
        policy[has] = mdp.sa_start[:-1][has]
    policy[mdp.sa_state[found]] = found
    ev = evaluate(mdp, Policy(policy))
    return ConstrainedResult(SolveStatus.OPTIMAL, Plan(Policy(policy), ev), float(c_obj[found].sum()),
                             {}, time.perf_counter() - t0)


def solve_relaxation(mdp: MDP, constraints: Sequence[Constraint], weights: Weights = None, *,
                     time_limit: float = 30.0, method: str = "branch") -> lp.LPResult:
    """The LP relaxation a method starts from (benchmark): ``"branch"``, the occupation LP
    over randomised policies, solved cold; ``"milp"``, the relaxation of exactly the
    (tightened) model that HiGHS is given. Both bound the deterministic optimum from below."""
    constraints = list(constraints)
    base, c_obj = base_model(mdp, constraints, weights)
    if method == "branch":
        return pure_lp(base, time_limit)[0]
    model, _, _ = prepare_milp(base, constraints, c_obj, None, time_limit)
    return lp.solve(model.c, model.A, model.row_lo, model.row_hi, model.col_lo, model.col_hi,
                    None, time_limit=time_limit)
