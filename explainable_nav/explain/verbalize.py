"""Every sentence the explainer says: the paper's QA phrases (Table I) and its contrastive template.

Two styles:

- ``paper`` (default): the template of Sukkerd et al. (2020), "I could [improve these QAs by
  these amounts] by [carrying out this alternative] instead. However, this would [worsen these
  other QAs by these amounts]. I decided not to do that because [the improvement] is not worth
  [the deterioration].", with units, plurals and lists in plain English.
- ``xplanning``: the original implementation's sentences word for word, quirks included
  ("at 0 location", "have 0 expected collision"), so our texts can be compared with its
  stored ones.

No domain lives here: a domain passes its number formats and the words its QA definitions
leave out as a :class:`Wording` (the navigation domain's: :mod:`explainable_nav.navigation.wording`).

Numbers are rounded half-up per QA (the domain's :class:`Wording`, else :data:`DEFAULT_FORMAT`), and a
difference is rounded after subtracting the unrounded values, like the original.

>>> from explainable_nav.core.model import QA
>>> from explainable_nav.core.results import SkipReason
>>> from explainable_nav.explain.facts import ExplanationFacts, PlanFacts, SkippedFacts
>>> t = QA("travel_time", "standard", unit="second")
>>> best = (SkippedFacts("travel_time", SkipReason.ALREADY_BEST),)
>>> whole_seconds = Wording({"travel_time": NumberFormat(decimals=0)})
>>> print(verbalize(ExplanationFacts("total", (t,), PlanFacts({"travel_time": 9.5}), skipped=best),
...                 wording=whole_seconds))
I'm planning to follow this policy. The expected travel time is 10 seconds. It already has the lowest possible expected travel time, so there is no tradeoff to explain.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from decimal import ROUND_FLOOR, ROUND_HALF_UP, Decimal
from typing import TYPE_CHECKING, Any, Iterable, Mapping, Sequence

from explainable_nav.core.model import QA, Criterion, QAKind
from explainable_nav.core.results import SkipReason
from explainable_nav.explain.facts import AlternativeFacts, ExplanationFacts, PlanFacts
from explainable_nav.errors import OptionError

if TYPE_CHECKING:  # the words need only a correction's fields, not the solver behind it
    from explainable_nav.core.inverse.infer import Correction

STYLES = ("paper", "xplanning")


# --- numbers ------------------------------------------------------------------------------

@dataclass(frozen=True)
class NumberFormat:
    """How a QA's numbers are written: at most ``decimals`` decimals (trailing zeros dropped,
    like the original's "0" and "1" for collisions), half-up; ``event_decimals`` for level counts."""

    decimals: int = 2
    event_decimals: int = 2


DEFAULT_FORMAT = NumberFormat()


@dataclass(frozen=True)
class Wording:
    """What a domain tells the verbaliser about its QAs, by QA name (the navigation domain's is
    :data:`explainable_nav.navigation.wording.NAV_WORDING`; without one, every word comes from
    the QA definitions and every number has up to :data:`DEFAULT_FORMAT`'s 2 decimals).

    ``formats``: how a QA's numbers are written. ``vocabulary``: words a QA definition may leave
    out (QA fields win): ``unit``, ``unit_plural``, ``event``, ``occurrence`` (what a
    nonstandard QA's level counts count, "location"), ``preposition`` ("at"), and ``verb`` for
    the xplanning style's "take 166 seconds" (default: "have travel time of 166 seconds").
    """

    formats: Mapping[str, NumberFormat] = field(default_factory=dict)
    vocabulary: Mapping[str, Mapping[str, str]] = field(default_factory=dict)
    # How a change in the world is told when a re-plan is explained: a template per
    # change kind (see :data:`CHANGE_TEMPLATES`), and the words for a changed element's values.
    changes: Mapping[str, str] = field(default_factory=dict)
    change_values: Mapping[str, str] = field(default_factory=dict)

    def with_formats(self, formats: Mapping[str, NumberFormat] | None) -> "Wording":
        """This wording with ``formats`` overriding its own, per QA name."""
        return dataclasses.replace(self, formats={**self.formats, **formats}) if formats else self


PLAIN = Wording()


