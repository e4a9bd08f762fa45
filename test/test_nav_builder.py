"""The navigation MDP on hand-checkable maps: the original's model, the bump variant, patrols."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from explainable_nav.core.model import Criterion, ModelError
from explainable_nav.core.policy import Policy, evaluate
from explainable_nav.navigation.builder import build, max_steps, per_round, rounds_per_step
from explainable_nav.navigation.domain import Bump, DomainConstants, find_config
from explainable_nav.navigation.mission import Mission, load_mission_and_map
from explainable_nav.navigation.map import Area, Corridor, Density, Location, MapError, NavMap
from explainable_nav.navigation.profiles import Price, PriceProfile

REPO = Path(__file__).resolve().parents[1]
STUDY_PRICES = PriceProfile({"travel_time": Price(1), "collision": Price(10, 0.1), "intrusiveness": Price(11)})


def line_map(density: Density = Density.SPARSE) -> NavMap:
    """a --7 m-- b --3.5 m-- g, with b semi-private and g private."""
    return NavMap.build([Location("a", 0, 0), Location("b", 7, 0, Area.SEMI_PRIVATE), Location("g", 10.5, 0, Area.PRIVATE)],
                        [Corridor("a", "b", 7.0, density), Corridor("b", "g", 3.5)])


def test_states_actions_and_qas_follow_the_original_model() -> None:
    p = build(line_map(), Mission("goal", STUDY_PRICES, "a", "g"))
    m = p.mdp
    assert m.criterion is Criterion.TOTAL
    assert {(s.attrs["location"], s.attrs["speed"]) for s in m.states} == {(x, v) for x in "abg" for v in (0.35, 0.7)}
    start = int(np.argmax(m.initial))
    assert m.states[start].attrs == {"location": "a", "speed": 0.35}  # start at half speed
    goals = {m.states[i].attrs["speed"] for i in np.flatnonzero(m.goal)}
    assert goals == {0.35, 0.7} and all(m.states[i].attrs["location"] == "g" for i in np.flatnonzero(m.goal))
    rows = {(m.states[m.sa_state[r]].name, m.actions[r].name): r for r in range(m.n_rows)}
    fast_ab = rows[("a@0.7", "moveTo(b)")]
    assert m.actions[fast_ab].attrs == {"type": "moveTo", "target": "b"}
    qa = dict(zip(m.qa_names, m.qa_values[fast_ab]))
    assert qa == pytest.approx({"travel_time": 10.0, "collision": 0.2, "intrusiveness": 1.0})
    slow_ab = rows[("a@0.35", "moveTo(b)")]
    assert dict(zip(m.qa_names, m.qa_values[slow_ab])) == pytest.approx(
        {"travel_time": 20.0, "collision": 0.0, "intrusiveness": 1.0})
    setspeed = rows[("a@0.35", "setSpeed(0.7)")]
    assert m.actions[setspeed].attrs == {"type": "setSpeed", "speed": 0.7}
    assert not m.qa_values[setspeed].any()  # QAs are charged on moveTo only
    assert np.allclose(m.offset, 1e-4)  # every action pays the per-step offset
    # hi(travel_time) = longest corridor / half speed; the profile's k = price x hi
    tt = m.qa("travel_time")
    assert tt.scale == pytest.approx(7.0 / 0.35) and tt.weight == pytest.approx(20.0)
    assert (m.qa("collision").scale, m.qa("collision").weight) == pytest.approx((1.0, 100.0))
    assert (m.qa("intrusiveness").scale, m.qa("intrusiveness").weight) == pytest.approx((3.0, 33.0))
    assert m.qa("intrusiveness").levels == (("non-intrusive", 0.0), ("somewhat-intrusive", 1.0), ("very-intrusive", 3.0))


def test_a_hand_evaluated_plan() -> None:
    """setSpeed(0.7) at a, both corridors at full speed: 10 s + 5 s, 0.2 collisions, b and g entered."""
    p = build(line_map(), Mission("goal", STUDY_PRICES, "a", "g"))
    pol = Policy.from_actions(p.mdp, {"a@0.35": "setSpeed(0.7)", "a@0.7": "moveTo(b)", "b@0.7": "moveTo(g)"})
    ev = evaluate(p.mdp, pol)
    assert ev.qa == pytest.approx({"travel_time": 15.0, "collision": 0.2, "intrusiveness": 4.0})
    assert ev.events["intrusiveness"] == pytest.approx({"non-intrusive": 0, "somewhat-intrusive": 1, "very-intrusive": 1})
    # cost = sum k v / hi + 3 actions x 1e-4 = $ (15 + 20 + 44) + 3e-4
    assert ev.cost == pytest.approx(15 + 0.2 * 100 + 4 * 11 + 3e-4)


def test_the_optimum_avoids_fast_sparse_corridors_when_collisions_are_expensive() -> None:
    from explainable_nav.core.solve import optimal_plan

    p = build(line_map(), Mission("goal", STUDY_PRICES, "a", "g"))
    plan = optimal_plan(p.mdp)
    # a-b slow (20 s, $0) beats fast (10 s + $20 of collisions); b-g is clear, so fast
    assert plan.qa == pytest.approx({"travel_time": 25.0, "collision": 0.0, "intrusiveness": 4.0})


def test_collisions_only_above_the_configured_speed() -> None:
    dom = DomainConstants().replace(collision_above=0.7, collision_probability={
        Density.CLEAR: 0.0, Density.SPARSE: 0.5, Density.DENSE: 0.9})
    p = build(line_map(), Mission("goal", STUDY_PRICES, "a", "g"), dom)
    assert p.mdp.qa_values[:, p.mdp.qa_index("collision")].max() == 0.0
    p2 = build(line_map(), Mission("goal", STUDY_PRICES, "a", "g"), dom.replace(collision_above=0.35))
    assert p2.mdp.qa_values[:, p2.mdp.qa_index("collision")].max() == pytest.approx(0.5)


def test_the_bump_variant_is_a_stochastic_row_with_an_extra_recover_step() -> None:
    dom = DomainConstants().replace(bump=Bump(probability=0.25, seconds=8.0, density=Density.SPARSE))
    p = build(line_map(), Mission("goal", STUDY_PRICES, "a", "g"), dom)
    m = p.mdp
    r = m.row_of("a@0.35", "moveTo(b)")
    nxt = {m.states[j].name: pr for j, pr in zip(m.P[r].indices, m.P[r].data)}
    assert nxt == pytest.approx({"b@0.35": 0.75, "b@0.35!bumped": 0.25})
    assert m.actions[m.row_of("b@0.35!bumped", "recover")].attrs["type"] == "recover"
    assert len(m.P[m.row_of("b@0.35", "moveTo(g)")].indices) == 1  # the clear corridor is not bumped
    pol = Policy.from_actions(m, {"a@0.35": "moveTo(b)", "b@0.35!bumped": "recover", "b@0.35": "moveTo(g)"})
    ev = evaluate(m, pol)
    # 20 s + 10 s, plus the bump's 8 s a quarter of the time
    assert ev.qa["travel_time"] == pytest.approx(30.0 + 0.25 * 8.0)
    assert ev.events["intrusiveness"]["somewhat-intrusive"] == pytest.approx(1.0)  # arrival counted once
    assert ev.cost - m.cost_of(ev.qa) == pytest.approx(1e-4 * (2 + 0.25))


def test_a_big_bump_changes_the_route() -> None:
    from explainable_nav.core.solve import optimal_plan

    nav = NavMap.build([Location("a", 0, 0), Location("c", 5, 5), Location("g", 10, 0)],
                       [Corridor("a", "g", 10.0, Density.DENSE), Corridor("a", "c", 12.0), Corridor("c", "g", 12.0)])
    mission = Mission("goal", STUDY_PRICES, "a", "g")
    plain = optimal_plan(build(nav, mission).mdp)
    assert plain.qa["travel_time"] == pytest.approx(10 / 0.35)  # the short dense corridor, slowly
    bumpy = build(nav, mission, DomainConstants().replace(bump=Bump(0.5, 30.0, Density.DENSE)))
    plan = optimal_plan(bumpy.mdp)
    assert plan.qa["travel_time"] == pytest.approx(24 / 0.7)  # around it, fast on clear corridors


def test_domain_yaml_loads_and_rejects_typos(tmp_path: Path) -> None:
    embedded = find_config("domain.yaml")
    assert embedded is not None and DomainConstants.load(embedded) == DomainConstants()
    p = tmp_path / "d.yaml"
    p.write_text("collision_probability: {dense: 0.9}\nbump: {probability: 0.1, seconds: 5}\n")
    d = DomainConstants.load(p)
    assert d.collision_probability[Density.DENSE] == 0.9 and d.collision_probability[Density.SPARSE] == 0.2
    assert d.bump == Bump(0.1, 5.0, Density.DENSE)
    p.write_text("colision_probability: {dense: 0.9}\n")
    with pytest.raises(MapError, match="unknown key 'colision_probability'.*did you mean 'collision_probability'"):
        DomainConstants.load(p)
    p.write_text("start_speed: 0.5\n")
    with pytest.raises(MapError, match="start_speed: 0.5 is not one of speeds"):
        DomainConstants.load(p)


# --- patrols --------------------------------------------------------------------------------------
def triangle(c_area: Area) -> NavMap:
    """a --10 m dense-- b, and a detour a -- c -- b over two clear sqrt(50) m corridors."""
    return NavMap.build([Location("a", 0, 0), Location("b", 10, 0, Area.SEMI_PRIVATE), Location("c", 5, 5, c_area)],
                        [Corridor("a", "b", 10.0, Density.DENSE), Corridor("a", "c", math.sqrt(50)),
                         Corridor("c", "b", math.sqrt(50))])


@pytest.mark.parametrize("c_area, per_round_hand", [
    # detour at full speed both ways: 4 corridors of sqrt(50) m at 0.7 m/s, no collision;
    # arrivals c, b, c, a: one somewhat-intrusive, three non-intrusive. Cost/round $40.4
    # beats the direct corridor slowly ($57.1) or fast (28.6 s + 0.8 collisions = $108.6).
    (Area.PUBLIC, {"travel_time": 4 * math.sqrt(50) / 0.7, "collision": 0.0, "intrusiveness": 1.0,
                   "non-intrusive": 3.0, "somewhat-intrusive": 1.0, "very-intrusive": 0.0}),
    # c private: two arrivals there cost $66 a round, so the direct corridor slowly wins:
    # 2 x 10 m / 0.35 m/s; arrivals b and a.
    (Area.PRIVATE, {"travel_time": 2 * 10 / 0.35, "collision": 0.0, "intrusiveness": 1.0,
                    "non-intrusive": 1.0, "somewhat-intrusive": 1.0, "very-intrusive": 0.0}),
])
def test_patrol_values_per_round_match_a_hand_computation(c_area: Area, per_round_hand: dict) -> None:
    from explainable_nav.core.solve import optimal_plan

    p = build(triangle(c_area), Mission("patrol", STUDY_PRICES, "a", waypoints=("a", "b")))
    assert p.mdp.criterion is Criterion.AVERAGE and p.per == "patrol round"
    plan = optimal_plan(p.mdp)
    qa, events = per_round(p.mdp, plan)
    L = 2 + 4  # default: the fewest moves of a round (a-b, b-a), plus 4
    assert rounds_per_step(p.mdp, plan) == pytest.approx(1 / L)
    got = {**qa, **events["intrusiveness"]}
    assert got == pytest.approx(per_round_hand)
    # per round = long-run average per step / rounds per step
    assert plan.qa["travel_time"] * L == pytest.approx(per_round_hand["travel_time"])


def test_patrol_states_carry_the_next_waypoint_and_every_state_can_act() -> None:
    p = build(triangle(Area.PUBLIC), Mission("patrol", STUDY_PRICES, "a", waypoints=("a", "b", "c"),
                                             max_steps_per_round=9))
    m = p.mdp
    assert all("next" in s.attrs and "clock" in s.attrs for s in m.states)
    assert {s.attrs["next"] for s in m.states} == {"a", "b", "c", None}  # None: waiting at the first waypoint
    assert (np.diff(m.sa_start) > 0).all()
    assert max(s.attrs["clock"] for s in m.states) == 8
    # each move picks its speed, so a round has exactly 9 steps whatever the speeds
    assert not any(a.attrs["type"] == "setSpeed" for a in m.actions)
    fast = m.row_of("a>b.1#0", "moveTo(b)@0.7")
    assert m.actions[fast].attrs == {"type": "moveTo", "target": "b", "speed": 0.7}
    assert m.offset[fast] == pytest.approx(1e-4)
    assert m.qa_values[fast, m.qa_index("collision")] == pytest.approx(0.4)
    assert m.qa_values[m.row_of("a>b.1#0", "moveTo(b)@0.35"), m.qa_index("collision")] == 0.0


def test_patrol_must_start_at_its_first_waypoint() -> None:
    with pytest.raises(ModelError, match="starts at its first waypoint 'a'"):
        build(triangle(Area.PUBLIC), Mission("patrol", STUDY_PRICES, "b", waypoints=("a", "b")))


def test_every_embedded_mission_builds() -> None:
    missions = sorted((REPO / "config" / "missions").glob("*.yaml"))
    assert len(missions) >= 4
    kinds = set()
    for f in missions:
        mission, nav = load_mission_and_map(f)
        p = build(nav, mission)
        kinds.add(mission.kind)
        assert 25 <= len(nav.ids) <= 40
        assert max_steps(nav, p.domain)["travel_time"] == pytest.approx(nav.longest_corridor() / 0.35)
    assert kinds == {"goal", "patrol"}


def test_plan_steps_are_in_path_order_and_policy_json_round_trips() -> None:
    from explainable_nav.navigation.policy_io import plan_steps, policy_from_original, policy_to_original

    p = build(line_map(), Mission("goal", STUDY_PRICES, "a", "g"))
    pol = Policy.from_actions(p.mdp, {"a@0.35": "setSpeed(0.7)", "a@0.7": "moveTo(b)", "b@0.7": "moveTo(g)",
                                      "b@0.35": "moveTo(a)"})  # b@0.35 is never reached
    assert plan_steps(p.mdp, pol) == [
        {"location": "a", "speed": 0.35, "action": "setSpeed", "target": 0.7},
        {"location": "a", "speed": 0.7, "action": "moveTo", "target": "b"},
        {"location": "b", "speed": 0.7, "action": "moveTo", "target": "g"}]
    data = policy_to_original(p.mdp, pol)
    assert len(data["policy"]) == 3 and {"state": {"rLoc": "a", "rSpeed": 0.35},
                                         "action": {"type": "setSpeed", "params": [0.7]}} in data["policy"]
    assert policy_from_original(p.mdp, data).same_as(p.mdp, pol)
    with pytest.raises(MapError, match=r"policy\[0\]: expected state"):
        policy_from_original(p.mdp, {"policy": [{"state": {"loc": "a"}}]})
    with pytest.raises(MapError, match="is it a policy for this map and mission"):
        policy_from_original(p.mdp, {"policy": [{"state": {"rLoc": "zz", "rSpeed": 0.35},
                                                 "action": {"type": "moveTo", "params": ["a"]}}]})


def test_a_bump_is_refused_for_a_patrol() -> None:
    dom = DomainConstants().replace(bump=Bump(0.5, 3.0))
    with pytest.raises(MapError, match="bump applies to goal missions only"):
        build(triangle(Area.PUBLIC), Mission("patrol", STUDY_PRICES, "a", waypoints=("a", "b")), dom)


def test_the_config_directory_can_be_pointed_elsewhere(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "domain.yaml").write_text("step_offset: 0.001\n")
    monkeypatch.setenv("EXPLAINABLE_NAV_CONFIG", str(tmp_path))
    assert find_config("domain.yaml") == tmp_path / "domain.yaml"
    assert DomainConstants.load().step_offset == 0.001
    # files it lacks still come from the next place (the source checkout here)
    assert find_config("missions/default.yaml") == REPO / "config" / "missions" / "default.yaml"


def test_check_preference_on_a_patrol_states_costs_per_round() -> None:
    from explainable_nav.navigation.preference import check_preference

    robot = build(triangle(Area.PUBLIC), Mission("patrol", STUDY_PRICES, "a", waypoints=("a", "b")))
    slow_user = PriceProfile({"travel_time": Price(1), "collision": Price(10, 0.1), "intrusiveness": Price(11)})
    res = check_preference(robot, slow_user)
    assert res.aligned and res.score == pytest.approx(1.0)
    # a round: 4 moves of sqrt(50) m at full speed ($1/s), one somewhat-intrusive arrival ($11), 4 offsets
    assert res.user.cost(res.robot) == pytest.approx(4 * math.sqrt(50) / 0.7 + 11 + 4e-4)
    # a user for whom collisions are free: the direct corridor at full speed is best
    reckless = PriceProfile({"travel_time": Price(1), "collision": Price(0, 0.1), "intrusiveness": Price(11)})
    res = check_preference(robot, reckless)
    assert not res.aligned
    assert res.user.values(res.best)[0]["travel_time"] == pytest.approx(2 * 10 / 0.7)
    assert res.gain["travel_time"] == pytest.approx(4 * math.sqrt(50) / 0.7 - 20 / 0.7)
    assert res.gain["cost"] == pytest.approx(res.gain["travel_time"], abs=1e-3)
    assert res.score == pytest.approx(res.user.cost(res.best) / res.user.cost(res.robot))
