"""The planner's problem without ROS (ros/planning.py): parameter checks, snapping, solving, queries."""

from __future__ import annotations

import math

import pytest

from explainable_nav.core.model import ModelError
from explainable_nav.errors import OptionError, PreferenceError
from explainable_nav.core.results import SolveStatus
from explainable_nav.navigation.map import Area, Corridor, Density, Location, NavMap
from explainable_nav.navigation.profiles import CostProfile, PriceProfile
from explainable_nav.ros.planning import (Planning, Settings, Snapper, Superseded, check_settings, default_prices,
                                          roadmap_params, start_param, user_profile)

PRICES = {"travel_time": 1.0, "collision": 100.0, "intrusiveness": 11.0}


def two_ways() -> NavMap:
    """a -> b directly along a dense 7 m corridor, or a -> c -> b, 10 m, clear, through a private room."""
    return NavMap.build([Location("a", 0, 0), Location("b", 7, 0), Location("c", 3.5, 3, Area.PRIVATE)],
                        [Corridor("a", "b", 7.0, Density.DENSE), Corridor("a", "c", 5.0), Corridor("c", "b", 5.0)])


def test_settings_are_checked_and_name_the_parameter():
    s = check_settings(PRICES, "collision, travel_time, intrusiveness", 5)
    assert s.order == ("collision", "travel_time", "intrusiveness") and s.time_limit == 5.0
    assert s.profile().order == s.order
    with pytest.raises(ModelError, match=r"cost\.collision: -1"):
        check_settings({**PRICES, "collision": -1.0}, "", 5)
    with pytest.raises(ModelError, match=r"cost\.travel_time: nan"):
        check_settings({**PRICES, "travel_time": math.nan}, "", 5)
    with pytest.raises(ModelError, match="every price is 0"):
        check_settings(dict.fromkeys(PRICES, 0.0), "", 5)
    with pytest.raises(ModelError, match=r"alternatives\.order"):
        check_settings(PRICES, "travel_time,speed", 5)
    with pytest.raises(ModelError, match=r"alternatives\.time_limit"):
        check_settings(PRICES, "", 0)


def test_prices_from_profiles():
    prices = PriceProfile.from_mapping({"travel_time": {"cost": 2, "per": 1}, "collision": {"cost": 10, "per": 0.1},
                                        "intrusiveness": 11})
    assert default_prices(prices) == pytest.approx({"travel_time": 2.0, "collision": 100.0, "intrusiveness": 11.0})
    assert default_prices(prices.to_cost_profile({"travel_time": 20.0, "collision": 1.0, "intrusiveness": 3.0})) \
        == pytest.approx({"travel_time": 2.0, "collision": 100.0, "intrusiveness": 11.0})
    with pytest.raises(ModelError, match="max-step-value"):
        default_prices(user_profile(["travel_time", "collision", "intrusiveness"], [1.0, 1.0, 1.0]))


def test_user_profile_from_a_check_preference_request():
    p = user_profile(["travelTime", "collision", "intrusiveness"], [3.0, 2.0, 1.0])
    assert isinstance(p, CostProfile) and p.order == ("travel_time", "collision", "intrusiveness")
    assert [o.k for o in p.objectives] == [3.0, 2.0, 1.0]
    with pytest.raises(PreferenceError, match="2 qa_names but 1 weights"):
        user_profile(["travel_time", "collision"], [1.0])
    with pytest.raises(PreferenceError, match="either profile_file or"):
        user_profile(["travel_time"], [1.0], "p.yaml")
    with pytest.raises(PreferenceError, match="must be a finite number >= 0"):
        user_profile(["travel_time", "collision", "intrusiveness"], [1.0, -2.0, 1.0])


def test_start_and_roadmap_parameters():
    assert start_param("") is None and start_param(" lobby ") == "lobby"
    assert start_param("1.5, -2") == (1.5, -2.0)
    values = {"roadmap.spacing": 0.5, "roadmap.occupied_threshold": 50, "roadmap.diagonal": False,
              "roadmap.area_kinds": ["public", "private"], "roadmap.area_values": [0, 90],
              "roadmap.density_kinds": ["clear"], "roadmap.density_values": [0]}
    rp = roadmap_params(values)
    assert rp.spacing == 0.5 and rp.area_values == {"public": 0, "private": 90} and not rp.diagonal
    with pytest.raises(OptionError, match=r"roadmap\.area_values: 1 values for 2 kinds"):
        roadmap_params({**values, "roadmap.area_values": [0]})


def test_snap_to_nearest_location_within_tolerance():
    s = Snapper(two_ways())
    assert s.snap(6.7, 0.3, 0.5) == "b"
    with pytest.raises(ModelError, match=r"goal_pose: \(20.00, 0.00\) is 13.00 m from the nearest location 'b'"):
        s.snap(20.0, 0.0, 1.5)
    with pytest.raises(ModelError, match="initialpose: position .* is not finite"):
        s.snap(math.nan, 0.0, 1.5, "initialpose")


def test_endpoints_of_a_goal_request():
    """The planner node and the replay --replan hook resolve a request's start and goal alike."""
    s = Snapper(two_ways())
    assert s.endpoints("a", (6.7, 0.3), 0.5) == ("a", "b")
    assert s.endpoints([0.2, 0.1], [6.7, 0.3], 0.5) == ("a", "b")  # as a recorded request's JSON has them
    with pytest.raises(ModelError, match="no start: send /initialpose"):
        s.endpoints(None, (6.7, 0.3), 0.5)
    with pytest.raises(ModelError, match="start: unknown location 'zz'"):
        s.endpoints("zz", (6.7, 0.3), 0.5)


def test_solve_reports_progress_can_be_superseded_and_answers_queries():
    p = Planning(settings=Settings(prices=PRICES))
    seen = []
    solved = p.solve(two_ways(), "a", "b", plan_id=4, progress=lambda f, t: seen.append(f))
    assert seen == sorted(seen) and seen[-1] == 1.0 and solved.plan_id == 4
    sol = solved.contrast.solution.qa
    assert sol["travel_time"] == pytest.approx(20.0) and sol["collision"] == 0.0  # half speed, the dense way
    with pytest.raises(Superseded):
        p.solve(two_ways(), "a", "b", cancelled=lambda: True)
    with pytest.raises(ModelError, match="the robot's start"):
        p.solve(two_ways(), "a", "a")
    contrast, fast = p.why_not(solved, "travel_time", 5.0)
    assert [a.improves for a in contrast.alternatives] == ["travel_time"]
    assert contrast.alternatives[0].threshold == pytest.approx(sol["travel_time"] - 5.0)
    assert fast.status is SolveStatus.OPTIMAL and fast.plan.qa["travel_time"] <= 15.0 + 1e-9
    contrast, none = p.why_not(solved, "collision", 0.5)
    assert none.status is SolveStatus.INFEASIBLE and contrast.alternatives == ()
    assert [(s.qa, s.reason.value, s.threshold) for s in contrast.skipped] == [("collision", "infeasible", -0.5)]
    with pytest.raises(OptionError, match="unknown QA 'speed'"):
        p.why_not(solved, "speed", 1.0)
    with pytest.raises(OptionError, match="why_not_amount"):
        p.why_not(solved, "travel_time", -1.0)
    only_time = p.check_preference(solved, user_profile(["travel_time", "collision", "intrusiveness"], [1.0, 0, 0]))
    assert not only_time.aligned and only_time.best.qa["travel_time"] == pytest.approx(10.0)
