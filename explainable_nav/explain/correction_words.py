"""What the robot says after the user picks a plan: "I would rather you took that one".

The sentences for a :class:`~explainable_nav.core.inverse.infer.Correction`, after
``core.inverse.infer.infer_weights`` changed (or could not change) the robot's priorities. Prices
are in units of the reference QA (the one whose weight is kept), so each changed weight is one
"1 <unit> of <QA> is worth <price> of <reference>" phrase.

>>> from explainable_nav.core.model import QA
>>> prices((QA("t", "standard"), QA("c", "count")), {"t": 1.0, "c": 4.2}, "t")
{'c': 4.2}
"""

from __future__ import annotations

from decimal import Decimal
from typing import TYPE_CHECKING, Mapping, Sequence

from explainable_nav.core.model import QA, QAKind
from explainable_nav.explain.english import join_words, plural
from explainable_nav.explain.number_format import is_one, price_text
from explainable_nav.explain.paper import noun
from explainable_nav.explain.words import PLAIN, Wording, Words, format_value

if TYPE_CHECKING:  # the words need only a correction's fields, not the solver behind it
    from explainable_nav.core.inverse.infer import Correction
    from explainable_nav.core.results import Plan


def _quantity(qa: QA, amount: str, wd: Wording = PLAIN) -> str:
    """"4.2 seconds of travel time", "1 expected collision", "3 points of intrusiveness"."""
    w = Words.of(qa, wd)
    one = is_one(amount)
    if qa.kind is QAKind.STANDARD and w.unit:
        return f"{amount}{w.unit_for(one)} of {w.noun}"
    if qa.kind is QAKind.COUNT:
        return f"{amount} expected {w.event if one else plural(w.event)}"
    return f"{amount} {'point' if one else 'points'} of {w.noun}"


def prices(qas: Sequence[QA], weights: Mapping[str, float], reference: str) -> dict[str, float]:
    """What one unit of each QA is worth in units of ``reference`` under ``weights``."""
    by = {q.name: q for q in qas}
    unit = weights[reference] / by[reference].scale
    return {q.name: (weights[q.name] / q.scale) / unit for q in qas if q.name != reference}


def correction_text(qas: Sequence[QA], correction: Correction, *, blocker: str = "another plan",
                    changed: Sequence[str] | None = None, tolerance: float = 1e-9,
                    wording: Wording = PLAIN, rivals: Sequence[str] | None = None,
                    nearest: str | None = None, applied: bool = True) -> str:
    """What the robot says about a :class:`~explainable_nav.core.inverse.infer.Correction`.

    ``blocker``: how to name the plan that still beats the chosen one (impossible case);
    ``rivals`` and ``nearest``: how to name ``correction.rivals`` and ``correction.nearest``
    (default: "another plan", "another plan"), each by how it differs from the chosen plan.
    ``changed``: names of earlier plans that the new priorities would change (None: not asked).
    ``wording``: the domain's words for its QAs (the navigation passes ``NAV_WORDING``).
    ``applied`` False (a dry run): what the robot *would* change; nothing changes yet.

    >>> from explainable_nav.core.model import QA
    >>> from types import SimpleNamespace as NS
    >>> qas = (QA("travel_time", "standard", unit="second"), QA("intrusiveness", "nonstandard", levels={"a": 1}))
    >>> c = NS(status="changed", reference="travel_time", planner_agrees=True,
    ...        previous={"travel_time": 1.0, "intrusiveness": 1.0}, weights={"travel_time": 1.0, "intrusiveness": 4.2})
    >>> print(correction_text(qas, c))
    From now on I will treat 1 point of intrusiveness as worth 4.2 seconds of travel time (it was 1 second); with these priorities the route you chose is my plan.
    >>> print(correction_text(qas, c, applied=False))
    If you apply this, I will treat 1 point of intrusiveness as worth 4.2 seconds of travel time (it was 1 second); with these priorities the route you chose would be my plan. Nothing has changed yet.
    """
    by = {q.name: q for q in qas}
    ref = by[correction.reference]
    if correction.status == "impossible":
        return _impossible_text(qas, correction, blocker, rivals, nearest, tolerance, wording)
    if correction.status == "unchanged":
        text = "The route you chose is already my plan, so I keep my priorities."
    else:
        parts = _price_changes(qas, correction.previous, correction.weights, ref, tolerance, wording)
        mine = "my plan" if correction.planner_agrees else "one of my best plans"
        lead, be = ("From now on I will treat", "is") if applied else ("If you apply this, I will treat", "would be")
        text = f"{lead} {join_words(parts)}; with these priorities the route you chose {be} {mine}."
        if not applied:
            text += " Nothing has changed yet."
    if changed is not None:
        text += " " + _changed_text(changed)
    return text


def _price_changes(qas: Sequence[QA], previous: Mapping[str, float], weights: Mapping[str, float], ref: QA,
                   tolerance: float, wording: Wording) -> list[str]:
    """"1 point of intrusiveness as worth 4.2 seconds of travel time (it was 1 second)" per changed price."""
    by = {q.name: q for q in qas}
    old = prices(qas, previous, ref.name)
    new = prices(qas, weights, ref.name)
    return [f"{_quantity(by[q], '1', wording)} as worth {_quantity(ref, price_text(new[q]), wording)} "
            f"(it was {_short(ref, price_text(old[q]), wording)})"
            for q in new if abs(new[q] - old[q]) > tolerance * max(1.0, abs(old[q]))]


