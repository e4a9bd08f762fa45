"""The numbers an explanation states, independent of any domain and of any wording: the types
every sentence builder of explain/ reads.

:class:`ExplanationFacts` is what :mod:`explainable_nav.explain.verbalize` turns into
words: the QA definitions (vocabulary), the solution's values, each alternative's
values with its gains and losses, and why some QAs got no alternative. It holds the
*unrounded* values in the units the text states (for a patrol: per round), so the
verbaliser can round differences after subtracting, like the original.

:class:`ChangeFacts` is what :func:`explainable_nav.explain.change_words.verbalize_change` turns
into words: the old and the new route, what changed in the world (:class:`ChangedElement`, kinds
and names as plain strings), the announced plan's values before and after the change (None after:
not executable, and why), the new plan's values; unrounded, in stated units too.

>>> from explainable_nav.core.model import QA
>>> f = ExplanationFacts(criterion="total", qas=(QA("time", "standard", unit="second"),),
...                      solution=PlanFacts({"time": 12.4}))
>>> f.unimproved
('time',)
>>> c = ChangeFacts("total", f.qas, "a => b", "a -> b", (ChangedElement("density", "a-b", "clear", "dense"),),
...                 {"time": 10.0}, {"time": 10.0}, {"time": 20.0})
>>> c.keeping_costs, c.new_against_old
({}, ({}, {'time': 10.0}))
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Mapping, Protocol, Sequence

from explainable_nav.core.alternatives import differences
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

    @property
    def per_unit(self) -> str | None:
        """What the stated values are per: ``per`` ("patrol round", else "step") under the
        average criterion; None under the total criterion."""
        return (self.per or "step") if self.criterion is Criterion.AVERAGE else None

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


@dataclass(frozen=True)
class ChangedElement:
    """One change in the world: ``kind`` (density, corridor_removed, length, area, location_removed,
    price, start), the element (a corridor ``a-b``, a location, a QA name), before and after."""

    kind: str
    element: str
    before: str = ""
    after: str = ""
    ends: tuple[str, ...] = ()  # a corridor's two location ids, in travel order


class ChangeItem(Protocol):
    """One changed element of a domain's change of plan, as :meth:`ChangeFacts.of` reads it."""

    kind: object  # an enum whose value is the kind, or the kind itself
    element: str
    before: str
    after: str
    ends: Sequence[str]


class ChangeRecord(Protocol):
    """What :meth:`ChangeFacts.of` reads of a domain's change of plan (the navigation's
    :class:`~explainable_nav.navigation.change.PlanChange`): explain/ cannot import the domain."""

    changes: Sequence[ChangeItem]
    old_route: str
    new_route: str
    old_before: Mapping[str, float]
    old_after: Mapping[str, float] | None
    new: Mapping[str, float]
    not_executable: str
    same_plan: bool
    changes_elsewhere: int
    off_route: bool


@dataclass(frozen=True)
class ChangeFacts:
    """Everything a re-plan explanation says, in numbers (see the module docstring)."""

    criterion: Criterion
    qas: tuple[QA, ...]
    old_route: str
    new_route: str
    changes: tuple[ChangedElement, ...]
    old_before: Mapping[str, float]
    old_after: Mapping[str, float] | None
    new: Mapping[str, float]
    not_executable: str = ""
    same_plan: bool = False
    changes_elsewhere: int = 0
    per: str | None = None
    tolerance: float = 1e-6
    off_route: bool = False  # the new route starts where the announced one does not pass (a start change)

    def __post_init__(self) -> None:
        object.__setattr__(self, "criterion", Criterion(self.criterion))
        object.__setattr__(self, "qas", tuple(self.qas))
        object.__setattr__(self, "changes", tuple(self.changes))
        for where, values in (("old_before", self.old_before), ("old_after", self.old_after), ("new", self.new)):
            missing = [q.name for q in self.qas if values is not None and q.name not in values]
            if missing:
                raise ValueError(f"{where}: no value for {', '.join(missing)}; give one per QA")
        if self.old_after is None and not self.not_executable:
            raise ValueError("not_executable: say why the old plan has no values after the change")

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(q.name for q in self.qas)

    @property
    def per_unit(self) -> str | None:
        """As :attr:`ExplanationFacts.per_unit`."""
        return (self.per or "step") if self.criterion is Criterion.AVERAGE else None

    @property
    def keeping_costs(self) -> dict[str, float]:
        """Per QA whose value moved: (after - before) for keeping the old plan; empty if not executable."""
        if self.old_after is None:
            return {}
        gains, losses = differences(self.old_before, self.old_after, self.names, self.tolerance)
        return {**{q: -d for q, d in gains.items()}, **losses}

    @property
    def new_against_old(self) -> tuple[dict[str, float], dict[str, float]]:
        """(gains, losses) of the new plan against keeping the old one (or, when that is not
        executable, against the old plan as announced)."""
        ref = self.old_after if self.old_after is not None else self.old_before
        return differences(ref, self.new, self.names, self.tolerance)

    @property
    def against_announced(self) -> tuple[dict[str, float], dict[str, float]]:
        """(gains, losses) of the new plan against the old plan as announced."""
        return differences(self.old_before, self.new, self.names, self.tolerance)

    @property
    def world_improved(self) -> bool:
        """The new plan is no worse than the announced one on any QA and better on one."""
        gains, losses = self.against_announced
        return bool(gains) and not losses

    @classmethod
    def of(cls, change: ChangeRecord, qas: tuple[QA, ...], criterion: Criterion | str = Criterion.TOTAL,
           per: str | None = None, tolerance: float = 1e-6) -> "ChangeFacts":
        """The facts of a :class:`~explainable_nav.navigation.change.PlanChange` (or anything with
        its fields; a change's ``kind`` may be an enum or its value)."""
        elements = tuple(ChangedElement(str(getattr(c.kind, "value", c.kind)), c.element, c.before, c.after,
                                        tuple(c.ends)) for c in change.changes)
        return cls(criterion=criterion, qas=qas, old_route=change.old_route, new_route=change.new_route,
                   changes=elements, old_before=dict(change.old_before),
                   old_after=None if change.old_after is None else dict(change.old_after), new=dict(change.new),
                   not_executable=change.not_executable, same_plan=bool(change.same_plan),
                   changes_elsewhere=int(change.changes_elsewhere), per=per, tolerance=tolerance,
                   off_route=bool(change.off_route))
