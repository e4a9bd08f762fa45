"""Re-planning explained (issue 11), the core: the announced plan carried over to the new model and
evaluated there exactly, the map diff on its route, the price diff, and why a plan is not executable.

The small floor: a straight hallway h2 - h3 - h4 (5 m each) and a detour h2 - s1 - s2 - h4
(4 + 10 + 4 m). Prices: $1 per second, $100 per expected collision, $11 per penalty point.
The robot starts at half speed (0.35 m/s); collisions only happen at 0.7 m/s.
"""

from __future__ import annotations

import math

import networkx as nx
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from explainable_nav.core.policy import evaluate
from explainable_nav.navigation.builder import build
from explainable_nav.navigation.change import (ChangeKind, MapChange, NotExecutable, ReplanReason, carry_over,
                                               diff_maps, explain_change)
from explainable_nav.navigation.domain import DomainConstants
from explainable_nav.navigation.mission import Mission
from explainable_nav.navigation.map import Area, Corridor, Density, Location, NavMap
from explainable_nav.navigation.profiles import Price, PriceProfile

FAST, SLOW = 0.7, 0.35
PRICES = {"travel_time": 1.0, "collision": 100.0, "intrusiveness": 11.0}


def profile(**prices: float) -> PriceProfile:
    p = dict(PRICES, **prices)
    return PriceProfile({q: Price(v) for q, v in p.items()})


def floor(density: dict | None = None, area: dict | None = None, drop: tuple = (), drop_loc: str = "") -> NavMap:
    locs = {"h2": (0, 0), "h3": (5, 0), "h4": (10, 0), "s1": (0, -4), "s2": (10, -4)}
    cors = [("h2", "h3", 5.0), ("h3", "h4", 5.0), ("h2", "s1", 4.0), ("s1", "s2", 10.0), ("s2", "h4", 4.0)]
    density, area = density or {}, area or {}
    return NavMap.build([Location(i, x, y, area.get(i, Area.PUBLIC)) for i, (x, y) in locs.items() if i != drop_loc],
                        [Corridor(a, b, n, density.get(f"{a}-{b}", Density.CLEAR)) for a, b, n in cors
                         if f"{a}-{b}" not in drop and drop_loc not in (a, b)])


def problem(nav: NavMap, start: str = "h2", goal: str = "h4", **prices: float):
    return build(nav, Mission("goal", profile(**prices), start, goal))


def test_a_corridor_turning_dense_raises_the_old_routes_collisions_exactly():
    ch = explain_change(problem(floor()), problem(floor({"h3-h4": Density.DENSE})), reason=ReplanReason.MASK,
                        previous_plan_id=3, new_plan_id=4)
    assert (ch.previous_plan_id, ch.new_plan_id, ch.reason) == (3, 4, ReplanReason.MASK)
    assert ch.old_route == "h2 => h3 => h4"
    assert ch.changes == (MapChange(ChangeKind.DENSITY, "h3-h4", "clear", "dense", ("h3", "h4")),)
    assert ch.changes_elsewhere == 0 and not ch.not_executable and not ch.same_plan
    # announced: 10 m at full speed, nothing on the way
    assert ch.old_before["travel_time"] == pytest.approx(10 / FAST)
    assert ch.old_before["collision"] == 0.0
    # the same route in the new world: the dense corridor at full speed costs 0.4 expected collisions
    assert ch.old_after["travel_time"] == pytest.approx(10 / FAST)
    assert ch.old_after["collision"] == pytest.approx(0.4)
    # the new plan slows down on h3-h4 ($7.14 of time) instead of risking $40 of collisions
    assert ch.new_route == "h2 => h3 -> h4"
    assert ch.new["travel_time"] == pytest.approx(5 / FAST + 5 / SLOW)
    assert ch.new["collision"] == 0.0
    assert ch.changed_corridors == (("h3", "h4"),)


def test_a_removed_corridor_makes_the_old_plan_not_executable_and_says_which():
    ch = explain_change(problem(floor()), problem(floor(drop=("h3-h4",))))
    assert ch.old_after is None
    assert ch.not_executable == "the corridor h3-h4 is gone"
    assert ch.changes[0] == MapChange(ChangeKind.CORRIDOR_REMOVED, "h3-h4", "clear", "", ("h3", "h4"))
    assert ch.reason is ReplanReason.MAP
    assert ch.new_route == "h2 => s1 => s2 => h4"
    assert ch.new["travel_time"] == pytest.approx(18 / FAST)


