"""The numbers a re-plan explanation states, independent of any domain and of any wording.

:class:`ChangeFacts` is what :func:`explainable_nav.explain.verbalize.verbalize_change` turns into
words: the old and the new route, what changed in the world (kinds and names as plain strings),
the announced plan's values before and after the change (None after: not executable, and why),
the new plan's values. Values are unrounded, in stated units (a patrol: per round).

>>> from explainable_nav.core.model import QA
>>> f = ChangeFacts("total", (QA("time", "standard", unit="second"),), "a => b", "a -> b",
...                 (ChangedElement("density", "a-b", "clear", "dense"),), {"time": 10.0}, {"time": 10.0},
...                 {"time": 20.0})
>>> f.keeping_costs, f.new_against_old
({}, ({}, {'time': 10.0}))
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from explainable_nav.core.alternatives import differences
from explainable_nav.core.model import QA, Criterion


@dataclass(frozen=True)
class ChangedElement:
    """One change in the world: ``kind`` (density, corridor_removed, length, area, location_removed,
    price, start), the element (a corridor ``a-b``, a location, a QA name), before and after."""

    kind: str
    element: str
    before: str = ""
    after: str = ""
    ends: tuple[str, ...] = ()  # a corridor's two location ids, in travel order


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
    def of(cls, change: Any, qas: tuple[QA, ...], criterion: Criterion | str = Criterion.TOTAL,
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
                   off_route=bool(getattr(change, "off_route", False)))