def rounded(x: float, decimals: int, rounding: str = ROUND_HALF_UP) -> Decimal:
    """``x`` rounded to ``decimals`` places, half-up on its shortest decimal form (not round())."""
    if not math.isfinite(x):
        raise ValueError(f"cannot state the non-finite number {x!r}")
    d = Decimal(repr(float(x))).quantize(Decimal(1).scaleb(-decimals), rounding=rounding)
    return d + 0  # turns -0 into 0


def number_text(d: Decimal) -> str:
    """A rounded number without trailing zeros or exponent: 1.0 -> "1", 0.20 -> "0.2"."""
    s = format(d.normalize(), "f")
    return "0" if s in ("-0", "") else s


def format_of(qa: QA, wording: Wording = PLAIN) -> NumberFormat:
    return wording.formats.get(qa.name, DEFAULT_FORMAT)


def format_value(qa: QA, x: float, wording: Wording = PLAIN) -> str:
    """A QA value as the text states it: ``format_value(travel_time, 165.5, NAV_WORDING) == "166"``."""
    return number_text(rounded(x, format_of(qa, wording).decimals))


def format_event(qa: QA, x: float, wording: Wording = PLAIN) -> str:
    return number_text(rounded(x, format_of(qa, wording).event_decimals))


# --- words per QA -------------------------------------------------------------------------

# Adverbs that are written "somewhat intrusive" in prose but "somewhat-intrusive" as a level name.
_ADVERBS = {"somewhat", "very", "slightly", "highly", "extremely", "moderately", "fairly", "quite", "rather"}


def plural(word: str) -> str:
    if word.endswith(("s", "x", "z", "ch", "sh")):
        return word + "es"
    if word.endswith("y") and word[-2:-1] not in tuple("aeiou"):
        return word[:-1] + "ies"
    return word + "s"


@dataclass(frozen=True)
class Words:
    """The words of one QA, from its definition, then the wording's vocabulary, then its kind."""

    noun: str  # "travel time", "intrusiveness"
    unit: str | None  # standard: "second"
    unit_plural: str | None
    event: str  # count: "collision"
    occurrence: str  # nonstandard: what a level count counts, "location"
    preposition: str  # "at" (locations); "" for "5 times"

    @classmethod
    def of(cls, qa: QA, wd: Wording = PLAIN) -> "Words":
        extra = wd.vocabulary.get(qa.name, {})
        unit = qa.unit or extra.get("unit")
        occurrence = "time"
        if qa.kind is QAKind.NONSTANDARD:
            # A nonstandard QA's amounts are penalty points; its unit, if any, names what a level counts.
            occurrence = extra.get("occurrence") or unit or "time"
            unit = None
        unit_plural = (qa.unit_plural or extra.get("unit_plural") or plural(unit)) if unit else None
        event = qa.event or extra.get("event") or qa.label
        prep = extra.get("preposition", "at" if occurrence != "time" else "")
        return cls(qa.label, unit, unit_plural, event, occurrence, prep)

    def unit_for(self, singular: bool) -> str:
        if not self.unit:
            return ""
        return " " + (self.unit if singular else self.unit_plural)


def _is_one(text: str) -> bool:
    return Decimal(text) == 1


def _at_most_one(text: str) -> bool:
    return Decimal(text) <= 1


def objective(qa: QA, wording: Wording = PLAIN) -> str:
    """Table I, objective: "minimize the expected travel time" / "... number of collisions"."""
    return f"minimize the {_paper_noun(qa, wording)}"


def _paper_noun(qa: QA, wd: Wording = PLAIN) -> str:
    w = Words.of(qa, wd)
    if qa.kind is QAKind.COUNT:
        return f"expected number of {plural(w.event)}"
    if qa.kind is QAKind.NONSTANDARD:
        return f"expected {w.noun} penalty"
    return f"expected {w.noun}"


def _paper_amount(qa: QA, x: float, wd: Wording) -> str:
    """"17 seconds", "0.2", "less than 0.5 seconds" (a nonzero difference that rounds to 0)."""
    w = Words.of(qa, wd)
    text = format_value(qa, x, wd)
    if Decimal(text) == 0 and x > 0:
        half = number_text(Decimal(5).scaleb(-format_of(qa, wd).decimals - 1))
        return f"less than {half}{w.unit_for(_is_one(half))}"
    return f"{text}{w.unit_for(_is_one(text))}"


def _level_prose(level: str) -> str:
    head, sep, tail = level.partition("-")
    return f"{head} {tail}" if sep and head.lower() in _ADVERBS else level


