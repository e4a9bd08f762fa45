"""The explanation of a plan in words, in one of two styles (the entry point; the sentences live in
the module of their job).

- ``paper`` (default, :mod:`~explainable_nav.explain.paper`): the template of Sukkerd et al.
  (2020), with units, plurals and lists in plain English.
- ``xplanning`` (:mod:`~explainable_nav.explain.xplanning`): the original implementation's
  sentences word for word, quirks included, so our texts can be compared with its stored ones.

The other sentences: a plan's caption (:mod:`~explainable_nav.explain.captions`), why the plan
changed (:mod:`~explainable_nav.explain.change_words`), a correction of the robot's priorities
(:mod:`~explainable_nav.explain.correction_words`), a why-not answer
(:mod:`~explainable_nav.explain.question_words`). The numbers they state are typed facts
(:mod:`~explainable_nav.explain.facts`); how numbers are written is in
:mod:`~explainable_nav.explain.number_format`, a QA's words in :mod:`~explainable_nav.explain.words`.

No domain lives here: a domain passes its number formats and the words its QA definitions
leave out as a :class:`~explainable_nav.explain.words.Wording` (the navigation domain's:
:mod:`explainable_nav.navigation.wording`).

Numbers are rounded half-up per QA (the domain's ``Wording``, else
:data:`~explainable_nav.explain.number_format.DEFAULT_FORMAT`), and a difference is rounded after
subtracting the unrounded values, like the original.

>>> from explainable_nav.core.model import QA
>>> from explainable_nav.core.results import SkipReason
>>> from explainable_nav.explain.facts import ExplanationFacts, PlanFacts, SkippedFacts
>>> from explainable_nav.explain.number_format import NumberFormat
>>> from explainable_nav.explain.words import Wording
>>> t = QA("travel_time", "standard", unit="second")
>>> best = (SkippedFacts("travel_time", SkipReason.ALREADY_BEST),)
>>> whole_seconds = Wording({"travel_time": NumberFormat(decimals=0)})
>>> print(verbalize(ExplanationFacts("total", (t,), PlanFacts({"travel_time": 9.5}), skipped=best),
...                 wording=whole_seconds))
I'm planning to follow this policy. The expected travel time is 10 seconds. It already has the lowest possible expected travel time, so there is no tradeoff to explain.
"""

from __future__ import annotations

from typing import Mapping

from explainable_nav.errors import OptionError
from explainable_nav.explain.facts import ExplanationFacts
from explainable_nav.explain.number_format import NumberFormat
from explainable_nav.explain.paper import alternative_text, solution_text
from explainable_nav.explain.words import PLAIN, Wording
from explainable_nav.explain.xplanning import xplanning_text

STYLES = ("paper", "xplanning")


def verbalize(facts: ExplanationFacts, style: str = "paper", *, wording: Wording = PLAIN,
              formats: Mapping[str, NumberFormat] | None = None, subject: str = "the robot") -> str:
    """The explanation of ``facts`` in ``style`` ("paper" or "xplanning"); paragraphs are
    separated by a blank line: the plan first, then one per alternative.

    ``wording``: the domain's number formats and words (:class:`~explainable_nav.explain.words.Wording`);
    ``formats`` overrides its number formats per QA name; ``subject`` is who the level phrases talk
    about ("the robot is expected to be non-intrusive at ...").
    """
    wd = wording.with_formats(formats)
    if style == "xplanning":
        return xplanning_text(facts, wd)
    if style != "paper":
        raise OptionError(f"style: '{style}' is not one of {', '.join(STYLES)}")
    paragraphs = [solution_text(facts, wd, subject)]
    paragraphs += [alternative_text(facts, a, wd, subject) for a in facts.alternatives]
    return "\n\n".join(paragraphs)
