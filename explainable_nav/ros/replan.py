"""The ``replay --replan`` hook: re-solve what a recorded planner acted on, in the recorded order.

The planner records everything a re-plan needs (see :mod:`~explainable_nav.ros.planner_node`):
all its parameters at start-up and each accepted change (``/planner/parameter_changes``), the
grids it received, and each request it took on (``/planner/requests``: plan id, goal, start).
This hook feeds them through the same :class:`~explainable_nav.ros.planning.Planning` and the
same words (:func:`~explainable_nav.ros.words.explanation_text`) as the nodes. A request
the recording never finished (superseded by a newer goal, or stopped) is skipped: its status
stream has no DONE or ERROR for that plan id. A request that re-planned the same mission (its
``replan`` reason set) is followed by why the plan changed, as the explainer says it.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from explainable_nav.core.documents import is_file
from explainable_nav.core.model import ModelError
from explainable_nav.errors import InputError
from explainable_nav.navigation.domain import DomainConstants
from explainable_nav.navigation.formats import load_map
from explainable_nav.navigation.map import NavMap
from explainable_nav.navigation.problem_context import ProblemContext
from explainable_nav.navigation.regions import load_regions
from explainable_nav.navigation.profiles import QA_NAMES
from explainable_nav.navigation.roadmap import build_roadmap
from explainable_nav.ros.messages import grid_from_msg, solved_msg
from explainable_nav.ros.common import (CONTEXT_TOPIC, EXPLANATION_TOPIC, PARAMETERS_TOPIC, PLAN_TOPIC,
                                        REQUESTS_TOPIC, STATUS_TOPIC)
from explainable_nav.navigation.change import ReplanReason
from explainable_nav.ros.context import context_of, from_msg
from explainable_nav.ros.names import absolute
from explainable_nav.ros.plan_change import change_text, plan_change_msg
from explainable_nav.ros.words import explanation_text
from explainable_nav.ros.planning import (ROADMAP_PARAMETERS, Planning, Snapper, Solved, check_settings,
                                          plan_change_of, roadmap_params)

GRIDS = (("map_topic", "map"), ("area_mask_topic", "area_mask"), ("density_mask_topic", "density_mask"))


def navmap_from_context(context: ProblemContext) -> NavMap:
    """The roadmap a planner published in its context (used when its map file is gone)."""
    return NavMap.build(context.locations, context.corridors, name="recorded")


class _Replanner:
    def __init__(self, parameters: dict[str, Any], contexts: list[ProblemContext]) -> None:
        self.p = dict(parameters)
        self.grids: dict[str, Any] = {}
        self.nav: NavMap | None = None
        self.dirty = False
        self.contexts = contexts
        self.constants = DomainConstants.load(self.p.get("domain_file") or None)
        self.announced: Solved | None = None  # the last plan published, as the planner keeps it

    def planning(self) -> Planning:
        settings = check_settings({q: self.p[f"cost.{q}"] for q in QA_NAMES}, self.p["alternatives.order"],
                                  self.p["alternatives.time_limit"])
        return Planning(self.constants, settings)

    def navmap(self) -> NavMap:
        if self.p.get("map_file"):
            if self.nav is None:
                path = Path(self.p["map_file"])
                grid = roadmap_params({n: self.p[n] for n in ROADMAP_PARAMETERS if n in self.p})
                self.nav = load_map(path, grid) if is_file(path) else navmap_from_context(self._context())
            return self.nav
        if self.dirty or self.nav is None:
            if "map" not in self.grids:
                raise ModelError("the recording has no map grid before this goal")
            self.nav = build_roadmap(self.grids["map"], roadmap_params({n: self.p[n] for n in ROADMAP_PARAMETERS if n in self.p}),
                                     self.grids.get("area_mask"), self.grids.get("density_mask"), name="roadmap")
            self.dirty = False
        return self.nav

    def regions(self) -> Any:
        """The planner's regions layer: its file, or (the file gone) the regions its context carried."""
        path = self.p.get("regions_file") or ""
        if path and is_file(Path(path)):
            return load_regions(path, "regions_file")
        return self.contexts[0].region_lookup() if path and self.contexts else None

    def _context(self) -> ProblemContext:
        if not self.contexts:
            raise ModelError(f"map file '{self.p['map_file']}' is gone and the recording has no context")
        return self.contexts[0]

    def solve(self, request: dict[str, Any], style: str) -> list[str]:
        """The explanation of the request's plan and, for a re-plan that changed it, why it changed."""
        nav = self.navmap()
        if request.get("patrol"):
            solved = self.planning().solve_patrol(nav, tuple(request["patrol"]), int(request["plan_id"]))
        else:
            start, goal = Snapper(nav).endpoints(request.get("start"), request["goal"], float(self.p["snap_tolerance"]),
                                                 absolute(self.p.get("initialpose_topic", "initialpose")))
            solved = self.planning().solve(nav, start, goal, int(request["plan_id"]))
        lattice = not self.p.get("map_file")
        context = context_of(solved, self.p.get("frame_id", "map"), lattice=lattice, regions=self.regions())
        texts = [explanation_text(solved_msg(solved), context, style)]
        announced, self.announced = self.announced, solved
        change = plan_change_of(announced, solved, ReplanReason(request["replan"]), lattice) \
            if request.get("replan") and announced is not None else None
        if change is not None:
            msg = plan_change_msg(change, solved.mdp.qas, announced.navmap, solved.navmap,
                                  criterion=solved.mdp.criterion.value, per=solved.problem.per)
            texts += [t for t in [change_text(msg, context, style)] if t]
        return texts


def replan(inputs: Any) -> list[str]:
    """Re-solve the recorded inputs; the explanation texts the explainer would publish, in order."""
    finished = {m.plan_id for _, m in inputs.decoded(STATUS_TOPIC) if m.state in (2, 3)}  # DONE, ERROR
    # A published plan is finished too: a node stopped right after publishing it may not have
    # recorded its DONE status yet (seen under load: the explainer's explanation, no DONE).
    finished |= {m.plan_id for _, m in inputs.decoded(PLAN_TOPIC)}
    styles = [m.style or "paper" for _, m in inputs.decoded(EXPLANATION_TOPIC) if m.text]
    contexts = [from_msg(m) for _, m in inputs.decoded(CONTEXT_TOPIC)]  # typed, or an old recording's JSON
    r: _Replanner | None = None
    texts: list[str] = []
    explained = 0  # plans explained so far: the index of the next one's recorded style
    for rec, msg in inputs.decoded():
        if rec.topic == PARAMETERS_TOPIC:
            data = json.loads(msg.data)
            if data.get("initial") or r is None:
                r = _Replanner(data["parameters"], contexts)
            else:
                r.p.update(data["parameters"])
                if any(n.startswith("roadmap.") for n in data["parameters"]):
                    r.dirty = True
        elif r is None:
            continue
        elif rec.type_name == "nav_msgs/msg/OccupancyGrid":
            for param, key in GRIDS:
                if param in r.p and rec.topic == absolute(r.p[param]):
                    try:
                        r.grids[key] = grid_from_msg(msg, key)
                        r.dirty = True
                    except ModelError:
                        pass  # the planner rejected it too
        elif rec.topic == REQUESTS_TOPIC:
            request = json.loads(msg.data)
            if request["plan_id"] not in finished:
                continue
            try:
                texts += r.solve(request, styles[explained] if explained < len(styles) else "paper")
                explained += 1
            except InputError:  # a model, a setting or a pose refused
                continue  # an error then (recorded as an ERROR status), an error now: no explanation either way
    return texts