def _short(qa: QA, amount: str, wd: Wording = PLAIN) -> str:
    """The reference amount without "of <QA>" when it repeats: "1 second"."""
    w = Words.of(qa, wd)
    if qa.kind is QAKind.STANDARD and w.unit:
        return f"{amount}{w.unit_for(is_one(amount))}"
    return _quantity(qa, amount, wd)


def _difference(qa: QA, d: float, wd: Wording) -> str:
    """A plan's value minus the chosen one's, as said: "3 seconds less travel time", "0.6 more
    expected collisions", "the same intrusiveness" (when it rounds to 0)."""
    w = Words.of(qa, wd)
    amount = format_value(qa, abs(d), wd)
    if Decimal(amount) == 0:
        return f"as many expected {plural(w.event)}" if qa.kind is QAKind.COUNT else f"the same {w.noun}"
    one = is_one(amount)
    if qa.kind is QAKind.STANDARD and w.unit:
        return f"{amount}{w.unit_for(one)} {'less' if d < 0 else 'more'} {w.noun}"
    if qa.kind is QAKind.COUNT:
        return f"{amount} {'fewer' if d < 0 else 'more'} expected {w.event if one else plural(w.event)}"
    return f"{amount} {'fewer' if d < 0 else 'more'} {'point' if one else 'points'} of {w.noun}"


def _differences(qas: Sequence[QA], plan: Plan, chosen: Plan, wd: Wording) -> str:
    """How ``plan`` differs from ``chosen`` in every QA, the changes first."""
    parts = [(qa, plan.qa[qa.name] - chosen.qa[qa.name]) for qa in qas]
    said = [_difference(qa, d, wd) for qa, d in parts]
    same = [t for t in said if t.startswith(("the same", "as many"))]
    return join_words([t for t in said if t not in same] + same)


def _figures(qas: Sequence[QA], plan: Plan, wd: Wording) -> str:
    """"603 seconds of travel time, 6.2 expected collisions and 98 points of intrusiveness"."""
    return join_words([_quantity(qa, format_value(qa, plan.qa[qa.name], wd), wd) for qa in qas])


def _impossible_text(qas: Sequence[QA], correction: Correction, blocker: str, rivals: Sequence[str] | None,
                     nearest: str | None, tolerance: float, wd: Wording) -> str:
    chosen = correction.plan
    found = tuple(correction.rivals)
    # a dominating plan is the blocker too, so it goes by the blocker's name unless named apart
    default = blocker if correction.dominated else "another plan"
    names = list(rivals) if rivals is not None else [default] * len(found)
    told = [f"{n}, with {_differences(qas, r, chosen, wd)}" for n, r in zip(names, found)]
    if correction.dominated:
        who = told[0] if told else blocker
        text = (f"I cannot make the route you chose my plan by changing my priorities: {who}, is no "
                "worse in any respect and better in at least one, so I would always prefer it.")
    elif told:
        by = {q.name: q for q in qas}
        strengths = [noun(by[q], wd) for q in correction.strengths]
        who = told[0] if len(told) == 1 else f"one of two others: {told[0]}, or {told[1]}"
        if strengths:
            text = (f"No priorities make the route you chose my plan: any priorities that make you prefer its "
                    f"lower {join_words(strengths)} also prefer {who}.")
        else:
            text = f"No priorities make the route you chose my plan: whatever my priorities, I would prefer {who}."
    elif correction.blocker is not None and correction.tied:
        text = (f"No priorities make the route you chose my only plan: at best it ties with {blocker}, "
                "which I would take instead.")
    elif correction.blocker is not None:
        text = (f"No priorities make the route you chose my plan: even where it comes closest, {blocker} "
                "is cheaper.")
    else:
        text = ("No priorities make the route you chose my only plan: at best it ties with another plan, "
                "which I might take instead.")
    near = correction.nearest
    near_w = correction.nearest_weights
    if near is not None and near_w is not None:
        ref = {q.name: q for q in qas}[correction.reference]
        parts = _price_changes(qas, correction.previous, near_w, ref, tolerance, wd)
        how = f" if I treat {join_words(parts)}" if parts else ""
        same = [i for i, r in enumerate(found) if r.qa == near.qa and r.cost == near.cost]
        if near.qa == chosen.qa and not found:  # the planner takes it where it ties
            text += (f" If I treat {join_words(parts)}, it is one of my best plans and the one I would take."
                     if parts else "")
        elif same:  # a rival already told: not its differences twice
            which = "that route" if len(found) == 1 else ("the first" if same[0] == 0 else "the second")
            text += f" I can make {which} my plan ({_figures(qas, near, wd)}){how}."
        else:
            text += (f" The closest route I can make my plan is {nearest or 'another plan'}, with "
                     f"{_figures(qas, near, wd)}{how}.")
    return text


def _changed_text(changed: Sequence[str]) -> str:
    if not changed:
        return "None of my earlier plans in this run would change."
    which = "plan" if len(changed) == 1 else "plans"
    return f"With these priorities my earlier {which} {join_words(list(changed))} would change."
