"""The planner's problem, without ROS: a map, the domain constants, a cost profile and the
alternative settings; it snaps poses to locations, solves missions (start -> goal, or a patrol
under the long-run average criterion) and answers queries.

The planner node, the ``replay --replan`` hook and the latency benchmark all solve through
this one class, so a recorded run and its re-plan take the same path.

>>> from explainable_nav.navigation.map import Corridor, Density, Location, NavMap
>>> nav = NavMap.build([Location("a", 0, 0), Location("b", 7, 0)], [Corridor("a", "b", 7.0, Density.DENSE)])
>>> p = Planning(settings=Settings(prices={"travel_time": 1, "collision": 100, "intrusiveness": 11}))
>>> goal = Snapper(nav).snap(6.5, 0.4, tolerance=1.0)
>>> solved = p.solve(nav, "a", goal)
>>> goal, round(solved.contrast.solution.qa["travel_time"]), [a.improves for a in solved.contrast.alternatives]
('b', 20, ['travel_time'])
"""

from __future__ import annotations

import contextlib
import math
import time
from dataclasses import dataclass, replace
from functools import cached_property
from typing import Any, Callable, ContextManager, Mapping

from explainable_nav.core.figures import ContrastFigures
from explainable_nav.core.limits import LIMITS, check_number, check_prices, clip, limit
from explainable_nav.core.model import MDP, ModelError
from explainable_nav.errors import OptionError, PreferenceError
from explainable_nav.core.results import AlternativeSettings, ConstrainedResult, Contrast, Improvement
from explainable_nav.navigation.builder import NavProblem, build, default_round_steps, rounds_per_step
from explainable_nav.navigation.domain import DomainConstants, find_config
from explainable_nav.navigation.explanation import stated_figures
from explainable_nav.navigation.mission import DEFAULT_MISSION, Mission, check_waypoints, load_profile
from explainable_nav.navigation.map import NavMap
from explainable_nav.navigation.poses import FreeSpace, Joined, PoseJoiner
from explainable_nav.navigation.roadmap import RoadmapParams
from explainable_nav.navigation.preference import PreferenceCheck, check_preference
from explainable_nav.ros.requests import (GOAL_OUTSIDE_MAP, INVALID_REQUEST, NO_VALID_PATH, START_OUTSIDE_MAP,
                                          failing_as)
from explainable_nav.navigation.profiles import (QA_NAMES, CostProfile, Objective, Price, PriceProfile, Profile,
                                                 parse_order, qa_name)

Progress = Callable[[float, str], None]


class Superseded(Exception):
    """A newer request replaced the one being solved; its result must not be published."""


@dataclass(frozen=True, eq=False)
class Solved:
    """One solved mission: everything an explanation, a "why not" or a preference check needs."""

    plan_id: int
    problem: NavProblem
    contrast: Contrast
    seconds: float
    # the poses the route is joined to at its ends (navigation/poses.py); None: it starts / ends at a location
    start_pose: tuple[float, float] | None = None
    goal_pose: tuple[float, float] | None = None

    @property
    def navmap(self) -> NavMap:
        return self.problem.nav

    @property
    def mission(self) -> Mission:
        return self.problem.mission

    @property
    def mdp(self) -> MDP:
        return self.problem.mdp

    @property
    def is_patrol(self) -> bool:
        return self.mission.is_patrol

    @cached_property
    def figures(self) -> ContrastFigures:
        """The contrast's figures in stated units, computed once for the message and every query."""
        return stated_figures(self.problem, self.contrast)


@dataclass(frozen=True)
class Settings:
    """What the planner's parameters set; ``prices`` are dollars per unit of each QA."""

    prices: Mapping[str, float]
    order: tuple[str, ...] = ()
    time_limit: float = 30.0
    relative_improvement: float = 0.01

    def profile(self) -> PriceProfile:
        """The prices as a profile whose order is the exploration order."""
        order = self.order or tuple(self.prices)
        return PriceProfile({q: Price(float(self.prices.get(q, 0.0)), 1.0) for q in order}, name="planner")


def check_settings(prices: Mapping[str, object], order: str, time_limit: object) -> Settings:
    """Validate parameter values into :class:`Settings`; errors name the parameter."""
    checked = check_prices({q: prices[q] for q in QA_NAMES if q in prices}, "cost")
    if not checked:
        raise ModelError("cost: no price given; give at least one QA a price > 0")
    names = parse_order(order, "alternatives.order") if str(order).strip() else ()
    return Settings(prices=checked, order=tuple(names),
                    time_limit=check_number("time_limit", time_limit, "alternatives.time_limit"))


