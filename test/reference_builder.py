"""The goal-mission MDP as built before issue 9 (a transition list through build_mdp): the
reference the array builder of navigation/builder.py must reproduce exactly."""

from __future__ import annotations

import networkx as nx

from explainable_nav.core.model import MDP, Criterion, build_mdp
from explainable_nav.navigation.builder import make_qas, move_name, speed_name, state_name
from explainable_nav.navigation.domain import DomainConstants
from explainable_nav.navigation.mission import Mission
from explainable_nav.navigation.map import NavMap
from explainable_nav.navigation.profiles import CostProfile


def move_values(nav: NavMap, a: str, b: str, speed: float, domain: DomainConstants) -> dict:
    """One move's QA values, written out here rather than taken from the builder it checks: the
    corridor's length over the speed, its density's collision probability above the safe speed,
    and one visit of the target's intrusiveness level."""
    c = nav.corridor(a, b)
    collision = domain.collision_probability[c.density] if speed > domain.collision_above else 0.0
    return {"travel_time": c.length / speed, "collision": collision,
            "intrusiveness": {domain.levels[nav.location(b).area][0]: 1.0}}


def goal_mdp(nav: NavMap, mission: Mission, profile: CostProfile, domain: DomainConstants) -> MDP:
    goal = mission.goal
    step, move_extra = domain.step_offset, profile.moveto_offset()
    start = state_name(mission.start, domain.start_speed)
    goals = [state_name(goal, v) for v in domain.speeds]
    comp = nx.node_connected_component(nav.graph, mission.start)
    reachable = [v for v in nav.graph if v in comp]  # map order (a set's order varies between runs)
    attrs: dict[str, dict] = {state_name(loc, v): {"location": loc, "speed": v}
                              for loc in reachable for v in domain.speeds}
    transitions, offset = [], {}
    bump = domain.bump
    for loc in reachable:
        if loc == goal:
            continue
        for v in domain.speeds:
            s = state_name(loc, v)
            for nb in nav.neighbours(loc):
                a = move_name(nb)
                nxt = {state_name(nb, v): 1.0}
                if bump.active and nav.corridor(loc, nb).density is bump.density:
                    bumped = _bumped(nb, v, attrs)
                    nxt = {state_name(nb, v): 1.0 - bump.probability, bumped: bump.probability}
                transitions.append((s, a, nxt, move_values(nav, loc, nb, v, domain),
                                    {"type": "moveTo", "target": nb}))
                offset[(s, a)] = step + move_extra
            for w in domain.speeds:
                if w != v:
                    transitions.append((s, speed_name(w), {state_name(loc, w): 1.0}, {},
                                        {"type": "setSpeed", "speed": w}))
                    offset[(s, speed_name(w))] = step
    for name, at in attrs.items():
        if at.get("bumped"):
            transitions.append((name, "recover", {state_name(at["location"], at["speed"]): 1.0},
                                {"travel_time": bump.seconds}, {"type": "recover"}))
            offset[(name, "recover")] = step
    return build_mdp(Criterion.TOTAL, {start: 1.0}, make_qas(profile, domain), transitions, goals=goals,
                     state_attrs=attrs, offset=offset)


def _bumped(loc: str, speed: float, attrs: dict) -> str:
    name = state_name(loc, speed) + "!bumped"
    attrs.setdefault(name, {"location": loc, "speed": speed, "bumped": True})
    return name


