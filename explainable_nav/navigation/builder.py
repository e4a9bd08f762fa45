"""Map + mission + domain constants -> the engine's explainable MDP.

The model is the original implementation's (see ``../shared/xplanning/README.md``):

- states (location, speed); the robot starts at ``start_speed``; a goal mission's goal is
  the goal location at any speed, absorbing;
- actions ``moveTo(adjacent)`` and ``setSpeed(other speed)``, deterministic;
- QAs are charged on moveTo only: ``travel_time`` = length / speed; ``collision`` = the
  density's probability when the speed is above ``collision_above``; ``intrusiveness`` =
  one arrival in the destination's level (goal included, start not);
- every action pays the per-step offset (1e-4), which breaks ties towards shorter plans.

A **bump** (``DomainConstants.bump``) makes a moveTo on a corridor of the bump's density
stochastic: with probability p the robot ends in a "bumped" state at the target whose
only action, ``recover``, costs the bump's seconds. The engine sees ordinary stochastic rows.

A **patrol** visits its waypoints in order forever under the long-run average criterion
(eq. 2). States are (location, next waypoint, round clock); each move chooses its speed
(``moveTo(b)@0.7``; a speed change between moves is free, the ``setSpeed`` tie-breaking offset
only exists in goal missions), and every round is padded to exactly ``max_steps_per_round``
steps with zero-cost ``wait`` steps at the first waypoint. Why: an average per *step* would
otherwise reward useless extra steps (a ``setSpeed`` costs almost nothing, so toggling it
dilutes the average, and so do detours over many short corridors). With a fixed number of
steps per round, minimising the average per step is minimising the cost per round, and
:func:`per_round` (average per step / rounds per step) states the values per round.
``max_steps_per_round`` bounds the moves of a round (default: the fewest possible plus 4,
room for detours). Speed is not part of a patrol state: it would double the states for a
1e-4 tie-breaker, and the engine's average-criterion MILPs grow much harder with it.

>>> from explainable_nav.navigation.map import NavMap, Location, Corridor
>>> nav = NavMap.build([Location("a", 0, 0), Location("b", 7, 0)], [Corridor("a", "b", 7.0)])
>>> from explainable_nav.navigation.formats import Mission
>>> from explainable_nav.navigation.profiles import PriceProfile, Price
>>> prof = PriceProfile({"travel_time": Price(1), "collision": Price(10, 0.1), "intrusiveness": Price(11)})
>>> p = build(nav, Mission("goal", prof, "a", "b"))
>>> p.mdp.n_states, [a.name for a in p.mdp.actions[:2]]
(4, ['moveTo(b)', 'setSpeed(0.7)'])
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
import networkx as nx
import numpy as np

from explainable_nav.core.limits import limit, over_limit
from explainable_nav.core.model import MDP, QA, Criterion, QAKind, build_mdp
from explainable_nav.core.results import AlternativeSettings, Plan
from explainable_nav.navigation.domain import DomainConstants
from explainable_nav.navigation.formats import Mission
from explainable_nav.navigation.map import MapError, NavMap
from explainable_nav.navigation.profiles import CostProfile, PriceProfile, Profile

PER_ROUND = "patrol round"


def speed_key(speed: float) -> str:
    return f"{float(speed):g}"


def state_name(loc: str, speed: float) -> str:
    return f"{loc}@{speed_key(speed)}"


def move_name(target: str) -> str:
    return f"moveTo({target})"


def speed_name(speed: float) -> str:
    return f"setSpeed({speed_key(speed)})"


def max_steps(nav: NavMap, domain: DomainConstants) -> dict[str, float]:
    """The original's max-step-value per QA for this map (travel time: longest corridor / slowest speed)."""
    return {"travel_time": nav.longest_corridor() / domain.slowest, **domain.max_step}


def resolve_profile(profile: Profile, nav: NavMap, domain: DomainConstants) -> CostProfile:
    hi = max_steps(nav, domain)
    if isinstance(profile, PriceProfile):
        return profile.to_cost_profile(hi)
    return profile.resolve(hi)


