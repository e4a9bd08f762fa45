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


def route_moves(mdp: Any, policy: Any) -> tuple[list[str], list[float]]:
    """The locations a plan passes in order (a patrol: one round), the first included, and the
    speed of each move between them."""
    steps = [st for st in plan_steps(mdp, policy) if st["action"] == "moveTo"]
    if not steps:
        return [], []
    return [str(steps[0]["location"])] + [str(st["target"]) for st in steps], [float(st["speed"]) for st in steps]


def route_ids(mdp: Any, policy: Any) -> list[str]:
    """The locations a plan passes in order (a patrol: one round), the first included."""
    return route_moves(mdp, policy)[0]


def level_metres(navmap: Any, ids: Sequence[str], levels: Any) -> dict[str, float]:
    """Metres driven into each intrusiveness level along the route ``ids``: a move counts in the
    level of the area it arrives in (``levels``: area kind -> (level name, penalty), the domain's
    :attr:`~explainable_nav.navigation.domain.DomainConstants.levels`). ROS-free, like
    :func:`route_texts`."""
    out: dict[str, float] = {}
    for a, b in zip(ids, ids[1:]):
        level = levels[navmap.location(b).area][0]
        out[level] = out.get(level, 0.0) + navmap.corridor(a, b).length
    return out


def metre_events(problem: Any, plan: Any, events: dict) -> dict:
    """``events`` with the intrusiveness levels as metres driven into each kind of area along the
    plan's route (per round for a patrol, whose :func:`route_ids` are one round)."""
    if "intrusiveness" not in events:
        return events
    ids = route_ids(problem.mdp, plan.policy)
    metres = level_metres(problem.nav, ids, problem.domain.levels)
    return {**events, "intrusiveness": {**{lv: 0.0 for lv in events["intrusiveness"]}, **metres}}


def _box(navmap: Any) -> tuple[float, float, float, float]:
    xs = [loc.x for loc in navmap.locations]
    ys = [loc.y for loc in navmap.locations]
    return (min(xs), min(ys), max(xs), max(ys))


def route_texts(navmap: Any, routes: Sequence[Sequence[str]], regions: Any = None,
                speeds: Sequence[Sequence[float]] | None = None) -> list[str]:
    """How the paper-style text refers to each plan on a lattice map (or with a regions layer):
    ``routes`` are the plans' location ids in order, the solution's first, ``speeds`` (optional)
    each move's speed along them; each route is told in words
    (:func:`~explainable_nav.navigation.route_words.route_words`), each alternative also by how it
    differs from the solution's (the regions it uses instead, where it leaves and rejoins the
    route, the metres of private areas and obstacles, and at full speed through obstacles, it
    drives more or less).

    Needs no MDP and no ROS: the ROS explainer can call it with the routes of an ``Explanation``
    message (``ros.messages.route``, each move's ``PolicyStep.speed``) and a
    :class:`~explainable_nav.navigation.map.NavMap` of the context's roadmap."""
    box = _box(navmap)
    full = max((v for sp in speeds for v in sp), default=None) if speeds else None

    def pos(i: str) -> tuple[float, float]:
        loc = navmap.location(i)
        return (loc.x, loc.y)

    out = []
    for k, ids in enumerate(routes):
        text = route_words([pos(i) for i in ids], box, regions)
        if k:
            pair = (speeds[0], speeds[k]) if speeds else None
            text += "; " + difference_words(routes[0], ids, pos, regions, navmap, pair, full)
        out.append(text)
    return out


def describer(problem: Any, contrast: Any, regions: Any = None) -> Callable[[Any], str]:
    """How the text refers to a plan of ``contrast``: :func:`route_texts` of the plans' routes."""
    plans = [contrast.solution] + [a.plan for a in contrast.alternatives]
    moves = [route_moves(problem.mdp, p.policy) for p in plans]
    texts = route_texts(problem.nav, [ids for ids, _ in moves], regions, [sp for _, sp in moves])
    by = {id(p): t for p, t in zip(plans, texts)}
    return lambda plan: by[id(plan)]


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


__all__: Sequence[str] = ("is_lattice", "route_moves", "route_ids", "level_metres", "metre_events", "route_texts", "describer",
                          "avoided_sentence", "with_sentence")
