"""`explainable-nav check-preference`: is the robot's plan the best one for the user's costs?

With ``--json``::

    {"aligned": bool, "score": best cost / robot plan's cost under the user's profile,
     "robot": plan, "best": plan, "gain": {qa: robot - best, "cost": robot - best}}

Each plan is ``{"qa", "events", "cost", "policy": [{"location", "speed", "action", "target"}]}``;
costs are under the user's profile (dollars when the profile gives prices), per round for a patrol.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

from explainable_nav.cli.nav_args import add_problem_args, load_problem
from explainable_nav.navigation.mission import load_profile
from explainable_nav.navigation.policy_io import describe_route
from explainable_nav.navigation.preference import check_preference
from explainable_nav.navigation.explanation import plan_json

LABELS = {"travel_time": ("travel time", 0), "collision": ("expected collisions", 1),
          "intrusiveness": ("intrusiveness", 0)}


def amount(qa: str, x: float) -> str:
    text = f"{x:.{LABELS[qa][1]}f}"
    if qa == "travel_time":
        return f"{text} s"
    if qa == "intrusiveness":
        return f"{text} point" + ("" if text == "1" else "s")
    return text


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "check-preference", help="is the robot's plan the best one for the user's cost profile?",
        description="The robot plans with its mission's profile; judge that plan with the user's profile: "
                    "the score (best cost / robot cost), the user's best plan and what they would gain.")
    add_problem_args(p, mission_help="the robot's mission")
    p.add_argument("--profile", metavar="USER_PROFILE", required=True,
                   help="the user's profile: our YAML (prices or preference), a mission file, or the "
                        "study's simpleCostStructure.json")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    return p


def run(args: argparse.Namespace) -> int:
    robot = load_problem(args)
    res = check_preference(robot, load_profile(args.profile))
    if args.json:
        out = {"aligned": res.aligned, "score": res.score, "robot": plan_json(res.user, res.robot),
               "best": plan_json(res.user, res.best), "gain": res.gain}
        print(json.dumps(out, indent=2, allow_nan=False))
        return 0
    per = f" per {res.user.per}" if res.user.per else ""
    if res.aligned:
        print(f"Aligned: the robot's plan is the best one for your costs (score {res.score:.4f}).")
    else:
        print(f"Not aligned: the robot's plan costs you ${res.user.cost(res.robot):.2f}{per}; the best plan "
              f"costs ${res.user.cost(res.best):.2f} (score {res.score:.4f}).")
    for label, plan in (("robot", res.robot), ("best", res.best)):
        vals, _ = res.user.values(plan)
        nums = ", ".join(f"{LABELS[q][0]} {amount(q, vals[q])}" for q in LABELS)
        print(f"  {label:5s} {describe_route(res.user.mdp, plan.policy)}\n        {nums}")
    if not res.aligned:
        g = res.gain
        better = [f"{LABELS[q][0]} by {amount(q, g[q])}" for q in LABELS if g[q] > 1e-6]
        worse = [f"{LABELS[q][0]} by {amount(q, -g[q])}" for q in LABELS if g[q] < -1e-6]
        print(f"  the best plan saves you ${g['cost']:.2f}{per}" + (f": it lowers {', '.join(better)}" if better else "")
              + (f" and raises {', '.join(worse)}" if worse else "") + ".")
    return 0
