"""Why the plan changed, in words: the re-plan contrast in the paper's style.

What changed on the old route, what keeping the old route would now do to each QA, and what the
new route trades against that. The xplanning style has no such sentence (the original never
re-plans), so it says the same. A domain's words for its changes come in its
:class:`~explainable_nav.explain.words.Wording` (``changes``, ``change_values``); these are the
domain-free ones.

>>> change_phrase(ChangedElement("price", "collision", "1", "100"))
'the price of a unit of collision went from 1 to 100'
"""

from __future__ import annotations

import dataclasses
from typing import Mapping, Sequence

from explainable_nav.core.model import QA, QAKind
from explainable_nav.errors import OptionError
from explainable_nav.explain.english import article, join_words
from explainable_nav.explain.facts import ChangedElement, ChangeFacts
from explainable_nav.explain.number_format import NumberFormat, number_text, rounded
from explainable_nav.explain.paper import amount, noun
from explainable_nav.explain.verbalize import STYLES
from explainable_nav.explain.words import PLAIN, Wording, Words

# Fields: {element}, {before}, {after} (a value as ``change_values`` says it), {after_article}
# ("a private"); a "<kind>_run" template tells consecutive elements with one change ({first}, {last}).
CHANGE_TEMPLATES: dict[str, str] = {
    "start": "I am now at {after} instead of {before}",
    "start_off_route": "I am now at {after}, off the route I announced",
    "elsewhere": "the world changed away from my old route",
    "other": "{element} changed from {before} to {after}",
}
#: At most this many changes are listed; the rest are counted ("and 3 other things changed").
MAX_CHANGES_TOLD = 4


def _price_unit(qa: QA, wd: Wording) -> str:
    """What one unit of a QA is called in a price: "a second of travel time", "a collision"."""
    w = Words.of(qa, wd)
    if qa.kind is QAKind.COUNT:
        return article(w.event)
    if qa.kind is QAKind.NONSTANDARD:
        return f"a point of {w.noun} penalty"
    return f"{article(w.unit)} of {w.noun}" if w.unit else f"a unit of {w.noun}"


def _template(kind: str, wd: Wording) -> str | None:
    return wd.changes.get(kind, CHANGE_TEMPLATES.get(kind))


def change_phrase(change: ChangedElement, qas: Sequence[QA] = (), wording: Wording = PLAIN) -> str:
    """One changed element in words, e.g. with the navigation's wording "the corridor h3-h4 is now
    dense with obstacles"; a price: "the price of a collision went from 1 to 100"."""
    if change.kind == "price":
        qa = next((q for q in qas if q.name == change.element), None)
        unit = _price_unit(qa, wording) if qa else f"a unit of {change.element.replace('_', ' ')}"
        before, after = (number_text(rounded(float(v), 2)) for v in (change.before, change.after))
        return f"the price of {unit} went from {before} to {after}"
    template = _template(change.kind, wording) or CHANGE_TEMPLATES["other"]
    say = wording.change_values
    after = say.get(change.after, change.after)
    return template.format(element=change.element, before=say.get(change.before, change.before), after=after,
                           after_article=article(change.after) if change.after else "another")


def _runs(changes: Sequence[ChangedElement]) -> list[tuple[ChangedElement, str]]:
    """Consecutive changes of one kind and outcome whose ends join up (corridors along a route), as
    (first change, last end) pairs; a change on its own has last end ""."""
    out: list[list] = []
    for c in changes:
        prev = out[-1] if out else None
        ends = tuple(c.ends)
        if (prev is not None and len(ends) == 2 and len(prev[0].ends) == 2
                and (prev[0].kind, prev[0].before, prev[0].after) == (c.kind, c.before, c.after)
                and (prev[1] or prev[0].ends[1]) == ends[0]):
            prev[1] = ends[1]
        else:
            out.append([c, ""])
    return [(c, last) for c, last in out]


