"""The numbers an explanation states, independent of any domain and of any wording.

:class:`ExplanationFacts` is what :mod:`explainable_nav.explain.verbalize` turns into
words: the QA definitions (vocabulary), the solution's values, each alternative's
values with its gains and losses, and why some QAs got no alternative. It holds the
*unrounded* values in the units the text states (for a patrol: per round), so the
verbaliser can round differences after subtracting, like the original.

>>> from explainable_nav.core.model import QA
>>> f = ExplanationFacts(criterion="total", qas=(QA("time", "standard", unit="second"),),
...                      solution=PlanFacts({"time": 12.4}))
>>> f.unimproved
('time',)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Mapping

from explainable_nav.core.alternatives import differences
from explainable_nav.core.model import QA, Criterion
from explainable_nav.core.results import Contrast, Plan, SkipReason, Skipped

ValuesFn = Callable[[Plan], tuple[Mapping[str, float], Mapping[str, Mapping[str, float]]]]
DescribeFn = Callable[[Plan], str]


@dataclass(frozen=True)
class PlanFacts:
    """One plan's stated values: per QA, per nonstandard level, and how to refer to it.

    ``policy`` is a reference the text may show (a file path, a route); empty: none.
    """

    qa: Mapping[str, float]
    events: Mapping[str, Mapping[str, float]] = field(default_factory=dict)
    policy: str = ""


@dataclass(frozen=True)
class AlternativeFacts:
    """An alternative found for ``improves``; gains / losses are positive differences."""

    improves: str
    plan: PlanFacts
    gains: Mapping[str, float]
    losses: Mapping[str, float]


@dataclass(frozen=True)
class SkippedFacts:
    """A QA that got no alternative of its own, and why.

    ``threshold`` (infeasible only): the value, in stated units, that no policy could reach.
    ``time_limit``: seconds per constrained solve, for the time-limit wording.
    """

    qa: str
    reason: SkipReason
    detail: str = ""
    threshold: float | None = None
    time_limit: float | None = None


@dataclass(frozen=True)
class ExplanationFacts:
    """Everything an explanation says, in numbers. ``per``: the unit of a long-run average
    ("patrol round"); None under the total criterion."""

    criterion: Criterion
    qas: tuple[QA, ...]
    solution: PlanFacts
    alternatives: tuple[AlternativeFacts, ...] = ()
    skipped: tuple[SkippedFacts, ...] = ()
    per: str | None = None
    tolerance: float = 1e-6

    def __post_init__(self) -> None:
        object.__setattr__(self, "criterion", Criterion(self.criterion))
        object.__setattr__(self, "qas", tuple(self.qas))
        object.__setattr__(self, "alternatives", tuple(self.alternatives))
        object.__setattr__(self, "skipped", tuple(self.skipped))
        names = self.qa_names
        for where, plan in [("solution", self.solution)] + [
                (f"alternatives[{i}]", a.plan) for i, a in enumerate(self.alternatives)]:
            missing = [n for n in names if n not in plan.qa]
            if missing:
                raise ValueError(f"{where}.qa: no value for {', '.join(missing)}; give one per QA")

    @property
    def qa_names(self) -> tuple[str, ...]:
        return tuple(q.name for q in self.qas)

    def qa(self, name: str) -> QA:
        for q in self.qas:
            if q.name == name:
                return q
        raise KeyError(f"unknown QA '{name}'; known: {', '.join(self.qa_names)}")

    @property
    def unimproved(self) -> tuple[str, ...]:
        """QAs (in QA order) that no alternative improves."""
        better = {q for a in self.alternatives for q in a.gains}
        return tuple(q for q in self.qa_names if q not in better)

    def skip_of(self, qa: str) -> SkippedFacts | None:
        return next((s for s in self.skipped if s.qa == qa), None)

    @classmethod
    def from_contrast(cls, contrast: Contrast, *, values: ValuesFn | None = None,
                      per: str | None = None, describe: DescribeFn | None = None) -> "ExplanationFacts":
        """The facts of an engine :class:`Contrast`.

        ``values(plan) -> (qa, events)`` converts a plan's evaluation into stated units (a
        patrol: long-run averages per step into values per round); default: the evaluation.
        ``describe(plan)`` gives the reference the text shows for a plan. Gains and losses
        are recomputed from the stated values with the contrast's tolerance, so they agree
        with the numbers in the text.
        """
        tol = contrast.settings.tolerance

        def facts(plan: Plan) -> PlanFacts:
            qa, ev = values(plan) if values else (plan.qa, plan.events)
            return PlanFacts(qa={k: float(v) for k, v in qa.items()},
                             events={k: {lv: float(c) for lv, c in d.items()} for k, d in ev.items()},
                             policy=describe(plan) if describe else "")

        sol = facts(contrast.solution)
        alts = []
        for a in contrast.alternatives:
            pf = facts(a.plan)
            alts.append(AlternativeFacts(a.improves, pf, *differences(sol.qa, pf.qa, contrast.mdp.qa_names, tol)))
        skipped = tuple(_skipped_facts(s, contrast, sol) for s in contrast.skipped)
        return cls(criterion=contrast.mdp.criterion, qas=contrast.mdp.qas, solution=sol,
                   alternatives=tuple(alts), skipped=skipped, per=per, tolerance=tol)


def _skipped_facts(s: Skipped, contrast: Contrast, sol: PlanFacts) -> SkippedFacts:
    threshold = None
    if s.reason is SkipReason.INFEASIBLE:
        raw = contrast.solution.qa[s.qa]
        theta = contrast.settings.improvement_for(s.qa).threshold(raw)
        # The stated value is a linear rescaling of the raw one (e.g. per step -> per round).
        threshold = theta * sol.qa[s.qa] / raw if raw else theta
    return SkippedFacts(qa=s.qa, reason=s.reason, detail=s.detail, threshold=threshold,
                        time_limit=contrast.settings.time_limit if s.reason is SkipReason.TIME_LIMIT else None)
