"""The questions people ask of a robot's route beyond "why not better on QA q?" (issue 25).

- "Why not through X / avoiding Y / along this route?" (:func:`ask`): the question is compiled as
  a restriction of the model (:mod:`explainable_nav.core.restrict`, after Krarup et al., JAIR
  2021), whose optimum under the robot's own prices is the cheapest plan that does what was
  asked; it is contrasted with the plan QA by QA. When no plan can do it, the answer says which
  part of the question makes it so.
- "What are my options?" (:func:`options`): the exact Pareto front of routes over all QAs
  (:mod:`explainable_nav.core.pareto`), each point with its figures and how its route differs
  from the plan. The robot's plan and every paper alternative are points of it.

A *place* is a location id, an area kind (``public``, ``semi-private``, ``private``: every
location of that kind), a name of ``regions`` (a mapping name -> location ids), or, to avoid, a
corridor written ``a-b``.

>>> from explainable_nav.navigation.mission import load_mission_and_map
>>> from explainable_nav.navigation.builder import build
>>> from explainable_nav.navigation.domain import find_config
>>> mission, nav = load_mission_and_map(find_config("missions/hurry.yaml"))
>>> answer = ask(build(nav, mission), Question(avoid=("s2",)))
>>> answer.status, sorted(answer.losses)
('answered', ['collision', 'travel_time'])
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from explainable_nav.core.graph import almost_sure_states
from explainable_nav.core.alternatives import differences
from explainable_nav.core.model import MDP, Criterion
from explainable_nav.core.pareto import FrontPoint, pareto_front, path_policy
from explainable_nav.core.policy import Policy, evaluate
from explainable_nav.core.restrict import via_product, without_rows
from explainable_nav.core.results import Plan
from explainable_nav.core.solve import optimal_plan
from explainable_nav.errors import InputError
from explainable_nav.navigation.builder import NavProblem
from explainable_nav.navigation.map import Area, NavMap, suggest
from explainable_nav.navigation.policy_io import describe_route, plan_steps

TOLERANCE = 1e-6


class QuestionError(InputError):
    """A question that names something the map does not have, or asks nothing."""


@dataclass(frozen=True)
class Question:
    """Pass each of ``via`` (in any order), enter none of ``avoid``; or follow ``route`` exactly."""

    via: tuple[str, ...] = ()
    avoid: tuple[str, ...] = ()
    route: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        for f in ("via", "avoid", "route"):
            object.__setattr__(self, f, tuple(str(x).strip() for x in getattr(self, f) if str(x).strip()))
        if not (self.via or self.avoid or self.route):
            raise QuestionError("question: name a place to pass (via), one to avoid, or a route")
        if self.route and self.via:
            raise QuestionError("question: a route already says which places to pass; give route or via, not both")

    def words(self, form: str = "gerund") -> str:
        """The question as a phrase: ``gerund`` "going through lab and avoiding h3", ``third``
        "goes through lab and avoids h3", ``base`` "go through lab and avoid h3"."""
        verbs = {"gerund": ("following", "going through", "avoiding"), "third": ("follows", "goes through", "avoids"),
                 "base": ("follow", "go through", "avoid")}[form]
        parts = []
        if self.route:
            parts.append(f"{verbs[0]} the route " + ", ".join(self.route))
        if self.via:
            parts.append(f"{verbs[1]} " + _and(self.via))
        if self.avoid:
            parts.append(f"{verbs[2]} " + _and(self.avoid))
        return " and ".join(parts)


@dataclass(frozen=True)
class Answer:
    """What the robot answers. ``status``: ``answered`` (``plan`` is the cheapest plan that does
    what was asked, in ``problem``, the restricted problem), ``already`` (the plan does it),
    ``impossible`` (``reason`` says which part makes it so). ``gains`` / ``losses``: the stated
    values' differences from the plan (positive), as an alternative's; ``extra_cost`` what it
    costs more under the robot's prices (stated units: per round for a patrol)."""

    question: Question
    status: str
    solution: Plan
    plan: Plan | None = None
    problem: NavProblem | None = None
    gains: Mapping[str, float] = field(default_factory=dict)
    losses: Mapping[str, float] = field(default_factory=dict)
    extra_cost: float = 0.0
    reason: str = ""
    route: str = ""