#: Used when neither a profile file nor the embedded default mission is there: the study's prices.
FALLBACK_PRICES = {"travel_time": 1.0, "collision": 100.0, "intrusiveness": 11.0}


def default_profile() -> Profile | None:
    """The embedded default mission's profile (config/missions/default.yaml), if installed."""
    path = find_config(DEFAULT_MISSION)
    return load_profile(path) if path else None


def default_prices(profile: Profile | None) -> dict[str, float]:
    """Dollars per unit of each QA from a profile; a preference-info profile without its max step
    values cannot be priced without a map, so it must give them."""
    if profile is None:
        return dict(FALLBACK_PRICES)
    if isinstance(profile, PriceProfile):
        return {q: p.per_unit for q, p in profile.prices.items()}
    missing = [o.qa for o in profile.objectives if o.hi is None]
    if missing:
        raise ModelError(f"profile_file: {profile.name}: give max-step-value for {', '.join(missing)} "
                         "(the planner prices QAs per unit, independently of the map), or use 'prices'")
    return {o.qa: o.k / o.scale for o in profile.objectives}


def user_profile(qa_names: list[str], weights: list[float], profile_file: str = "") -> Profile:
    """A CheckPreference request's profile: a file, or scaling constants k per QA (the original's
    preference-info, max step values from the map)."""
    if profile_file:
        if qa_names or weights:
            raise PreferenceError("check_preference: give either profile_file or qa_names + weights, not both")
        return load_profile(profile_file)
    if len(qa_names) != len(weights):
        raise PreferenceError(f"check_preference: {len(qa_names)} qa_names but {len(weights)} weights; "
                         "give one weight per QA name")
    objectives = []
    for name, k in zip(qa_names, weights):
        q = qa_name(name, "check_preference.qa_names")
        if not (math.isfinite(k) and k >= 0):
            raise PreferenceError(f"check_preference.weights: {q} = {k!r} must be a finite number >= 0")
        objectives.append(Objective(q, float(k)))
    if not any(o.k for o in objectives):
        raise PreferenceError("check_preference.weights: every weight is 0, so every plan is equally good; "
                         "give at least one QA a weight > 0")
    return CostProfile(tuple(objectives), name="user")


ROADMAP_PARAMETERS = ("roadmap.spacing", "roadmap.occupied_threshold", "roadmap.diagonal", "roadmap.area_kinds",
                      "roadmap.area_values", "roadmap.density_kinds", "roadmap.density_values",
                      "roadmap.robot_radius", "roadmap.inflation", "roadmap.knight", "roadmap.refine")


def _check_mask_mapping(kinds_name: str, values_name: str, kinds: list, values: list, parse: Callable) -> None:
    """A mask mapping a cell can be classified by: each kind known and given once, one value per
    kind, and no two kinds with the same value (the nearest value would always pick the first)."""
    if len(kinds) != len(values):
        raise OptionError(f"{values_name}: {len(values)} values for {len(kinds)} kinds; give one value per kind")
    seen: dict[Any, int] = {}
    for i, k in enumerate(kinds):
        kind = parse(k, f"{kinds_name}[{i}]")
        if kind in seen:
            raise OptionError(f"{kinds_name}: '{clip(k)}' (item {i}) repeats item {seen[kind]}; give each kind once")
        seen[kind] = i
    by_value: dict[Any, int] = {}
    for i, v in enumerate(values):
        if v in by_value:
            raise OptionError(f"{values_name}: {v!r} is the value of both '{clip(kinds[by_value[v]])}' and "
                             f"'{clip(kinds[i])}', so a cell cannot tell them apart; give each kind its own "
                             "value in 0..100")
        by_value[v] = i