def _paper_levels(qa: QA, plan: PlanFacts, wd: Wording,
                  verb: str, subject: str) -> str | None:
    """"the robot is expected to be non-intrusive at 5 locations and somewhat intrusive at 2
    locations"; levels that round to 0 are left out; None when every level does."""
    w = Words.of(qa, wd)
    counts = plan.events.get(qa.name, {})
    parts = []
    for level in qa.level_names:
        n = format_event(qa, counts.get(level, 0.0), wd)
        if Decimal(n) == 0:
            continue
        noun = w.occurrence if _is_one(n) else plural(w.occurrence)
        where = f"{w.preposition} " if w.preposition else ""
        parts.append(f"{_level_prose(level)} {where}{n} {noun}")
    if not parts:
        return None
    return f"{subject} {verb} {_join(parts)}"


def value(qa: QA, plan: PlanFacts, wording: Wording = PLAIN,
          subject: str = "the robot") -> str:
    """Table I, value: "the expected travel time is 166 seconds", "the expected number of
    collisions is 0.2", "the robot is expected to be non-intrusive at 5 locations and somewhat
    intrusive at 2 locations (an intrusiveness penalty of 2)"."""
    x = plan.qa[qa.name]
    if qa.kind is QAKind.NONSTANDARD:
        text = format_value(qa, x, wording)
        levels = _paper_levels(qa, plan, wording, "is expected to be", subject)
        if levels is None:
            return f"the {_paper_noun(qa, wording)} is {text}"
        return f"{levels} ({_article(Words.of(qa, wording).noun)} penalty of {text})"
    return f"the {_paper_noun(qa, wording)} is {_paper_amount(qa, x, wording)}"


# --- lists --------------------------------------------------------------------------------

def _article(phrase: str) -> str:
    return ("an " if phrase[:1].lower() in "aeiou" else "a ") + phrase


def _join(items: Sequence[str]) -> str:
    """Plain English: "a", "a and b", "a, b and c"; semicolons when an item has its own list."""
    items = list(items)
    if len(items) <= 1:
        return "".join(items)
    nested = any("," in i or " and " in i for i in items)
    if len(items) == 2:
        return f"{items[0]}{', and ' if nested else ' and '}{items[1]}"
    sep = "; " if nested else ", "
    last = "; and " if sep == "; " else " and "
    return sep.join(items[:-1]) + last + items[-1]


def _join_xplanning(items: Sequence[str]) -> str:
    """The original's lists: "a", "a, and b", "a, b, and c"."""
    items = list(items)
    if len(items) <= 1:
        return "".join(items)
    return ", ".join(items[:-1]) + ", and " + items[-1]


def _sentence(text: str) -> str:
    return text[:1].upper() + text[1:] + "."


# --- the paper style ----------------------------------------------------------------------

def _per(facts: ExplanationFacts) -> str | None:
    if facts.criterion is Criterion.AVERAGE:
        return facts.per or "step"
    return None


def _paper_changes(facts: ExplanationFacts, amounts: Mapping[str, float], plan: PlanFacts,
                   wd: Wording, subject: str) -> str:
    """"the expected travel time by 17 seconds and the expected number of collisions by 0.2
    [per patrol round] (the robot would be ...)" for the QAs in ``amounts``, in QA order."""
    parts, notes = [], []
    for qa in facts.qas:
        if qa.name not in amounts:
            continue
        parts.append(f"the {_paper_noun(qa, wd)} by {_paper_amount(qa, amounts[qa.name], wd)}")
        if qa.kind is QAKind.NONSTANDARD:
            levels = _paper_levels(qa, plan, wd, "would be", subject)
            if levels:
                notes.append(levels)
    text = _join(parts)
    per = _per(facts)
    if per:
        text += f" per {per}"
    if notes:
        text += f" ({'; '.join(notes)})"
    return text


def _paper_nouns(facts: ExplanationFacts, names: Iterable[str], wd: Wording) -> list[str]:
    wanted = set(names)
    return [_paper_noun(q, wd) for q in facts.qas if q.name in wanted]


def _paper_reference(plan: PlanFacts) -> str:
    return f" ({plan.policy})" if plan.policy else ""


