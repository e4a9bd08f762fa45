"""The ``xplanning`` style against every explanation the original system stored.

For each ``*_explanation.json`` under ``../shared/xplanning`` (examples/ and every
study/*/explanation-agent*/), our text must equal the stored one with policy paths reduced
to file names, comparing the alternative paragraphs as a set and every list of QAs inside a
sentence as a set: the original listed QAs in hash-set order, which varies between texts
(the stored data has both "reduce ... travel time ..., and reduce ... collision" and the
reverse, and "lowest expected collision, and intrusiveness" and the reverse).

Two sources of the unrounded numbers, both our own navigation pipeline:

- the stored policy files evaluated exactly on our MDP (checks the wording and rounding);
- the engine's own solution and alternatives (``find_alternatives``) for some exploration
  order (checks the whole explanation, end to end).
"""

from __future__ import annotations

import functools
import itertools
import json
import re
from pathlib import Path

import pytest

from explainable_nav.core.policy import evaluate
from explainable_nav.core.results import Plan
from explainable_nav.core.alternatives import differences
from explainable_nav.explain.facts import AlternativeFacts, ExplanationFacts, PlanFacts
from explainable_nav.explain.verbalize import verbalize
from explainable_nav.explain.words import format_event, format_value
from explainable_nav.navigation.builder import build
from explainable_nav.navigation.mission import load_mission_and_map
from explainable_nav.navigation.policy_io import load_original_policy
from explainable_nav.navigation.wording import NAV_WORDING
from nav_helpers import TIE_MISSIONS, explanation_file, explanation_folders, folder_id, needs_shared


pytestmark = needs_shared
CASES = [explanation_file(f) for f in explanation_folders()]
IDS = [folder_id(f.parent) for f in CASES]
ORIGINAL_QA = {"travel_time": "travelTime", "collision": "collision", "intrusiveness": "intrusiveness"}


# --- comparing texts ----------------------------------------------------------------------

def _names_only(text: str) -> str:
    return re.sub(r"\[([^\]]*)\]", lambda m: f"[{m.group(1).rsplit('/', 1)[-1]}]", text)


def _items(text: str, head: str) -> frozenset[str]:
    """The clauses of a list whose items all start with ``head`` ("A, and B" / "A, B, and C")."""
    return frozenset(re.split(rf",(?: and)? (?={re.escape(head)})", text))


ALT = re.compile(r"Alternatively, following this policy (\[[^\]]*\]) would (.*?)\."
                 r"(?: However, I didn't choose that policy because it would (.*?)\. "
                 r"The decrease in (.*) (?:is|are) not worth (.*)\.)?$")


def canonical(text: str) -> tuple:
    """The text as comparable parts: the solution paragraph (its "lowest" list as a set)
    and the set of alternative paragraphs (their QA lists as sets)."""
    first, *alts = _names_only(text).split("\n\n")
    m = re.match(r"(.*?)(?: It has the lowest expected (.*)\.)?$", first)
    lowest = frozenset(re.split(r", (?:and )?", m.group(2))) if m.group(2) else frozenset()
    parsed = set()
    for p in alts:
        a = ALT.match(p)
        assert a, f"not an alternative paragraph: {p!r}"
        ref, gains, losses, dec, inc = a.groups()
        parsed.add((ref, _items(gains, "reduce the expected "),
                    _items(losses, "increase the expected ") if losses else None,
                    _items(f"the decrease in {dec}", "the decrease in ") if dec else None,
                    _items(inc, "the increase in ") if inc else None))
    return m.group(1), lowest, frozenset(parsed), len(alts)


def test_canonical_form_sees_order_only_where_the_original_had_none():
    a = ("I'm planning to follow this policy [/x/s.json]. It is expected to take 1 second. "
         "It has the lowest expected collision, and intrusiveness.\n\n"
         "Alternatively, following this policy [/y/a.json] would reduce the expected travel time by 2 seconds, "
         "and reduce the expected collision by 0.2. However, I didn't choose that policy because it would "
         "increase the expected intrusiveness by 1: it would be non-intrusive at 1 location (0-penalty), "
         "somewhat-intrusive at 1 location (1-penalty), and very-intrusive at 0 location (0-penalty). "
         "The decrease in expected travel time, and the decrease in expected collision are not worth the "
         "increase in expected intrusiveness.")
    b = (a.replace("collision, and intrusiveness", "intrusiveness, and collision")
         .replace("reduce the expected travel time by 2 seconds, and reduce the expected collision by 0.2",
                  "reduce the expected collision by 0.2, and reduce the expected travel time by 2 seconds")
         .replace("/x/", "/z/"))
    assert canonical(a) == canonical(b)
    assert canonical(a) != canonical(a.replace("by 0.2", "by 0.4"))
    assert canonical(a) != canonical(a.replace("0 location (0", "0 locations (0"))
    assert canonical(a) != canonical(a.replace("[/y/a.json]", "[/y/b.json]"))


