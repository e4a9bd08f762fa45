"""Explain time per study mission: solution + every alternative + the text, in-process.

Usage: python bench/bench_explain.py [--repeat N] [--shared DIR]

For each of the 48 study questions of ../shared/xplanning (the participant's mission),
times ``explain`` (optimal plan, one constrained MILP per explored QA, facts and the
``paper`` text) on an already built MDP, and separately the build (map + mission -> MDP).
Prints per-mission times and the median and p95 over missions. Target: median <= 30 ms.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

from explainable_nav.navigation.builder import build
from study import add_shared_arg, study_questions  # bench/study.py, beside this script
from explainable_nav.navigation.explanation import explain
from explainable_nav.navigation.formats import load_map
from explainable_nav.navigation.mission import load_mission


def percentile(xs: list[float], q: float) -> float:
    s = sorted(xs)
    i = min(len(s) - 1, max(0, round(q * (len(s) - 1))))
    return s[i]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="runs per mission; the fastest counts (default 3)")
    add_shared_arg(ap)
    args = ap.parse_args()
    questions = study_questions(args.shared)
    explain_ms, build_ms = [], []
    for q in questions:
        mission = load_mission(q / f"{q.name.replace('question-', '')}.json")
        nav = load_map(mission.map_path)
        t0 = time.perf_counter()
        problem = build(nav, mission)
        build_ms.append((time.perf_counter() - t0) * 1e3)
        best = float("inf")
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            ex = explain(problem)
            best = min(best, (time.perf_counter() - t0) * 1e3)
        explain_ms.append(best)
        print(f"{q.name:22s} states {problem.mdp.n_states:3d} rows {problem.mdp.n_rows:4d} "
              f"alternatives {len(ex.contrast.alternatives)}  explain {best:7.1f} ms")
    print(f"\nexplain over {len(questions)} study missions (best of {args.repeat}): "
          f"median {statistics.median(explain_ms):.1f} ms, p95 {percentile(explain_ms, 0.95):.1f} ms, "
          f"max {max(explain_ms):.1f} ms  (target: median <= 30 ms)")
    print(f"build (map + mission -> MDP): median {statistics.median(build_ms):.1f} ms, "
          f"p95 {percentile(build_ms, 0.95):.1f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