def _paper_solution(facts: ExplanationFacts, wd, subject: str) -> str:
    sentences = [f"I'm planning to follow this policy{_paper_reference(facts.solution)}."]
    values = _join([value(q, facts.solution, wd, subject) for q in facts.qas])
    per = _per(facts)
    sentences.append(_sentence(f"per {per}, {values}" if per else values))
    best, fallback, notes = [], [], []
    for name in facts.unimproved:
        skip = facts.skip_of(name)
        qa = facts.qa(name)
        reason = skip.reason if skip else None
        if reason is SkipReason.ALREADY_BEST:
            best.append(name)
        elif reason is SkipReason.INFEASIBLE and _at_floor(facts.solution.qa.get(name), skip.threshold):
            notes.append(_paper_at_floor(qa, wd))
        elif reason is SkipReason.INFEASIBLE:
            notes.append(_paper_infeasible(qa, skip.threshold, wd, per))
        elif reason is SkipReason.TIME_LIMIT:
            limit = f" of {_seconds(skip.time_limit)}" if skip.time_limit else ""
            notes.append(f"I could not finish my search for a policy with a lower {_paper_noun(qa, wd)} "
                         f"within the time limit{limit}.")
        else:  # no record of why (hand-built facts), or improved only within the tolerance
            fallback.append(name)
    # "No tradeoff" only when every QA is known to be (as good as) best: none was cut short.
    settled = all((s := facts.skip_of(n)) is not None and s.reason in (SkipReason.ALREADY_BEST, SkipReason.INFEASIBLE)
                  for n in facts.qa_names)
    no_tradeoff = not facts.alternatives and settled
    if best:
        tail = ", so there is no tradeoff to explain" if no_tradeoff and not notes else ""
        sentences.append(f"It already has the lowest possible {_join(_paper_nouns(facts, best, wd))}{tail}.")
    if fallback:
        sentences.append(f"I did not find a policy with a lower {_join(_paper_nouns(facts, fallback, wd))}.")
    sentences.extend(notes)
    if no_tradeoff and notes:
        sentences.append("So there is no tradeoff to explain.")
    return " ".join(sentences)


def _seconds(x: float) -> str:
    text = number_text(rounded(x, 2))
    return f"{text} second" + ("" if _is_one(text) else "s")


def _at_floor(value: float | None, threshold: float | None) -> bool:
    """Asked for less than nothing: the plan's value is 0, the least a QA of costs >= 0 can be."""
    return value is not None and threshold is not None and threshold < 0 and abs(value) <= 1e-12


def _paper_at_floor(qa: QA, wd) -> str:
    """A why-not that asks to improve a QA already at 0: say so, not "down to 0 or less".

    >>> from explainable_nav.core.model import QA
    >>> _paper_at_floor(QA("collision", "count", event="collision"), PLAIN)
    'It already has no expected collisions, so no other policy could have fewer.'
    """
    w = Words.of(qa, wd)
    if qa.kind is QAKind.COUNT:
        return f"It already has no expected {plural(w.event)}, so no other policy could have fewer."
    if qa.kind is QAKind.NONSTANDARD:
        return f"It already has no expected {w.noun} penalty, so no other policy could have less."
    return f"Its {_paper_noun(qa, wd)} is already 0, the least it can be."


def _paper_infeasible(qa: QA, threshold: float | None, wd, per: str | None) -> str:
    noun = _paper_noun(qa, wd)
    if threshold is None:
        return f"No other policy could reduce the {noun} by enough to matter."
    # Rounded down, so that "no policy reaches this or less" stays true after rounding.
    d = rounded(max(threshold, 0.0), format_of(qa, wd).decimals, ROUND_FLOOR)
    text = number_text(d)
    unit = Words.of(qa, wd).unit_for(_is_one(text))
    per_text = f" per {per}" if per else ""
    return f"No other policy could bring the {noun} down to {text}{unit}{per_text} or less."


def _paper_alternative(facts: ExplanationFacts, alt: AlternativeFacts, wd, subject: str) -> str:
    return _paper_alternative_words(facts, alt, wd, subject) + _optimality_note(alt)


def _optimality_note(alt: AlternativeFacts) -> str:
    """Nothing for a proven alternative; else what the time limit left open, in both styles."""
    if alt.optimality == "proven optimal":
        return ""
    return f" (I stopped searching at my time limit: this alternative is {alt.optimality}.)"


