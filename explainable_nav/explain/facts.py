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

from explainable_nav.core.figures import ContrastFigures, PlanFigures, ValuesFn, contrast_figures
from explainable_nav.core.model import QA, Criterion
from explainable_nav.core.results import Contrast, Plan, SkipReason, optimality_phrase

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
    # How good the search proved it (core.results.optimality_phrase): an alternative cut short by
    # its time limit is said to be so, with its gap, so that no one reads it as the best possible.
    optimality: str = "proven optimal"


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
                      per: str | None = None, describe: DescribeFn | None = None,
                      figures: ContrastFigures | None = None) -> "ExplanationFacts":
        """The facts of an engine :class:`Contrast`.

        Every number is :func:`~explainable_nav.core.figures.contrast_figures`' (``figures``, or
        computed with ``values(plan) -> (qa, events)``, the plan's evaluation in stated units: a
        patrol's per round), the same figures the message and the CLI's JSON carry.
        ``describe(plan)`` gives the reference the text shows for a plan.
        """
        f = figures or contrast_figures(contrast, values, per=per)

        def facts(plan: Plan, pf: PlanFigures) -> PlanFacts:
            return PlanFacts(qa=pf.qa, events=pf.events, policy=describe(plan) if describe else "")

        alts = tuple(AlternativeFacts(a.improves, facts(a.plan, af.plan), af.gains, af.losses,
                                      optimality=optimality_phrase(af.proven_optimal, af.gap))
                     for a, af in zip(contrast.alternatives, f.alternatives))
        skipped = tuple(SkippedFacts(qa=s.qa, reason=s.reason, detail=s.detail, threshold=s.threshold,
                                     time_limit=f.time_limit if s.reason is SkipReason.TIME_LIMIT else None)
                        for s in f.skipped)
        return cls(criterion=contrast.mdp.criterion, qas=contrast.mdp.qas, solution=facts(contrast.solution, f.solution),
                   alternatives=alts, skipped=skipped, per=per, tolerance=f.tolerance)
