"""`explainable-nav options`: "what are my options?": the exact Pareto front of routes.

Every route that no other route beats on all QAs at once (explainable_nav.core.pareto), up to
``--max-points``, each with its figures and how it differs from the robot's plan; ``--qa``
names the two QAs to plot (``--out front.svg`` or ``.png``). The robot's plan and each of its
paper alternatives are points of this front. With ``--json``::

    {"qas": [...], "per": null | "patrol round",
     "points": [{"values": {qa: value}, "cost", "route", "adds": [loc], "drops": [loc], "is_plan"}]}
"""

from __future__ import annotations

import argparse
import json
from typing import Any

from explainable_nav.cli import UserError
from explainable_nav.cli.nav_args import add_problem_args, load_problem
from explainable_nav.navigation.questions import matching_options, options, options_json


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "options", help="every non-dominated route (the exact Pareto front) with its figures, as a list or a plot",
        description="List the routes no other route beats on every QA at once, with their figures and how "
                    "each differs from the robot's plan; plot two QAs against each other with --out.")
    add_problem_args(p)
    p.add_argument("--qa", metavar="QA,QA", default="travel_time,intrusiveness",
                   help="the two QAs to plot (default travel_time,intrusiveness)")
    p.add_argument("--max-points", type=int, default=50, metavar="N", help="list at most N routes (default 50)")
    p.add_argument("--out", metavar="FILE", help="write the plot to FILE (.svg or .png)")
    p.add_argument("--json", action="store_true", help="print the front as JSON")
    return p


def run(args: argparse.Namespace) -> int:
    if args.max_points < 1:
        raise UserError(f"--max-points: {args.max_points} must be at least 1")
    problem = load_problem(args)
    axes = tuple(q.strip() for q in args.qa.split(",") if q.strip())
    if len(axes) != 2 or len(set(axes)) != 2:
        raise UserError(f"--qa: name two different QAs, e.g. travel_time,intrusiveness (got '{args.qa}')")
    for q in axes:
        if q not in problem.mdp.qa_names:
            raise UserError(f"--qa: unknown QA '{q}'; known: {', '.join(problem.mdp.qa_names)}")
    if args.out and not args.out.lower().endswith((".svg", ".png")):
        raise UserError(f"--out: '{args.out}' must end in .svg or .png")
    opts = options(problem, max_points=args.max_points)
    if args.out:
        from explainable_nav.navigation.explanation import contrast_for
        from explainable_nav.navigation.front_plot import plot_front

        contrast = contrast_for(problem)
        alts = [o for o in matching_options(problem, opts, [a.plan for a in contrast.alternatives]) if o is not None]
        plot_front(problem, opts, axes, args.out, alternatives=alts)
    if args.json:
        print(json.dumps(options_json(problem, opts), indent=2, allow_nan=False))
        return 0
    names = problem.mdp.qa_names
    per = f" (per {problem.per})" if problem.per else ""
    print(f"{len(opts)} route(s) no other route beats on every QA{per}: " + ", ".join(names))
    for i, o in enumerate(opts, 1):
        mark = "  <- my plan" if o.is_plan else ""
        diff = ""
        if not o.is_plan:
            diff = (f" [via {', '.join(o.adds) or '-'}; not {', '.join(o.drops) or '-'}]" if o.adds or o.drops
                    else " [same places, other speeds]")
        print(f"{i:3d}. " + ", ".join(f"{q} {o.values[q]:.4g}" for q in names) + f"{diff}{mark}")
    return 0