def _paper_alternative_words(facts: ExplanationFacts, alt: AlternativeFacts, wd, subject: str) -> str:
    ref = _paper_reference(alt.plan)
    if not alt.gains:
        return (f"I also considered another policy{ref} for a lower {_paper_noun(facts.qa(alt.improves), wd)}, "
                f"but it would not improve anything.")
    gains = _paper_changes(facts, alt.gains, alt.plan, wd, subject)
    first = f"I could reduce {gains} by following another policy{ref} instead."
    if not alt.losses:
        return (f"{first} This would not make anything else worse, but I decided not to do that "
                f"because it would not lower the overall cost of my plan.")
    losses = _paper_changes(facts, alt.losses, alt.plan, wd, subject)
    gain_nouns = _join([f"the decrease in the {n}" for n in _paper_nouns(facts, alt.gains, wd)])
    loss_nouns = _join([f"the increase in the {n}" for n in _paper_nouns(facts, alt.losses, wd)])
    verb = "is" if len(alt.gains) == 1 else "are"
    return (f"{first} However, this would increase {losses}. "
            f"I decided not to do that because {gain_nouns} {verb} not worth {loss_nouns}.")


# --- the xplanning style ------------------------------------------------------------------

def _x_noun(qa: QA, wd: Wording = PLAIN) -> str:
    return Words.of(qa, wd).event if qa.kind is QAKind.COUNT else Words.of(qa, wd).noun


def _x_levels(qa: QA, plan: PlanFacts, wd, verb: str) -> str:
    """"it will be non-intrusive at 8 locations (0-penalty), ..., and very-intrusive at 0 location (0-penalty)"."""
    w = Words.of(qa, wd)
    counts = plan.events.get(qa.name, {})
    parts = []
    for level, penalty in qa.levels:
        c = counts.get(level, 0.0)
        n = format_event(qa, c, wd)
        noun = w.occurrence if _at_most_one(n) else plural(w.occurrence)
        where = f"{w.preposition} " if w.preposition else ""
        parts.append(f"{level} {where}{n} {noun} ({format_value(qa, c * penalty, wd)}-penalty)")
    return f"it {verb} be {_join_xplanning(parts)}"


def _x_amount(qa: QA, text: str, wd: Wording) -> str:
    return f"{text}{Words.of(qa, wd).unit_for(_at_most_one(text))}"


def _x_value_clause(qa: QA, plan: PlanFacts, wd) -> str:
    text = format_value(qa, plan.qa[qa.name], wd)
    if qa.kind is QAKind.NONSTANDARD:
        return f"have {Words.of(qa, wd).noun}-penalty of {text}: {_x_levels(qa, plan, wd, 'will')}"
    if qa.kind is QAKind.COUNT:
        event = Words.of(qa, wd).event
        return f"have {text} expected {event if _at_most_one(text) else plural(event)}"
    verb = wd.vocabulary.get(qa.name, {}).get("verb")
    if verb:  # the original's travel time: "take 125 seconds"
        return f"{verb} {_x_amount(qa, text, wd)}"
    return f"have {Words.of(qa, wd).noun} of {_x_amount(qa, text, wd)}"


def _x_change(qa: QA, verb: str, amount: float, plan: PlanFacts, wd) -> str:
    text = format_value(qa, amount, wd)
    clause = f"{verb} the expected {_x_noun(qa, wd)} by {_x_amount(qa, text, wd)}"
    if qa.kind is QAKind.NONSTANDARD:
        clause += f": {_x_levels(qa, plan, wd, 'would')}"
    return clause


def _x_policy(plan: PlanFacts, fallback: str) -> str:
    return f"[{plan.policy or fallback}]"


def _xplanning(facts: ExplanationFacts, wd) -> str:
    sol = facts.solution
    first = [f"I'm planning to follow this policy {_x_policy(sol, 'solnPolicy.json')}."]
    clauses = [_x_value_clause(q, sol, wd) for q in facts.qas]
    joined = clauses[0] if len(clauses) == 1 else "; ".join(clauses[:-1]) + "; and " + clauses[-1]
    per = _per(facts)
    first.append(f"Per {per}, it is expected to {joined}." if per else f"It is expected to {joined}.")
    lowest = [_x_noun(facts.qa(n), wd) for n in facts.unimproved]
    if lowest:
        first.append(f"It has the lowest expected {_join_xplanning(lowest)}.")
    paragraphs = [" ".join(first)]
    for i, alt in enumerate(facts.alternatives, start=1):
        gains = [_x_change(q, "reduce", alt.gains[q.name], alt.plan, wd)
                 for q in facts.qas if q.name in alt.gains]
        losses = [_x_change(q, "increase", alt.losses[q.name], alt.plan, wd)
                  for q in facts.qas if q.name in alt.losses]
        text = (f"Alternatively, following this policy {_x_policy(alt.plan, f'altPolicy{i}.json')} "
                f"would {_join_xplanning(gains)}.")
        if losses:
            dec = [f"the decrease in expected {_x_noun(q, wd)}" for q in facts.qas if q.name in alt.gains]
            inc = [f"the increase in expected {_x_noun(q, wd)}" for q in facts.qas if q.name in alt.losses]
            verb = "is" if len(dec) == 1 else "are"
            text += (f" However, I didn't choose that policy because it would {_join_xplanning(losses)}. "
                     f"{_sentence(f'{_join_xplanning(dec)} {verb} not worth {_join_xplanning(inc)}')}")
        paragraphs.append(text + _optimality_note(alt))
    return "\n\n".join(paragraphs)