def region_locations(nav: NavMap, regions: Any) -> dict[str, list[str]]:
    """The locations of the map in each named region of a regions file (a
    :class:`~explainable_nav.navigation.regions.Regions`), for the ``regions`` of a question."""
    locs = nav.locations
    names = regions.names_at([v.x for v in locs], [v.y for v in locs])
    out: dict[str, list[str]] = {}
    for loc, name in zip(locs, names):
        if name is not None:
            out.setdefault(name, []).append(loc.id)
    return out


def place_locations(nav: NavMap, name: str, regions: Mapping[str, Iterable[str]] | None = None,
                    where: str = "place") -> frozenset[str]:
    """The locations a place name stands for (see the module docstring)."""
    if name in nav.graph:
        return frozenset([name])
    if regions and name in regions:
        locs = frozenset(str(x) for x in regions[name])
        missing = sorted(x for x in locs if x not in nav.graph)
        if missing:
            raise QuestionError(f"{where}: region '{name}' names '{missing[0]}', which is not a location of the map")
        return locs
    kinds = {a.value: a for a in Area}
    if name.lower() in kinds:
        area = kinds[name.lower()]
        return frozenset(v for v in nav.ids if nav.location(v).area is area)
    known = list(nav.ids) + list(regions or ()) + list(kinds)
    raise QuestionError(f"{where}: unknown place '{name}'{suggest(name, known)}; name a location, a region "
                        "or an area kind (public, semi-private, private)")


def match_route(nav: NavMap, snapped: Sequence[str]) -> tuple[str, ...]:
    """A drawn route as a route of the roadmap: ``snapped`` are the nearest locations of its poses
    in order; repeats are dropped and two that no corridor joins are joined by the shortest way
    between them (a path drawn in RViz has a pose every few metres, not one per location).

    >>> from explainable_nav.navigation.map import Corridor, Location, NavMap
    >>> nav = NavMap.build([Location(v, i, 0) for i, v in enumerate("abc")],
    ...                    [Corridor("a", "b", 1.0), Corridor("b", "c", 1.0)])
    >>> match_route(nav, ["a", "a", "c"])
    ('a', 'b', 'c')
    """
    import networkx as nx

    out: list[str] = []
    for v in snapped:
        if v not in nav.graph:
            raise QuestionError(f"path: '{v}' is not a location of the map")
        if out and v == out[-1]:
            continue
        if out and not nav.graph.has_edge(out[-1], v):
            try:
                way = nx.shortest_path(nav.graph, out[-1], v, weight=lambda a, b, d: d["corridor"].length)
            except nx.NetworkXNoPath:
                raise QuestionError(f"path: no corridor leads from {out[-1]} to {v}; draw the path along the "
                                    "roadmap") from None
            out.extend(way[1:])
        else:
            out.append(v)
    if len(out) < 2:
        raise QuestionError("path: the drawn path stays at one location; draw it from the start to the goal")
    return tuple(out)


def _corridor(nav: NavMap, name: str) -> tuple[str, str] | None:
    """``a-b`` as a corridor of the map, when ``name`` is not itself a place."""
    if name in nav.graph or "-" not in name:
        return None
    for i in range(1, len(name)):
        if name[i - 1] == "-":
            a, b = name[:i - 1], name[i:]
            if a in nav.graph and b in nav.graph:
                if not nav.graph.has_edge(a, b):
                    raise QuestionError(f"avoid: there is no corridor between '{a}' and '{b}'")
                return a, b
    return None


