"""Conformance with the original implementation's stored study: values, alternatives, scores.

Every explanation folder of ``../shared/xplanning`` (each agent's of the 48 study questions,
and ``examples/``) is its own test case. The expectations are read from the stored files at
test time; nothing of them is copied here.
"""

from __future__ import annotations

import functools
import hashlib
import itertools
from pathlib import Path

import pytest

from explainable_nav.core.policy import evaluate
from explainable_nav.navigation.builder import NavProblem, build
from explainable_nav.navigation.formats import load_map
from explainable_nav.navigation.mission import load_mission
from explainable_nav.navigation.policy_io import load_original_policy
from explainable_nav.navigation.profiles import QA_NAMES
from nav_helpers import (TIE_MISSIONS, explanation_file, explanation_folders, folder_id, load_json, needs_shared, our_rounded,
                         stored_values, study_questions)

pytestmark = needs_shared

FOLDERS = explanation_folders()
QUESTIONS = study_questions()


@functools.lru_cache(maxsize=None)
def _problem(mission_path: str) -> NavProblem:
    m = load_mission(mission_path)
    return build(load_map(m.map_path), m)


def problem_of(mission: Path) -> NavProblem:
    return _problem(str(mission))


def robot_mission(folder: Path) -> Path:
    return folder / load_json(explanation_file(folder))["Mission"]


def stored_entries(folder: Path) -> dict[str, dict]:
    """Policy file name -> its stored formatted values."""
    d = load_json(explanation_file(folder))
    return {k: v for k, v in d.items() if k.endswith(".json") and k != "Mission"}


def _key(qa: dict, events: dict) -> tuple:
    return tuple(qa[q] for q in QA_NAMES) + tuple(sorted(events.items()))


# --- the builder, checked on its own: stored policies evaluate to their stored values ----------
@pytest.mark.parametrize("folder", FOLDERS, ids=folder_id)
def test_stored_policies_evaluate_to_stored_values(folder: Path) -> None:
    p = problem_of(robot_mission(folder))
    for name, entry in stored_entries(folder).items():
        ev = evaluate(p.mdp, load_original_policy(p.mdp, folder / name))
        assert our_rounded(ev.qa, ev.events) == stored_values(entry), name


@pytest.mark.parametrize("question", QUESTIONS, ids=lambda q: q.name)
def test_stored_agent_policies_evaluate_to_stored_values(question: Path) -> None:
    n = question.name.replace("question-", "")
    p = problem_of(question / f"{n}.json")
    for vals in sorted(question.glob("agentPolicyValues*.json")):
        k = vals.stem.replace("agentPolicyValues", "")
        # an agent's QA values do not depend on whose profile the MDP carries
        ev = evaluate(p.mdp, load_original_policy(p.mdp, question / f"agentPolicy{k}.json"))
        assert our_rounded(ev.qa, ev.events) == stored_values(load_json(vals)), vals.name


# --- the solver: our optimal plan has the stored solution's values ------------------------------
@pytest.mark.parametrize("folder", FOLDERS, ids=folder_id)
def test_solution_values_equal_stored(folder: Path) -> None:
    from explainable_nav.core.solve import optimal_plan

    p = problem_of(robot_mission(folder))
    plan = optimal_plan(p.mdp)
    assert our_rounded(plan.qa, plan.events) == stored_values(stored_entries(folder)["solnPolicy.json"])


# --- alternatives: the stored set for at least one exploration order -----------------------------
@functools.lru_cache(maxsize=None)
def _alternative_sets(mission_path: str, digest: str) -> dict[tuple[str, ...], frozenset]:
    """Our alternative set per exploration order.

    The alternative found for a QA does not depend on the order; only the skipping does
    ("a QA an earlier alternative improves is not explored again"). So: one constrained
    problem per QA (``find_alternatives`` with that QA alone), the skipping applied per order,
    and ``find_alternatives`` itself run for the profile's order, which must agree.
    """
    from explainable_nav.core.alternatives import find_alternatives
    from explainable_nav.core.solve import optimal_plan

    p = _problem(mission_path)
    solution = optimal_plan(p.mdp)
    own = {q: find_alternatives(p.mdp, p.settings((q,)), solution=solution).alternatives for q in QA_NAMES}

    def key(a) -> tuple:
        return _key(*our_rounded(a.plan.qa, a.plan.events))

    out = {}
    for order in itertools.permutations(QA_NAMES):
        found: list = []
        for q in order:
            if not any(q in a.gains for a in found):
                found.extend(own[q])
        out[order] = frozenset(key(a) for a in found)
    full = find_alternatives(p.mdp, p.settings(), solution=solution)
    assert frozenset(key(a) for a in full.alternatives) == out[p.order], "find_alternatives disagrees with its rule"
    return out


def alternative_sets(mission: Path) -> dict[tuple[str, ...], frozenset]:
    return _alternative_sets(str(mission), hashlib.sha1(mission.read_bytes()).hexdigest())


def stored_alternative_set(folder: Path) -> frozenset:
    return frozenset(_key(*stored_values(v)) for k, v in stored_entries(folder).items() if k.startswith("alt"))


@pytest.mark.parametrize("folder", FOLDERS, ids=folder_id)
def test_alternatives_equal_stored_for_some_order(folder: Path) -> None:
    mission = robot_mission(folder)
    ours = alternative_sets(mission)
    stored = stored_alternative_set(folder)
    matching = [o for o, s in ours.items() if s == stored]
    if mission.stem in TIE_MISSIONS:
        # documented difference: no order reproduces the stored set; in some order we find
        # exactly the stored alternatives plus the one the original's float tie skipped.
        assert not matching, f"{mission.stem}: expected the documented difference, got the stored set"
        extra = [o for o, s in ours.items() if stored < s and len(s - stored) == 1]
        assert extra, f"{mission.stem}: no order gives the stored set plus one; ours: {ours}, stored: {stored}"
    else:
        assert matching, f"no exploration order gives the stored alternatives {sorted(stored)}; ours: {ours}"