# --- captions -----------------------------------------------------------------------------

def plan_caption(facts: ExplanationFacts, plan: PlanFacts, wording: Wording = PLAIN) -> str:
    """A plan's values in a few words, for a picture: "travel time 166 seconds, 0.2 collisions,
    intrusiveness 10 (non-intrusive 8, very intrusive 3)" (levels that round to 0 left out)."""
    parts = []
    for qa in facts.qas:
        x = plan.qa[qa.name]
        if qa.kind is QAKind.COUNT:
            text = format_value(qa, x, wording)
            parts.append(f"{text} {Words.of(qa, wording).event if _is_one(text) else plural(Words.of(qa, wording).event)}")
        elif qa.kind is QAKind.NONSTANDARD:
            counts = plan.events.get(qa.name, {})
            shown = [(lv, format_event(qa, counts.get(lv, 0.0), wording)) for lv in qa.level_names]
            levels = [f"{_level_prose(lv)} {n}" for lv, n in shown if Decimal(n) != 0]
            detail = f" ({', '.join(levels)})" if levels else ""
            parts.append(f"{Words.of(qa, wording).noun} {format_value(qa, x, wording)}{detail}")
        else:
            parts.append(f"{Words.of(qa, wording).noun} {_paper_amount(qa, x, wording)}")
    per = _per(facts)
    return ", ".join(parts) + (f" per {per}" if per else "")


def plan_names(facts: ExplanationFacts, wording: Wording = PLAIN) -> list[str]:
    """Panel names: "solution", then "alternative k: lower <QA>" per alternative."""
    return ["solution"] + [f"alternative {i}: lower {_paper_noun(facts.qa(a.improves), wording)}"
                           for i, a in enumerate(facts.alternatives, start=1)]


# --- entry point --------------------------------------------------------------------------

def verbalize(facts: ExplanationFacts, style: str = "paper", *, wording: Wording = PLAIN,
              formats: Mapping[str, NumberFormat] | None = None, subject: str = "the robot") -> str:
    """The explanation of ``facts`` in ``style`` ("paper" or "xplanning"); paragraphs are
    separated by a blank line: the plan first, then one per alternative.

    ``wording``: the domain's number formats and words (:class:`Wording`); ``formats``
    overrides its number formats per QA name; ``subject`` is who the level phrases talk about
    ("the robot is expected to be non-intrusive at ...").
    """
    wd = wording.with_formats(formats)
    if style == "xplanning":
        return _xplanning(facts, wd)
    if style != "paper":
        raise OptionError(f"style: '{style}' is not one of {', '.join(STYLES)}")
    paragraphs = [_paper_solution(facts, wd, subject)]
    paragraphs += [_paper_alternative(facts, a, wd, subject) for a in facts.alternatives]
    return "\n\n".join(paragraphs)


# --- plan changes: "why did you change your plan?" -------------------------------------------
# The re-plan contrast in the paper's style: what changed on the old route, what keeping the old
# route would now do to each QA, and what the new route trades against that. The xplanning style
# has no such sentence (the original never re-plans), so it says the same. A domain's words for
# its changes come in its Wording (``changes``, ``change_values``); these are the domain-free ones.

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
        return _article(w.event)
    if qa.kind is QAKind.NONSTANDARD:
        return f"a point of {w.noun} penalty"
    return f"{_article(w.unit)} of {w.noun}" if w.unit else f"a unit of {w.noun}"


def _template(kind: str, wd: Wording) -> str | None:
    return wd.changes.get(kind, CHANGE_TEMPLATES.get(kind))


