"""Bounds for deterministic policies above the randomised LP: the Lagrangian sweep against the
Lagrangian branching of core.constrained.lagrange (prints figures, asserts nothing).

Per shared benchmark model (../shared/benchmarks, skipped when absent) and QA: theta = 0.99 x the
solution's value, the QA's weight demoted as for an alternative. Printed, each one run: the sweep's
bound (for one constraint the randomised optimum) and best policy, then the branching's bound and
best policy after ``--nodes`` node sweeps or ``--limit`` seconds, each gap to the best policy
either found, and the bound's rise as a share of the sweep's gap (the baseline, same run).

    python bench/bench_bounds.py --models pow rov --nodes 15 --limit 120
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_scip import FILES, GENERATED, alternative_problems, models  # noqa: E402

from explainable_nav.core.constrained.lagrange import lagrangian_branching, lagrangian_sweep  # noqa: E402
from explainable_nav.core.constrained.milp import base_model  # noqa: E402
from explainable_nav.core.results import relative_gap  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", nargs="+", default=["pow", "rov"], choices=[*GENERATED, *FILES])
    ap.add_argument("--nodes", type=int, default=15, help="node sweeps of the branching")
    ap.add_argument("--limit", type=float, default=120.0, help="seconds for the branching")
    ap.add_argument("--qas", nargs="+", default=None, help="only these QAs")
    args = ap.parse_args(argv)
    for _, mdp, sol in models(args.models):
        for qa, theta, k, w in alternative_problems(mdp, sol, args.qas):
            base, c_obj = base_model(mdp, k, w)
            t0 = time.perf_counter()
            root = lagrangian_sweep(mdp, k, c_obj, base.vmax, time_limit=args.limit)
            t1 = time.perf_counter()
            br = lagrangian_branching(mdp, k, c_obj, base.vmax, time_limit=args.limit, node_limit=args.nodes,
                                      root=root)
            t2 = time.perf_counter()
            vals = [v for v in (root.value, br.value) if v is not None]
            if not vals or root.bound is None:
                print(f"  {qa:14s} theta {theta:<10.6g} no policy found (sweep {t1 - t0:.1f} s)", flush=True)
                continue
            best = min(vals)
            g0, g1 = relative_gap(best, root.bound), relative_gap(best, br.bound)
            rise = (br.bound - root.bound) / (best - root.bound) if best > root.bound else 0.0
            print(f"  {qa:14s} theta {theta:<10.6g} sweep: bound {root.bound:.8g} policy {root.value:.8g} "
                  f"{t1 - t0:.1f} s | branching ({br.stopped or 'done'}, {br.solves - root.solves} solves): "
                  f"bound {br.bound:.8g} policy {br.value:.8g} {t2 - t1:.1f} s | gap to best {best:.8g}: "
                  f"{100 * g0:.3g} % -> {100 * g1:.3g} % (bound closes {100 * rise:.3g} % of the sweep's gap)",
                  flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
