"""`explainable-nav prefer`: the user picks one of the robot's alternatives; the new priorities.

The robot plans the mission and finds its alternatives (as ``explain`` does); ``--choose`` names
one, by the QA it improves or by its number (1 = the first); ``--route`` names any plan by its
locations instead (the cheapest plan along them). The command prints the weights
closest to the mission's under which that alternative is the robot's plan, and what the robot
would say. With ``--json``::

    {"status": "changed" | "unchanged" | "impossible", "reference": qa, "distance": L1 of relative changes,
     "previous": {qa: weight}, "weights": {qa: weight}, "previous_prices": {qa: weight / scale},
     "prices": {...}, "planner_agrees": bool, "chosen": plan, "blocker": plan | null,
     "dominated": bool, "detail": str, "text": str}

and when impossible also ``"tied"`` (the blocker only ties with it where it comes closest),
``"strengths"``, ``"rivals"`` and ``"nearest"`` (docs/cli.md).

Exit status 1 when no weights make the alternative the plan (the text says why).
Weights are the profile's scaling constants k (the cost adds k x value / scale); prices are
cost units per unit of a QA, what the planner node's ``cost.*`` parameters hold.

Named like ros/prefer.py: the same Prefer at two levels, this the command, that the service.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

from explainable_nav.cli import UserError
from explainable_nav.cli.nav_args import add_order_arg, add_problem_args, load_problem
from explainable_nav.errors import PreferenceError
from explainable_nav.navigation.correction import choose, correct, correction_json, route_policy
from explainable_nav.navigation.explanation import contrast_for
from explainable_nav.navigation.profiles import parse_order


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "prefer", help="pick one of the robot's alternatives: the closest priorities that make it the plan",
        description="Plan a mission, find its alternatives, and for the one named by --choose find the "
                    "weights closest to the mission's (least total relative change, travel time kept) "
                    "under which it is the robot's optimal plan; say what changed.")
    add_problem_args(p)
    add_order_arg(p)
    which = p.add_mutually_exclusive_group(required=True)
    which.add_argument("--choose", metavar="QA|N",
                       help="the alternative: the QA it improves (travel_time, collision, intrusiveness) or "
                            "its number, 1 = the first")
    which.add_argument("--route", metavar="LOC,LOC,...",
                       help="instead of an alternative, the cheapest plan along these locations, start first")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    return p


def run(args: argparse.Namespace) -> int:
    order = parse_order(args.order) if args.order else None
    problem = load_problem(args)
    planned = None
    try:
        if args.route:
            policy = route_policy(problem.mdp, [r.strip() for r in args.route.split(",") if r.strip()])
        else:
            contrast = contrast_for(problem, order)
            policy, planned = choose(contrast, args.choose).policy, contrast.solution.policy
    except PreferenceError as exc:  # the plan --choose or --route names is not there: say which flag
        raise UserError(f"--{exc}") from None
    nc = correct(problem, policy, planned=planned)
    if args.json:
        print(json.dumps(correction_json(problem, nc), indent=2, allow_nan=False))
        return 0 if nc.correction.ok else 1
    c = nc.correction
    print(nc.text if nc.text is not None else c.detail or c.status)
    names = problem.mdp.qa_names
    print("weights: " + ", ".join(f"{q} {c.previous[q]:.6g} -> {c.weights[q]:.6g}" for q in names)
          + f" ({c.reference} kept; relative change {c.distance:.4g})")
    return 0 if c.ok else 1
