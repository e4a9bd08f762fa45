"""The paper style: Table I's QA phrases and the contrastive template of Sukkerd et al. (2020),
"I could [improve these QAs by these amounts] by [carrying out this alternative] instead. However,
this would [worsen these other QAs by these amounts]. I decided not to do that because [the
improvement] is not worth [the deterioration].", with units, plurals and lists in plain English.

The phrases here (:func:`noun`, :func:`amount`, :func:`changes`) are also what the captions, the
re-plan, correction and why-not sentences are built from.

>>> from explainable_nav.core.model import QA
>>> objective(QA("collision", "count", event="collision"))
'minimize the expected number of collisions'
"""

from __future__ import annotations

from decimal import ROUND_FLOOR, Decimal
from typing import Iterable, Mapping

from explainable_nav.core.model import QA, QAKind
from explainable_nav.core.results import SkipReason
from explainable_nav.explain.english import article, join_words, level_prose, plural, sentence
from explainable_nav.explain.facts import AlternativeFacts, ExplanationFacts, PlanFacts
from explainable_nav.explain.number_format import is_one, number_text, rounded, seconds_text
from explainable_nav.explain.words import PLAIN, Wording, Words, format_event, format_of, format_value


def noun(qa: QA, wd: Wording = PLAIN) -> str:
    """"expected travel time", "expected number of collisions", "expected intrusiveness penalty"."""
    w = Words.of(qa, wd)
    if qa.kind is QAKind.COUNT:
        return f"expected number of {plural(w.event)}"
    if qa.kind is QAKind.NONSTANDARD:
        return f"expected {w.noun} penalty"
    return f"expected {w.noun}"


def objective(qa: QA, wording: Wording = PLAIN) -> str:
    """Table I, objective: "minimize the expected travel time" / "... number of collisions"."""
    return f"minimize the {noun(qa, wording)}"


def amount(qa: QA, x: float, wd: Wording) -> str:
    """"17 seconds", "0.2", "less than 0.5 seconds" (a nonzero difference that rounds to 0)."""
    w = Words.of(qa, wd)
    text = format_value(qa, x, wd)
    if Decimal(text) == 0 and x > 0:
        half = number_text(Decimal(5).scaleb(-format_of(qa, wd).decimals - 1))
        return f"less than {half}{w.unit_for(is_one(half))}"
    return f"{text}{w.unit_for(is_one(text))}"


def _levels(qa: QA, plan: PlanFacts, wd: Wording, verb: str, subject: str) -> str | None:
    """"the robot is expected to be non-intrusive at 5 locations and somewhat intrusive at 2
    locations"; levels that round to 0 are left out; None when every level does."""
    w = Words.of(qa, wd)
    counts = plan.events.get(qa.name, {})
    parts = []
    for level in qa.level_names:
        n = format_event(qa, counts.get(level, 0.0), wd)
        if Decimal(n) == 0:
            continue
        occurrence = w.occurrence if is_one(n) else plural(w.occurrence)
        where = f"{w.preposition} " if w.preposition else ""
        parts.append(f"{level_prose(level)} {where}{n} {occurrence}")
    if not parts:
        return None
    return f"{subject} {verb} {join_words(parts)}"


def value(qa: QA, plan: PlanFacts, wording: Wording = PLAIN,
          subject: str = "the robot") -> str:
    """Table I, value: "the expected travel time is 166 seconds", "the expected number of
    collisions is 0.2", "the robot is expected to be non-intrusive at 5 locations and somewhat
    intrusive at 2 locations (an intrusiveness penalty of 2)"."""
    x = plan.qa[qa.name]
    if qa.kind is QAKind.NONSTANDARD:
        text = format_value(qa, x, wording)
        levels = _levels(qa, plan, wording, "is expected to be", subject)
        if levels is None:
            return f"the {noun(qa, wording)} is {text}"
        return f"{levels} ({article(Words.of(qa, wording).noun)} penalty of {text})"
    return f"the {noun(qa, wording)} is {amount(qa, x, wording)}"


def changes(facts: ExplanationFacts, amounts: Mapping[str, float], plan: PlanFacts,
            wording: Wording = PLAIN, subject: str = "the robot") -> str:
    """"the expected travel time by 17 seconds and the expected number of collisions by 0.2
    [per patrol round] (the robot would be ...)" for the QAs in ``amounts``, in QA order."""
    parts, notes = [], []
    for qa in facts.qas:
        if qa.name not in amounts:
            continue
        parts.append(f"the {noun(qa, wording)} by {amount(qa, amounts[qa.name], wording)}")
        if qa.kind is QAKind.NONSTANDARD:
            levels = _levels(qa, plan, wording, "would be", subject)
            if levels:
                notes.append(levels)
    text = join_words(parts)
    per = facts.per_unit
    if per:
        text += f" per {per}"
    if notes:
        text += f" ({'; '.join(notes)})"
    return text


def nouns(facts: ExplanationFacts, names: Iterable[str], wording: Wording = PLAIN) -> list[str]:
    """The nouns of ``names``, in QA order: "expected travel time"."""
    wanted = set(names)
    return [noun(q, wording) for q in facts.qas if q.name in wanted]


def _reference(plan: PlanFacts) -> str:
    return f" ({plan.policy})" if plan.policy else ""


