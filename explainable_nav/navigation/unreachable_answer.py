""""Why can't you get there?" answered (issue 25): what blocks the goal, and the plan once opened.

:func:`why_unreachable_change` (two maps, as ``explain-change`` takes them) and
:func:`why_unreachable_grid` (an occupancy grid and its roadmap parameters) return a plain
:class:`UnreachableAnswer`: ``status`` ``blocked`` (``elements`` is the fewest map elements whose
change makes a plan exist, ``problem`` / ``plan`` the mission and its optimal plan once they are
changed), ``reachable`` (the mission has a plan as the map is: nothing blocks it) or ``apart``
(no change of the candidate elements connects it). The search is in
:mod:`~explainable_nav.navigation.unreachable` and
:mod:`~explainable_nav.navigation.unreachable_grid`; this module solves and words it.

>>> from explainable_nav.navigation.mission import load_mission_and_map
>>> from explainable_nav.navigation.domain import find_config
>>> from explainable_nav.navigation.map import NavMap
>>> mission, before = load_mission_and_map(find_config("missions/hurry.yaml"))
>>> g = before.graph.copy(); g.remove_edges_from(list(g.edges("lab")))
>>> ans = why_unreachable_change(before, NavMap(g, before.name), mission)
>>> ans.status, len(ans.elements)
('blocked', 1)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterable, Mapping, Sequence

import networkx as nx
import numpy as np

from explainable_nav.core.results import Plan
from explainable_nav.core.solve import optimal_plan
from explainable_nav.errors import InputError
from explainable_nav.navigation.builder import NavProblem, build
from explainable_nav.navigation.domain import DomainConstants
from explainable_nav.navigation.mission import Mission
from explainable_nav.navigation.map import MapError, NavMap
from explainable_nav.navigation.policy_io import describe_route
from explainable_nav.navigation.roadmap import Grid, RoadmapParams
from explainable_nav.navigation.unreachable import Blockers, Element, change_blockers, restored
from explainable_nav.navigation.unreachable_grid import grid_blockers, roadmap_after_clearing

#: At most this many cells are named one by one; the rest are counted.
CELLS_NAMED = 4


@dataclass(frozen=True)
class UnreachableAnswer:
    """The answer as plain data (for the CLI, JSON and the ROS Ask service)."""

    mission: Mission
    status: str  # "blocked" | "reachable" | "apart"
    elements: tuple[Element, ...] = ()
    problem: NavProblem | None = None
    plan: Plan | None = None
    values: Mapping[str, float] = field(default_factory=dict)
    route: str = ""
    source: str = "change"  # "change" (two maps) | "grid"
    cell_values: Mapping[tuple[int, int], int] = field(default_factory=dict)
    exact: bool = True  # the elements are proven the fewest


def targets_of(mission: Mission) -> list[str]:
    """The locations that must connect: start and goal, or a patrol's waypoints."""
    return list(dict.fromkeys([mission.start] + ([mission.goal] if mission.goal else list(mission.waypoints))))


def _has_plan(nav: NavMap, mission: Mission) -> bool:
    """Whether the targets connect on ``nav`` (the builder's own check, without its error)."""
    targets = targets_of(mission)
    if any(t not in nav.graph for t in targets):
        return False
    return all(nx.has_path(nav.graph, targets[0], t) for t in targets[1:])


def _solved(mission: Mission, status: str, blockers: Blockers, nav: NavMap, domain: DomainConstants | None,
            source: str, **kw) -> UnreachableAnswer:
    problem = build(nav, mission, domain)
    plan = optimal_plan(problem.mdp)
    values, _ = problem.values(plan)
    return UnreachableAnswer(mission, status, blockers.elements, problem, plan, values,
                             describe_route(problem.mdp, plan.policy), source, **kw)


def why_unreachable_change(before: NavMap, after: NavMap, mission: Mission,
                           domain: DomainConstants | None = None) -> UnreachableAnswer:
    """What, of the elements removed between ``before`` and ``after``, keeps ``mission`` from a
    plan on ``after``: the fewest to restore, and the optimal plan once they are restored."""
    if _has_plan(after, mission):
        return _solved(mission, "reachable", Blockers((), True), after, domain, "change")
    blockers = change_blockers(before, after, targets_of(mission))
    if not blockers.connected:
        return UnreachableAnswer(mission, "apart", source="change")
    return _solved(mission, "blocked", blockers, restored(before, after, blockers.elements), domain, "change")


def why_unreachable_grid(grid: Grid, params: RoadmapParams, mission: Mission, area_mask: Grid | None = None,
                         density_mask: Grid | None = None,
                         domain: DomainConstants | None = None) -> UnreachableAnswer:
    """The fewest occupied or unknown cells of ``grid`` to clear so that the goal mission has a
    plan on its roadmap, and the optimal plan on the roadmap rebuilt with them cleared."""
    if mission.is_patrol:
        raise MapError("mission: why-unreachable on a grid answers goal missions; for a patrol ask about each "
                       "leg's goal")
    assert mission.goal is not None
    blockers = grid_blockers(grid, params, mission.start, mission.goal)
    if not blockers.connected:
        return UnreachableAnswer(mission, "apart", source="grid")
    nav = roadmap_after_clearing(grid, params, blockers, area_mask, density_mask)
    if not (mission.start in nav.graph and mission.goal in nav.graph
            and nx.has_path(nav.graph, mission.start, mission.goal)):
        # the search reads the grid as given: a roadmap that inflates obstacles itself still blocks
        raise MapError("grid: clearing the cells in the way did not connect start and goal on the rebuilt "
                       "roadmap; when the roadmap inflates obstacles by a robot radius, give the inflated grid "
                       "(and no radius) to why-unreachable")
    status = "blocked" if blockers.elements else "reachable"
    return _solved(mission, status, blockers, nav, domain, "grid", exact=blockers.exact,
                   cell_values={e.cell: int(grid.data[e.cell]) for e in blockers.elements})


