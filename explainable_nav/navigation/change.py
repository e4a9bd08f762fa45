"""Why did the plan change? The announced plan evaluated exactly in the new model, against the new plan.

When the planner re-plans for a reason other than a new goal (a new map or mask, a pose off the
route, new prices), the person who heard the old plan wants to know why the robot now does
something else. The answer in the paper's spirit: keep the *announced* policy, carry it over to
the new MDP by state names (a state is ``location@speed``, an action ``moveTo(target)``), evaluate
it exactly there (:func:`~explainable_nav.core.policy.evaluate`) and contrast it with the new plan.
Where it cannot be carried over, say why: the corridor it takes is gone, a location it passes is no
longer free, or it no longer reaches the goal.

What changed in the world is a diff of the two maps restricted to the old route (corridors whose
density changed or that vanished, locations whose area kind changed or that vanished) plus the
QAs whose price per unit changed.

>>> from explainable_nav.navigation.map import Corridor, Density, Location, NavMap
>>> from explainable_nav.navigation.mission import Mission
>>> from explainable_nav.navigation.profiles import Price, PriceProfile
>>> prof = PriceProfile({"travel_time": Price(1), "collision": Price(100), "intrusiveness": Price(11)})
>>> locs = [Location("a", 0, 0), Location("b", 7, 0), Location("c", 0, 7)]
>>> old = NavMap.build(locs, [Corridor("a", "b", 7.0), Corridor("a", "c", 9.0), Corridor("c", "b", 9.0)])
>>> new = NavMap.build(locs, [Corridor("a", "b", 7.0, Density.DENSE), Corridor("a", "c", 9.0),
...                           Corridor("c", "b", 9.0)])
>>> ch = explain_change(build(old, Mission("goal", prof, "a", "b")), build(new, Mission("goal", prof, "a", "b")))
>>> ch.old_route, ch.new_route, [(c.element, c.before, c.after) for c in ch.changes]
('a => b', 'a -> b', [('a-b', 'clear', 'dense')])
>>> round(ch.old_after["collision"], 3), round(ch.new["travel_time"], 2), ch.same_plan
(0.4, 20.0, False)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum
from typing import Mapping, Sequence

import numpy as np

from explainable_nav.core.model import MDP, ModelError
from explainable_nav.core.policy import Policy, PolicyError, evaluate, reachable_under
from explainable_nav.core.results import Plan
from explainable_nav.navigation.builder import NavProblem, build
from explainable_nav.navigation.map import NavMap
from explainable_nav.navigation.policy_io import plan_steps, route_text

__all__ = ["ReplanReason", "ChangeKind", "MapChange", "PlanChange", "NotExecutable", "carry_over",
           "diff_maps", "price_changes", "same_map", "route_of", "route_corridors", "route_locations", "starts_off",
           "AnnouncedRoute", "Whereabouts", "explain_change", "reason_of"]


class ReplanReason(str, Enum):
    """Why the planner solves: a new mission (GOAL, PATROL) or a re-plan of the mission it already
    had (the others, the values of PlanChange's REASON_* constants). The ROS planner carries one per
    request to where the plan is published; only a re-plan is contrasted with the plan before.

    >>> ReplanReason.MASK.is_replan, ReplanReason.GOAL.is_replan
    (True, False)
    >>> ReplanReason.MAP.says
    'the map changed'
    """

    GOAL = "goal"  # a new goal: planned anew, not a re-plan
    PATROL = "patrol"  # a patrol set (at start-up or by the patrol parameter): planned anew
    MAP = "map"  # a new floor map, or a roadmap.* parameter (the roadmap changed)
    MASK = "mask"  # a new area or density mask on the same floor
    POSE = "pose"  # the robot is somewhere else than the plan assumed (the start parameter, or off its route)
    PRICES = "prices"  # prices or other planner parameters changed (cost.*, alternatives.*, snap_tolerance)

    @property
    def is_replan(self) -> bool:
        return self not in (ReplanReason.GOAL, ReplanReason.PATROL)

    @property
    def says(self) -> str:
        """The words of a DONE status: ``(re-planned: <says>)``."""
        return {ReplanReason.GOAL: "a new goal", ReplanReason.PATROL: "a new patrol",
                ReplanReason.MAP: "the map changed", ReplanReason.MASK: "a mask changed",
                ReplanReason.POSE: "the start changed", ReplanReason.PRICES: "a parameter changed"}[self]


class ChangeKind(str, Enum):
    DENSITY = "density"  # a corridor's obstacle density changed (before/after: density names)
    CORRIDOR_REMOVED = "corridor_removed"  # a corridor is gone
    LENGTH = "length"  # a corridor's length changed (metres)
    AREA = "area"  # a location's area kind changed (before/after: area kinds)
    LOCATION_REMOVED = "location_removed"  # a location is gone (no longer free space)
    PRICE = "price"  # a QA's price per unit changed (before/after: numbers as text)
    START = "start"  # the robot's start location changed (before/after: location ids)


@dataclass(frozen=True)
class MapChange:
    """One change in the world: ``element`` is a corridor ``a-b`` (in travel order), a location id or a QA."""

    kind: ChangeKind
    element: str
    before: str = ""
    after: str = ""
    ends: tuple[str, ...] = ()  # a corridor's two location ids (lattice ids may contain '-')


class NotExecutable(Exception):
    """The old policy cannot be followed in the new model; ``change`` is what blocks it (may be None)."""

    def __init__(self, reason: str, change: MapChange | None = None) -> None:
        super().__init__(reason)
        self.change = change


@dataclass(frozen=True)
class PlanChange:
    """The contrast of a re-plan: the announced plan before and after the change, and the new plan.

    Values are in the units an explanation states (totals; a patrol's per round). ``old_after`` is
    None when the old plan is no longer executable; ``not_executable`` then says why. ``changes``:
    what changed on the old route (and the prices, and the start); ``changes_elsewhere`` counts the
    map changes off the old route, which the words leave out.
    """

    previous_plan_id: int
    new_plan_id: int
    reason: ReplanReason
    changes: tuple[MapChange, ...]
    old_before: Mapping[str, float]
    old_after: Mapping[str, float] | None
    new: Mapping[str, float]
    old_route: str = ""
    new_route: str = ""
    not_executable: str = ""
    same_plan: bool = False
    changes_elsewhere: int = 0
    old_legs: tuple[tuple[str, str, float], ...] = field(default=(), repr=False)  # (from, to, speed), for pictures
    new_legs: tuple[tuple[str, str, float], ...] = field(default=(), repr=False)

    @property
    def off_route(self) -> bool:
        """The new route starts at a location the announced route does not pass: the robot is off
        the route it announced (pushed, or told it is elsewhere), not further along it."""
        return starts_off(self.old_legs, self.new_legs)

    @property
    def changed_corridors(self) -> tuple[tuple[str, str], ...]:
        """The changed corridors on the old route as (a, b) pairs, for highlighting."""
        return tuple((c.ends[0], c.ends[1]) for c in self.changes if len(c.ends) == 2)


# --- the world: maps, prices, start ------------------------------------------------------------

def starts_off(old_legs: Sequence[tuple[str, ...]], new_legs: Sequence[tuple[str, ...]]) -> bool:
    """Does the route ``new_legs`` start at a location the route ``old_legs`` (as told: its most
    likely walk, ``(from, to, ...)`` legs) does not pass?"""
    if not old_legs or not new_legs:
        return False
    return new_legs[0][0] not in {loc for leg in old_legs for loc in leg[:2]}


def route_corridors(legs: Sequence[tuple[str, str, float]]) -> list[tuple[str, str]]:
    """The corridors of a route in travel order, each once."""
    seen: set[frozenset] = set()
    out = []
    for a, b, _ in legs:
        key = frozenset((a, b))
        if key not in seen:
            seen.add(key)
            out.append((a, b))
    return out


def diff_maps(old: NavMap, new: NavMap, legs: Sequence[tuple[str, str, float]]) -> tuple[list[MapChange], int]:
    """What changed between ``old`` and ``new`` on the route ``legs`` (``(from, to, speed)``), in
    travel order, and how many map elements changed elsewhere."""
    on_route: list[MapChange] = []
    corridors = route_corridors(legs)
    places = list(dict.fromkeys([a for a, _ in corridors] + [b for _, b in corridors]))
    for a, b in corridors:
        on_route += _corridor_changes(old, new, a, b)
    for loc in places:
        on_route += _location_changes(old, new, loc)
    route_keys = {frozenset(c) for c in corridors}
    elsewhere = sum(len(_corridor_changes(old, new, c.a, c.b)) for c in old.corridors
                    if frozenset((c.a, c.b)) not in route_keys)
    elsewhere += sum(len(_location_changes(old, new, loc)) for loc in old.ids if loc not in places)
    return on_route, elsewhere


def _corridor_changes(old: NavMap, new: NavMap, a: str, b: str) -> list[MapChange]:
    name, ends = f"{a}-{b}", (a, b)
    was = old.graph.edges[a, b]["corridor"]
    if not new.graph.has_edge(a, b):
        return [MapChange(ChangeKind.CORRIDOR_REMOVED, name, was.density.value, "", ends)]
    now = new.graph.edges[a, b]["corridor"]
    out = []
    if now.density is not was.density:
        out.append(MapChange(ChangeKind.DENSITY, name, was.density.value, now.density.value, ends))
    if abs(now.length - was.length) > 1e-9 * max(1.0, was.length):
        out.append(MapChange(ChangeKind.LENGTH, name, f"{was.length:g}", f"{now.length:g}", ends))
    return out


def _location_changes(old: NavMap, new: NavMap, loc: str) -> list[MapChange]:
    was = old.location(loc).area
    if loc not in new.graph:
        return [MapChange(ChangeKind.LOCATION_REMOVED, loc, was.value, "")]
    now = new.location(loc).area
    return [MapChange(ChangeKind.AREA, loc, was.value, now.value)] if now is not was else []


def same_map(a: NavMap, b: NavMap) -> bool:
    """The same locations (ids, places, areas) and corridors (ends, lengths, densities)."""
    def corridors(m: NavMap) -> set:
        return {(frozenset((c.a, c.b)), c.length, c.density) for c in m.corridors}
    return set(a.locations) == set(b.locations) and corridors(a) == corridors(b)


def price_changes(old: MDP, new: MDP, rel_tol: float = 1e-9) -> list[MapChange]:
    """QAs whose price per unit (weight / scale: the dollars one unit adds to the cost) changed."""
    out = []
    for q in old.qas:
        if q.name not in new.qa_names:
            continue
        before, after = q.weight / q.scale, new.qa(q.name).weight / new.qa(q.name).scale
        if abs(after - before) > rel_tol * max(abs(before), abs(after), 1e-12):
            out.append(MapChange(ChangeKind.PRICE, q.name, f"{before:.6g}", f"{after:.6g}"))
    return out


def reason_of(changes: Sequence[MapChange], elsewhere: int = 0) -> ReplanReason:
    """The reason a set of changes gives, when the caller does not know it (the CLI)."""
    kinds = {c.kind for c in changes}
    if kinds & {ChangeKind.CORRIDOR_REMOVED, ChangeKind.LOCATION_REMOVED, ChangeKind.LENGTH}:
        return ReplanReason.MAP
    if kinds & {ChangeKind.DENSITY, ChangeKind.AREA} or elsewhere:
        return ReplanReason.MASK
    if ChangeKind.START in kinds:
        return ReplanReason.POSE
    return ReplanReason.PRICES


# --- the old policy in the new model -------------------------------------------------------------

def carry_over(old: MDP, policy: Policy, new: MDP, old_nav: NavMap | None = None,
               new_nav: NavMap | None = None) -> Policy:
    """``policy`` (of ``old``) as a policy of ``new``: the same action name in each state of the same
    name, over the states it reaches from ``new``'s initial distribution.

    Raises :class:`NotExecutable` naming the first step that cannot be taken: its action does not
    exist in the new model (a corridor removed, a location no longer free), the state is one the old
    policy never planned for, or the result never reaches the goal. With the two maps the reason
    names the corridor or location; without them, the state and action.
    """
    rows = np.full(new.n_states, -1, dtype=np.int64)
    queue = [int(s) for s in np.flatnonzero(new.initial > 0)]
    seen = set(queue)
    while queue:
        s = queue.pop(0)
        if new.goal[s]:
            continue
        name = new.states[s].name
        try:
            r_old = int(policy.rows[old.state_index(name)])
        except ModelError:  # a state the old model did not have
            r_old = -1
        if r_old < 0:
            loc = new.states[s].attrs.get("location", name)
            raise NotExecutable(f"my old plan has no step from {loc}", MapChange(ChangeKind.START, str(loc)))
        action = old.actions[r_old]
        r_new = next((r for r in new.rows(s) if new.actions[r].name == action.name), None)
        if r_new is None:
            raise _blocked(new.states[s].attrs.get("location", name), action, old_nav, new_nav, name)
        rows[s] = r_new
        for t in new.P[r_new].indices:
            if int(t) not in seen:
                seen.add(int(t))
                queue.append(int(t))
    return Policy(rows)


def _blocked(here: str, action, old_nav: NavMap | None, new_nav: NavMap | None, state: str) -> NotExecutable:
    target = action.attrs.get("target")
    if target is not None and new_nav is not None:
        if target not in new_nav.graph:
            was = old_nav.location(target).area.value if old_nav is not None and target in old_nav.graph else ""
            return NotExecutable(f"{target} is no longer free", MapChange(ChangeKind.LOCATION_REMOVED, target, was))
        if not new_nav.graph.has_edge(here, target):
            was = old_nav.corridor(here, target).density.value if old_nav is not None and \
                old_nav.graph.has_edge(here, target) else ""
            return NotExecutable(f"the corridor {here}-{target} is gone",
                                 MapChange(ChangeKind.CORRIDOR_REMOVED, f"{here}-{target}", was, "", (here, target)))
    return NotExecutable(f"my old plan's step '{action.name}' in state '{state}' does not exist any more")


def route_of(problem: NavProblem, legs: Sequence[tuple[str, str, float]], straight_runs: bool = False) -> str:
    """A route as the texts write it (``=>`` full speed, ``->`` slower); ``straight_runs`` (a lattice
    roadmap, whose locations are many and unnamed): straight runs at one speed told as one leg."""
    if not legs:
        return ""
    fastest = max(problem.domain.speeds)
    positions = {loc.id: (loc.x, loc.y) for loc in problem.nav.locations} if straight_runs else None
    return route_text(legs[0][0], [(a, b, v >= fastest) for a, b, v in legs], positions)


def route_locations(problem: NavProblem, plan: Plan) -> frozenset[str]:
    """Every location the robot may be at while it follows the plan: those of the states reachable
    under its policy from its start, every outcome of a step included (not only the most likely
    one the route text tells), its start and goal too. Anywhere else, it has left its route."""
    mdp = problem.mdp
    reach = np.flatnonzero(reachable_under(mdp, plan.policy))
    return frozenset(str(mdp.states[s].attrs.get("location", mdp.states[s].name)) for s in reach) | \
        {problem.mission.start}


class Whereabouts(str, Enum):
    """Where a followed pose is against an announced route (:meth:`AnnouncedRoute.locate`)."""

    ON_ROUTE = "on_route"  # at a location the route may pass, or on one of its corridors
    AT_GOAL = "at_goal"  # at the goal location: the mission is done
    IN_TRANSIT = "in_transit"  # farther than the tolerance from every location: between two
    OFF_ROUTE = "off_route"  # at a location the route never passes, away from its corridors


@dataclass(frozen=True)
class AnnouncedRoute:
    """Where a robot that follows an announced goal plan may be: the locations the plan may pass
    (:func:`route_locations`) and the corridors it may drive (as segments). A pose at a roadmap
    location off both means the robot was pushed or driven off the route it announced.

    >>> from explainable_nav.navigation.map import Corridor, Location, NavMap
    >>> from explainable_nav.navigation.mission import Mission
    >>> from explainable_nav.navigation.profiles import Price, PriceProfile
    >>> prof = PriceProfile({"travel_time": Price(1), "collision": Price(100), "intrusiveness": Price(11)})
    >>> nav = NavMap.build([Location("a", 0, 0), Location("b", 4, 0), Location("c", 0, 3)],
    ...                    [Corridor("a", "b", 4.0), Corridor("a", "c", 3.0), Corridor("c", "b", 5.0)])
    >>> route = AnnouncedRoute.of(build(nav, Mission("goal", prof, "a", "b")))
    >>> sorted(route.locations), route.locate(0.1, 3.0, 0.25), route.locate(2.0, 0.1, 0.25)
    (['a', 'b'], (<Whereabouts.OFF_ROUTE: 'off_route'>, 'c'), (<Whereabouts.ON_ROUTE: 'on_route'>, None))
    """

    goal: str
    locations: frozenset[str]
    ids: tuple[str, ...] = field(repr=False)  # every location of the map, in the order of ``xy``
    xy: np.ndarray = field(repr=False)  # (n, 2) their positions
    segments: np.ndarray = field(repr=False)  # (k, 2, 2) the corridors the plan may drive, end to end

    @classmethod
    def of(cls, problem: NavProblem, plan: Plan | None = None) -> "AnnouncedRoute":
        """The route of ``plan`` (default: the problem's optimal plan) on a goal mission."""
        if problem.mission.goal is None:
            raise ValueError("AnnouncedRoute: a patrol has no route to leave; give a goal mission")
        if plan is None:
            from explainable_nav.core.solve import optimal_plan  # lazily: HiGHS is slow to import

            plan = optimal_plan(problem.mdp)
        nav, mdp = problem.nav, problem.mdp
        reach = reachable_under(mdp, plan.policy) & ~mdp.goal
        moves = {(str(mdp.states[s].attrs["location"]), str(mdp.actions[plan.policy.rows[s]].attrs["target"]))
                 for s in np.flatnonzero(reach) if mdp.actions[plan.policy.rows[s]].attrs.get("type") == "moveTo"}
        at = {loc.id: (loc.x, loc.y) for loc in nav.locations}
        segments = np.array([(at[a], at[b]) for a, b in sorted(moves)], dtype=float).reshape(-1, 2, 2)
        ids = tuple(at)
        return cls(problem.mission.goal, route_locations(problem, plan), ids,
                   np.array([at[i] for i in ids], dtype=float).reshape(-1, 2), segments)

    def locate(self, x: float, y: float, tolerance: float) -> tuple[Whereabouts, str | None]:
        """Where the pose ``(x, y)`` is, and the location it snaps to (None in transit and between
        the ends of a route corridor): within ``tolerance`` metres of the nearest location, or of a
        corridor the route drives (a corridor may pass close by a location the route does not visit)."""
        if not (math.isfinite(x) and math.isfinite(y)) or not len(self.ids):
            return Whereabouts.IN_TRANSIT, None
        d = np.hypot(self.xy[:, 0] - x, self.xy[:, 1] - y)
        i = int(np.argmin(d))
        here = self.ids[i] if d[i] <= tolerance else None
        if here == self.goal:
            return Whereabouts.AT_GOAL, here
        if here in self.locations:
            return Whereabouts.ON_ROUTE, here
        if _distance_to_segments(np.array([x, y]), self.segments) <= tolerance:
            return Whereabouts.ON_ROUTE, here
        return (Whereabouts.IN_TRANSIT, None) if here is None else (Whereabouts.OFF_ROUTE, here)


def _distance_to_segments(p: np.ndarray, segments: np.ndarray) -> float:
    """The distance from point ``p`` to the nearest of ``segments`` ((k, 2, 2)); inf without any."""
    if not len(segments):
        return math.inf
    a, b = segments[:, 0], segments[:, 1]
    ab = b - a
    length2 = np.einsum("ij,ij->i", ab, ab)
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.where(length2 > 0, length2, 1.0), 0.0, 1.0)
    return float(np.min(np.hypot(*(a + t[:, None] * ab - p).T)))


def _legs(problem: NavProblem, plan: Plan) -> tuple[tuple[str, str, float], ...]:
    return tuple((str(st["location"]), str(st["target"]), float(st["speed"]))
                 for st in plan_steps(problem.mdp, plan.policy) if st["action"] == "moveTo")


def explain_change(old: NavProblem, new: NavProblem, old_plan: Plan | None = None, new_plan: Plan | None = None, *,
                   reason: ReplanReason | None = None, previous_plan_id: int = 0, new_plan_id: int = 0,
                   straight_runs: bool = False) -> PlanChange:
    """The :class:`PlanChange` from the announced ``old_plan`` on ``old`` to ``new_plan`` on ``new``
    (either plan defaults to the problem's optimal plan). ``reason`` defaults to what the changes
    suggest (:func:`reason_of`); ``straight_runs``: routes as on a lattice (:func:`route_of`)."""
    from explainable_nav.navigation.rounds import best_plan  # a patrol on the round graph: its cheapest round

    old_plan = old_plan or best_plan(old)
    new_plan = new_plan or best_plan(new)
    old_legs, new_legs = _legs(old, old_plan), _legs(new, new_plan)
    changes, elsewhere = diff_maps(old.nav, new.nav, old_legs)
    changes += price_changes(old.mdp, new.mdp)
    if old.mission.start != new.mission.start:
        changes.append(MapChange(ChangeKind.START, new.mission.start, old.mission.start, new.mission.start))
    old_after: dict[str, float] | None = None
    why, same = "", False
    try:
        carried = carry_over(old.mdp, old_plan.policy, new.mdp, old.nav, new.nav)
        after = Plan(carried, evaluate(new.mdp, carried))
        old_after = dict(new.values(after)[0])
        # From a start off the announced route the same policy drives another route: say it.
        same = carried.same_as(new.mdp, new_plan.policy) and not starts_off(old_legs, new_legs)
    except NotExecutable as exc:
        why = str(exc)
        if exc.change is not None and exc.change not in changes and exc.change.kind is not ChangeKind.START:
            changes.insert(0, exc.change)
    except PolicyError:
        why = "my old plan would never reach the goal"
    return PlanChange(previous_plan_id=previous_plan_id, new_plan_id=new_plan_id,
                      reason=reason or reason_of(changes, elsewhere), changes=tuple(changes),
                      old_before=dict(old.values(old_plan)[0]), old_after=old_after, new=dict(new.values(new_plan)[0]),
                      old_route=route_of(old, old_legs, straight_runs),
                      new_route=route_of(new, new_legs, straight_runs), not_executable=why, same_plan=same,
                      changes_elsewhere=elsewhere, old_legs=old_legs, new_legs=new_legs)
