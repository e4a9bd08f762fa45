"""`explainable-nav why-not`: "why not through X / avoiding Y / along this route?".

The question is compiled as a restriction of the model and solved exactly under the robot's
own prices (explainable_nav.navigation.questions); the answer contrasts that plan with the
robot's, QA by QA, or says which part of the question no plan can meet. Places: location ids,
region names of ``--regions`` (every location inside), area kinds (public, semi-private,
private), corridors ``a-b`` (avoid only). With ``--json``::

    {"question": {"via", "avoid", "route", "words"}, "status": "answered" | "already" | "impossible",
     "reason", "solution": plan, "plan": plan | null, "gains", "losses", "extra_cost", "text"}

Exit status 1 when no plan does what was asked.
"""

from __future__ import annotations

import argparse
import json
import re
from typing import Any

from explainable_nav.cli.nav_args import add_problem_args, add_regions_arg, load_problem, load_regions_arg
from explainable_nav.navigation.questions import Question, answer_json, answer_text, ask, region_locations


def _names(text: str | None) -> tuple[str, ...]:
    # a comma inside parentheses is part of a lattice location's id, "(43, 36)"
    return tuple(t.strip() for t in re.split(r",(?![^()]*\))", text or "") if t.strip())


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "why-not", help="why not through a place, avoiding one, or along a route: the cheapest such plan "
                        "and what it trades",
        description="Find the cheapest plan under the robot's priorities that passes --via, avoids --avoid "
                    "or follows --route, and say what it would gain and lose against the robot's plan.")
    add_problem_args(p)
    p.add_argument("--via", metavar="PLACE,...", help="places to pass, in any order (locations or area kinds)")
    p.add_argument("--avoid", metavar="PLACE,...", help="places never to enter (locations, area kinds, "
                                                         "corridors written a-b)")
    p.add_argument("--route", metavar="LOC,LOC,...", help="a whole route, start first, goal last")
    add_regions_arg(p)
    p.add_argument("--json", action="store_true", help="print the answer as JSON")
    return p


def run(args: argparse.Namespace) -> int:
    question = Question(via=_names(args.via), avoid=_names(args.avoid), route=_names(args.route))
    problem = load_problem(args)
    regions = load_regions_arg(args)
    answer = ask(problem, question, region_locations(problem.nav, regions) if regions is not None else None)
    if args.json:
        print(json.dumps(answer_json(problem, answer), indent=2, allow_nan=False))
    else:
        print(answer_text(problem, answer))
    return 1 if answer.status == "impossible" else 0