def test_a_location_no_longer_free_is_named():
    ch = explain_change(problem(floor()), problem(floor(drop_loc="h3")))
    assert ch.not_executable == "h3 is no longer free"
    assert MapChange(ChangeKind.LOCATION_REMOVED, "h3", "public", "") in ch.changes
    assert ch.reason is ReplanReason.MAP


def test_an_area_turning_private_raises_the_old_routes_intrusiveness():
    ch = explain_change(problem(floor()), problem(floor(area={"h3": Area.PRIVATE})))
    assert ch.changes == (MapChange(ChangeKind.AREA, "h3", "public", "private"),)
    assert ch.old_after["intrusiveness"] == pytest.approx(3.0)  # one arrival at a very-intrusive place
    # $33 of intrusiveness against 11.4 s more on the detour
    assert ch.new_route == "h2 => s1 => s2 => h4"
    assert ch.new["intrusiveness"] == 0.0 and ch.new["travel_time"] == pytest.approx(18 / FAST)
    assert ch.reason is ReplanReason.MASK


def test_a_change_off_the_route_keeps_the_plan_and_is_counted_elsewhere():
    ch = explain_change(problem(floor()), problem(floor({"s1-s2": Density.DENSE})))
    assert ch.same_plan and ch.changes == () and ch.changes_elsewhere == 1
    assert ch.old_after == pytest.approx(ch.old_before)


def test_new_prices_keep_the_old_values_and_name_the_price():
    nav = floor({"h3-h4": Density.SPARSE})
    ch = explain_change(problem(nav, collision=1.0), problem(nav, collision=100.0), reason=ReplanReason.PRICES)
    assert ch.changes == (MapChange(ChangeKind.PRICE, "collision", "1", "100"),)
    assert ch.old_route == "h2 => h3 => h4" and ch.old_after["collision"] == pytest.approx(0.2)
    assert ch.old_after == pytest.approx(ch.old_before)  # the world is the same, only the prices moved
    assert ch.new["collision"] == 0.0


def test_a_new_start_on_the_old_policy_is_evaluated_from_there():
    ch = explain_change(problem(floor()), problem(floor({"h3-h4": Density.DENSE}), start="h3"))
    assert MapChange(ChangeKind.START, "h3", "h2", "h3") in ch.changes
    # from h3 the old policy speeds up and crosses the now dense corridor
    assert ch.old_after["travel_time"] == pytest.approx(5 / FAST)
    assert ch.old_after["collision"] == pytest.approx(0.4)


def test_carry_over_refuses_a_state_the_old_policy_never_planned_for():
    from explainable_nav.core.solve import optimal_plan

    old = problem(floor(drop=("h2-s1", "s1-s2")))  # s1 cut off: the old model has no state there
    new = problem(floor(), start="s1")

    plan = optimal_plan(old.mdp)
    with pytest.raises(NotExecutable, match="my old plan has no step from s1"):
        carry_over(old.mdp, plan.policy, new.mdp, old.nav, new.nav)


def test_diff_maps_lists_route_changes_in_travel_order():
    old, new = floor(), floor({"h2-h3": Density.SPARSE, "h3-h4": Density.DENSE}, area={"h4": Area.SEMI_PRIVATE})
    changes, elsewhere = diff_maps(old, new, [("h2", "h3", FAST), ("h3", "h4", FAST)])
    assert [(c.kind, c.element) for c in changes] == [(ChangeKind.DENSITY, "h2-h3"), (ChangeKind.DENSITY, "h3-h4"),
                                                      (ChangeKind.AREA, "h4")]
    assert elsewhere == 0


# --- property: the old plan's values in the new model are those of walking its route there -------------

DOMAIN = DomainConstants()


def walk(nav: NavMap, legs) -> dict[str, float]:
    """The QA values of a deterministic route walked by hand on ``nav``: no MDP, no linear algebra."""
    qa = {"travel_time": 0.0, "collision": 0.0, "intrusiveness": 0.0}
    for a, b, speed in legs:
        c = nav.corridor(a, b)
        qa["travel_time"] += c.length / speed
        if speed > DOMAIN.collision_above:
            qa["collision"] += DOMAIN.collision_probability[c.density]
        qa["intrusiveness"] += DOMAIN.levels[nav.location(b).area][1]
    return qa


