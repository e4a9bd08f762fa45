"""`explainable-nav why-unreachable`: "why can't you get there?".

The goal of ``--mission`` has no plan on ``--map`` (default: the mission's map) as it is now;
``--before`` is the map before it changed (as ``explain-change --map`` takes it). The answer
names the fewest locations and corridors removed since whose restoring gives a plan, and that
plan's route and figures (explainable_nav.navigation.unreachable_answer). On an occupancy-grid
map (a map_server YAML or a roadmap file, with ``--robot-radius`` etc.) no ``--before`` is
needed: the candidates are the grid's occupied and unknown cells, the fewest to clear are named.
With ``--json``::

    {"status": "blocked" | "reachable" | "apart", "source": "change" | "grid", "exact",
     "elements": [{"kind": "location" | "corridor" | "cell", "name", "ends", "cell"}], "names",
     "plan": plan | null, "route", "values", "text"}

Exit status 0 when it found what blocks the goal, 1 when the goal is in fact reachable (it says
so) or nothing on the earlier map would connect it, 2 for bad input.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

from explainable_nav.cli import UserError
from pathlib import Path

from explainable_nav.cli.nav_args import add_problem_args, roadmap_of
from explainable_nav.navigation.domain import DomainConstants, read_data
from explainable_nav.navigation.formats import load_map
from explainable_nav.navigation.mission import load_mission, load_mission_and_map
from explainable_nav.navigation.grid_maps import grids_of, is_grid_map
from explainable_nav.navigation.unreachable_answer import (UnreachableAnswer, targets_of, unreachable_json,
                                                           unreachable_text, why_unreachable_change,
                                                           why_unreachable_grid)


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


def _grid_answer(args: argparse.Namespace) -> UnreachableAnswer | None:
    """The answer on an occupancy-grid map, or None when the map is not one."""
    mission = load_mission(args.mission)
    path = Path(args.map) if args.map else mission.map_path
    if path is None or not Path(path).is_file():
        return None  # load_mission_and_map says what is wrong
    _, data = read_data(path)
    if not is_grid_map(data):
        return None
    if args.before:
        raise UserError("--before: on an occupancy-grid map the candidates are its blocked cells; drop --before "
                        "(it takes a map of locations and corridors)")
    occ, area, density, params, _ = grids_of(Path(path), data, roadmap_of(args))
    return why_unreachable_grid(occ, params, mission, area, density, DomainConstants.load(args.domain))


def answer(args: argparse.Namespace) -> UnreachableAnswer:
    on_grid = _grid_answer(args)
    if on_grid is not None:
        return on_grid
    mission, nav = load_mission_and_map(args.mission, args.map, roadmap_of(args))
    domain = DomainConstants.load(args.domain)
    if args.before is None:
        before = nav
        missing = [t for t in targets_of(mission) if t not in nav.graph]
        if missing:
            nav.require(missing[0], "mission")
    else:
        before = load_map(args.before, roadmap_of(args))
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
