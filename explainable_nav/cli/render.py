"""`explainable-nav render`: a picture of the robot's plan and each alternative on the map.

One panel per plan (``--overlay``: all on one map, a colour each), PNG or SVG by the
suffix of ``--out``. On a hand-made map (the study floor): full-speed legs are blue, slower legs
light blue; circles, squares and pentagons are public, semi-private and private areas; bars
beside a corridor are obstacles. On an occupancy-grid map (a map_server YAML, our roadmap file,
a route-graph file naming its map) the grid is the background, its masks translucent overlays,
each plan one line (alternatives dashed) and no location is drawn one by one
(:mod:`~explainable_nav.navigation.lattice_pictures`).

A change of plan (``--new-map``, ``--new-mission``, ``--new-profile`` or ``--start``, as
``explain-change`` takes them): one panel on the new map, the old route grey and dashed, the
corridors that changed on it in red, the new route in blue, and the explanation as its caption.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from explainable_nav.cli import UserError
from explainable_nav.core.documents import exists, is_dir, is_file
from explainable_nav.core.limits import check_number
from explainable_nav.cli.nav_args import (add_order_arg, add_problem_args, add_regions_arg, load_problem,
                                          load_regions_arg, roadmap_of)
from explainable_nav.navigation.pictures import FORMATS, DrawnPlan, Leg, drawn_plans, legs_from_steps, render, save
from explainable_nav.navigation.explanation import explain
from explainable_nav.navigation.policy_io import plan_steps
from explainable_nav.navigation.profiles import parse_order
from explainable_nav.navigation.roadmap import RoadmapParams


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "render", help="draw the plan and its alternatives on the map (PNG or SVG)",
        description="Plan a navigation mission, find its alternatives and draw them on the map: "
                    "one panel per plan with its QA values, and a legend.")
    add_problem_args(p)
    add_regions_arg(p)
    p.add_argument("--out", required=True, metavar="FILE", help="output picture, .png or .svg")
    add_order_arg(p)
    p.add_argument("--overlay", action="store_true", help="draw every plan on one map, a colour per plan")
    p.add_argument("--solution-only", action="store_true", help="draw the solution alone")
    p.add_argument("--dpi", type=float, default=100.0, help="pixels per inch of a PNG (default 100)")
    change = p.add_argument_group("a change of plan (as explain-change takes it)")
    change.add_argument("--new-map", metavar="MAP", help="the changed map: draw the old route greyed beside the new")
    change.add_argument("--new-mission", metavar="MISSION", help="the changed mission (same goal, other prices)")
    change.add_argument("--new-profile", metavar="PROFILE", help="new prices: a profile file")
    change.add_argument("--start", metavar="LOCATION", help="the robot's location when it re-plans")
    return p


def _is_change(args: argparse.Namespace) -> bool:
    return bool(args.new_map or args.new_mission or args.new_profile or args.start)


def _change_figure(args: argparse.Namespace) -> Any:
    from explainable_nav.cli.explain_change import problems, words
    from explainable_nav.navigation.change import explain_change

    if args.overlay or args.solution_only or args.order:
        raise UserError("--overlay, --solution-only and --order do not apply to a change of plan (one panel)")
    old, new = problems(args)
    change = explain_change(old, new)
    text = words(change, new, "paper") or f"My plan stays the same ({change.old_route})."
    new_plan = DrawnPlan("new plan", tuple(Leg(*leg) for leg in change.new_legs), text)
    old_plan = DrawnPlan("old plan", tuple(Leg(*leg) for leg in change.old_legs))
    m = new.mission
    ends = dict(waypoints=m.waypoints) if m.is_patrol else dict(start=m.start, goal=m.goal)
    return render(new.nav, [new_plan], greyed=[old_plan], highlight=change.changed_corridors, gone=old.nav,
                  title=f"{m.name or 'mission'}: why the plan changed", **ends)


def run(args: argparse.Namespace) -> int:
    out = Path(args.out)
    check_number("dpi", args.dpi, "--dpi")
    if out.suffix.lower() not in FORMATS:
        raise UserError(f"--out: '{out}' must end in .png or .svg")
    if exists(out) and not is_file(out):  # writing into a FIFO would wait for a reader forever
        raise UserError(f"--out: '{out}' exists and is not a regular file; choose another path")
    if not is_dir(out.parent):
        raise UserError(f"--out: folder '{out.parent}' does not exist; create it or choose another path")
    fig = _change_figure(args) if _is_change(args) else _plans_figure(args)
    try:
        save(fig, out, dpi=args.dpi)
    except OSError as exc:
        raise UserError(f"--out: cannot write '{out}': {exc.strerror or exc}") from None
    print(out)
    return 0


def floor_of(map_path: Any, roadmap: RoadmapParams) -> dict[str, Any]:
    """What a map file is drawn on: ``grid``, ``area_mask``, ``density_mask`` and ``roadmap`` (the
    threshold and class values they are read with) of an occupancy-grid map or of a route-graph
    file naming its map; empty for a map of hand-placed locations (drawn location by location).
    ``roadmap``: the caller's settings, which a roadmap file's own values override (as the map
    was built)."""
    from collections.abc import Mapping

    from explainable_nav.navigation.domain import read_data
    from explainable_nav.navigation.grid_maps import grids_of, is_grid_map
    from explainable_nav.navigation.map_server import named_file, read_map_yaml

    p, data = read_data(map_path)
    if is_grid_map(data):
        occ, area, dens, params, _ = grids_of(p, data, roadmap)
        return dict(grid=occ, area_mask=area, density_mask=dens, roadmap=params)
    spec = data.get("route_graph") if isinstance(data, Mapping) else None
    if not (isinstance(spec, Mapping) and spec.get("map")):
        return {}
    grids = {k: read_map_yaml(named_file(p, f"route_graph.{k}", spec[k])) if spec.get(k) else None
             for k in ("map", "area_mask", "density_mask")}
    params = RoadmapParams(**{k: spec[k] for k in ("occupied_threshold", "area_values", "density_values")
                              if k in spec})
    return dict(grid=grids["map"], area_mask=grids["area_mask"], density_mask=grids["density_mask"], roadmap=params)


def _plans_figure(args: argparse.Namespace) -> Any:
    problem = load_problem(args)
    # the map file was read and checked by load_problem; read again for its grids, which the roadmap does not keep
    floor = floor_of(args.map or problem.mission.map_path, roadmap_of(args))
    regions = load_regions_arg(args)
    ex = explain(problem, parse_order(args.order) if args.order else None, regions=regions)
    contrast, mission = ex.contrast, problem.mission
    plans = [contrast.solution] + [a.plan for a in contrast.alternatives]
    panels = drawn_plans(ex.facts, [legs_from_steps(plan_steps(problem.mdp, p.policy)) for p in plans])
    if args.solution_only:
        panels = panels[:1]
    if mission.is_patrol:
        loop = " → ".join(mission.waypoints + mission.waypoints[:1])
        title = f"{mission.name or 'patrol'}: {loop}, repeated"
        fig = render(problem.nav, panels, waypoints=mission.waypoints, overlay=args.overlay, title=title,
                     regions=regions, **floor)
    else:
        title = f"{mission.name or 'mission'}: {mission.start} → {mission.goal}"
        fig = render(problem.nav, panels, start=mission.start, goal=mission.goal, overlay=args.overlay,
                     title=title, regions=regions, **floor)
    return fig