def roadmap_params(values: Mapping[str, Any]) -> RoadmapParams:
    """:class:`RoadmapParams` from the planner's ``roadmap.*`` parameter values."""
    from explainable_nav.navigation.map import parse_area, parse_density

    from explainable_nav.ros.param_table import PARAMETERS

    # A recording made before a parameter existed has no value for it: the table's default then
    # (the robot's size and the knight's moves keep the values their roadmaps were built with, below).
    older = ("roadmap.robot_radius", "roadmap.inflation", "roadmap.knight", "roadmap.refine")
    v = {n: PARAMETERS["planner"][n].default for n in ROADMAP_PARAMETERS if n not in older} | dict(values)
    for kinds, vals, parse in (("area_kinds", "area_values", parse_area),
                               ("density_kinds", "density_values", parse_density)):
        _check_mask_mapping(f"roadmap.{kinds}", f"roadmap.{vals}", list(v[f"roadmap.{kinds}"]),
                            list(v[f"roadmap.{vals}"]), parse)
    return RoadmapParams(spacing=float(v["roadmap.spacing"]), occupied_threshold=int(v["roadmap.occupied_threshold"]),
                         diagonal=bool(v["roadmap.diagonal"]),
                         # absent from recordings made before the robot had a size: a point robot
                         robot_radius=float(v.get("roadmap.robot_radius", 0.0)),
                         inflation=float(v.get("roadmap.inflation", 0.0)),
                         # recordings made before it: 8 directions, as their roadmap was built
                         knight=bool(v.get("roadmap.knight", False)),
                         refine=int(v.get("roadmap.refine", 1)),  # before it: one lattice
                         area_values=dict(zip(v["roadmap.area_kinds"], v["roadmap.area_values"])),
                         density_values=dict(zip(v["roadmap.density_kinds"], v["roadmap.density_values"])))


def start_param(text: Any) -> str | tuple[float, float] | None:
    """The ``start`` parameter: a location id, ``"x,y"`` in the map frame, or empty (None)."""
    text = str(text).strip()
    if not text:
        return None
    parts = text.split(",")
    if len(parts) == 2:
        try:
            return float(parts[0]), float(parts[1])
        except ValueError:
            pass
    return text


class Snapper:
    """Poses joined to a map's locations, with a tolerance: by a free segment for the robot's disc
    when the roadmap's free space is given (:mod:`~explainable_nav.navigation.poses`)."""

    def __init__(self, navmap: NavMap, space: FreeSpace | None = None) -> None:
        self.navmap = navmap
        self.joiner = PoseJoiner(navmap, space)

    def snap(self, x: float, y: float, tolerance: float, name: str = "goal_pose") -> str:
        return self.joiner.join(x, y, tolerance, name).location

    def endpoints(self, start: str | tuple[float, float] | None, goal_xy: tuple[float, float], tolerance: float,
                  initialpose_topic: str = "/initialpose") -> tuple[str, str]:
        """A goal request's (start, goal) location ids (see :meth:`joins`)."""
        s, g = self.joins(start, goal_xy, tolerance, initialpose_topic)
        return (s if isinstance(s, str) else s.location), g.location

    def joins(self, start: str | tuple[float, float] | None, goal_xy: tuple[float, float], tolerance: float,
              initialpose_topic: str = "/initialpose") -> tuple[str | Joined, Joined]:
        """A goal request's start (a location id, checked, or a pose joined) and goal pose joined;
        no start is an error that names ``initialpose_topic``."""
        with failing_as(GOAL_OUTSIDE_MAP):
            goal = self.joiner.join(*goal_xy, tolerance, "goal_pose")
        with failing_as(INVALID_REQUEST):
            if start is None:
                raise ModelError(f"no start: send {initialpose_topic} (RViz 2D Pose Estimate) or set "
                                 "the 'start' parameter")
        with failing_as(START_OUTSIDE_MAP):
            if isinstance(start, str):
                self.navmap.require(start, "start")
                return start, goal
            return self.joiner.join(*start, tolerance, "initialpose"), goal


def check_patrol(waypoints: Any, navmap: NavMap | None = None) -> tuple[str, ...]:
    """The ``patrol`` parameter: empty (goal missions) or at least two location ids, each on
    ``navmap`` when it is known; errors name the parameter."""
    if not waypoints:
        return ()
    wps = check_waypoints(list(waypoints), "patrol")
    if navmap is not None:
        for i, w in enumerate(wps):
            navmap.require(w, f"patrol[{i}]")
            navmap.require_path(wps[0], w, f"patrol[{i}]")
        # the round the builder would pad to: refused here, not by every round's solve
        steps, most = default_round_steps(navmap, wps), limit("max_steps_per_round")
        if steps > most:
            raise ModelError(f"patrol: a round of these {len(wps)} waypoints takes {steps} moves (the fewest plus "
                             f"4), more than the limit of {most} ({LIMITS['max_steps_per_round'].env}); give fewer "
                             "or closer waypoints, or raise the limit")
    return wps