# --- building our side --------------------------------------------------------------------

@functools.lru_cache(maxsize=None)
def _problem(mission: Path):
    m, nav = load_mission_and_map(mission)
    return build(nav, m)


def _stored(case: Path) -> dict:
    return json.loads(case.read_text())


def _plan_facts(problem, plan: Plan, name: str) -> PlanFacts:
    qa, events = problem.values(plan)
    return PlanFacts(qa, events, policy=name)


def _stored_policy_plan(problem, path: Path) -> Plan:
    policy = load_original_policy(problem.mdp, path)
    return Plan(policy, evaluate(problem.mdp, policy))


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_xplanning_text_of_the_stored_policies(case: Path):
    """The stored solution and alternatives, evaluated on our MDP, verbalised: the stored text."""
    stored = _stored(case)
    problem = _problem(case.parent / stored["Mission"])
    names = ["solnPolicy.json"] + [p.rsplit("/", 1)[-1] for p in stored["Alternative Policies"]]
    plans = {n: _plan_facts(problem, _stored_policy_plan(problem, case.parent / n), n) for n in names}
    # The stored per-policy values are the original's rounding of each plan's values.
    for n, pf in plans.items():
        want = stored[n]
        for qa in problem.mdp.qas:
            got = format_value(qa, pf.qa[qa.name], NAV_WORDING)
            w = want[ORIGINAL_QA[qa.name]]
            assert got == (w["Value"] if isinstance(w, dict) else w), (n, qa.name)
        levels = want["intrusiveness"]["Event-based Values"]
        qa = problem.mdp.qa("intrusiveness")
        assert {lv: format_event(qa, c, NAV_WORDING) for lv, c in pf.events["intrusiveness"].items()} == levels, n
    sol = plans["solnPolicy.json"]
    alts = []
    for n in names[1:]:
        gains, losses = differences(sol.qa, plans[n].qa, problem.mdp.qa_names, 1e-6)
        alts.append(AlternativeFacts(min(gains, default=""), plans[n], gains, losses))
    facts = ExplanationFacts(problem.mdp.criterion, problem.mdp.qas, sol, tuple(alts))
    assert canonical(verbalize(facts, "xplanning", wording=NAV_WORDING)) == canonical(stored["Explanation"])


# --- end to end: the engine's own solution and alternatives --------------------------------



@functools.lru_cache(maxsize=None)
def _pipeline_text(mission_text: str, mission: Path, order: tuple[str, ...]) -> str:
    from explainable_nav.navigation.explanation import contrast_for

    problem = _problem(mission)
    contrast = contrast_for(problem, order)
    facts = ExplanationFacts.from_contrast(contrast, values=problem.values, per=problem.per)
    return verbalize(facts, "xplanning", wording=NAV_WORDING)


def _orders(problem) -> list[tuple[str, ...]]:
    first = tuple(problem.order)
    return [first] + [o for o in itertools.permutations(problem.mdp.qa_names) if o != first]


def _masked(text: str) -> tuple:
    return canonical(re.sub(r"\[[^\]]*\]", "[P]", text))


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_xplanning_text_end_to_end(case: Path):
    """Solve, find alternatives, verbalise: the stored text (policy paths masked) for some
    exploration order; in the tie missions, the stored paragraphs plus the one the tie hid."""
    stored = _stored(case)
    mission = case.parent / stored["Mission"]
    problem = _problem(mission)
    want = _masked(stored["Explanation"])
    tie = mission.stem in TIE_MISSIONS
    tried = []
    for order in _orders(problem):
        got = _masked(_pipeline_text(mission.read_text(), mission, order))
        if not tie and got == want:
            return
        if tie and got[0] == want[0] and got[3] == want[3] + 1 and want[2] < got[2]:
            return
        tried.append((order, got))
    pytest.fail(f"no exploration order reproduces the stored text{' (with the tie)' if tie else ''}:\n"
                f"stored: {want}\n" + "\n".join(f"{o}: {g}" for o, g in tried))
