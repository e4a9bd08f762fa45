"""The words of a re-plan explanation (issue 11): hand-built facts with known numbers, and the
core's facts on the small floor of test_nav_change."""

from __future__ import annotations

import pytest

from explainable_nav.core.model import QA
from explainable_nav.explain.facts import ChangedElement, ChangeFacts
from explainable_nav.explain.change_words import change_phrase, verbalize_change
from explainable_nav.explain.words import PLAIN
from explainable_nav.navigation.builder import make_qas, resolve_profile
from explainable_nav.navigation.change import explain_change
from explainable_nav.navigation.domain import DomainConstants
from explainable_nav.navigation.map import Area, Density
from explainable_nav.navigation.wording import NAV_WORDING
from test_nav_change import floor, problem, profile

def say(facts, **kw) -> str:
    """The words with the navigation's wording, as the CLI and the explainer node say them."""
    return verbalize_change(facts, wording=NAV_WORDING, **kw)


QAS = make_qas(resolve_profile(profile(), floor(), DomainConstants()), DomainConstants())


def facts(before, after, new, changes=(), **kw) -> ChangeFacts:
    full = lambda d: None if d is None else {"travel_time": 0.0, "collision": 0.0, "intrusiveness": 0.0} | d  # noqa: E731
    return ChangeFacts("total", QAS, kw.pop("old_route", "h2 => h3 => h4"), kw.pop("new_route", "h2 => s1 => s2"),
                       tuple(changes), full(before), full(after), full(new), **kw)


def test_the_issues_example_sentence():
    f = facts({"travel_time": 20.0}, {"travel_time": 20.0, "collision": 0.4}, {"travel_time": 29.0},
              [ChangedElement("density", "h3-h4", "clear", "dense")])
    assert say(f) == (
        "I changed my route from (h2 => h3 => h4) to (h2 => s1 => s2): the corridor h3-h4 is now dense with "
        "obstacles, so keeping my old route would raise the expected number of collisions from 0 to 0.4. "
        "Compared with keeping it, the new route reduces the expected number of collisions by 0.4 but increases "
        "the expected travel time by 9 seconds.")


def test_nothing_is_said_when_the_plan_stays():
    f = facts({"travel_time": 20.0}, {"travel_time": 20.0}, {"travel_time": 20.0}, same_plan=True)
    assert say(f) == ""


def test_a_better_world_is_said_to_be_better():
    f = facts({"travel_time": 30.0, "collision": 0.2}, {"travel_time": 30.0}, {"travel_time": 25.0},
              [ChangedElement("density", "h3-h4", "sparse", "clear")])
    text = say(f)
    assert "so keeping my old route would lower the expected number of collisions from 0.2 to 0." in text
    assert text.endswith("The world improved: the new route is better than the one I announced on every count, "
                         "it reduces the expected travel time by 5 seconds and the expected number of collisions "
                         "by 0.2.")


def test_not_executable_says_why_and_compares_with_the_announced_route():
    f = facts({"travel_time": 20.0}, None, {"travel_time": 31.4}, [ChangedElement("corridor_removed", "h3-h4")],
              not_executable="the corridor h3-h4 is gone")
    assert say(f) == (
        "I changed my route from (h2 => h3 => h4) to (h2 => s1 => s2): the corridor h3-h4 is gone, so I can no "
        "longer follow my old route. Compared with the route I announced, the new route increases the expected "
        "travel time by 11 seconds.")
    g = facts({"travel_time": 20.0}, None, {"travel_time": 31.4}, not_executable="my old plan would never reach the goal")
    assert "so I can no longer follow my old route (my old plan would never reach the goal)" in say(g)


def test_prices_and_patrol_rounds():
    f = ChangeFacts("average", QAS, "a => b", "a -> b", (ChangedElement("price", "collision", "1", "100"),),
                    {"travel_time": 10.0, "collision": 0.2, "intrusiveness": 0.0},
                    {"travel_time": 10.0, "collision": 0.2, "intrusiveness": 0.0},
                    {"travel_time": 17.0, "collision": 0.0, "intrusiveness": 0.0}, per="patrol round")
    assert say(f) == (
        "I changed my route from (a => b) to (a -> b): the price of a collision went from 1 to 100, and my old "
        "route's expected values stay the same. Compared with keeping it, the new route reduces the expected "
        "number of collisions by 0.2 per patrol round but increases the expected travel time by 7 seconds per "
        "patrol round.")