def check_prices_fit(settings: Settings, navmap: NavMap, constants: DomainConstants) -> None:
    """Refuse prices that give no plan on ``navmap``: a move would cost more than the solvers
    hold exactly (:func:`~explainable_nav.navigation.builder.cost_range_error`); the message
    names the ``cost.*`` parameter and the range that works."""
    from explainable_nav.navigation.builder import cost_range_error, max_steps

    if navmap.graph.number_of_edges() == 0:
        return  # no move at all: the map's own error says so when a goal comes
    profile = settings.profile().to_cost_profile(max_steps(navmap, constants))
    reason = cost_range_error(profile, lambda qa: f"cost.{qa}", per_unit=True)
    if reason:
        raise ModelError(reason)


class Planning:
    """Solves missions on a map with the current settings: start -> goal, or a patrol."""

    def __init__(self, constants: DomainConstants | None = None, settings: Settings | None = None) -> None:
        self.constants = constants or DomainConstants()
        self.settings = settings or Settings(prices=default_prices(default_profile()))

    def mission(self, start: str, goal: str) -> Mission:
        return Mission(kind="goal", profile=self.settings.profile(), start=start, goal=goal, name="ros")

    def patrol_mission(self, waypoints: tuple[str, ...]) -> Mission:
        """Visit ``waypoints`` in order forever, from the first (a patrol starts at its first waypoint)."""
        return Mission(kind="patrol", profile=self.settings.profile(), start=waypoints[0],
                       waypoints=tuple(waypoints), name="ros patrol")

    def build(self, navmap: NavMap, start: str, goal: str) -> NavProblem:
        return build(navmap, self.mission(start, goal), self.constants)

    def alternative_settings(self, problem: NavProblem) -> AlternativeSettings:
        return replace(problem.settings(), time_limit=self.settings.time_limit,
                       default_improvement=Improvement(relative=self.settings.relative_improvement))

    def solve(self, navmap: NavMap, start: str, goal: str, plan_id: int = 0, progress: Progress | None = None,
              cancelled: Callable[[], bool] | None = None) -> Solved:
        """Optimal plan and alternatives; raises :class:`Superseded` between stages when ``cancelled()``."""
        with failing_as(NO_VALID_PATH):
            navmap.require_path(start, goal)
            if start == goal:
                raise ModelError(f"goal_pose: snaps to '{goal}', the robot's start; send a goal elsewhere")
        return self._solve(navmap, self.mission(start, goal), f"{start} -> {goal}", plan_id, progress, cancelled)

    def solve_joined(self, snapper: Snapper, start: str | tuple[float, float] | None, goal_xy: tuple[float, float],
                     tolerance: float, initialpose_topic: str, plan_id: int = 0, progress: Progress | None = None,
                     cancelled: Callable[[], bool] | None = None,
                     around: Callable[[str, str], ContextManager[None]] | None = None) -> Solved:
        """:meth:`solve` between the locations the start and goal poses join, the poses kept with the
        plan so that its path starts at the robot and ends at the goal; ``around(start, goal)``: a
        context the solve runs in (the node's: a failure for want of a path says what blocks it)."""
        s, g = snapper.joins(start, goal_xy, tolerance, initialpose_topic)
        start_id = s if isinstance(s, str) else s.location
        with around(start_id, g.location) if around is not None else contextlib.nullcontext():
            solved = self.solve(snapper.navmap, start_id, g.location, plan_id, progress, cancelled)
        return replace(solved, start_pose=None if isinstance(s, str) else (s.x, s.y), goal_pose=(g.x, g.y))

    def solve_patrol(self, navmap: NavMap, waypoints: tuple[str, ...], plan_id: int = 0,
                     progress: Progress | None = None, cancelled: Callable[[], bool] | None = None) -> Solved:
        """A patrol of ``waypoints`` (long-run average cost) and its alternatives; as :meth:`solve`."""
        wps = check_patrol(waypoints, navmap)
        if not wps:
            raise ModelError("patrol: no waypoints; give at least two location ids")
        return self._solve(navmap, self.patrol_mission(wps), "patrol " + " -> ".join(wps + wps[:1]), plan_id,
                           progress, cancelled)

    def _solve(self, navmap: NavMap, mission: Mission, what: str, plan_id: int, progress: Progress | None,
               cancelled: Callable[[], bool] | None) -> Solved:
        from explainable_nav.core.alternatives import find_alternatives
        from explainable_nav.core.solve import optimal_plan

        def stage(fraction: float, text: str) -> None:
            if cancelled and cancelled():
                raise Superseded(text)
            if progress:
                progress(fraction, text)

        t0 = time.perf_counter()
        check_prices_fit(self.settings, navmap, self.constants)  # a map's longer corridor may make them too big
        stage(0.1, f"building the MDP for {what}")
        problem = build(navmap, mission, self.constants)
        stage(0.3, f"solving the MDP ({problem.mdp.n_states} states)")
        if problem.rounds is not None:  # a patrol on the round graph: its own exact search
            from explainable_nav.navigation.rounds import round_contrast

            contrast = round_contrast(problem.rounds, self.alternative_settings(problem))
            stage(1.0, "done")
            return Solved(plan_id, problem, contrast, time.perf_counter() - t0)
        solution = optimal_plan(problem.mdp)
        stage(0.5, "computing alternatives")
        contrast = find_alternatives(problem.mdp, self.alternative_settings(problem), solution=solution)
        stage(1.0, "done")
        return Solved(plan_id, problem, contrast, time.perf_counter() - t0)

    def why_not(self, solved: Solved, qa: str, amount: float) -> tuple[Contrast, ConstrainedResult]:
        """The best plan that improves ``qa`` by ``amount`` (θ = solution value - amount), as a
        contrast of the solution with it (or with why there is none); for a patrol the amount is
        per round, as the explanation states values."""
        from explainable_nav.core.alternatives import why_not_contrast

        if qa not in solved.mdp.qa_names:
            raise OptionError(f"why_not_qa: unknown QA '{clip(qa)}'; known: {', '.join(solved.mdp.qa_names)}")
        if not (math.isfinite(amount) and amount > 0):
            raise OptionError(f"why_not_amount: {amount!r} must be a number > 0 (in the QA's unit)")
        if solved.problem.rounds is not None:  # a patrol on the round graph: the amount is per round already
            from explainable_nav.navigation.rounds import round_why_not_contrast

            return round_why_not_contrast(solved.problem.rounds, solved.contrast, qa, amount)
        stated = solved.figures.solution.qa[qa] - float(amount)
        return why_not_contrast(solved.contrast, qa, self.raw_amount(solved, amount),
                                detail=f"no plan has an expected {qa} <= {stated:.6g}")

    @staticmethod
    def raw_amount(solved: Solved, amount: float) -> float:
        """An amount in stated units (per round for a patrol) in the engine's (per step)."""
        # A patrol's engine values are long-run averages per step; a round lasts 1/rps steps.
        return float(amount) * rounds_per_step(solved.mdp, solved.contrast.solution) if solved.is_patrol \
            else float(amount)

    def check_preference(self, solved: Solved, profile: Profile) -> PreferenceCheck:
        """The robot's current plan judged under a user's profile."""
        if solved.problem.rounds is not None:  # its optimum is a round's, not the engine's per-step one
            raise ModelError("check_preference: not available yet for a patrol solved on the round graph "
                             "(past 20,000 clocked states); check it on a smaller map or a goal mission")
        return check_preference(solved.problem, profile, robot_policy=solved.contrast.solution.policy)