# --- check-preference: answer keys and score cards ----------------------------------------------
def _question_parts(question: Path):
    n = question.name.replace("question-", "")
    user_mission = question / f"{n}.json"
    agents = sorted(question.glob("explanation-agent*"), key=lambda p: int(p.name.split("agent")[1]))
    return user_mission, agents


@pytest.mark.parametrize("question", QUESTIONS, ids=lambda q: q.name)
def test_check_preference_reproduces_answer_key_and_score_card_from_stored_policies(question: Path) -> None:
    from explainable_nav.navigation.preference import check_preference

    user_mission, agents = _question_parts(question)
    user = problem_of(user_mission)
    key, card = load_json(question / "answerKey.json"), load_json(question / "scoreCard.json")
    best = load_original_policy(user.mdp, question / "solnPolicy.json")
    for agent in agents:
        k = agent.name.replace("explanation-agent", "")
        robot = problem_of(robot_mission(agent))
        res = check_preference(robot, user.mission.profile,
                               robot_policy=load_original_policy(robot.mdp, question / f"agentPolicy{k}.json"),
                               best_policy=best)
        assert res.score == pytest.approx(card[f"agentPolicy{k}"], abs=1e-9), agent.name
        assert ("yes" if res.aligned else "no") == key[f"agentPolicy{k}"], agent.name


@pytest.mark.parametrize("question", QUESTIONS, ids=lambda q: q.name)
def test_check_preference_reproduces_answer_key_and_score_card_by_solving(question: Path) -> None:
    from explainable_nav.navigation.preference import check_preference

    user_mission, agents = _question_parts(question)
    user = problem_of(user_mission)
    key, card = load_json(question / "answerKey.json"), load_json(question / "scoreCard.json")
    for agent in agents:
        k = agent.name.replace("explanation-agent", "")
        res = check_preference(problem_of(robot_mission(agent)), user.mission.profile)
        assert res.score == pytest.approx(card[f"agentPolicy{k}"], abs=1e-9), agent.name
        assert ("yes" if res.aligned else "no") == key[f"agentPolicy{k}"], agent.name


STUDY_FOLDERS = [f for f in FOLDERS if f.name.startswith("explanation-agent")]


@pytest.mark.parametrize("folder", STUDY_FOLDERS, ids=folder_id)
def test_explanation_score_card_from_stored_policies(folder: Path) -> None:
    """The folder's score card: its solution and alternatives under the participant's profile."""
    from explainable_nav.navigation.preference import check_preference

    user_mission, _ = _question_parts(folder.parent)
    user = problem_of(user_mission)
    robot = problem_of(robot_mission(folder))
    best = load_original_policy(user.mdp, folder.parent / "solnPolicy.json")
    for name, score in load_json(folder / "scoreCard.json").items():
        res = check_preference(robot, user.mission.profile,
                               robot_policy=load_original_policy(robot.mdp, folder / f"{name}.json"), best_policy=best)
        assert res.score == pytest.approx(score, abs=1e-9), name


@pytest.mark.parametrize("folder", STUDY_FOLDERS, ids=folder_id)
def test_explanation_score_card_by_solving(folder: Path) -> None:
    """Our own solution and alternatives score like the stored ones they match (by stored values)."""
    from explainable_nav.core.alternatives import find_alternatives
    from explainable_nav.navigation.preference import check_preference

    user_mission, _ = _question_parts(folder.parent)
    user = problem_of(user_mission)
    mission = robot_mission(folder)
    robot = problem_of(mission)
    card = load_json(folder / "scoreCard.json")
    entries = stored_entries(folder)
    stored_by_key = {_key(*stored_values(v)): k.removesuffix(".json") for k, v in entries.items()}
    sets = alternative_sets(mission)
    order = next((o for o, s in sets.items() if s == stored_alternative_set(folder)), None) or \
        next(o for o, s in sets.items() if stored_alternative_set(folder) <= s)
    c = find_alternatives(robot.mdp, robot.settings(order))
    plans = [("solnPolicy", c.solution)] + [(None, a.plan) for a in c.alternatives]
    checked = 0
    for name, plan in plans:
        name = name or stored_by_key.get(_key(*our_rounded(plan.qa, plan.events)))
        if name is None:
            continue  # the alternative the original's float tie skipped (missions 22, 23, 25)
        res = check_preference(robot, user.mission.profile, robot_policy=plan.policy)
        assert res.score == pytest.approx(card[name], abs=1e-9), name
        checked += 1
    assert checked == len(card)


# --- policy files: ours write what the original wrote -------------------------------------------
def _entries(data: dict) -> set:
    return {(e["state"]["rLoc"], float(e["state"]["rSpeed"]), e["action"]["type"], str(e["action"]["params"][0]))
            for e in data["policy"]}


@pytest.mark.parametrize("folder", FOLDERS[::7], ids=folder_id)
def test_policy_json_round_trips_like_the_stored_files(folder: Path) -> None:
    from explainable_nav.navigation.policy_io import policy_to_original

    p = problem_of(robot_mission(folder))
    for name in stored_entries(folder):
        stored = load_json(folder / name)
        pol = load_original_policy(p.mdp, folder / name)
        # the same entries: reachable non-goal states only
        assert _entries(policy_to_original(p.mdp, pol)) == _entries(stored), name
