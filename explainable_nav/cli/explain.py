"""`explainable-nav explain`: a navigation plan, its Pareto alternatives, and why the robot chose it.

With ``--json``::

    {"mission": {...}, "order": [qa, ...],
     "solution": {"qa": {"travel_time", "collision", "intrusiveness"},
                  "events": {"intrusiveness": {"non-intrusive", "somewhat-intrusive", "very-intrusive"}},
                  "cost", "policy": [{"location", "speed", "action", "target"}]},
     "alternatives": [{... same ..., "improves": qa, "threshold": θ, "gains": {...}, "losses": {...},
                       "proven_optimal"}],   # "gap", "optimality" too when not proven optimal
     "skipped": [{"qa", "reason", "detail", "threshold"}],   # threshold: the θ an infeasible QA missed
     "explanation": text}

A patrol's values are per patrol round (``"per": "patrol round"``; the per-step averages
are under ``"per_step"``). Gains, losses and θ are in the same units: the figures the text and
the ``Explanation`` message state (:mod:`explainable_nav.core.figures`).
"""

from __future__ import annotations

import argparse
import json
from typing import Any

from explainable_nav.cli.nav_args import add_order_arg, add_problem_args, add_regions_arg, load_problem, load_regions_arg
from explainable_nav.navigation.explanation import explain, explanation_json, plan_json
from explainable_nav.navigation.profiles import parse_order


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "explain", help="explain a navigation plan: the solution, its alternatives, the tradeoffs",
        description="Plan a navigation mission, find one Pareto-optimal alternative per QA and explain "
                    "in words why the robot chose its plan.")
    add_problem_args(p)
    add_regions_arg(p)
    p.add_argument("--style", choices=("paper", "xplanning"), default="paper",
                   help="wording: 'paper' (default) or the original's stored texts ('xplanning')")
    add_order_arg(p)
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    return p


def run(args: argparse.Namespace) -> int:
    order = parse_order(args.order) if args.order else None
    problem = load_problem(args)
    ex = explain(problem, order, style=args.style, regions=load_regions_arg(args))
    if args.json:
        print(json.dumps(explanation_json(ex), indent=2, allow_nan=False))
    elif ex.text is not None:
        print(ex.text)
    else:  # verbaliser not installed: the numbers alone
        print(json.dumps(plan_json(problem, ex.contrast.solution)["qa"], indent=2))
    return 0
