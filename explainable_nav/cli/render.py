"""`explainable-nav render`: a picture of the robot's plan and each alternative on the map.

One panel per plan (``--overlay``: all on one map, a colour each), PNG or SVG by the
suffix of ``--out``. Full-speed legs are blue, slower legs light blue; circles, squares and
pentagons are public, semi-private and private areas; bars beside a corridor are obstacles.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from explainable_nav.cli import UserError
from explainable_nav.cli.nav_args import add_order_arg, add_problem_args, load_problem
from explainable_nav.navigation.pictures import FORMATS, drawn_plans, legs_from_steps, render, save
from explainable_nav.navigation.explanation import explain
from explainable_nav.navigation.policy_io import plan_steps
from explainable_nav.navigation.profiles import parse_order


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "render", help="draw the plan and its alternatives on the map (PNG or SVG)",
        description="Plan a navigation mission, find its alternatives and draw them on the map: "
                    "one panel per plan with its QA values, and a legend.")
    add_problem_args(p)
    p.add_argument("--out", required=True, metavar="FILE", help="output picture, .png or .svg")
    add_order_arg(p)
    p.add_argument("--overlay", action="store_true", help="draw every plan on one map, a colour per plan")
    p.add_argument("--solution-only", action="store_true", help="draw the solution alone")
    p.add_argument("--dpi", type=float, default=100.0, help="pixels per inch of a PNG (default 100)")
    return p


def run(args: argparse.Namespace) -> int:
    out = Path(args.out)
    if not 10 <= args.dpi <= 1000:
        raise UserError(f"--dpi: {args.dpi:g} must be between 10 and 1000")
    if out.suffix.lower() not in FORMATS:
        raise UserError(f"--out: '{out}' must end in .png or .svg")
    if not out.parent.is_dir():
        raise UserError(f"--out: folder '{out.parent}' does not exist; create it or choose another path")
    problem = load_problem(args)
    ex = explain(problem, parse_order(args.order) if args.order else None)
    contrast, mission = ex.contrast, problem.mission
    plans = [contrast.solution] + [a.plan for a in contrast.alternatives]
    panels = drawn_plans(ex.facts, [legs_from_steps(plan_steps(problem.mdp, p.policy)) for p in plans])
    if args.solution_only:
        panels = panels[:1]
    if mission.is_patrol:
        loop = " → ".join(mission.waypoints + mission.waypoints[:1])
        title = f"{mission.name or 'patrol'}: {loop}, repeated"
        fig = render(problem.nav, panels, waypoints=mission.waypoints, overlay=args.overlay, title=title)
    else:
        title = f"{mission.name or 'mission'}: {mission.start} → {mission.goal}"
        fig = render(problem.nav, panels, start=mission.start, goal=mission.goal, overlay=args.overlay,
                     title=title)
    try:
        save(fig, out, dpi=args.dpi)
    except OSError as exc:
        raise UserError(f"--out: cannot write '{out}': {exc.strerror or exc}") from None
    print(out)
    return 0
