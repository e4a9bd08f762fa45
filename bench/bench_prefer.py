"""How close one correction gets a misaligned robot to the participant's priorities (the study).

Usage: python bench/bench_prefer.py [--shared DIR] [--sizes 10k,100k [--ros]]

With --sizes, instead: the inference at building scale beside one plain explanation of the same
mission, CLI, in-process and (--ros) over the Prefer service (prefer_scale.py, beside this script).

For each of the 48 study questions of ../shared/xplanning and each misaligned robot (answer key
"no"), starting from the robot's own weights:

- ``aligned``: the user chooses the aligned robot's plan (agent 0, optimal for the participant);
  infer_weights gives the closest weights that make it the robot's plan. Printed: how far the
  robot's prices were from the participant's before (baseline) and after, as the L1 norm of
  relative differences of prices per unit of travel time (sum over collision and intrusiveness
  of |r - r_participant| / r_participant, r = price / travel time price), and the ratio after /
  before (< 1: the correction moved the robot towards the participant).
- ``offered``: the realistic case: the user only sees the robot's own explanation and picks the
  offered alternative that is cheapest under the participant's profile (if it beats the robot's
  plan for them). Counted: how often the robot's plan after that one correction is optimal for the
  participant (the answer key's test: same policy or cost within 1e-5).

Also prints the time of one inference beside one plain solve (optimal_plan) of the same model,
measured in the same run, and their ratio. Every figure is from one run: the inference is exact,
so only the times vary between runs.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time

import numpy as np

from explainable_nav.core.inverse.infer import infer_weights
from explainable_nav.core.policy import evaluate
from explainable_nav.core.solve import optimal_plan
from explainable_nav.navigation.builder import build
from study import add_shared_arg, study_questions  # bench/study.py, beside this script
from explainable_nav.navigation.explanation import contrast_for
from explainable_nav.navigation.formats import load_map
from explainable_nav.navigation.mission import load_mission
from explainable_nav.navigation.policy_io import load_original_policy
from explainable_nav.navigation.preference import ALIGNED_TOLERANCE, transfer


def ratios(mdp, weights) -> np.ndarray:
    """Prices of collision and intrusiveness per unit of travel-time price."""
    w = mdp.weight_vector(weights) / mdp.scales
    return w[1:] / w[0]


def price_gap(mdp, weights, participant: np.ndarray) -> float:
    return float(np.sum(np.abs(ratios(mdp, weights) - participant) / participant))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_shared_arg(ap)
    ap.add_argument("--sizes", help="comma-separated grid sizes (1k, 10k, 22k, 100k): the scale benchmark instead")
    ap.add_argument("--ros", action="store_true", help="with --sizes: also over the Prefer service (DDS)")
    args = ap.parse_args()
    if args.sizes:
        from prefer_scale import run  # bench/prefer_scale.py, beside this script

        return run([s.strip() for s in args.sizes.split(",") if s.strip()], args.ros)
    questions = study_questions(args.shared)
    before_all, after_all, ms, solve_ms = [], [], [], []
    n_robots = n_offered = n_reached = n_ok = 0
    print(f"{'question':22s} robots  price gap before -> after (mean)  ratio  offered: reached/picked")
    for q in questions:
        user_m = load_mission(q / f"{q.name.replace('question-', '')}.json")
        nav = load_map(user_m.map_path)
        user = build(nav, user_m)
        part = ratios(user.mdp, None)
        best_cost = optimal_plan(user.mdp).cost
        key = json.loads((q / "answerKey.json").read_text())
        before, after = [], []
        picked = reached = 0
        for agent in sorted(q.glob("explanation-agent*")):
            k = agent.name.split("agent")[1]
            if key[f"agentPolicy{k}"] != "no":
                continue
            ex = json.loads(next(agent.glob("*_explanation.json")).read_text())
            robot_m = load_mission(agent / ex["Mission"])
            robot = build(nav, robot_m)
            aligned = load_original_policy(robot.mdp, q / "agentPolicy0.json")
            t0 = time.perf_counter()
            corr = infer_weights(robot.mdp, aligned)
            ms.append((time.perf_counter() - t0) * 1e3)
            t0 = time.perf_counter()
            optimal_plan(robot.mdp)  # the baseline: one plain solve of the same model
            solve_ms.append((time.perf_counter() - t0) * 1e3)
            n_robots += 1
            n_ok += corr.status == "changed" and corr.planner_agrees
            before.append(price_gap(robot.mdp, None, part))
            after.append(price_gap(robot.mdp, corr.weights, part))
            # the offered case: the robot's own alternatives, judged with the participant's costs
            contrast = contrast_for(robot)
            own = evaluate(user.mdp, transfer(contrast.solution.policy, robot, user)).cost
            costs = [(evaluate(user.mdp, transfer(a.plan.policy, robot, user)).cost, a) for a in contrast.alternatives]
            cheaper = [(c, a) for c, a in costs if c < own - ALIGNED_TOLERANCE]
            if not cheaper:
                continue
            picked += 1
            _, choice = min(cheaper, key=lambda ca: ca[0])
            c2 = infer_weights(robot.mdp, choice.plan.policy)
            if not c2.ok:
                continue
            new_plan = optimal_plan(robot.mdp, c2.weights)
            cost_for_user = evaluate(user.mdp, transfer(new_plan.policy, robot, user)).cost
            reached += abs(cost_for_user - best_cost) <= ALIGNED_TOLERANCE
        n_offered += picked
        n_reached += reached
        before_all += before
        after_all += after
        b, a = statistics.mean(before), statistics.mean(after)
        print(f"{q.name:22s} {len(before):6d}  {b:16.3f} -> {a:6.3f}         {a / b:5.2f}  {reached:7d}/{picked}")
    b, a = statistics.mean(before_all), statistics.mean(after_all)
    print(f"\n{n_robots} misaligned robots; choosing agent 0's plan made it the robot's plan for {n_ok} of them")
    print(f"price gap to the participant (L1 of relative differences of price ratios): mean before {b:.3f}, "
          f"after {a:.3f}, ratio {a / b:.2f}; median before {statistics.median(before_all):.3f}, "
          f"after {statistics.median(after_all):.3f}")
    print(f"offered alternatives: for {n_offered} robots one was cheaper for the participant; choosing it "
          f"reached the participant's optimal plan for {n_reached} ({100 * n_reached / max(1, n_offered):.0f}%)")
    ratio = statistics.median(i / b for i, b in zip(ms, solve_ms))
    print(f"one inference: median {statistics.median(ms):.1f} ms, max {max(ms):.1f} ms; one optimal_plan of the "
          f"same model: median {statistics.median(solve_ms):.1f} ms; inference / solve, median ratio {ratio:.1f} "
          "(times: this run only)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