def _told_changes(facts: ChangeFacts, wd: Wording) -> str:
    phrases = []
    for c, last in _runs(facts.changes):
        run = _template(f"{c.kind}_run", wd) if last else None
        if c.kind == "start" and facts.off_route:  # not further along it: "instead of" misleads
            phrases.append(change_phrase(dataclasses.replace(c, kind="start_off_route"), facts.qas, wd))
        elif run:
            phrases.append(run.format(first=c.ends[0], last=last, after=wd.change_values.get(c.after, c.after)))
        else:
            phrases.append(change_phrase(c, facts.qas, wd))
    if not phrases:
        return _template("elsewhere", wd) if facts.changes_elsewhere else ""
    if len(phrases) > MAX_CHANGES_TOLD:
        rest = len(phrases) - MAX_CHANGES_TOLD + 1
        phrases = phrases[:MAX_CHANGES_TOLD - 1] + [f"{rest} other things changed on my old route"]
    return join_words(phrases)


def _moves(facts: ChangeFacts, amounts: Mapping[str, float], wd: Wording, per: str | None) -> str:
    """"raise the expected number of collisions from 0 to 0.4" per QA that moved, in QA order."""
    out = []
    for qa in facts.qas:
        if qa.name in amounts:
            verb = "raise" if amounts[qa.name] > 0 else "lower"
            before = amount(qa, facts.old_before[qa.name], wd)
            after = amount(qa, facts.old_after[qa.name], wd)
            out.append(f"{verb} the {noun(qa, wd)} from {before} to {after}")
    return join_words(out) + (f" per {per}" if per and out else "")


def _amounts(facts: ChangeFacts, amounts: Mapping[str, float], wd: Wording, per: str | None) -> str:
    parts = [f"the {noun(q, wd)} by {amount(q, amounts[q.name], wd)}"
             for q in facts.qas if q.name in amounts]
    return join_words(parts) + (f" per {per}" if per and parts else "")


def verbalize_change(facts: ChangeFacts, style: str = "paper", *, wording: Wording = PLAIN,
                     formats: Mapping[str, NumberFormat] | None = None) -> str:
    """The re-plan explanation of a :class:`~explainable_nav.explain.facts.ChangeFacts`; empty
    when the new plan is the old one (nothing to explain). ``wording``: the domain's numbers and
    words, its changes' templates included; ``formats`` overrides its number formats."""
    if style not in STYLES:
        raise OptionError(f"style: '{style}' is not one of {', '.join(STYLES)}")
    if facts.same_plan:
        return ""
    wd = wording.with_formats(formats)
    per = facts.per_unit
    head = f"I changed my route from ({facts.old_route}) to ({facts.new_route})"
    moved = any(c.kind == "start" for c in facts.changes)
    told = _told_changes(facts, wd)
    gains, losses = facts.new_against_old
    if facts.old_after is None:
        reason = facts.not_executable
        cannot = "so I can no longer follow my old route"
        if reason and reason not in told:
            cannot += f" ({reason})"
        first = f"{head}: {told}, {cannot}." if told else f"{head}: {reason}, {cannot}."
        against = "Compared with the route I announced"
    elif moved:  # from another place, before and after are not comparable: only old-from-here vs new
        first = f"{head}: {told}." if told else f"{head}."
        against = "Compared with following my old plan from here"
    else:
        moves = _moves(facts, facts.keeping_costs, wd, per)
        consequence = f"so keeping my old route would {moves}" if moves else \
            "and my old route's expected values stay the same"
        first = f"{head}: {told}, {consequence}." if told else f"{head}: {consequence}."
        against = "Compared with keeping it"
    if facts.world_improved and not moved:
        better, _ = facts.against_announced
        second = (f"The world improved: the new route is better than the one I announced on every count, "
                  f"it reduces {_amounts(facts, better, wd, per)}.")
    elif gains and losses:
        second = (f"{against}, the new route reduces {_amounts(facts, gains, wd, per)} but increases "
                  f"{_amounts(facts, losses, wd, per)}.")
    elif losses:
        second = f"{against}, the new route increases {_amounts(facts, losses, wd, per)}."
    elif gains:
        second = f"{against}, the new route reduces {_amounts(facts, gains, wd, per)} and makes nothing worse."
    else:
        second = f"{against}, the new route is as good on every count."
    return f"{first} {second}"
