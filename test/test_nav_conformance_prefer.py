"""Study check of inverse planning: from each misaligned robot of the study, choosing the aligned
robot's plan (agent 0, optimal for the participant) yields weights under which it is the robot's
plan. Reads ../shared/xplanning/study (skipped with the reason when absent)."""

from __future__ import annotations

from pathlib import Path

import pytest

from explainable_nav.core.inverse.infer import infer_weights
from explainable_nav.core.solve import optimal_plan
from explainable_nav.navigation.builder import build
from explainable_nav.navigation.formats import load_map
from explainable_nav.navigation.mission import load_mission
from explainable_nav.navigation.policy_io import load_original_policy
from nav_helpers import explanation_file, load_json, needs_shared, study_questions

pytestmark = needs_shared


def misaligned_agents(question: Path) -> list[Path]:
    key = load_json(question / "answerKey.json")
    return [a for a in sorted(question.glob("explanation-agent*"))
            if a.name != "explanation-agent0" and key[f"agentPolicy{a.name.split('agent')[1]}"] == "no"]


@pytest.mark.parametrize("question", study_questions(), ids=lambda q: q.name)
def test_choosing_the_aligned_plan_gives_weights_that_make_it_the_robots_plan(question: Path) -> None:
    agents = misaligned_agents(question)
    assert agents, "every study question has misaligned robots"
    for agent in agents:
        mission = load_mission(agent / load_json(explanation_file(agent))["Mission"])
        robot = build(load_map(mission.map_path), mission)
        aligned = load_original_policy(robot.mdp, question / "agentPolicy0.json")
        assert not optimal_plan(robot.mdp).policy.same_as(robot.mdp, aligned), agent.name
        corr = infer_weights(robot.mdp, aligned)
        assert corr.status == "changed", (agent.name, corr.detail)
        assert corr.reference == "travel_time"
        assert corr.weights["travel_time"] == robot.mdp.qa("travel_time").weight
        assert corr.planner_agrees, agent.name
        assert optimal_plan(robot.mdp, corr.weights).policy.same_as(robot.mdp, aligned), agent.name