def make_qas(profile: CostProfile, domain: DomainConstants) -> tuple[QA, ...]:
    """The three QAs in the text's order (travel time, collision, intrusiveness)."""
    o = {ob.qa: ob for ob in profile.objectives}
    levels = tuple(domain.level_penalties().items())
    return (
        QA("travel_time", QAKind.STANDARD, weight=o["travel_time"].k, scale=o["travel_time"].scale,
           unit="second", noun="travel time"),
        QA("collision", QAKind.COUNT, weight=o["collision"].k, scale=o["collision"].scale,
           event="collision", noun="collision"),
        QA("intrusiveness", QAKind.NONSTANDARD, weight=o["intrusiveness"].k, scale=o["intrusiveness"].scale,
           levels=levels, noun="intrusiveness"),
    )


@dataclass(frozen=True)
class NavProblem:
    """A built navigation problem: the MDP plus what is needed to explain it."""

    mdp: MDP
    nav: NavMap
    mission: Mission
    profile: CostProfile
    domain: DomainConstants

    @property
    def order(self) -> tuple[str, ...]:
        """The default exploration order: the profile's."""
        return self.profile.order

    @property
    def per(self) -> str | None:
        return PER_ROUND if self.mission.is_patrol else None

    def settings(self, order: tuple[str, ...] | None = None) -> AlternativeSettings:
        return AlternativeSettings(order=tuple(order) if order else self.order)

    def cost(self, plan: Plan) -> float:
        """The plan's scalarised cost in stated units: total, or per patrol round."""
        return plan.cost / rounds_per_step(self.mdp, plan) if self.mission.is_patrol else plan.cost

    def values(self, plan: Plan) -> tuple[dict[str, float], dict[str, dict[str, float]]]:
        """The values an explanation states: totals, or per patrol round."""
        if self.mission.is_patrol:
            return per_round(self.mdp, plan)
        return dict(plan.qa), {k: dict(v) for k, v in plan.events.items()}


def build(nav: NavMap, mission: Mission, domain: DomainConstants | None = None) -> NavProblem:
    """The :class:`NavProblem` of a mission on a map."""
    domain = domain or DomainConstants()
    profile = resolve_profile(mission.profile, nav, domain)
    where = str(mission.source) if mission.source else "mission"
    nav.require(mission.start, f"{where}: start")
    if mission.is_patrol:
        for i, w in enumerate(mission.waypoints):
            nav.require(w, f"{where}: waypoints[{i}]")
            nav.require_path(mission.waypoints[0], w, f"{where}: waypoints[{i}]")
        nav.require_path(mission.start, mission.waypoints[0], f"{where}: waypoints[0]")
        mdp = _patrol_mdp(nav, mission, profile, domain, where)
    else:
        assert mission.goal is not None
        nav.require(mission.goal, f"{where}: goal")
        if mission.goal == mission.start:
            raise MapError(f"{where}: goal '{mission.goal}' is the start; choose another goal")
        nav.require_path(mission.start, mission.goal, f"{where}: goal")
        mdp = _goal_mdp(nav, mission, profile, domain)
    return NavProblem(mdp, nav, mission, profile, domain)


def _move_values(nav: NavMap, a: str, b: str, speed: float, domain: DomainConstants) -> dict:
    c = nav.corridor(a, b)
    collision = domain.collision_probability[c.density] if speed > domain.collision_above else 0.0
    level = domain.levels[nav.location(b).area][0]
    return {"travel_time": c.length / speed, "collision": collision, "intrusiveness": {level: 1.0}}