# --- re-planning the same mission ---------------------------------------------------------------

def parameter_replan_reason(changes: Mapping[str, Any], patrol: bool = False) -> Any:
    """The :class:`~explainable_nav.navigation.change.ReplanReason` of setting these parameters: a
    patrol set (``patrol``: one is set now) or cleared (the last goal planned anew) is a new mission;
    else the start moved (pose), the roadmap's parameters changed (map), or prices and other
    settings (prices)."""
    from explainable_nav.navigation.change import ReplanReason

    if "patrol" in changes:
        return ReplanReason.PATROL if patrol else ReplanReason.GOAL
    if "start" in changes:
        return ReplanReason.POSE
    if any(n.startswith("roadmap.") for n in changes):
        return ReplanReason.MAP
    return ReplanReason.PRICES


def same_mission(a: Solved, b: Solved) -> bool:
    """The same goal (or patrol): a re-plan of it, not a new mission."""
    return (a.mission.kind, a.mission.goal, a.mission.waypoints) == (b.mission.kind, b.mission.goal, b.mission.waypoints)


def plan_change_of(announced: Solved, solved: Solved, reason: Any, lattice: bool = False) -> Any:
    """The :class:`~explainable_nav.navigation.change.PlanChange` from the announced plan to the new
    one, or None when the new plan is for another mission (a new goal is explained anew).
    ``lattice``: the map is a roadmap built from grids (routes told by their straight runs)."""
    from explainable_nav.navigation.change import explain_change

    if not same_mission(announced, solved):
        return None
    return explain_change(announced.problem, solved.problem, announced.contrast.solution, solved.contrast.solution,
                          reason=reason, previous_plan_id=announced.plan_id, new_plan_id=solved.plan_id,
                          straight_runs=lattice)
