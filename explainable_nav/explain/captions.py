"""A plan in a few words, for a picture's panel: its name and its values.

>>> from explainable_nav.core.model import QA
>>> from explainable_nav.explain.facts import ExplanationFacts, PlanFacts
>>> f = ExplanationFacts("total", (QA("collision", "count", event="collision"),), PlanFacts({"collision": 1.0}))
>>> plan_caption(f, f.solution), plan_names(f)
('1 collision', ['solution'])
"""

from __future__ import annotations

from decimal import Decimal

from explainable_nav.core.model import QAKind
from explainable_nav.explain.english import level_prose, plural
from explainable_nav.explain.facts import ExplanationFacts, PlanFacts
from explainable_nav.explain.number_format import is_one
from explainable_nav.explain.paper import amount, noun
from explainable_nav.explain.words import PLAIN, Wording, Words, format_event, format_value


def plan_caption(facts: ExplanationFacts, plan: PlanFacts, wording: Wording = PLAIN) -> str:
    """A plan's values in a few words, for a picture: "travel time 166 seconds, 0.2 collisions,
    intrusiveness 10 (non-intrusive 8, very intrusive 3)" (levels that round to 0 left out)."""
    parts = []
    for qa in facts.qas:
        x = plan.qa[qa.name]
        if qa.kind is QAKind.COUNT:
            text = format_value(qa, x, wording)
            parts.append(f"{text} {Words.of(qa, wording).event if is_one(text) else plural(Words.of(qa, wording).event)}")
        elif qa.kind is QAKind.NONSTANDARD:
            counts = plan.events.get(qa.name, {})
            shown = [(lv, format_event(qa, counts.get(lv, 0.0), wording)) for lv in qa.level_names]
            levels = [f"{level_prose(lv)} {n}" for lv, n in shown if Decimal(n) != 0]
            detail = f" ({', '.join(levels)})" if levels else ""
            parts.append(f"{Words.of(qa, wording).noun} {format_value(qa, x, wording)}{detail}")
        else:
            parts.append(f"{Words.of(qa, wording).noun} {amount(qa, x, wording)}")
    per = facts.per_unit
    return ", ".join(parts) + (f" per {per}" if per else "")


def plan_names(facts: ExplanationFacts, wording: Wording = PLAIN) -> list[str]:
    """Panel names: "solution", then "alternative k: lower <QA>" per alternative."""
    return ["solution"] + [f"alternative {i}: lower {noun(facts.qa(a.improves), wording)}"
                           for i, a in enumerate(facts.alternatives, start=1)]
