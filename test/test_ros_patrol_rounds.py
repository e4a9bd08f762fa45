"""The ROS shell's planning (no rclpy needed) on a patrol past the clocked model's size: solved on
the round graph, the same plan and values as the navigation layer's, "why not" per round, and a
preference check refused in words rather than answered from per-move averages."""

from __future__ import annotations

import pytest

from explainable_nav.core.model import ModelError
from explainable_nav.navigation.builder import build
from explainable_nav.navigation.explanation import explain
from explainable_nav.ros.planning import Planning
from test_nav_rounds import grid_map


def test_planning_solves_a_large_patrol_on_the_round_graph_and_answers_why_not_per_round() -> None:
    nav = grid_map(40, 40, seed=2)
    wps = ("c0_0", "c39_0", "c20_20")
    planning = Planning()
    solved = planning.solve_patrol(nav, wps)
    assert solved.problem.rounds is not None
    ref = build(nav, planning.patrol_mission(wps), planning.constants, patrol_model="rounds")
    want = ref.values(explain(ref).contrast.solution)[0]
    assert solved.problem.values(solved.contrast.solution)[0] == pytest.approx(want, rel=1e-9)
    amount = 0.02 * want["travel_time"]
    contrast, res = planning.why_not(solved, "travel_time", amount)
    assert res.plan is not None and [a.improves for a in contrast.alternatives] == ["travel_time"]
    assert "travel_time" in contrast.alternatives[0].gains
    got = solved.problem.values(res.plan)[0]
    assert got["travel_time"] <= want["travel_time"] - amount + 1e-9
    with pytest.raises(ModelError, match="check_preference"):
        planning.check_preference(solved, planning.settings.profile())