def solution_text(facts: ExplanationFacts, wd: Wording, subject: str) -> str:
    """The first paragraph: the plan's values and why some QAs have no alternative."""
    sentences = [f"I'm planning to follow this policy{_reference(facts.solution)}."]
    values = join_words([value(q, facts.solution, wd, subject) for q in facts.qas])
    per = facts.per_unit
    sentences.append(sentence(f"per {per}, {values}" if per else values))
    best, fallback, notes = [], [], []
    for name in facts.unimproved:
        skip = facts.skip_of(name)
        qa = facts.qa(name)
        reason = skip.reason if skip else None
        if reason is SkipReason.ALREADY_BEST:
            best.append(name)
        elif reason is SkipReason.INFEASIBLE and _at_floor(facts.solution.qa.get(name), skip.threshold):
            notes.append(_at_floor_text(qa, wd))
        elif reason is SkipReason.INFEASIBLE:
            notes.append(_infeasible_text(qa, skip.threshold, wd, per))
        elif reason is SkipReason.TIME_LIMIT:
            limit = f" of {seconds_text(skip.time_limit)}" if skip.time_limit else ""
            notes.append(f"I could not finish my search for a policy with a lower {noun(qa, wd)} "
                         f"within the time limit{limit}.")
        else:  # no record of why (hand-built facts), or improved only within the tolerance
            fallback.append(name)
    # "No tradeoff" only when every QA is known to be (as good as) best: none was cut short.
    settled = all((s := facts.skip_of(n)) is not None and s.reason in (SkipReason.ALREADY_BEST, SkipReason.INFEASIBLE)
                  for n in facts.qa_names)
    no_tradeoff = not facts.alternatives and settled
    if best:
        tail = ", so there is no tradeoff to explain" if no_tradeoff and not notes else ""
        sentences.append(f"It already has the lowest possible {join_words(nouns(facts, best, wd))}{tail}.")
    if fallback:
        sentences.append(f"I did not find a policy with a lower {join_words(nouns(facts, fallback, wd))}.")
    sentences.extend(notes)
    if no_tradeoff and notes:
        sentences.append("So there is no tradeoff to explain.")
    return " ".join(sentences)


def _at_floor(value: float | None, threshold: float | None) -> bool:
    """Asked for less than nothing: the plan's value is 0, the least a QA of costs >= 0 can be."""
    return value is not None and threshold is not None and threshold < 0 and abs(value) <= 1e-12


def _at_floor_text(qa: QA, wd: Wording) -> str:
    """A why-not that asks to improve a QA already at 0: say so, not "down to 0 or less".

    >>> from explainable_nav.core.model import QA
    >>> _at_floor_text(QA("collision", "count", event="collision"), PLAIN)
    'It already has no expected collisions, so no other policy could have fewer.'
    """
    w = Words.of(qa, wd)
    if qa.kind is QAKind.COUNT:
        return f"It already has no expected {plural(w.event)}, so no other policy could have fewer."
    if qa.kind is QAKind.NONSTANDARD:
        return f"It already has no expected {w.noun} penalty, so no other policy could have less."
    return f"Its {noun(qa, wd)} is already 0, the least it can be."


def _infeasible_text(qa: QA, threshold: float | None, wd: Wording, per: str | None) -> str:
    what = noun(qa, wd)
    if threshold is None:
        return f"No other policy could reduce the {what} by enough to matter."
    # Rounded down, so that "no policy reaches this or less" stays true after rounding.
    d = rounded(max(threshold, 0.0), format_of(qa, wd).decimals, ROUND_FLOOR)
    text = number_text(d)
    unit = Words.of(qa, wd).unit_for(is_one(text))
    per_text = f" per {per}" if per else ""
    return f"No other policy could bring the {what} down to {text}{unit}{per_text} or less."


def alternative_text(facts: ExplanationFacts, alt: AlternativeFacts, wd: Wording, subject: str) -> str:
    """One alternative's paragraph: the template, then what a time limit left open."""
    return _alternative_words(facts, alt, wd, subject) + optimality_note(alt)


def optimality_note(alt: AlternativeFacts) -> str:
    """Nothing for a proven alternative; else what the time limit left open, in both styles."""
    if alt.optimality == "proven optimal":
        return ""
    return f" (I stopped searching at my time limit: this alternative is {alt.optimality}.)"


def _alternative_words(facts: ExplanationFacts, alt: AlternativeFacts, wd: Wording, subject: str) -> str:
    ref = _reference(alt.plan)
    if not alt.gains:
        return (f"I also considered another policy{ref} for a lower {noun(facts.qa(alt.improves), wd)}, "
                f"but it would not improve anything.")
    gains = changes(facts, alt.gains, alt.plan, wd, subject)
    first = f"I could reduce {gains} by following another policy{ref} instead."
    if not alt.losses:
        return (f"{first} This would not make anything else worse, but I decided not to do that "
                f"because it would not lower the overall cost of my plan.")
    losses = changes(facts, alt.losses, alt.plan, wd, subject)
    gain_nouns = join_words([f"the decrease in the {n}" for n in nouns(facts, alt.gains, wd)])
    loss_nouns = join_words([f"the increase in the {n}" for n in nouns(facts, alt.losses, wd)])
    verb = "is" if len(alt.gains) == 1 else "are"
    return (f"{first} However, this would increase {losses}. "
            f"I decided not to do that because {gain_nouns} {verb} not worth {loss_nouns}.")