def _goal_mdp(nav: NavMap, mission: Mission, profile: CostProfile, domain: DomainConstants) -> MDP:
    goal = mission.goal
    step, move_extra = domain.step_offset, profile.moveto_offset()
    start = state_name(mission.start, domain.start_speed)
    goals = [state_name(goal, v) for v in domain.speeds]
    reachable = nx.node_connected_component(nav.graph, mission.start)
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
                transitions.append((s, a, nxt, _move_values(nav, loc, nb, v, domain),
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


# --- patrol -----------------------------------------------------------------------
def default_round_steps(nav: NavMap, waypoints: tuple[str, ...]) -> int:
    """The fewest moves of a round plus 4: room for detours around dense corridors or private rooms."""
    hops = sum(nx.shortest_path_length(nav.graph, waypoints[i], waypoints[(i + 1) % len(waypoints)])
               for i in range(len(waypoints)))
    return hops + 4


def _patrol_mdp(nav: NavMap, mission: Mission, profile: CostProfile, domain: DomainConstants, where: str) -> MDP:
    wps = mission.waypoints
    n = len(wps)
    L = mission.max_steps_per_round or default_round_steps(nav, wps)
    if L > limit("max_steps_per_round"):  # the MDP grows with L times the locations: refuse before building
        raise MapError(f"{where}: max_steps_per_round: " + over_limit("max_steps_per_round", L))
    dist = {w: nx.single_source_shortest_path_length(nav.graph, w) for w in set(wps)}
    # rest[t]: moves from waypoint t through the remaining legs back to waypoint 0.
    rest = [0] * n
    for t in range(n - 1, 0, -1):
        rest[t] = dist[wps[t]][wps[(t + 1) % n]] + (rest[t + 1] if t + 1 < n else 0)
    if domain.bump.active:
        raise MapError(f"{where}: the domain's bump applies to goal missions only; set bump.probability: 0 "
                       "for a patrol")
    if mission.start != wps[0]:
        raise MapError(f"{where}: start: a patrol starts at its first waypoint '{wps[0]}'; remove 'start' "
                       "or put the start first in 'waypoints'")
    if rest[1] + dist[wps[1]][wps[0]] > L:
        raise MapError(f"{where}: max_steps_per_round: {L} steps cannot complete a round (it needs at least "
                       f"{rest[1] + dist[wps[1]][wps[0]]} moves); raise it")

    def viable(loc: str, t: int, k: int) -> bool:
        return k + dist[wps[t]][loc] + rest[t] <= L

    def name(loc: str, t: int | None, k: int) -> str:
        tag = "wait" if t is None else f">{wps[t]}.{t}"
        return f"{loc}{tag}#{k}"

    attrs: dict[str, dict] = {}

    def node(loc: str, t: int | None, k: int) -> str:
        s = name(loc, t, k)
        if s not in attrs:
            attrs[s] = {"location": loc, "speed": None, "next": None if t is None else wps[t], "leg": t, "clock": k}
            queue.append((loc, t, k))
        return s

    def after_round(k: int) -> str:
        return node(wps[0], 1, 0) if k >= L else node(wps[0], None, k)

    step, move_extra = domain.step_offset, profile.moveto_offset()
    queue: deque = deque()
    init = node(wps[0], 1, 0)
    transitions, offset = [], {}
    while queue:
        loc, t, k = queue.popleft()
        s = name(loc, t, k)
        if t is None:  # waiting at the first waypoint for the round's clock to run out
            transitions.append((s, "wait", {after_round(k + 1): 1.0}, {}, {"type": "wait"}))
            continue
        for nb in nav.neighbours(loc):
            if nb == wps[t]:
                nt = (t + 1) % n
                ok = t == 0 or viable(nb, nt, k + 1)
            else:
                nt, ok = t, viable(nb, t, k + 1)
            if not ok:
                continue
            nxt = after_round(k + 1) if t == 0 and nb == wps[0] else node(nb, nt, k + 1)
            for w in domain.speeds:
                a = f"{move_name(nb)}@{speed_key(w)}"
                transitions.append((s, a, {nxt: 1.0}, _move_values(nav, loc, nb, w, domain),
                                    {"type": "moveTo", "target": nb, "speed": w}))
                offset[(s, a)] = step + move_extra
    return build_mdp(Criterion.AVERAGE, {init: 1.0}, make_qas(profile, domain), transitions,
                     state_attrs=attrs, offset=offset)


def round_starts(mdp: MDP) -> np.ndarray:
    """Per state: is it the first step of a patrol round? All False in a goal mission."""
    return np.array([s.attrs.get("clock") == 0 and s.attrs.get("leg") == 1 for s in mdp.states], dtype=bool)


def rounds_per_step(mdp: MDP, plan: Plan) -> float:
    """Long-run patrol rounds completed per step: the frequency of entering a round's first step."""
    starts = round_starts(mdp).astype(float)
    occ = plan.evaluation.occupation
    rows = plan.policy.rows
    active = np.flatnonzero((occ > 0) & (rows >= 0))
    return float(occ[active] @ (mdp.P[rows[active]] @ starts))


def per_round(mdp: MDP, plan: Plan) -> tuple[dict[str, float], dict[str, dict[str, float]]]:
    """A patrol plan's QA values and event counts per round (long-run average per step / rounds per step)."""
    rps = rounds_per_step(mdp, plan)
    if rps <= 0:
        raise MapError("patrol: the plan never completes a round; check the waypoints")
    qa = {k: v / rps for k, v in plan.qa.items()}
    events = {k: {lv: c / rps for lv, c in d.items()} for k, d in plan.events.items()}
    return qa, events