def change_phrase(change: Any, qas: Sequence[QA] = (), wording: Wording = PLAIN) -> str:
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
                           after_article=_article(change.after) if change.after else "another")


def _runs(changes: Sequence[Any]) -> list[tuple[Any, str]]:
    """Consecutive changes of one kind and outcome whose ends join up (corridors along a route), as
    (first change, last end) pairs; a change on its own has last end ""."""
    out: list[list] = []
    for c in changes:
        prev = out[-1] if out else None
        ends = tuple(getattr(c, "ends", ()))
        if (prev is not None and len(ends) == 2 and len(prev[0].ends) == 2
                and (prev[0].kind, prev[0].before, prev[0].after) == (c.kind, c.before, c.after)
                and (prev[1] or prev[0].ends[1]) == ends[0]):
            prev[1] = ends[1]
        else:
            out.append([c, ""])
    return [(c, last) for c, last in out]


def _told_changes(facts: Any, wd: Wording) -> str:
    phrases = []
    for c, last in _runs(facts.changes):
        run = _template(f"{c.kind}_run", wd) if last else None
        if c.kind == "start" and getattr(facts, "off_route", False):  # not further along it: "instead of" misleads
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
    return _join(phrases)


def _moves(facts: Any, amounts: Mapping[str, float], wd: Wording, per: str | None) -> str:
    """"raise the expected number of collisions from 0 to 0.4" per QA that moved, in QA order."""
    out = []
    for qa in facts.qas:
        if qa.name in amounts:
            verb = "raise" if amounts[qa.name] > 0 else "lower"
            before = _paper_amount(qa, facts.old_before[qa.name], wd)
            after = _paper_amount(qa, facts.old_after[qa.name], wd)
            out.append(f"{verb} the {_paper_noun(qa, wd)} from {before} to {after}")
    return _join(out) + (f" per {per}" if per and out else "")


def _amounts(facts: Any, amounts: Mapping[str, float], wd: Wording, per: str | None) -> str:
    parts = [f"the {_paper_noun(q, wd)} by {_paper_amount(q, amounts[q.name], wd)}"
             for q in facts.qas if q.name in amounts]
    return _join(parts) + (f" per {per}" if per and parts else "")


def verbalize_change(facts: Any, style: str = "paper", *, wording: Wording = PLAIN,
                     formats: Mapping[str, NumberFormat] | None = None) -> str:
    """The re-plan explanation of a :class:`~explainable_nav.explain.change.ChangeFacts`; empty
    when the new plan is the old one (nothing to explain). ``wording``: the domain's numbers and
    words, its changes' templates included; ``formats`` overrides its number formats."""
    if style not in STYLES:
        raise OptionError(f"style: '{style}' is not one of {', '.join(STYLES)}")
    if facts.same_plan:
        return ""
    wd = wording.with_formats(formats)
    per = (facts.per or "step") if facts.criterion is Criterion.AVERAGE else None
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


# --- corrections: "I would rather you took that one" ------------------------------------------
# What the robot says after the user picks a plan and core.inverse.infer.infer_weights changed its
# priorities. Prices are in units of the reference QA (the one whose weight is kept), so each
# changed weight is one "1 <unit> of <QA> is worth <price> of <reference>" phrase.

def _quantity(qa: QA, amount: str, wd: Wording = PLAIN) -> str:
    """"4.2 seconds of travel time", "1 expected collision", "3 points of intrusiveness"."""
    w = Words.of(qa, wd)
    one = _is_one(amount)
    if qa.kind is QAKind.STANDARD and w.unit:
        return f"{amount}{w.unit_for(one)} of {w.noun}"
    if qa.kind is QAKind.COUNT:
        return f"{amount} expected {w.event if one else plural(w.event)}"
    return f"{amount} {'point' if one else 'points'} of {w.noun}"


def price_text(x: float) -> str:
    """A price with three significant digits and no exponent: 4.2, 0.0123, 1250."""
    if x == 0:
        return "0"
    digits = max(0, 2 - int(math.floor(math.log10(abs(x)))))
    return number_text(rounded(x, digits))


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
        text = f"{lead} {_join(parts)}; with these priorities the route you chose {be} {mine}."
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
        return f"{amount}{w.unit_for(_is_one(amount))}"
    return _quantity(qa, amount, wd)


