"""The xplanning style: the original implementation's sentences word for word, quirks included
("at 0 location", "have 0 expected collision"), so our texts can be compared with its stored ones.

>>> from explainable_nav.core.model import QA
>>> from explainable_nav.explain.facts import ExplanationFacts, PlanFacts
>>> c = QA("collision", "count", event="collision")
>>> print(xplanning_text(ExplanationFacts("total", (c,), PlanFacts({"collision": 0.0})), PLAIN))
I'm planning to follow this policy [solnPolicy.json]. It is expected to have 0 expected collision. It has the lowest expected collision.
"""

from __future__ import annotations

from explainable_nav.core.model import QA, QAKind
from explainable_nav.explain.english import join_xplanning, plural, sentence
from explainable_nav.explain.facts import ExplanationFacts, PlanFacts
from explainable_nav.explain.number_format import at_most_one
from explainable_nav.explain.paper import optimality_note
from explainable_nav.explain.words import PLAIN, Wording, Words, format_event, format_value


def _noun(qa: QA, wd: Wording = PLAIN) -> str:
    return Words.of(qa, wd).event if qa.kind is QAKind.COUNT else Words.of(qa, wd).noun


def _levels(qa: QA, plan: PlanFacts, wd: Wording, verb: str) -> str:
    """"it will be non-intrusive at 8 locations (0-penalty), ..., and very-intrusive at 0 location (0-penalty)"."""
    w = Words.of(qa, wd)
    counts = plan.events.get(qa.name, {})
    parts = []
    for level, penalty in qa.levels:
        c = counts.get(level, 0.0)
        n = format_event(qa, c, wd)
        noun = w.occurrence if at_most_one(n) else plural(w.occurrence)
        where = f"{w.preposition} " if w.preposition else ""
        parts.append(f"{level} {where}{n} {noun} ({format_value(qa, c * penalty, wd)}-penalty)")
    return f"it {verb} be {join_xplanning(parts)}"


def _amount(qa: QA, text: str, wd: Wording) -> str:
    return f"{text}{Words.of(qa, wd).unit_for(at_most_one(text))}"


def _value_clause(qa: QA, plan: PlanFacts, wd: Wording) -> str:
    text = format_value(qa, plan.qa[qa.name], wd)
    if qa.kind is QAKind.NONSTANDARD:
        return f"have {Words.of(qa, wd).noun}-penalty of {text}: {_levels(qa, plan, wd, 'will')}"
    if qa.kind is QAKind.COUNT:
        event = Words.of(qa, wd).event
        return f"have {text} expected {event if at_most_one(text) else plural(event)}"
    verb = wd.vocabulary.get(qa.name, {}).get("verb")
    if verb:  # the original's travel time: "take 125 seconds"
        return f"{verb} {_amount(qa, text, wd)}"
    return f"have {Words.of(qa, wd).noun} of {_amount(qa, text, wd)}"


def _change(qa: QA, verb: str, amount: float, plan: PlanFacts, wd: Wording) -> str:
    text = format_value(qa, amount, wd)
    clause = f"{verb} the expected {_noun(qa, wd)} by {_amount(qa, text, wd)}"
    if qa.kind is QAKind.NONSTANDARD:
        clause += f": {_levels(qa, plan, wd, 'would')}"
    return clause


def _policy(plan: PlanFacts, fallback: str) -> str:
    return f"[{plan.policy or fallback}]"


def xplanning_text(facts: ExplanationFacts, wd: Wording) -> str:
    """The explanation in the original's words: the plan, then one paragraph per alternative."""
    sol = facts.solution
    first = [f"I'm planning to follow this policy {_policy(sol, 'solnPolicy.json')}."]
    clauses = [_value_clause(q, sol, wd) for q in facts.qas]
    joined = clauses[0] if len(clauses) == 1 else "; ".join(clauses[:-1]) + "; and " + clauses[-1]
    per = facts.per_unit
    first.append(f"Per {per}, it is expected to {joined}." if per else f"It is expected to {joined}.")
    lowest = [_noun(facts.qa(n), wd) for n in facts.unimproved]
    if lowest:
        first.append(f"It has the lowest expected {join_xplanning(lowest)}.")
    paragraphs = [" ".join(first)]
    for i, alt in enumerate(facts.alternatives, start=1):
        gains = [_change(q, "reduce", alt.gains[q.name], alt.plan, wd)
                 for q in facts.qas if q.name in alt.gains]
        losses = [_change(q, "increase", alt.losses[q.name], alt.plan, wd)
                  for q in facts.qas if q.name in alt.losses]
        text = (f"Alternatively, following this policy {_policy(alt.plan, f'altPolicy{i}.json')} "
                f"would {join_xplanning(gains)}.")
        if losses:
            dec = [f"the decrease in expected {_noun(q, wd)}" for q in facts.qas if q.name in alt.gains]
            inc = [f"the increase in expected {_noun(q, wd)}" for q in facts.qas if q.name in alt.losses]
            verb = "is" if len(dec) == 1 else "are"
            text += (f" However, I didn't choose that policy because it would {join_xplanning(losses)}. "
                     f"{sentence(f'{join_xplanning(dec)} {verb} not worth {join_xplanning(inc)}')}")
        paragraphs.append(text + optimality_note(alt))
    return "\n\n".join(paragraphs)
