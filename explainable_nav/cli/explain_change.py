"""`explainable-nav explain-change`: why the robot changed its plan, offline.

The announced plan is the optimal plan of ``--mission`` on ``--map``; the world then changes: a
new map (``--new-map``: densities, areas, corridors), new prices (``--new-profile`` or a whole
``--new-mission`` with the same goal) or another start (``--start``: the robot was moved). The
old plan is carried over to the new model, evaluated there exactly and contrasted with the new
plan, as the planner node does when it re-plans. With ``--json``::

    {"reason", "changes": [{"kind", "element", "before", "after"}], "changes_elsewhere",
     "old_route", "new_route", "old_before": {qa: value}, "old_after": {qa: value} | null,
     "new": {qa: value}, "not_executable", "same_plan", "explanation"}
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from typing import Any

from explainable_nav.cli import UserError
from explainable_nav.cli.nav_args import add_problem_args, roadmap_of
from explainable_nav.navigation.builder import NavProblem, build
from explainable_nav.navigation.change import PlanChange, explain_change
from explainable_nav.navigation.domain import DomainConstants
from explainable_nav.navigation.mission import load_mission_and_map, load_profile


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "explain-change", help="explain a change of plan: the old plan in the changed world against the new plan",
        description=__doc__.split("\n\n")[1], formatter_class=argparse.RawDescriptionHelpFormatter)
    add_problem_args(p, "mission file of the announced plan")
    p.add_argument("--new-map", metavar="MAP", help="the changed map (default: the same map)")
    p.add_argument("--new-mission", metavar="MISSION", help="the changed mission: same goal, other prices or start")
    p.add_argument("--new-profile", metavar="PROFILE", help="new prices: a profile file (as --profile_file of the "
                   "planner: our YAML, a mission, preference-info JSON)")
    p.add_argument("--start", metavar="LOCATION", help="the robot's location when it re-plans (default: the start)")
    p.add_argument("--style", choices=("paper", "xplanning"), default="paper", help="wording (both say the same)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    return p


def problems(args: argparse.Namespace) -> tuple[NavProblem, NavProblem]:
    """The announced problem and the changed one, from the arguments."""
    if not (args.new_map or args.new_mission or args.new_profile or args.start):
        raise UserError("nothing changed: give --new-map, --new-mission, --new-profile or --start")
    if args.new_mission and args.new_profile:
        raise UserError("give --new-mission or --new-profile, not both (a mission carries its own prices)")
    domain = DomainConstants.load(args.domain)
    grid = roadmap_of(args)
    mission, nav = load_mission_and_map(args.mission, args.map, grid)
    new_mission, new_nav = load_mission_and_map(args.new_mission or args.mission, args.new_map or args.map, grid)
    if args.new_profile:
        new_mission = dataclasses.replace(new_mission, profile=load_profile(args.new_profile))
    if args.start:
        new_mission = dataclasses.replace(new_mission, start=args.start)
    if (new_mission.kind, new_mission.goal, new_mission.waypoints) != (mission.kind, mission.goal, mission.waypoints):
        raise UserError(f"--new-mission: its goal ({new_mission.goal or ', '.join(new_mission.waypoints)}) is not the "
                        f"announced one ({mission.goal or ', '.join(mission.waypoints)}); a new goal is a new plan, "
                        "explain it with `explainable-nav explain`")
    if mission.is_patrol and args.start:
        raise UserError("--start: a patrol starts at its first waypoint; change the map or the prices instead")
    return build(nav, mission, domain), build(new_nav, new_mission, domain)


def change_json(change: PlanChange, text: str) -> dict:
    return {"reason": change.reason.value,
            "changes": [{"kind": c.kind.value, "element": c.element, "before": c.before, "after": c.after,
                         "ends": list(c.ends)}
                        for c in change.changes],
            "changes_elsewhere": change.changes_elsewhere, "old_route": change.old_route,
            "new_route": change.new_route, "old_before": dict(change.old_before),
            "old_after": None if change.old_after is None else dict(change.old_after), "new": dict(change.new),
            "not_executable": change.not_executable, "same_plan": change.same_plan, "explanation": text}


def words(change: PlanChange, new: NavProblem, style: str) -> str:
    from explainable_nav.explain.change_words import verbalize_change
    from explainable_nav.explain.facts import ChangeFacts
    from explainable_nav.navigation.wording import NAV_WORDING

    return verbalize_change(ChangeFacts.of(change, new.mdp.qas, new.mdp.criterion, new.per), style,
                            wording=NAV_WORDING)


def run(args: argparse.Namespace) -> int:
    old, new = problems(args)
    change = explain_change(old, new)
    text = words(change, new, args.style)
    if args.json:
        print(json.dumps(change_json(change, text), indent=2, allow_nan=False))
    else:
        print(text or f"My plan stays the same ({change.old_route}).")
    return 0
