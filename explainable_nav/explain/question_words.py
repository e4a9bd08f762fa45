"""The words of an answer to "why not through X / avoiding Y / along this route?" (paper style).

>>> from explainable_nav.core.model import QA
>>> from explainable_nav.explain.facts import ExplanationFacts, PlanFacts
>>> qas = (QA("travel_time", "standard", unit="second"), QA("collision", "count", event="collision"))
>>> f = ExplanationFacts("total", qas, PlanFacts({"travel_time": 50.0, "collision": 0.4}))
>>> asked = {"gerund": "going through the lab", "third": "goes through the lab", "base": "go through the lab"}.get
>>> print(question_text(f, "answered", asked, PlanFacts({"travel_time": 46.0, "collision": 1.0}),
...                     {"travel_time": 4.0}, {"collision": 0.6}))
Going through the lab would reduce the expected travel time by 4 seconds. However, it would increase the expected number of collisions by 0.6. I decided not to do that because the decrease in the expected travel time is not worth the increase in the expected number of collisions.
"""

from __future__ import annotations

from typing import Callable, Mapping

from explainable_nav.explain.english import join_words
from explainable_nav.explain.facts import ExplanationFacts, PlanFacts
from explainable_nav.explain.paper import changes, nouns
from explainable_nav.explain.words import PLAIN, Wording


def question_text(facts: ExplanationFacts, status: str, asked: Callable[[str], str], plan: PlanFacts | None = None,
                  gains: Mapping[str, float] | None = None, losses: Mapping[str, float] | None = None,
                  reason: str = "", wording: Wording = PLAIN, subject: str = "the robot") -> str:
    """What the robot says. ``facts``: the explanation's facts (its solution is the plan);
    ``status``: ``answered`` / ``already`` / ``impossible``; ``asked(form)``: the question as a
    phrase in the ``gerund`` ("going through the lab"), ``third`` ("goes through the lab") or
    ``base`` ("go through the lab") form; ``plan`` with ``gains`` / ``losses``: the cheapest plan
    that does it."""
    going = asked("gerund")
    going = going[:1].upper() + going[1:]
    if status == "already":
        return f"My plan already {asked('third')}" + (f" ({facts.solution.policy})." if facts.solution.policy else ".")
    if status == "impossible":
        return f"I cannot {asked('base')}" + (f": {reason}." if reason else ": no plan does that.")
    assert plan is not None
    gains, losses = dict(gains or {}), dict(losses or {})
    ref = f" ({plan.policy})" if plan.policy else ""
    if not gains and not losses:
        return (f"{going}{ref} would be as good as my plan in every respect; I chose mine because it costs no "
                "more under my priorities.")
    if not gains:
        return (f"{going}{ref} would not improve anything: it would increase "
                f"{changes(facts, losses, plan, wording, subject)}.")
    first = f"{going}{ref} would reduce {changes(facts, gains, plan, wording, subject)}."
    if not losses:
        return f"{first} It would not make anything else worse, but it would not lower the overall cost of my plan."
    gain_nouns = join_words([f"the decrease in the {n}" for n in nouns(facts, gains, wording)])
    loss_nouns = join_words([f"the increase in the {n}" for n in nouns(facts, losses, wording)])
    verb = "is" if len(gains) == 1 else "are"
    return (f"{first} However, it would increase {changes(facts, losses, plan, wording, subject)}. "
            f"I decided not to do that because {gain_nouns} {verb} not worth {loss_nouns}.")
