"""The verbaliser on hand-built contrasts: one test per template branch, exact sentences.

The contrasts are built from :class:`Evaluation` values chosen here (no solver), so each
test states the numbers it feeds in and the words it expects back.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from explainable_nav.core.model import QA, build_mdp
from explainable_nav.core.policy import Evaluation, Policy, evaluate
from explainable_nav.core.results import (Alternative, AlternativeSettings, Contrast, Plan, SkipReason,
                                          Skipped)
from explainable_nav.explain.facts import AlternativeFacts, ExplanationFacts, PlanFacts
from explainable_nav.explain.number_format import NumberFormat, rounded
from explainable_nav.explain.paper import objective, value
from explainable_nav.explain.verbalize import verbalize
from explainable_nav.explain.words import format_value
from explainable_nav.navigation.wording import NAV_WORDING

LEVELS = (("non-intrusive", 0.0), ("somewhat-intrusive", 1.0), ("very-intrusive", 3.0))
QAS = (QA("travel_time", "standard", unit="second"), QA("collision", "count", event="collision"),
       QA("intrusiveness", "nonstandard", levels=LEVELS))


def _mdp():
    """A two-state MDP carrying the navigation QAs: all a Contrast needs from it."""
    return build_mdp("total", {"s": 1.0}, QAS, goals=["g"], transitions=[("s", "go", {"g": 1.0}, {})])


def _plan(t: float, c: float, non: float, some: float, very: float) -> Plan:
    events = {"intrusiveness": {"non-intrusive": non, "somewhat-intrusive": some, "very-intrusive": very}}
    ev = Evaluation(qa={"travel_time": t, "collision": c, "intrusiveness": some + 3 * very},
                    events=events, cost=0.0, occupation=np.ones(2))
    return Plan(Policy(np.zeros(2, dtype=np.int64)), ev)


def _alt(improves: str, plan: Plan) -> Alternative:
    # gains / losses are left empty on purpose: the facts recompute them from the values.
    return Alternative(improves=improves, plan=plan, threshold=0.0, gains={}, losses={})


def _contrast(solution, alternatives=(), skipped=(), **settings) -> Contrast:
    return Contrast(_mdp(), solution, tuple(alternatives), tuple(skipped), AlternativeSettings(**settings))


def _text(contrast: Contrast, style: str = "paper", **kw) -> list[str]:
    return verbalize(ExplanationFacts.from_contrast(contrast, **kw), style, wording=NAV_WORDING).split("\n\n")


SOLUTION = _plan(166.4, 0.0, 8, 1, 3)


def test_no_tradeoff_when_every_qa_is_already_best():
    c = _contrast(SOLUTION, skipped=[Skipped(q, SkipReason.ALREADY_BEST) for q in ("travel_time", "collision",
                                                                                    "intrusiveness")])
    assert _text(c) == [
        "I'm planning to follow this policy. The expected travel time is 166 seconds; the expected number of "
        "collisions is 0; and the robot is expected to be non-intrusive at 8 locations, somewhat intrusive at "
        "1 location and very intrusive at 3 locations (an intrusiveness penalty of 10). It already has the "
        "lowest possible expected travel time, expected number of collisions and expected intrusiveness "
        "penalty, so there is no tradeoff to explain."]


def test_one_alternative_and_the_qas_already_best():
    alt = _plan(149.2, 0.2, 8, 1, 3)
    c = _contrast(SOLUTION, [_alt("travel_time", alt)],
                  [Skipped("collision", SkipReason.ALREADY_BEST), Skipped("intrusiveness", SkipReason.ALREADY_BEST)])
    assert _text(c) == [
        "I'm planning to follow this policy. The expected travel time is 166 seconds; the expected number of "
        "collisions is 0; and the robot is expected to be non-intrusive at 8 locations, somewhat intrusive at "
        "1 location and very intrusive at 3 locations (an intrusiveness penalty of 10). It already has the "
        "lowest possible expected number of collisions and expected intrusiveness penalty.",
        "I could reduce the expected travel time by 17 seconds by following another policy instead. However, "
        "this would increase the expected number of collisions by 0.2. I decided not to do that because the "
        "decrease in the expected travel time is not worth the increase in the expected number of collisions."]


def test_several_alternatives_with_several_gains_and_losses():
    sol = _plan(125.0, 0.6, 7, 5, 0)
    a1 = _plan(133.0, 0.4, 7, 5, 0)
    a2 = _plan(120.0, 0.4, 6, 5, 1)  # two gains, one loss with level counts
    a3 = _plan(140.0, 0.8, 8, 4, 0)  # one gain in intrusiveness, two losses
    c = _contrast(sol, [_alt("collision", a1), _alt("travel_time", a2), _alt("intrusiveness", a3)])
    routes = {id(a1): "route A", id(a2): "route B", id(a3): "route C"}
    paragraphs = _text(c, describe=lambda p: routes.get(id(p), "route S"))
    assert paragraphs == [
        "I'm planning to follow this policy (route S). The expected travel time is 125 seconds; the expected "
        "number of collisions is 0.6; and the robot is expected to be non-intrusive at 7 locations and "
        "somewhat intrusive at 5 locations (an intrusiveness penalty of 5).",
        "I could reduce the expected number of collisions by 0.2 by following another policy (route A) instead. "
        "However, this would increase the expected travel time by 8 seconds. I decided not to do that because "
        "the decrease in the expected number of collisions is not worth the increase in the expected travel time.",
        "I could reduce the expected travel time by 5 seconds and the expected number of collisions by 0.2 by "
        "following another policy (route B) instead. However, this would increase the expected intrusiveness "
        "penalty by 3 (the robot would be non-intrusive at 6 locations, somewhat intrusive at 5 locations and "
        "very intrusive at 1 location). I decided not to do that because the decrease in the expected travel "
        "time and the decrease in the expected number of collisions are not worth the increase in the expected "
        "intrusiveness penalty.",
        "I could reduce the expected intrusiveness penalty by 1 (the robot would be non-intrusive at 8 locations "
        "and somewhat intrusive at 4 locations) by following another policy (route C) instead. However, this "
        "would increase the expected travel time by 15 seconds and the expected number of collisions by 0.2. "
        "I decided not to do that because the decrease in the expected intrusiveness penalty is not worth the "
        "increase in the expected travel time and the increase in the expected number of collisions."]


def test_infeasible_qa_says_no_policy_reaches_the_threshold():
    # theta = 0.99 x 166.4 = 164.736: stated rounded down, so "164 or less" stays true.
    c = _contrast(SOLUTION, skipped=[Skipped("travel_time", SkipReason.INFEASIBLE),
                                     Skipped("collision", SkipReason.ALREADY_BEST),
                                     Skipped("intrusiveness", SkipReason.ALREADY_BEST)])
    first = _text(c)[0]
    assert first.endswith(
        "It already has the lowest possible expected number of collisions and expected intrusiveness penalty. "
        "No other policy could bring the expected travel time down to 164 seconds or less. "
        "So there is no tradeoff to explain.")


def test_time_limit_says_the_search_stopped_and_claims_no_lack_of_tradeoff():
    alt = _plan(149.2, 0.2, 8, 1, 3)
    c = _contrast(SOLUTION, [_alt("travel_time", alt)],
                  [Skipped("collision", SkipReason.ALREADY_BEST), Skipped("intrusiveness", SkipReason.TIME_LIMIT)],
                  time_limit=2.5)
    first = _text(c)[0]
    assert first.endswith(
        "It already has the lowest possible expected number of collisions. I could not finish my search for a "
        "policy with a lower expected intrusiveness penalty within the time limit of 2.5 seconds.")
    no_alt = _contrast(SOLUTION, skipped=[Skipped("travel_time", SkipReason.TIME_LIMIT),
                                          Skipped("collision", SkipReason.ALREADY_BEST),
                                          Skipped("intrusiveness", SkipReason.ALREADY_BEST)])
    assert "no tradeoff" not in _text(no_alt)[0]


def test_patrol_on_a_real_average_cost_mdp_against_a_hand_computation():
    # A two-stop patrol a -> b -> a. At a the robot can go carefully (10 s, no collision risk) or
    # fast (6 s, 0.4 expected collisions); b -> a takes 14 s. Arrivals: b semi-private, a public.
    mdp = build_mdp("average", {"a": 1.0}, QAS, transitions=[
        ("a", "careful", {"b": 1.0}, {"travel_time": 10.0, "intrusiveness": {"somewhat-intrusive": 1.0}}),
        ("a", "fast", {"b": 1.0}, {"travel_time": 6.0, "collision": 0.4,
                                   "intrusiveness": {"somewhat-intrusive": 1.0}}),
        ("b", "back", {"a": 1.0}, {"travel_time": 14.0, "intrusiveness": {"non-intrusive": 1.0}})])
    plans = {}
    for name, first in (("careful", "careful"), ("fast", "fast")):
        policy = Policy.from_actions(mdp, {"a": first, "b": "back"})
        plans[name] = Plan(policy, evaluate(mdp, policy))
    # By hand: each state is visited half the time, so the averages per step are half a round's.
    assert plans["careful"].qa["travel_time"] == pytest.approx((10 + 14) / 2)
    assert plans["fast"].qa["collision"] == pytest.approx(0.4 / 2)
    assert plans["careful"].events["intrusiveness"]["somewhat-intrusive"] == pytest.approx(1 / 2)
    c = Contrast(mdp, plans["careful"], (_alt("travel_time", plans["fast"]),),
                 (Skipped("collision", SkipReason.ALREADY_BEST), Skipped("intrusiveness", SkipReason.ALREADY_BEST)),
                 AlternativeSettings())

    def per_round(plan: Plan):  # a round is 2 steps
        return ({k: 2 * v for k, v in plan.qa.items()},
                {q: {lv: 2 * n for lv, n in d.items()} for q, d in plan.events.items()})

    assert _text(c, values=per_round, per="patrol round") == [
        "I'm planning to follow this policy. Per patrol round, the expected travel time is 24 seconds; the "
        "expected number of collisions is 0; and the robot is expected to be non-intrusive at 1 location and "
        "somewhat intrusive at 1 location (an intrusiveness penalty of 1). It already has the lowest possible "
        "expected number of collisions and expected intrusiveness penalty.",
        "I could reduce the expected travel time by 4 seconds per patrol round by following another policy "
        "instead. However, this would increase the expected number of collisions by 0.4 per patrol round. "
        "I decided not to do that because the decrease in the expected travel time is not worth the increase "
        "in the expected number of collisions."]


def test_differences_are_rounded_after_subtracting():
    # Both round to 10 s, yet the difference 0.8 s is stated as 1 second; 0.24 s as "less than".
    sol, alt = _plan(10.4, 0.0, 1, 0, 0), _plan(9.6, 0.2, 1, 0, 0)
    text = _text(_contrast(sol, [_alt("travel_time", alt)]))[1]
    assert text.startswith("I could reduce the expected travel time by 1 second by following")
    tiny = _text(_contrast(sol, [_alt("travel_time", _plan(10.16, 0.2, 1, 0, 0))]))[1]
    assert tiny.startswith("I could reduce the expected travel time by less than 0.5 seconds by following")


def test_half_up_rounding_not_bankers():
    t, c, i = QAS
    assert [format_value(t, x, NAV_WORDING) for x in (0.5, 1.5, 2.5, 165.5)] == ["1", "2", "3", "166"]
    assert [format_value(c, x, NAV_WORDING) for x in (0.25, 0.35, 1.0, 0.6000000000000001)] == ["0.3", "0.4", "1", "0.6"]
    assert str(rounded(2.675, 2)) == "2.68"  # round(2.675, 2) gives 2.67
    generic = QA("energy", "standard", unit="joule")
    assert format_value(generic, 1.23456) == "1.23"  # a QA not in the table: up to 2 decimals
    assert verbalize(ExplanationFacts("total", (generic,), PlanFacts({"energy": 1.0}))).startswith(
        "I'm planning to follow this policy. The expected energy is 1 joule.")
    fmt = {"energy": NumberFormat(decimals=3)}
    assert "1.235 joules" in verbalize(ExplanationFacts("total", (generic,), PlanFacts({"energy": 1.2345})),
                                       formats=fmt)


def test_table_one_objective_and_value_per_qa_kind():
    t, c, i = QAS
    plan = PlanFacts({"travel_time": 600.0, "collision": 0.5, "intrusiveness": 2.0},
                     {"intrusiveness": {"non-intrusive": 5.0, "somewhat-intrusive": 2.0, "very-intrusive": 0.0}})
    assert [objective(q) for q in QAS] == ["minimize the expected travel time",
                                           "minimize the expected number of collisions",
                                           "minimize the expected intrusiveness penalty"]
    assert value(t, plan) == "the expected travel time is 600 seconds"
    assert value(c, plan) == "the expected number of collisions is 0.5"
    assert value(i, plan, NAV_WORDING) == ("the robot is expected to be non-intrusive at 5 locations and somewhat "
                                           "intrusive at 2 locations (an intrusiveness penalty of 2)")
    minutes = QA("travel_time", "standard", unit="minute")
    assert value(minutes, PlanFacts({"travel_time": 10.0})) == "the expected travel time is 10 minutes"


def test_xplanning_style_keeps_the_original_quirks():
    sol = _plan(125.0, 0.6, 7, 5, 0)
    alt = _plan(133.0, 0.4, 7, 5, 0)
    c = _contrast(sol, [_alt("collision", alt)], [Skipped("intrusiveness", SkipReason.ALREADY_BEST)])
    assert _text(c, "xplanning", describe=lambda p: "/p/alt.json" if p is alt else "/p/soln.json") == [
        "I'm planning to follow this policy [/p/soln.json]. It is expected to take 125 seconds; have 0.6 "
        "expected collision; and have intrusiveness-penalty of 5: it will be non-intrusive at 7 locations "
        "(0-penalty), somewhat-intrusive at 5 locations (5-penalty), and very-intrusive at 0 location "
        "(0-penalty). It has the lowest expected travel time, and intrusiveness.",
        "Alternatively, following this policy [/p/alt.json] would reduce the expected collision by 0.2. "
        "However, I didn't choose that policy because it would increase the expected travel time by 8 seconds. "
        "The decrease in expected collision is not worth the increase in expected travel time."]
    # Without a reference the original's file names stand in; "lowest" lists every unimproved QA.
    none = _text(_contrast(_plan(10.0, 1.2, 1, 0, 0)), "xplanning")
    assert none == ["I'm planning to follow this policy [solnPolicy.json]. It is expected to take 10 seconds; "
                    "have 1.2 expected collisions; and have intrusiveness-penalty of 0: it will be non-intrusive "
                    "at 1 location (0-penalty), somewhat-intrusive at 0 location (0-penalty), and very-intrusive "
                    "at 0 location (0-penalty). It has the lowest expected travel time, collision, and "
                    "intrusiveness."]


def test_without_a_reason_no_best_value_is_claimed():
    # Hand-built facts with no skip record: the plan is not said to be the best possible.
    first = _text(_contrast(SOLUTION))[0]
    assert first.endswith("I did not find a policy with a lower expected travel time, expected number of "
                          "collisions and expected intrusiveness penalty.")
    assert "lowest possible" not in first and "no tradeoff" not in first


def test_a_generic_mdp_gets_words_from_its_qa_definitions():
    energy = QA("energy", "standard", unit="joule")
    spills = QA("spills", "count", event="spill")
    noise = QA("noise", "nonstandard", levels=(("quiet", 0.0), ("very-loud", 2.0)), unit="room")
    sol = PlanFacts({"energy": 12.345, "spills": 1.0, "noise": 4.0}, {"noise": {"quiet": 1.0, "very-loud": 2.0}})
    alt = PlanFacts({"energy": 10.0, "spills": 1.5, "noise": 2.0}, {"noise": {"quiet": 2.0, "very-loud": 1.0}})
    facts = ExplanationFacts("total", (energy, spills, noise), sol, (
        AlternativeFacts("energy", alt, {"energy": 2.345, "noise": 2.0}, {"spills": 0.5}),))
    assert verbalize(facts, subject="the rover").split("\n\n") == [
        "I'm planning to follow this policy. The expected energy is 12.35 joules; the expected number of spills "
        "is 1; and the rover is expected to be quiet at 1 room and very loud at 2 rooms (a noise penalty of 4). "
        "I did not find a policy with a lower expected number of spills.",
        "I could reduce the expected energy by 2.35 joules and the expected noise penalty by 2 (the rover would "
        "be quiet at 2 rooms and very loud at 1 room) by following another policy instead. However, this would "
        "increase the expected number of spills by 0.5. I decided not to do that because the decrease in the "
        "expected energy and the decrease in the expected noise penalty are not worth the increase in the "
        "expected number of spills."]


def test_unknown_style_is_a_clear_error():
    facts = ExplanationFacts.from_contrast(_contrast(SOLUTION))
    with pytest.raises(ValueError, match="style: 'fancy' is not one of paper, xplanning"):
        verbalize(facts, "fancy")


def test_facts_need_a_value_for_every_qa():
    with pytest.raises(ValueError, match=r"solution.qa: no value for collision, intrusiveness"):
        ExplanationFacts("total", QAS, PlanFacts({"travel_time": 1.0}))



@pytest.mark.parametrize("style", ["paper", "xplanning"])
def test_an_alternative_cut_short_by_its_time_limit_says_how_far_from_the_best_it_may_be(style):
    # Issue 14: an unproven alternative must not read as the best possible; a proven one reads as before.
    sol, alt = _plan(125.0, 0.6, 7, 5, 0), _plan(133.0, 0.4, 7, 5, 0)

    def text(**proof) -> str:
        a = dataclasses.replace(_alt("collision", alt), **proof)
        return "\n\n".join(_text(_contrast(sol, [a]), style))

    proven = text()
    assert "time limit" not in proven
    within = text(proven_optimal=False, gap=0.0291)
    note = " (I stopped searching at my time limit: this alternative is within 3 % of the best possible.)"
    assert within == proven + note
    assert text(proven_optimal=False, gap=None) == proven + note.replace("within 3 % of the best possible",
                                                                         "not proven optimal")


def test_a_why_not_below_a_qa_already_at_zero_says_it_has_none():
    """Asked to lower collisions by 0.5 when the plan has none (θ = 0 - 0.5 < 0): not "down to 0 or less"."""
    c = _contrast(SOLUTION, skipped=[Skipped("collision", SkipReason.INFEASIBLE)])
    facts = ExplanationFacts.from_contrast(c)
    facts = dataclasses.replace(facts, skipped=tuple(dataclasses.replace(s, threshold=-0.5) for s in facts.skipped))
    text = verbalize(facts, "paper", wording=NAV_WORDING)
    assert "It already has no expected collisions, so no other policy could have fewer." in text
    assert "or less" not in text
    # a plan with collisions, asked for fewer than any plan has: the bound is stated as before
    with_some = _contrast(_plan(166.4, 0.3, 8, 1, 3), skipped=[Skipped("collision", SkipReason.INFEASIBLE)])
    facts = ExplanationFacts.from_contrast(with_some)
    facts = dataclasses.replace(facts, skipped=tuple(dataclasses.replace(s, threshold=0.1) for s in facts.skipped))
    assert "down to 0.1 or less" in verbalize(facts, "paper", wording=NAV_WORDING)