def _difference(qa: QA, d: float, wd: Wording) -> str:
    """A plan's value minus the chosen one's, as said: "3 seconds less travel time", "0.6 more
    expected collisions", "the same intrusiveness" (when it rounds to 0)."""
    w = Words.of(qa, wd)
    amount = format_value(qa, abs(d), wd)
    if Decimal(amount) == 0:
        return f"as many expected {plural(w.event)}" if qa.kind is QAKind.COUNT else f"the same {w.noun}"
    one = _is_one(amount)
    if qa.kind is QAKind.STANDARD and w.unit:
        return f"{amount}{w.unit_for(one)} {'less' if d < 0 else 'more'} {w.noun}"
    if qa.kind is QAKind.COUNT:
        return f"{amount} {'fewer' if d < 0 else 'more'} expected {w.event if one else plural(w.event)}"
    return f"{amount} {'fewer' if d < 0 else 'more'} {'point' if one else 'points'} of {w.noun}"


def _differences(qas: Sequence[QA], plan: Any, chosen: Any, wd: Wording) -> str:
    """How ``plan`` differs from ``chosen`` in every QA, the changes first."""
    parts = [(qa, plan.qa[qa.name] - chosen.qa[qa.name]) for qa in qas]
    said = [_difference(qa, d, wd) for qa, d in parts]
    same = [t for t in said if t.startswith(("the same", "as many"))]
    return _join([t for t in said if t not in same] + same)


def _figures(qas: Sequence[QA], plan: Any, wd: Wording) -> str:
    """"603 seconds of travel time, 6.2 expected collisions and 98 points of intrusiveness"."""
    return _join([_quantity(qa, format_value(qa, plan.qa[qa.name], wd), wd) for qa in qas])


def _impossible_text(qas: Sequence[QA], correction: Correction, blocker: str, rivals: Sequence[str] | None,
                     nearest: str | None, tolerance: float, wd: Wording) -> str:
    chosen = correction.plan
    found = tuple(getattr(correction, "rivals", ()) or ())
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
        strengths = [_paper_noun(by[q], wd) for q in getattr(correction, "strengths", ())]
        who = told[0] if len(told) == 1 else f"one of two others: {told[0]}, or {told[1]}"
        if strengths:
            text = (f"No priorities make the route you chose my plan: any priorities that make you prefer its "
                    f"lower {_join(strengths)} also prefer {who}.")
        else:
            text = f"No priorities make the route you chose my plan: whatever my priorities, I would prefer {who}."
    elif correction.blocker is not None and getattr(correction, "tied", False):
        text = (f"No priorities make the route you chose my only plan: at best it ties with {blocker}, "
                "which I would take instead.")
    elif correction.blocker is not None:
        text = (f"No priorities make the route you chose my plan: even where it comes closest, {blocker} "
                "is cheaper.")
    else:
        text = ("No priorities make the route you chose my only plan: at best it ties with another plan, "
                "which I might take instead.")
    near = getattr(correction, "nearest", None)
    near_w = getattr(correction, "nearest_weights", None)
    if near is not None and near_w is not None:
        ref = {q.name: q for q in qas}[correction.reference]
        parts = _price_changes(qas, correction.previous, near_w, ref, tolerance, wd)
        how = f" if I treat {_join(parts)}" if parts else ""
        same = [i for i, r in enumerate(found) if r.qa == near.qa and r.cost == near.cost]
        if near.qa == chosen.qa and not found:  # the planner takes it where it ties
            text += (f" If I treat {_join(parts)}, it is one of my best plans and the one I would take."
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
    return f"With these priorities my earlier {which} {_join(list(changed))} would change."


# --- for other sentence builders (explain.questions) ----------------------------------------

def paper_changes(facts: ExplanationFacts, amounts: Mapping[str, float], plan: PlanFacts,
                  wording: Wording = PLAIN, subject: str = "the robot") -> str:
    """The paper style's list of changes: "the expected travel time by 17 seconds and ..."."""
    return _paper_changes(facts, amounts, plan, wording, subject)


def paper_nouns(facts: ExplanationFacts, names: Iterable[str], wording: Wording = PLAIN) -> list[str]:
    """The paper style's nouns of ``names``, in QA order: "expected travel time"."""
    return _paper_nouns(facts, names, wording)


def join_words(items: Sequence[str]) -> str:
    """Plain English lists: "a", "a and b", "a, b and c"."""
    return _join(items)
