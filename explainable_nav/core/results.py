"""Plain data the engine returns and the explainer / ROS shell consume.

No solving happens here; these types are the contract between the layers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum
from typing import Mapping

from explainable_nav.core.model import MDP
from explainable_nav.core.policy import Evaluation, Policy


@dataclass(frozen=True)
class Plan:
    """A deterministic policy with its exact evaluation."""

    policy: Policy
    evaluation: Evaluation

    @property
    def qa(self) -> dict[str, float]:
        return self.evaluation.qa

    @property
    def events(self) -> dict[str, dict[str, float]]:
        return self.evaluation.events

    @property
    def cost(self) -> float:
        return self.evaluation.cost


@dataclass(frozen=True)
class Improvement:
    """How much an alternative must improve its QA: θ = (1 - relative) x value - absolute."""

    relative: float = 0.01
    absolute: float = 0.0

    def threshold(self, value: float) -> float:
        return (1.0 - self.relative) * value - self.absolute


@dataclass(frozen=True)
class SoftPenalty:
    """Penalty on violation v = max(0, E[QA] - θ) of a soft constraint (paper eq. 3).

    ``kind`` "linear": scale x v. "quadratic" (default convex penalty): scale x v**2,
    approximated by ``pieces`` linear pieces over [0, max_violation] (default: the
    largest violation the model allows).
    """

    scale: float
    kind: str = "quadratic"
    pieces: int = 8
    max_violation: float | None = None


@dataclass(frozen=True)
class Constraint:
    """E[QA] <= bound; hard unless ``soft`` says how a violation is penalised."""

    qa: str
    bound: float
    soft: SoftPenalty | None = None


class SolveStatus(str, Enum):
    """How a solve ended, for every solver of the engine: a :class:`ConstrainedResult` is one of
    the first four; an LP (:class:`~explainable_nav.core.lp.LPResult`) may also be UNBOUNDED or
    CUTOFF, the branch-and-bound (:class:`~explainable_nav.core.constrained.branch.BranchResult`) NODE_LIMIT."""

    OPTIMAL = "optimal"
    INFEASIBLE = "infeasible"
    TIME_LIMIT = "time_limit"  # stopped with no proven optimum
    ERROR = "error"
    UNBOUNDED = "unbounded"  # an LP without a finite optimum
    CUTOFF = "cutoff"  # an LP proven to reach the objective bound it was given
    NODE_LIMIT = "node_limit"  # the branch-and-bound used up its node budget

    def __format__(self, spec: str) -> str:
        # the value in f-strings on every Python (3.12 would print "SolveStatus.OPTIMAL")
        return format(self.value, spec)


@dataclass(frozen=True)
class ConstrainedResult:
    """Outcome of one constrained solve (MILP, branch-and-bound or path search, see
    :func:`~explainable_nav.core.constrained.methods.solve_constrained`). ``plan`` is evaluated exactly
    (not the solver's objective)."""

    status: SolveStatus
    plan: Plan | None = None
    objective: float | None = None  # the solver's objective (cost + penalties), for diagnostics only
    violation: Mapping[str, float] = field(default_factory=dict)  # soft constraints: E[QA] - θ if > 0
    seconds: float = 0.0
    message: str = ""
    # False when the status rests on a big-M that had to be clipped (see core.constrained.milp.M_CAP): the
    # answer is then the best found under the clipped bounds, not a proof.
    proven: bool = True
    # A lower bound on every deterministic policy's objective that a method proved (None: none),
    # and the plan's relative gap to it, (objective - bound) / |objective| (see relative_gap).
    bound: float | None = None
    gap: float | None = None


class SkipReason(str, Enum):
    ALREADY_BEST = "already_best"  # the solution already has the best possible value
    IMPROVED_BY_EARLIER = "improved_by_earlier"  # an earlier alternative improves it
    INFEASIBLE = "infeasible"  # no deterministic policy meets θ
    TIME_LIMIT = "time_limit"  # the constrained solve stopped before proving anything usable
    ERROR = "error"  # the solver failed (numerical trouble); ``detail`` says how


@dataclass(frozen=True)
class Skipped:
    """A QA without an alternative; ``threshold``: the θ (raw units) that no policy met, when
    the reason is INFEASIBLE (None: the default improvement rule's, see core.figures)."""

    qa: str
    reason: SkipReason
    detail: str = ""
    threshold: float | None = None


@dataclass(frozen=True)
class Alternative:
    """A Pareto-optimal alternative found for ``improves`` (θ = ``threshold``).

    ``gains`` / ``losses`` hold, for every QA that differs by more than the tolerance,
    solution value - alternative value (gains) or the reverse (losses), both > 0.
    """

    improves: str
    plan: Plan
    threshold: float
    gains: Mapping[str, float]
    losses: Mapping[str, float]
    proven_optimal: bool = True
    # how far the alternative's objective may be above the best possible, relative (0 when
    # proven optimal; None when no bound was proven); see ConstrainedResult.gap
    gap: float | None = 0.0

    @property
    def optimality(self) -> str:
        """The words for how good the alternative is: "proven optimal", "within 3 % of the best
        possible", or "not proven optimal" (no bound)."""
        return optimality_phrase(self.proven_optimal, self.gap)


def relative_gap(objective: float, bound: float | None) -> float | None:
    """(objective - bound) / |objective|, at least 0; None without a finite bound.

    >>> relative_gap(103.0, 100.0), relative_gap(5.0, None), relative_gap(0.0, 0.0)
    (0.02912621359223301, None, 0.0)
    """
    if bound is None or not math.isfinite(bound):
        return None
    return max(0.0, (objective - bound) / max(abs(objective), 1e-12))


def optimality_phrase(proven: bool, gap: float | None) -> str:
    """>>> optimality_phrase(True, 0.0), optimality_phrase(False, 0.0291), optimality_phrase(False, None)
    ('proven optimal', 'within 3 % of the best possible', 'not proven optimal')
    """
    if proven:
        return "proven optimal"
    if gap is None:
        return "not proven optimal"
    # rounded up (the gap is itself an upper bound): 2.91 % -> 3 %, 0.0123 % -> 0.02 %
    pct = max(100.0 * gap, 1e-4)
    step = 1.0 if pct >= 1.0 else 10.0 ** math.floor(math.log10(pct))
    return f"within {math.ceil(pct / step - 1e-9) * step:.4g} % of the best possible"


# How a constrained problem is solved (core.constrained.methods.solve_constrained): "milp", HiGHS on eq. 1/2;
# "branch", branch-and-bound on the occupation LP; "auto", the faster of them per model class.
METHODS = ("auto", "branch", "milp")


@dataclass(frozen=True)
class AlternativeSettings:
    """How alternatives are chosen; the defaults are the original implementation's.

    ``order``: QA exploration order (default: the MDP's QA order).
    ``demote``: QA i's weight becomes demote x min(1, min of the other weights).
    ``improvement``: per-QA θ rule; QAs not named use ``default_improvement``.
    ``time_limit``: seconds per constrained solve. ``tolerance``: a difference counts as a gain or
    a loss only when larger than this. ``method``: how each constrained problem is solved
    (``auto``, ``branch`` or ``milp``; see :func:`explainable_nav.core.constrained.methods.solve_constrained`).
    """

    order: tuple[str, ...] | None = None
    demote: float = 0.1
    improvement: Mapping[str, Improvement] = field(default_factory=dict)
    default_improvement: Improvement = Improvement()
    time_limit: float = 30.0
    tolerance: float = 1e-6
    method: str = "auto"

    def improvement_for(self, qa: str) -> Improvement:
        return self.improvement.get(qa, self.default_improvement)


@dataclass(frozen=True)
class Contrast:
    """The solution, its alternatives and why other QAs got none: what an explanation says."""

    mdp: MDP
    solution: Plan
    alternatives: tuple[Alternative, ...]
    skipped: tuple[Skipped, ...]
    settings: AlternativeSettings

    @property
    def unimproved(self) -> tuple[str, ...]:
        """QAs (in MDP order) that no alternative improves: "it has the lowest ..."."""
        better = {q for a in self.alternatives for q in a.gains}
        return tuple(q for q in self.mdp.qa_names if q not in better)
