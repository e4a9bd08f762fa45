"""Arguments the navigation subcommands share: --map, --mission, --domain, --order."""

from __future__ import annotations

import argparse
from typing import Any

from explainable_nav.navigation.builder import NavProblem, build
from explainable_nav.navigation.domain import DomainConstants
from explainable_nav.navigation.formats import load_mission_and_map


def add_problem_args(p: argparse.ArgumentParser, mission_help: str = "mission file") -> None:
    p.add_argument("--map", metavar="MAP", help="map file: the original's JSON or our YAML "
                   "(default: the map the mission names)")
    p.add_argument("--mission", metavar="MISSION", help=f"{mission_help}: the original's JSON or our YAML "
                   "(default: the embedded config/missions/default.yaml)")
    p.add_argument("--domain", metavar="DOMAIN", help="domain constants YAML (default: the embedded "
                   "config/domain.yaml, else the original's values)")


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


def load_problem(args: argparse.Namespace) -> NavProblem:
    mission, nav = load_mission_and_map(args.mission, args.map)
    return build(nav, mission, DomainConstants.load(args.domain))
