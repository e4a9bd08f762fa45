"""`explainable-nav why-unreachable`: "why can't you get there?".

The goal of ``--mission`` has no plan on ``--map`` (default: the mission's map) as it is now;
``--before`` is the map before it changed (as ``explain-change --map`` takes it). The answer
names the fewest locations and corridors removed since whose restoring gives a plan, and that
plan's route and figures (explainable_nav.navigation.unreachable_answer). With ``--json``::

    {"status": "blocked" | "reachable" | "apart", "source": "change",
     "elements": [{"kind": "location" | "corridor", "name", "ends", "cell"}], "names",
     "plan": plan | null, "route", "values", "text"}

Exit status 0 when it found what blocks the goal, 1 when the goal is in fact reachable (it says
so) or nothing on the earlier map would connect it, 2 for bad input.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

from explainable_nav.cli import UserError
from explainable_nav.cli.nav_args import add_problem_args
from explainable_nav.navigation.domain import DomainConstants
from explainable_nav.navigation.formats import load_map, load_mission_and_map
from explainable_nav.navigation.unreachable_answer import (UnreachableAnswer, targets_of, unreachable_json,
                                                           unreachable_text, why_unreachable_change)


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "why-unreachable", help="why the goal has no plan: the fewest map elements in the way, and the plan "
                                "once they are open",
        description=__doc__.split("\n\n")[1], formatter_class=argparse.RawDescriptionHelpFormatter)
    add_problem_args(p)
    p.add_argument("--before", metavar="OLD_MAP", help="the map before it changed: its removed locations and "
                                                        "corridors are the candidates")
    p.add_argument("--json", action="store_true", help="print the answer as JSON")
    return p


def answer(args: argparse.Namespace) -> UnreachableAnswer:
    mission, nav = load_mission_and_map(args.mission, args.map)
    domain = DomainConstants.load(args.domain)
    if args.before is None:
        before = nav
        missing = [t for t in targets_of(mission) if t not in nav.graph]
        if missing:
            nav.require(missing[0], "mission")
    else:
        before = load_map(args.before)
    result = why_unreachable_change(before, nav, mission, domain)
    if result.status != "reachable" and args.before is None:
        raise UserError(f"--before: '{mission.goal or ', '.join(mission.waypoints)}' is not reachable on map "
                        f"'{nav.name}'; give --before OLD_MAP, the map before it changed, to find what blocks it")
    return result


def run(args: argparse.Namespace) -> int:
    result = answer(args)
    if args.json:
        print(json.dumps(unreachable_json(result), indent=2, allow_nan=False))
    else:
        print(unreachable_text(result))
    return 0 if result.status == "blocked" else 1