@st.composite
def worlds(draw):
    n = draw(st.integers(3, 6))
    ids = [f"l{i}" for i in range(n)]
    g = nx.gnp_random_graph(n, 0.6, seed=draw(st.integers(0, 10**6)))
    edges = sorted(set(g.edges) | {(i, i + 1) for i in range(n - 1)})  # a path keeps it connected
    kinds = st.sampled_from(list(Density))
    areas = st.sampled_from(list(Area))
    lengths = [draw(st.floats(1.0, 20.0)) for _ in edges]

    def one_map():
        locs = [Location(ids[i], float(i), 0.0, draw(areas)) for i in range(n)]
        return NavMap.build(locs, [Corridor(ids[a], ids[b], length, draw(kinds))
                                   for (a, b), length in zip(edges, lengths)])
    prices = {q: draw(st.sampled_from([0.5, 1.0, 10.0, 100.0])) for q in PRICES}
    return one_map(), one_map(), ids[0], ids[-1], prices


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(worlds())
def test_the_old_plans_new_values_are_a_fresh_walk_of_its_route_in_the_new_world(world):
    old_nav, new_nav, start, goal, prices = world
    old, new = problem(old_nav, start, goal, **prices), problem(new_nav, start, goal, **prices)
    ch = explain_change(old, new)
    assert not ch.not_executable  # same corridors: always executable
    # fresh: walk the announced legs on the new map by hand
    expected = walk(new_nav, ch.old_legs)
    assert ch.old_after == pytest.approx(expected, abs=1e-9)
    assert ch.old_before == pytest.approx(walk(old_nav, ch.old_legs), abs=1e-9)
    # and a fresh evaluate of the carried-over policy in the new model agrees
    from explainable_nav.core.solve import optimal_plan
    carried = carry_over(old.mdp, optimal_plan(old.mdp).policy, new.mdp)
    assert evaluate(new.mdp, carried).qa == pytest.approx(expected, abs=1e-9)
    assert ch.same_plan == (ch.old_legs == ch.new_legs)
    if ch.same_plan:
        assert ch.new == pytest.approx(ch.old_after)
    # the new plan is optimal in the new world: keeping the old one never costs less there
    cost = lambda v: sum(prices[q] * v[q] for q in PRICES)  # noqa: E731
    assert cost(ch.new) <= cost(ch.old_after) + 1e-6 * (1 + cost(ch.old_after)) + 1e-3  # offsets: <= 1e-4 a step
    assert math.isfinite(cost(ch.new))


def test_a_patrol_round_is_carried_over_and_stated_per_round():
    nav = floor({"h3-h4": Density.SPARSE})
    mission = lambda collision: Mission("patrol", profile(collision=collision), "h2",  # noqa: E731
                                        waypoints=("h2", "h4"))
    old, new = build(nav, mission(1.0)), build(nav, mission(100.0))
    ch = explain_change(old, new)
    assert ch.reason is ReplanReason.PRICES and not ch.same_plan
    assert ch.old_after == pytest.approx(ch.old_before)  # the same world, per round
    # per round the old patrol crosses the sparse corridor at full speed there and back: 0.2 + 0.2
    assert ch.old_before["collision"] == pytest.approx(walk(nav, ch.old_legs)["collision"])
    assert ch.new["collision"] < ch.old_before["collision"]


# --- a robot pushed off its announced route (the planner's pose re-plan) ----------------------------

def _reachable_locations_by_hand(mdp, policy) -> set[str]:
    """Every location the policy can lead to, following every outcome of every step: a plain search."""
    todo = [int(s) for s in (mdp.initial > 0).nonzero()[0]]
    seen = set(todo)
    while todo:
        s = todo.pop()
        if mdp.goal[s]:
            continue
        for t in mdp.P[int(policy.rows[s])].indices:
            if int(t) not in seen:
                seen.add(int(t))
                todo.append(int(t))
    return {mdp.states[s].attrs["location"] for s in seen}


