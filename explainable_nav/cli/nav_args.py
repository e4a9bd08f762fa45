"""Arguments the navigation subcommands share: --map, --mission, --domain, --order."""

from __future__ import annotations

import argparse
from typing import Any

from explainable_nav.navigation.builder import NavProblem, build
from explainable_nav.navigation.domain import DomainConstants
from explainable_nav.core.model import ModelError
from explainable_nav.navigation.mission import load_mission_and_map
from explainable_nav.navigation.roadmap import RoadmapParams


def add_problem_args(p: argparse.ArgumentParser, mission_help: str = "mission file") -> None:
    p.add_argument("--map", metavar="MAP", help="map file: the original's JSON, our YAML, a map_server map "
                   "YAML (PGM/PNG) or our roadmap file naming one with its masks (default: the map the mission names)")
    p.add_argument("--mission", metavar="MISSION", help=f"{mission_help}: the original's JSON or our YAML "
                   "(default: the embedded config/missions/default.yaml)")
    p.add_argument("--domain", metavar="DOMAIN", help="domain constants YAML (default: the embedded "
                   "config/domain.yaml, else the original's values)")
    grid = p.add_argument_group("occupancy-grid maps (a map_server YAML; a roadmap file's own values win)")
    grid.add_argument("--robot-radius", type=float, metavar="M", help="the robot's radius in metres: a corridor "
                      "exists only where the disc swept along it stays on free cells (default 0)")
    grid.add_argument("--inflation", type=float, metavar="M", help="metres of margin kept beyond the radius, as "
                      "Nav2's inflation layer (default 0)")
    grid.add_argument("--spacing", type=float, metavar="M", help="metres between lattice locations (default 1)")
    grid.add_argument("--refine", type=int, metavar="N", help="near obstacles the lattice is N times finer, so "
                      "narrow passages are kept and routes stay near the shortest (default 4; 1: one lattice)")


def add_regions_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--regions", metavar="FILE", help="regions file: named places of the map (YAML of named "
                   "polygons, or a label mask with names; docs/regions.md) that routes are told in")


def load_regions_arg(args: argparse.Namespace) -> Any:
    """The ``--regions`` file's :class:`~explainable_nav.navigation.regions.Regions`, or None."""
    if not getattr(args, "regions", None):
        return None
    from explainable_nav.navigation.regions import load_regions

    return load_regions(args.regions, "--regions")


def add_order_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--order", metavar="QA,QA,QA", help="QA exploration order for alternatives, names "
                   "travel_time, collision, intrusiveness (default: the profile's order)")


def roadmap_of(args: argparse.Namespace) -> RoadmapParams:
    """How a grid map becomes a roadmap, from --robot-radius, --inflation, --spacing and --refine."""
    from explainable_nav.cli import UserError

    given = {k: getattr(args, k, None) for k in ("robot_radius", "inflation", "spacing", "refine")}
    try:
        return RoadmapParams(**{k: (v if k == "refine" else float(v)) for k, v in given.items() if v is not None})
    except ModelError as exc:
        flag = str(exc).split(":")[0].replace("roadmap.", "--").replace("_", "-")
        raise UserError(f"{flag}: {str(exc).split(': ', 1)[1]}") from None


def load_problem(args: argparse.Namespace) -> NavProblem:
    mission, nav = load_mission_and_map(args.mission, args.map, roadmap_of(args))
    return build(nav, mission, DomainConstants.load(args.domain))