def _row_moves(mdp: MDP) -> tuple[np.ndarray, np.ndarray]:
    """Per row, the location it leaves and the location it moves to ('' for a speed change)."""
    loc = np.array([str(s.attrs.get("location", s.name)) for s in mdp.states], dtype=object)
    frm = loc[mdp.sa_state]
    to = np.array([str(a.attrs["target"]) if a.attrs.get("type") == "moveTo" else "" for a in mdp.actions],
                  dtype=object)
    return frm, to


def _state_locations(mdp: MDP) -> np.ndarray:
    return np.array([str(s.attrs.get("location", s.name)) for s in mdp.states], dtype=object)


def restricted_mdp(problem: NavProblem, question: Question,
                   regions: Mapping[str, Iterable[str]] | None = None,
                   parts: str = "all") -> tuple[MDP | None, str]:
    """The model of ``problem`` restricted to the plans that do what ``question`` asks, or None
    with the reason when no plan can (``parts``: ``avoid`` or ``all``, to find which part fails)."""
    mdp, nav, mission = problem.mdp, problem.nav, problem.mission
    frm, to = _row_moves(mdp)
    forbidden = np.zeros(mdp.n_rows, dtype=bool)
    ends = [mission.start] + ([mission.goal] if mission.goal else list(mission.waypoints))
    for name in question.avoid:
        cor = _corridor(nav, name)
        if cor is not None:
            a, b = cor
            forbidden |= ((frm == a) & (to == b)) | ((frm == b) & (to == a))
            continue
        locs = place_locations(nav, name, regions, "avoid")
        hit = [e for e in ends if e in locs]
        if hit:
            what = "where I start" if hit[0] == mission.start else (
                "my goal" if hit[0] == mission.goal else "a waypoint of my patrol")
            if locs == frozenset([hit[0]]):
                return None, f"{hit[0]} is {what}"
            return None, f"{_place_phrase(name, locs)} includes {hit[0]}, {what}"
        forbidden |= np.isin(to, list(locs)) | np.isin(frm, list(locs))
    if question.route and parts == "all":
        route = question.route
        for r in route:
            if r not in nav.graph:
                raise QuestionError(f"route: unknown location '{r}'{suggest(r, nav.ids)}")
        if route[0] != mission.start:
            return None, f"the route starts at {route[0]}, but I am at {mission.start}"
        if mission.goal and route[-1] != mission.goal:
            return None, f"the route ends at {route[-1]}, but my goal is {mission.goal}"
        for a, b in zip(route, route[1:]):
            if not nav.graph.has_edge(a, b):
                return None, f"there is no corridor between {a} and {b}"
        legs = set(zip(route, route[1:]))
        moves = to != ""
        on_route = np.array([(f, t) in legs for f, t in zip(frm, to)], dtype=bool)
        forbidden |= moves & ~on_route
    restricted = without_rows(mdp, forbidden) if forbidden.any() else mdp
    if restricted is None or not _solvable(restricted):
        return None, ""
    if question.via and parts == "all":
        groups = []
        sloc = _state_locations(restricted)
        for name in question.via:
            locs = place_locations(nav, name, regions, "via")
            groups.append(np.isin(sloc, list(locs)))
        restricted = via_product(restricted, groups)
        if not _solvable(restricted):
            return None, ""
    return restricted, ""


def _solvable(mdp: MDP) -> bool:
    """Whether some plan exists: a proper one from the start (total), any (average: every
    remaining state has a row, which :func:`without_rows` keeps)."""
    starts = np.flatnonzero(mdp.initial > 0)
    if mdp.criterion is Criterion.TOTAL:
        return bool(np.all(almost_sure_states(mdp)[starts]))
    return bool(starts.size)


