"""What the robot says after a correction (explain.verbalize, issue 12 block), on real inferences."""

from __future__ import annotations

from explainable_nav.core.inverse.infer import infer_weights, plans_that_change
from explainable_nav.core.model import QA, build_mdp
from explainable_nav.core.policy import Policy
from explainable_nav.core.solve import optimal_plan
from explainable_nav.explain.correction_words import correction_text, prices
from explainable_nav.explain.number_format import price_text

QAS = (QA("travel_time", "standard", unit="second"), QA("collision", "count"),
       QA("intrusiveness", "nonstandard", levels={"public": 0, "semi-private": 1, "private": 3}))


def routes(**w):
    qas = [QA(q.name, q.kind, weight=w.get(q.name, 1.0), unit=q.unit, levels=q.levels) for q in QAS]
    return build_mdp("total", {"s": 1.0}, qas, goals=["g"], transitions=[
        ("s", "hall", {"g": 1.0}, {"travel_time": 10.0, "intrusiveness": {"private": 1}}),
        ("s", "lobby", {"g": 1.0}, {"travel_time": 22.6}),
        ("s", "worse", {"g": 1.0}, {"travel_time": 30.0, "intrusiveness": {"private": 1}}),
    ])


def test_the_issue_sentence_from_a_real_inference():
    m = routes()
    corr = infer_weights(m, Policy.from_actions(m, {"s": "lobby"}))
    # the lobby costs 12.6 more seconds and saves 3 points: a point must be worth > 4.2 seconds
    assert correction_text(m.qas, corr) == (
        "From now on I will treat 1 point of intrusiveness as worth 4.2 seconds of travel time "
        "(it was 1 second); with these priorities the route you chose is my plan.")


def test_a_count_qa_is_priced_per_expected_event_and_lists_join():
    m = build_mdp("total", {"s": 1.0}, QAS, goals=["g"], transitions=[
        ("s", "fast", {"g": 1.0}, {"travel_time": 10.0, "collision": 1.0, "intrusiveness": {"private": 1}}),
        ("s", "safe", {"g": 1.0}, {"travel_time": 30.0})])
    corr = infer_weights(m, Policy.from_actions(m, {"s": "safe"}))
    text = correction_text(m.qas, corr)
    assert text.startswith("From now on I will treat ")
    assert "1 expected collision as worth" in text or "1 point of intrusiveness as worth" in text
    assert text.endswith("with these priorities the route you chose is my plan.")


def test_unchanged_impossible_and_the_earlier_plans_that_would_change():
    m = routes()
    same = infer_weights(m, optimal_plan(m).policy)
    assert correction_text(m.qas, same, changed=[]) == (
        "The route you chose is already my plan, so I keep my priorities. "
        "None of my earlier plans in this run would change.")
    bad = infer_weights(m, Policy.from_actions(m, {"s": "worse"}))
    assert correction_text(m.qas, bad, blocker="the route through the hall").startswith(
        "I cannot make the route you chose my plan by changing my priorities: the route through the hall, "
        "with 20 seconds less travel time, as many expected collisions and the same intrusiveness, "
        "is no worse in any respect")
    corr = infer_weights(m, Policy.from_actions(m, {"s": "lobby"}))
    history = [(m, optimal_plan(m).policy), (routes(intrusiveness=9.0), Policy.from_actions(m, {"s": "lobby"}))]
    changed = plans_that_change(history, corr.weights)
    assert changed == [0]
    assert correction_text(m.qas, corr, changed=[f"{i + 1}" for i in changed]).endswith(
        "With these priorities my earlier plan 1 would change.")


def test_prices_are_per_unit_of_the_reference_and_printed_with_three_digits():
    assert prices(QAS, {"travel_time": 2.0, "collision": 9.0, "intrusiveness": 1.0}, "travel_time") == {
        "collision": 4.5, "intrusiveness": 0.5}
    assert [price_text(x) for x in (4.2000042, 0.012345, 1250.4, 1.0, 0.0)] == ["4.2", "0.0123", "1250", "1", "0"]