@pytest.mark.parametrize("kind, element, before, after, words", [
    ("density", "a-b", "clear", "sparse", "the corridor a-b is now partly blocked by obstacles"),
    ("density", "a-b", "dense", "clear", "the corridor a-b is now clear"),
    ("length", "a-b", "5", "7.5", "the corridor a-b is now 7.5 m long instead of 5 m"),
    ("area", "lab", "public", "semi-private", "lab is now a semi-private area"),
    ("area", "lab", "public", "private", "lab is now a private area"),
    ("location_removed", "lab", "public", "", "lab is no longer free"),
    ("price", "travel_time", "1", "2.5", "the price of a second of travel time went from 1 to 2.5"),
    ("price", "intrusiveness", "11", "0", "the price of a point of intrusiveness penalty went from 11 to 0"),
])
def test_change_phrases(kind, element, before, after, words):
    assert change_phrase(ChangedElement(kind, element, before, after), QAS, NAV_WORDING) == words


def test_many_changes_are_counted_not_listed():
    many = [ChangedElement("density", f"l{i}-l{i + 1}", "clear", "dense") for i in range(6)]
    text = say(facts({}, {"collision": 2.4}, {"travel_time": 9.0}, many))
    assert "the corridor l2-l3 is now dense with obstacles and 3 other things changed on my old route" in text


def test_the_core_facts_say_the_right_corridor_and_numbers():
    old, new = problem(floor()), problem(floor({"h3-h4": Density.DENSE}))
    text = say(ChangeFacts.of(explain_change(old, new), new.mdp.qas))
    assert text.startswith("I changed my route from (h2 => h3 => h4) to (h2 => h3 -> h4): the corridor h3-h4 is "
                           "now dense with obstacles, so keeping my old route would raise the expected number of "
                           "collisions from 0 to 0.4.")
    assert text.endswith("increases the expected travel time by 7 seconds.")  # 5/0.35 - 5/0.7 = 7.14 s
    moved = explain_change(old, problem(floor({"h3-h4": Density.DENSE}, area={"h4": Area.PUBLIC}), start="h3"))
    words = say(ChangeFacts.of(moved, new.mdp.qas))
    assert "I am now at h3 instead of h2" in words and "Compared with following my old plan from here" in words


def test_facts_refuse_missing_values():
    with pytest.raises(ValueError, match="new: no value for collision"):
        ChangeFacts("total", QAS, "", "", (), {q.name: 0.0 for q in QAS}, None,
                    {"travel_time": 1.0, "intrusiveness": 0.0}, not_executable="gone")
    with pytest.raises(ValueError, match="not_executable"):
        ChangeFacts("total", QAS, "", "", (), {q.name: 0.0 for q in QAS}, None, {q.name: 0.0 for q in QAS})
    with pytest.raises(ValueError, match="style"):
        say(facts({}, {}, {"travel_time": 1.0}), style="haiku")


def test_a_run_of_corridors_with_the_same_change_is_told_as_one():
    run = [ChangedElement("density", f"({i}, 0)-({i + 1}, 0)", "clear", "dense", (f"({i}, 0)", f"({i + 1}, 0)"))
           for i in (2, 3, 4)]
    other = ChangedElement("density", "(7, 0)-(8, 0)", "clear", "sparse", ("(7, 0)", "(8, 0)"))
    text = say(facts({}, {"collision": 1.2}, {"travel_time": 4.0}, run + [other]))
    assert ("the corridors from (2, 0) to (5, 0) are now dense with obstacles, and the corridor (7, 0)-(8, 0) is now "
            "partly blocked by obstacles, so") in text


def test_without_a_domain_wording_the_words_are_plain():
    f = facts({"travel_time": 20.0}, {"travel_time": 20.0, "collision": 0.4}, {"travel_time": 29.0},
              [ChangedElement("density", "h3-h4", "clear", "dense")])
    assert verbalize_change(f, wording=PLAIN).startswith(
        "I changed my route from (h2 => h3 => h4) to (h2 => s1 => s2): h3-h4 changed from clear to dense, so keeping "
        "my old route would raise the expected number of collisions from 0 to 0.4.")


def test_a_robot_off_its_announced_route_says_so_not_instead_of_its_old_start():
    old = problem(floor())  # h2 => h3 => h4
    off = explain_change(old, problem(floor(), start="s1"))
    for style in ("paper", "xplanning"):  # the xplanning style has no change sentence of its own
        assert say(ChangeFacts.of(off, QAS), style=style) == (
            "I changed my route from (h2 => h3 => h4) to (s1 => s2 => h4): I am now at s1, off the route I "
            "announced. Compared with following my old plan from here, the new route is as good on every count.")
    # a start further along the announced route keeps the old words
    moved = explain_change(old, problem(floor({"h3-h4": Density.DENSE}), start="h3"))
    assert not ChangeFacts.of(moved, QAS).off_route
    assert "I am now at h3 instead of h2" in say(ChangeFacts.of(moved, QAS))