def ask(problem: NavProblem, question: Question, regions: Mapping[str, Iterable[str]] | None = None,
        solution: Plan | None = None) -> Answer:
    """The cheapest plan under the robot's prices that does what ``question`` asks, against the
    plan (``solution``, default: the optimum of ``problem``)."""
    solution = solution or optimal_plan(problem.mdp)
    if _does(problem, solution, question, regions):
        return Answer(question, "already", solution, route=describe_route(problem.mdp, solution.policy))
    restricted, reason = restricted_mdp(problem, question, regions)
    if restricted is None:
        return Answer(question, "impossible", solution, reason=reason or _why_impossible(problem, question, regions))
    sub = dataclasses.replace(problem, mdp=restricted)
    plan = optimal_plan(restricted)
    sol_values, _ = problem.values(solution)
    values, _ = sub.values(plan)
    gains, losses = differences(sol_values, values, problem.mdp.qa_names, TOLERANCE)
    return Answer(question, "answered", solution, plan, sub, gains, losses,
                  extra_cost=sub.cost(plan) - problem.cost(solution), route=describe_route(restricted, plan.policy))


def _why_impossible(problem: NavProblem, question: Question, regions) -> str:
    """Which part of an impossible question makes it so."""
    nav = problem.nav
    if question.avoid:
        only_avoid, _ = restricted_mdp(problem, Question(avoid=question.avoid), regions, parts="avoid")
        if only_avoid is None:
            return f"avoiding {_and(question.avoid)} leaves no way to {_target(problem)}"
    if question.route:
        return f"the route {', '.join(question.route)} leaves the corridors I can use"
    for name in question.via:
        alone = dataclasses.replace(question, via=(name,))
        if restricted_mdp(problem, alone, regions)[0] is None:
            locs = place_locations(nav, name, regions, "via")
            tail = f" while avoiding {_and(question.avoid)}" if question.avoid else ""
            return f"I cannot pass {_place_phrase(name, locs)} on my way to {_target(problem)}{tail}"
    return f"no single route passes {_and(question.via)} together" + (
        f" while avoiding {_and(question.avoid)}" if question.avoid else "")


def _target(problem: NavProblem) -> str:
    return problem.mission.goal or "the next waypoint"


def _place_phrase(name: str, locs: frozenset[str]) -> str:
    if locs == frozenset([name]):
        return name
    return f"{name} ({len(locs)} location{'s' if len(locs) != 1 else ''})"


def _does(problem: NavProblem, plan: Plan, question: Question, regions) -> bool:
    """Whether ``plan`` already does what ``question`` asks (read along its route)."""
    steps = plan_steps(problem.mdp, plan.policy)
    moves = [(st["location"], st["target"]) for st in steps if st["action"] == "moveTo"]
    visited = [problem.mission.start] + [b for _, b in moves]
    nav = problem.nav
    for name in question.avoid:
        cor = _corridor(nav, name)
        if cor is not None:
            if any({a, b} == set(cor) for a, b in moves):
                return False
        elif set(visited) & place_locations(nav, name, regions, "avoid"):
            return False
    for name in question.via:
        if not set(visited) & place_locations(nav, name, regions, "via"):
            return False
    if question.route and tuple(visited) != question.route:
        return False
    return True


def _and(items: Sequence[str]) -> str:
    items = list(items)
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


# --- "what are my options?" ------------------------------------------------------------------

@dataclass(frozen=True)
class Option:
    """One point of the front: its plan, stated values, cost under the robot's prices, route, and
    how it differs from the robot's plan (locations it passes that the plan does not, and the
    reverse)."""

    plan: Plan
    values: Mapping[str, float]
    cost: float
    route: str
    adds: tuple[str, ...]
    drops: tuple[str, ...]
    is_plan: bool


