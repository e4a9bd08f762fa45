"""Every figure an explanation states, computed once from a :class:`Contrast`.

The CLI's ``--json``, the typed ``Explanation`` message and the words all read the same
:class:`ContrastFigures`, so they cannot disagree: values in the units the text states (totals,
or a patrol's per round), gains and losses as differences of those stated values (the
verbaliser rounds after subtracting, like the original), and each θ rescaled to the same units.

Why the gains are not the :class:`Alternative`'s own: those are differences of the raw
evaluation (a patrol: per step), which the text never states.

>>> from explainable_nav.core.model import QA, build_mdp
>>> from explainable_nav.core.alternatives import find_alternatives
>>> m = build_mdp("total", {"s": 1.0}, [QA("t", "standard", weight=1.0), QA("r", "count", weight=5.0)],
...     goals=["g"], transitions=[("s", "fast", {"g": 1.0}, {"t": 2.0, "r": 0.1}),
...                               ("s", "safe", {"g": 1.0}, {"t": 5.0})])
>>> f = contrast_figures(find_alternatives(m))
>>> a = f.alternatives[0]
>>> a.improves, a.gains, a.losses, round(a.threshold, 6)
('r', {'r': 0.1}, {'t': 3.0}, 0.099)
>>> contrast_json(f)["alternatives"][0]["gains"]
{'r': 0.1}
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Mapping

from explainable_nav.core.alternatives import differences
from explainable_nav.core.results import Contrast, Plan, SkipReason, optimality_phrase

#: A plan's values in stated units: ``(qa, events)``; default: the evaluation's.
ValuesFn = Callable[[Plan], "tuple[Mapping[str, float], Mapping[str, Mapping[str, float]]]"]
CostFn = Callable[[Plan], float]


@dataclass(frozen=True)
class PlanFigures:
    """One plan's stated values: per QA, per nonstandard level, and its scalarised cost."""

    qa: Mapping[str, float]
    events: Mapping[str, Mapping[str, float]]
    cost: float


@dataclass(frozen=True)
class AlternativeFigures:
    """An alternative in stated units: θ, and the positive differences against the solution."""

    improves: str
    plan: PlanFigures
    threshold: float
    gains: Mapping[str, float]
    losses: Mapping[str, float]
    proven_optimal: bool
    gap: float | None


@dataclass(frozen=True)
class SkippedFigures:
    """A QA without an alternative; ``threshold``: the θ (stated units) no policy met, or None."""

    qa: str
    reason: SkipReason
    detail: str
    threshold: float | None


@dataclass(frozen=True)
class ContrastFigures:
    """The stated figures of a whole contrast (``per``: the unit of a long-run average)."""

    criterion: str
    solution: PlanFigures
    alternatives: tuple[AlternativeFigures, ...]
    skipped: tuple[SkippedFigures, ...]
    tolerance: float
    time_limit: float
    per: str | None = None


def _stated_threshold(theta: float, raw: float, stated: float) -> float:
    # The stated value is a linear rescaling of the raw one (a patrol: per step -> per round).
    return theta * (stated / raw) if raw else theta  # the ratio first: exactly theta when not rescaled


def contrast_figures(contrast: Contrast, values: ValuesFn | None = None, cost: CostFn | None = None,
                     per: str | None = None) -> ContrastFigures:
    """The figures of ``contrast`` in stated units (``values``, ``cost``: default the evaluation's).

    Each plan's values are computed once (a patrol's per-round conversion walks the occupation
    measure); gains and losses use the contrast's tolerance."""
    names = contrast.mdp.qa_names
    tol = contrast.settings.tolerance

    def plan_figures(plan: Plan) -> PlanFigures:
        qa, ev = values(plan) if values else (plan.qa, plan.events)
        return PlanFigures(qa={k: float(v) for k, v in qa.items()},
                           events={k: {lv: float(c) for lv, c in d.items()} for k, d in ev.items()},
                           cost=float(cost(plan) if cost else plan.cost))

    sol = plan_figures(contrast.solution)
    raw = contrast.solution.qa
    alts = []
    for a in contrast.alternatives:
        pf = plan_figures(a.plan)
        gains, losses = differences(sol.qa, pf.qa, names, tol)
        alts.append(AlternativeFigures(a.improves, pf, _stated_threshold(a.threshold, raw[a.improves],
                                                                         sol.qa[a.improves]),
                                       gains, losses, bool(a.proven_optimal), a.gap))
    skipped = []
    for s in contrast.skipped:
        theta = None
        if s.reason is SkipReason.INFEASIBLE:
            bound = s.threshold if s.threshold is not None else \
                contrast.settings.improvement_for(s.qa).threshold(raw[s.qa])
            theta = _stated_threshold(bound, raw[s.qa], sol.qa[s.qa])
        skipped.append(SkippedFigures(s.qa, s.reason, s.detail, theta))
    return ContrastFigures(contrast.mdp.criterion.value, sol, tuple(alts), tuple(skipped), tol,
                           contrast.settings.time_limit, per)


def contrast_json(figures: ContrastFigures) -> dict[str, Any]:
    """The one JSON form of a contrast's figures (the CLI's ``solve`` and ``explain --json``
    add their own fields around it): ``{"solution", "alternatives", "skipped"}``. An alternative
    not proven optimal also has ``gap`` (null: no bound) and ``optimality``, that in words."""
    def plan(p: PlanFigures) -> dict[str, Any]:
        return {"qa": dict(p.qa), "events": {k: dict(v) for k, v in p.events.items()}, "cost": p.cost}

    def alternative(a: AlternativeFigures) -> dict[str, Any]:
        out = {"improves": a.improves, "threshold": a.threshold, **plan(a.plan), "gains": dict(a.gains),
               "losses": dict(a.losses), "proven_optimal": a.proven_optimal}
        if not a.proven_optimal:
            gap = a.gap if a.gap is not None and math.isfinite(a.gap) else None
            out.update(gap=gap, optimality=optimality_phrase(False, gap))
        return out

    return {"solution": plan(figures.solution), "alternatives": [alternative(a) for a in figures.alternatives],
            "skipped": [{"qa": s.qa, "reason": s.reason.value, "detail": s.detail, "threshold": s.threshold}
                        for s in figures.skipped]}