def test_the_route_is_every_location_reachable_under_the_policy_every_outcome_included():
    from explainable_nav.core.solve import optimal_plan
    from explainable_nav.navigation.change import route_locations
    from explainable_nav.navigation.domain import Bump

    bumpy = DomainConstants(bump=Bump(probability=0.3, seconds=5.0, density=Density.CLEAR))
    for domain in (DOMAIN, bumpy):
        p = build(floor(), Mission("goal", profile(), "h2", "h4"), domain)
        plan = optimal_plan(p.mdp)
        assert route_locations(p, plan) == _reachable_locations_by_hand(p.mdp, plan.policy) == {"h2", "h3", "h4"}


def _route(nav: NavMap | None = None, start: str = "h2", goal: str = "h4"):
    from explainable_nav.navigation.change import AnnouncedRoute

    return AnnouncedRoute.of(problem(nav or floor(), start, goal))


def test_a_pose_at_a_location_the_route_never_passes_is_off_it_anywhere_else_it_is_not():
    from explainable_nav.navigation.change import Whereabouts as W

    route = _route()  # h2 => h3 => h4
    assert route.locations == {"h2", "h3", "h4"} and route.goal == "h4"
    assert route.locate(0.1, -4.1, 0.25) == (W.OFF_ROUTE, "s1")
    assert route.locate(10.0, -3.8, 0.25) == (W.OFF_ROUTE, "s2")
    assert route.locate(5.1, 0.1, 0.25) == (W.ON_ROUTE, "h3")
    assert route.locate(0.0, 0.0, 0.25) == (W.ON_ROUTE, "h2")  # the start
    assert route.locate(9.9, 0.0, 0.25) == (W.AT_GOAL, "h4")
    assert route.locate(2.5, 0.2, 0.25) == (W.ON_ROUTE, None)  # driving h2-h3
    assert route.locate(5.0, -2.0, 0.25) == (W.IN_TRANSIT, None)  # between locations, off the corridors
    assert route.locate(0.0, -2.0, 0.25) == (W.IN_TRANSIT, None)  # on the corridor h2-s1 it does not drive
    assert route.locate(0.0, -3.7, 0.25) == (W.IN_TRANSIT, None)  # 0.3 m from s1: beyond the tolerance
    assert route.locate(0.0, -3.7, 0.5) == (W.OFF_ROUTE, "s1")
    assert route.locate(float("nan"), 0.0, 0.25) == (W.IN_TRANSIT, None)
    # from s1 the route is another one: s1 is on it, h3 is not
    assert _route(start="s1").locate(5.0, 0.0, 0.25) == (W.OFF_ROUTE, "h3")


def test_a_location_beside_a_corridor_the_route_drives_is_on_the_route():
    from explainable_nav.navigation.change import Whereabouts as W

    base = floor()
    nook = NavMap.build(list(base.locations) + [Location("nook", 7.5, 0.2)],
                        list(base.corridors) + [Corridor("nook", "s2", 5.0)])
    route = _route(nook)
    assert "nook" not in route.locations
    assert route.locate(7.5, 0.2, 0.25) == (W.ON_ROUTE, "nook")  # 0.2 m from h3-h4: the robot is on it
    assert route.locate(7.5, 0.2, 0.1) == (W.OFF_ROUTE, "nook")


def test_a_patrol_has_no_route_to_leave():
    from explainable_nav.navigation.change import AnnouncedRoute

    patrol = build(floor(), Mission("patrol", profile(), "h2", waypoints=("h2", "h4")))
    with pytest.raises(ValueError, match="a patrol has no route to leave; give a goal mission"):
        AnnouncedRoute.of(patrol)


def test_a_start_off_the_old_route_is_a_change_even_with_the_same_policy():
    from explainable_nav.navigation.change import starts_off

    old = problem(floor())
    off = explain_change(old, problem(floor(), start="s1"), reason=ReplanReason.POSE)
    assert off.off_route and not off.same_plan  # the old policy from s1 is the new one, but not the route told
    assert off.old_after == pytest.approx(off.new)
    assert MapChange(ChangeKind.START, "s1", "h2", "s1") in off.changes
    along = explain_change(old, problem(floor(), start="h3"), reason=ReplanReason.POSE)
    assert not along.off_route and along.same_plan  # further along the announced route: nothing to say
    assert starts_off([("h2", "h3", FAST)], [("s1", "s2", FAST)]) and not starts_off([("h2", "h3", FAST)],
                                                                                      [("h3", "h4", FAST)])
    assert not starts_off([], [("s1", "s2", FAST)])