def options(problem: NavProblem, max_points: int | None = 50, solution: Plan | None = None) -> list[Option]:
    """The Pareto front of routes over all QAs, each as an :class:`Option` (lexicographic order of
    the QA values, the robot's plan marked)."""
    mdp = problem.mdp
    solution = solution or optimal_plan(mdp)
    front: list[FrontPoint] = pareto_front(mdp, max_points=max_points)
    plan_visits = _visits(problem, solution)
    sol_values, _ = problem.values(solution)
    out = []
    for pt in front:
        plan = Plan(Policy(path_policy(mdp, pt.rows)), evaluate(mdp, Policy(path_policy(mdp, pt.rows))))
        values, _ = problem.values(plan)
        visits = _visits(problem, plan)
        same = all(abs(values[q] - sol_values[q]) <= TOLERANCE * (1.0 + abs(sol_values[q])) for q in mdp.qa_names)
        out.append(Option(plan, values, problem.cost(plan), describe_route(mdp, plan.policy),
                          tuple(v for v in visits if v not in plan_visits),
                          tuple(v for v in plan_visits if v not in visits), same))
    return out


def matching_options(problem: NavProblem, opts: Sequence[Option], plans: Iterable[Plan]) -> list[Option | None]:
    """For each plan, the option of ``opts`` with the same stated values (None: not on the front)."""
    out = []
    for plan in plans:
        values, _ = problem.values(plan)
        out.append(next((o for o in opts if all(abs(o.values[q] - values[q]) <= TOLERANCE * (1.0 + abs(values[q]))
                                                 for q in problem.mdp.qa_names)), None))
    return out


def _visits(problem: NavProblem, plan: Plan) -> list[str]:
    steps = plan_steps(problem.mdp, plan.policy)
    return [problem.mission.start] + [st["target"] for st in steps if st["action"] == "moveTo"]


# --- words and JSON ----------------------------------------------------------------------------

def answer_text(problem: NavProblem, answer: Answer) -> str:
    """The answer in words (the paper's style: what it would gain and lose, and why not)."""
    from explainable_nav.explain.facts import ExplanationFacts, PlanFacts
    from explainable_nav.explain.question_words import question_text
    from explainable_nav.navigation.wording import NAV_WORDING

    def facts_of(prob: NavProblem, plan: Plan, route: str) -> PlanFacts:
        qa, ev = prob.values(plan)
        return PlanFacts(qa=dict(qa), events={k: dict(v) for k, v in ev.items()}, policy=route)

    sol_route = describe_route(problem.mdp, answer.solution.policy)
    facts = ExplanationFacts(problem.mdp.criterion, problem.mdp.qas, facts_of(problem, answer.solution, sol_route),
                             per=problem.per)
    plan = facts_of(answer.problem, answer.plan, answer.route) if answer.plan is not None else None
    return question_text(facts, answer.status, answer.question.words, plan, answer.gains, answer.losses,
                         answer.reason, wording=NAV_WORDING)


def answer_json(problem: NavProblem, answer: Answer) -> dict:
    """``{"question", "status", "reason", "solution", "plan", "gains", "losses", "extra_cost", "text"}``."""
    from explainable_nav.navigation.explanation import plan_json

    q = answer.question
    return {"question": {"via": list(q.via), "avoid": list(q.avoid), "route": list(q.route), "words": q.words()},
            "status": answer.status, "reason": answer.reason,
            "solution": plan_json(problem, answer.solution),
            "plan": plan_json(answer.problem, answer.plan) if answer.plan is not None else None,
            "gains": dict(answer.gains), "losses": dict(answer.losses), "extra_cost": answer.extra_cost,
            "text": answer_text(problem, answer)}


def options_json(problem: NavProblem, opts: Sequence[Option]) -> dict:
    """``{"qas", "points": [{"values", "cost", "route", "adds", "drops", "is_plan"}]}``."""
    return {"qas": list(problem.mdp.qa_names), "per": problem.per,
            "points": [{"values": dict(o.values), "cost": o.cost, "route": o.route, "adds": list(o.adds),
                        "drops": list(o.drops), "is_plan": o.is_plan} for o in opts]}
