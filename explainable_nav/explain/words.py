"""The words and numbers of one QA: its definition first, then the domain's :class:`Wording`
(the words and number formats a QA definition leaves out), then its kind.

No domain lives here: the navigation domain's wording is
:data:`explainable_nav.navigation.wording.NAV_WORDING`.

>>> from explainable_nav.core.model import QA
>>> t = QA("travel_time", "standard", unit="second")
>>> format_value(t, 165.5, Wording({"travel_time": NumberFormat(decimals=0)})), Words.of(t).unit_for(False)
('166', ' seconds')
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Mapping

from explainable_nav.core.model import QA, QAKind
from explainable_nav.explain.english import plural
from explainable_nav.explain.number_format import DEFAULT_FORMAT, NumberFormat, number_text, rounded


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
    # How a change in the world is told when a re-plan is explained: a template per change kind
    # (see explainable_nav.explain.change_words.CHANGE_TEMPLATES), and the words for a changed
    # element's values.
    changes: Mapping[str, str] = field(default_factory=dict)
    change_values: Mapping[str, str] = field(default_factory=dict)

    def with_formats(self, formats: Mapping[str, NumberFormat] | None) -> "Wording":
        """This wording with ``formats`` overriding its own, per QA name."""
        return dataclasses.replace(self, formats={**self.formats, **formats}) if formats else self


PLAIN = Wording()


def format_of(qa: QA, wording: Wording = PLAIN) -> NumberFormat:
    return wording.formats.get(qa.name, DEFAULT_FORMAT)


def format_value(qa: QA, x: float, wording: Wording = PLAIN) -> str:
    """A QA value as the text states it: ``format_value(travel_time, 165.5, NAV_WORDING) == "166"``."""
    return number_text(rounded(x, format_of(qa, wording).decimals))


def format_event(qa: QA, x: float, wording: Wording = PLAIN) -> str:
    return number_text(rounded(x, format_of(qa, wording).event_decimals))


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