# --- words and JSON ----------------------------------------------------------------------------

def _and(items: Sequence[str]) -> str:
    items = list(items)
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def element_names(answer: UnreachableAnswer, regions: Mapping[str, Iterable[str]] | None = None) -> list[str]:
    """The blocking set by name: a region whose every location is in it by the region's name."""
    locs = {e.name for e in answer.elements if e.kind == "location"}
    names, used = [], set()
    for name, members in (regions or {}).items():
        members = set(members)
        if len(members) > 1 and members <= locs and not members & used:
            names.append(name)
            used |= members
    names += [e.name for e in answer.elements if e.kind != "location" or e.name not in used]
    return names


def _blocks(answer: UnreachableAnswer, regions) -> str:
    """What blocks the way, as a clause."""
    if answer.source == "grid":
        cells = answer.elements
        occupied = sum(1 for e in cells if answer.cell_values.get(e.cell, 100) >= 0)
        kind = "occupied" if occupied == len(cells) else ("unknown" if occupied == 0 else "occupied or unknown")
        shown = [e.name for e in cells[:CELLS_NAMED]]
        more = len(cells) - len(shown)
        where = _and(shown + ([f"{more} more"] if more else []))
        noun = "the cell" if len(cells) == 1 else f"{len(cells)} cells"
        return f"{noun} at {where} {'is' if len(cells) == 1 else 'are'} {kind}"
    parts = []
    locs = {e.name for e in answer.elements if e.kind == "location"}
    for name in element_names(answer, regions):
        if name in locs or (regions and name in regions):
            parts.append(f"{name} is no longer free")
        else:
            parts.append(f"the corridor {name} is gone")
    return _and(parts)


def unreachable_text(answer: UnreachableAnswer, regions: Mapping[str, Iterable[str]] | None = None) -> str:
    """The answer in words: "I cannot get to lab: the corridor s2-lab is gone; if it were open
    again I would take elevator => s2 => lab (58 seconds, ...)."."""
    m = answer.mission
    target = f"get to {m.goal}" if m.goal else "patrol " + ", ".join(m.waypoints)
    if answer.status == "reachable":
        tail = f": I would take {answer.route} ({_caption(answer)})." if answer.plan is not None else "."
        return f"I can {target}; nothing blocks the way{tail}"
    if answer.status == "apart":
        what = "clearing any cells" if answer.source == "grid" else "restoring everything removed from the map"
        return f"I cannot {target}, and {what} would not connect it."
    n = len(answer.elements)
    if answer.source == "grid":
        opened = "it were free" if n == 1 else "they were free"
    else:
        opened = ("it were open again" if n == 1 else "they were open again")
    hedge = "" if answer.exact else " (perhaps not the fewest that would do)"
    return (f"I cannot {target}: {_blocks(answer, regions)}{hedge}; if {opened} I would take {answer.route} "
            f"({_caption(answer)}).")


def _caption(answer: UnreachableAnswer) -> str:
    from explainable_nav.explain.facts import ExplanationFacts, PlanFacts
    from explainable_nav.explain.captions import plan_caption
    from explainable_nav.navigation.wording import NAV_WORDING

    problem = answer.problem
    assert problem is not None and answer.plan is not None
    qa, ev = problem.values(answer.plan)
    plan = PlanFacts(qa=dict(qa), events={k: dict(v) for k, v in ev.items()}, policy=answer.route)
    facts = ExplanationFacts(problem.mdp.criterion, problem.mdp.qas, plan, per=problem.per)
    return plan_caption(facts, plan, NAV_WORDING)


def unreachable_json(answer: UnreachableAnswer, regions: Mapping[str, Iterable[str]] | None = None) -> dict:
    """``{"status", "source", "exact", "elements": [{"kind", "name", "ends", "cell"}], "names", "plan",
    "route", "values", "text"}``."""
    from explainable_nav.navigation.explanation import plan_json

    return {"status": answer.status, "source": answer.source, "exact": answer.exact,
            "elements": [{"kind": e.kind, "name": e.name, "ends": list(e.ends),
                          "cell": list(e.cell) if e.cell is not None else None} for e in answer.elements],
            "names": element_names(answer, regions),
            "plan": plan_json(answer.problem, answer.plan) if answer.plan is not None else None,
            "route": answer.route, "values": dict(answer.values), "text": unreachable_text(answer, regions)}


#: The largest grid (cells) searched for what blocks a failed goal before its error goes out: the
#: search runs in the solve, and past this size it would hold the ERROR back for seconds.
FAILED_GOAL_CELLS = 2_500


def failed_goal_words(grid: Grid | None, params: RoadmapParams | None, mission: Mission,
                      area_mask: Grid | None = None, density_mask: Grid | None = None,
                      domain: DomainConstants | None = None) -> str:
    """What to add to the error of a goal with no plan: the fewest cells in the way and the plan
    once they are free, in words; "" when there is no grid to search (a map file), it is too
    large (:data:`FAILED_GOAL_CELLS`) or the search cannot say (it never hides the error itself)."""
    if grid is None or params is None or np.asarray(grid.data).size > FAILED_GOAL_CELLS:
        return ""
    try:
        got = why_unreachable_grid(grid, params, mission, area_mask, density_mask, domain)
    except InputError:
        return ""
    return unreachable_text(got) if got.status in ("blocked", "apart") else ""
