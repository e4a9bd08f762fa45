"""What an explanation on a lattice roadmap states differently from one on a hand-made floor.

A lattice roadmap (:mod:`~explainable_nav.navigation.roadmap`) has thousands of unnamed
locations ``"(x, y)"``: "non-intrusive at 86 locations" counts lattice points, and a route of 40
of them is unreadable. On such a map (:func:`is_lattice`) the paper-style text

- states intrusiveness in metres driven in each kind of area (:func:`metre_events`): a move
  counts where it arrives, as the planner's intrusiveness counts it (builder: the level of the
  move's destination), so the metres are the lengths of the moves into each kind of area;
- refers to each plan by its route in words (:mod:`~explainable_nav.navigation.route_words`),
  and to each alternative by how it differs from the plan;
- says which areas and obstacles the plan keeps out of that the shortest way passes.

A hand-made map (the study floor, a route graph with named nodes) keeps the paper's
per-location counts and its routes of location names.
"""

from __future__ import annotations

from typing import Any, Callable, Sequence

from explainable_nav.navigation.policy_io import plan_steps
from explainable_nav.navigation.roadmap import location_id
from explainable_nav.navigation.route_words import avoided_words, difference_words, route_words


def is_lattice(navmap: Any) -> bool:
    """Whether every location of ``navmap`` is an unnamed lattice point (its id is its position)."""
    x, y = navmap.coordinates()  # the arrays: stops at the first named location without a Location per place
    return all(v == location_id(a, b) for v, a, b in zip(navmap.arrays().ids, x.tolist(), y.tolist()))


def route_ids(mdp: Any, policy: Any) -> list[str]:
    """The locations a plan passes in order (a patrol: one round), the first included."""
    steps = [st for st in plan_steps(mdp, policy) if st["action"] == "moveTo"]
    if not steps:
        return []
    return [str(steps[0]["location"])] + [str(st["target"]) for st in steps]


def metre_events(problem: Any, plan: Any, events: dict) -> dict:
    """``events`` with the intrusiveness levels as metres driven into each kind of area along the
    plan's route (per round for a patrol, whose :func:`route_ids` are one round)."""
    if "intrusiveness" not in events:
        return events
    nav, levels = problem.nav, problem.domain.levels
    ids = route_ids(problem.mdp, plan.policy)
    out = {lv: 0.0 for lv in events["intrusiveness"]}
    for a, b in zip(ids, ids[1:]):
        level = levels[nav.location(b).area][0]
        out[level] = out.get(level, 0.0) + nav.corridor(a, b).length
    return {**events, "intrusiveness": out}


def _box(navmap: Any) -> tuple[float, float, float, float]:
    xs = [loc.x for loc in navmap.locations]
    ys = [loc.y for loc in navmap.locations]
    return (min(xs), min(ys), max(xs), max(ys))


def describer(problem: Any, contrast: Any, regions: Any = None) -> Callable[[Any], str]:
    """How the text refers to a plan: its route in words; an alternative also by how it differs
    from the solution's route."""
    nav = problem.nav
    box = _box(nav)
    routes: dict[int, list[str]] = {}

    def ids_of(plan: Any) -> list[str]:
        if id(plan) not in routes:
            routes[id(plan)] = route_ids(problem.mdp, plan.policy)
        return routes[id(plan)]

    def pos(i: str) -> tuple[float, float]:
        loc = nav.location(i)
        return (loc.x, loc.y)

    def describe(plan: Any) -> str:
        ids = ids_of(plan)
        text = route_words([pos(i) for i in ids], box, regions)
        if plan is not contrast.solution:
            text += "; " + difference_words(ids_of(contrast.solution), ids, pos, regions)
        return text

    return describe


def avoided_sentence(problem: Any, contrast: Any, regions: Any = None) -> str | None:
    """What the solution keeps out of that the shortest way passes (None: nothing, or a patrol,
    whose round has no single shortest way)."""
    if problem.mission.is_patrol:
        return None
    ids = route_ids(problem.mdp, contrast.solution.policy)
    return avoided_words(problem.nav, ids, regions)


def with_sentence(text: str, sentence: str | None) -> str:
    """``sentence`` added at the end of the first paragraph (the plan's)."""
    if not sentence:
        return text
    first, sep, rest = text.partition("\n\n")
    return f"{first} {sentence}{sep}{rest}"


__all__: Sequence[str] = ("is_lattice", "route_ids", "metre_events", "describer", "avoided_sentence",
                          "with_sentence")
