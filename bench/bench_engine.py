"""Engine benchmark (prints figures, asserts nothing): generated MDPs from 100 to 10,000
states; the time of the optimal solve, of one constrained problem per QA (theta = 0.99 x the
solution's value, the QA's weight demoted as for an alternative) by each ``--methods``
(auto: the portfolio of solve_constrained: branch-and-bound, then HiGHS, then the search
again if HiGHS has no proof; branch: the search alone; milp: HiGHS on eq. 1/2), of the
occupation LP they both relax to (solved cold), and the ratio to that LP ("x12.3"), the
gap between the answer and the LP bound, and "unproven" where a clipped big-M leaves
HiGHS's "optimal" without proof.

    python bench/bench_engine.py                      # all sizes, both criteria
    python bench/bench_engine.py --sizes 100 1000 --criterion total --time-limit 30 --methods auto milp

Models:
- total: a slippery grid (moves go sideways w.p. 0.1 each), goal in the far corner;
  travel time per move by terrain (1-3 s), collisions (count) on cluttered cells,
  intrusiveness (nonstandard) on entering semi-private / private cells.
- average: a patrol ring with docks; 'step' moves on w.p. 0.9 (else stays), 'dash' jumps
  two cells w.p. 0.7 (else one), docks can 'rest' (forever: a recurrent class of its own);
  energy, collisions, intrusiveness and idle steps, per step.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

from explainable_nav.core.alternatives import demoted_weights
from explainable_nav.core.constrained.methods import METHODS, solve_constrained, solve_relaxation
from explainable_nav.core.model import MDP, QA, build_mdp
from explainable_nav.core.results import Constraint
from explainable_nav.core.solve import optimal_plan

LEVELS = {"public": 0.0, "semi_private": 1.0, "private": 3.0}


def slippery_grid(n_states: int, seed: int = 0) -> MDP:
    rng = np.random.default_rng(seed)
    w = max(2, int(round(math.sqrt(n_states))))
    h = max(2, int(round(n_states / w)))
    goal = (w - 1, h - 1)
    terrain = rng.choice([1.0, 1.0, 2.0, 3.0], size=(w, h))
    clutter = rng.random((w, h)) < 0.25
    area = rng.choice(list(LEVELS), p=[0.7, 0.2, 0.1], size=(w, h))
    name = lambda x, y: "goal" if (x, y) == goal else f"c{x}_{y}"
    clip = lambda x, y: (min(max(x, 0), w - 1), min(max(y, 0), h - 1))
    tr = []
    for x in range(w):
        for y in range(h):
            if (x, y) == goal:
                continue
            for a, (dx, dy) in {"E": (1, 0), "W": (-1, 0), "N": (0, 1), "S": (0, -1)}.items():
                nxt: dict[str, float] = {}
                intr: dict[str, float] = {}
                coll = 0.0
                for (ex, ey), p in (((dx, dy), 0.8), ((dy, dx), 0.1), ((-dy, -dx), 0.1)):
                    tx, ty = clip(x + ex, y + ey)
                    nxt[name(tx, ty)] = nxt.get(name(tx, ty), 0.0) + p
                    coll += p * (0.2 if clutter[tx, ty] else 0.0)
                    intr[area[tx, ty]] = intr.get(area[tx, ty], 0.0) + p
                tr.append((name(x, y), a, nxt, {"time": float(terrain[x, y]), "collision": coll,
                                                "intrusiveness": intr}))
    qas = [QA("time", "standard", weight=1.0, unit="second", scale=3.0),
           QA("collision", "count", weight=2.0),
           QA("intrusiveness", "nonstandard", weight=1.0, levels=LEVELS, scale=3.0)]
    return build_mdp("total", {name(0, 0): 1.0}, qas, tr, goals=["goal"], offset=1e-4)


def patrol_ring(n_states: int, seed: int = 0) -> MDP:
    rng = np.random.default_rng(seed)
    n = max(3, n_states)
    dock = rng.random(n) < 0.05
    dock[0] = True
    clutter = rng.random(n) < 0.2
    area = rng.choice(list(LEVELS), p=[0.7, 0.2, 0.1], size=n)
    name = lambda i: f"p{i % n}"
    tr = []
    for i in range(n):
        j, k = (i + 1) % n, (i + 2) % n
        tr.append((name(i), "step", {name(i): 0.1, name(j): 0.9},
                   {"energy": 1.0, "intrusiveness": {area[j]: 0.9, area[i]: 0.1} if area[i] != area[j]
                    else {area[j]: 1.0}}))
        tr.append((name(i), "dash", {name(k): 0.7, name(j): 0.3},
                   {"energy": 2.0, "collision": 0.2 * (0.7 * clutter[k] + 0.3 * clutter[j]),
                    "intrusiveness": {area[k]: 0.7, area[j]: 0.3} if area[k] != area[j] else {area[k]: 1.0}}))
        if dock[i]:  # resting forever is an absorbing class of its own: multichain
            tr.append((name(i), "rest", {name(i): 1.0}, {"energy": 0.1, "idle": 1.0}))
    qas = [QA("energy", "standard", weight=1.0, unit="joule"), QA("collision", "count", weight=3.0),
           QA("intrusiveness", "nonstandard", weight=1.0, levels=LEVELS, scale=3.0),
           QA("idle", "count", weight=2.0)]
    return build_mdp("average", {name(0): 1.0}, qas, tr)


def bench(mdp: MDP, label: str, time_limit: float, mip_gap: float, methods: list[str]) -> None:
    t0 = time.perf_counter()
    sol = optimal_plan(mdp)
    t_opt = time.perf_counter() - t0
    print(f"{label:8s} {mdp.n_states:6d} states {mdp.n_rows:6d} rows  optimal {t_opt * 1e3:9.1f} ms  "
          f"cost {sol.cost:.6g}", flush=True)
    for qa in mdp.qa_names:
        theta = 0.99 * sol.qa[qa]
        k = [Constraint(qa, theta)]
        w = demoted_weights(mdp, qa)
        lp_res = solve_relaxation(mdp, k, w, time_limit=time_limit)  # the occupation LP, cold
        line = f"    {qa:14s} theta {theta:10.5g}  LP {lp_res.seconds * 1e3:8.1f} ms"
        for method in methods:
            res = solve_constrained(mdp, k, w, time_limit=time_limit, mip_start=sol.policy, mip_gap=mip_gap,
                                    method=method)
            ratio = res.seconds / lp_res.seconds if lp_res.seconds > 0 else float("inf")
            gap = ""
            if res.objective is not None and lp_res.objective is not None:
                gap = f" gap {100 * (res.objective - lp_res.objective) / max(abs(res.objective), 1e-12):.3f}%"
            proof = "" if res.proven or res.status.value != "optimal" else " unproven"
            line += (f" | {method} {res.seconds * 1e3:9.1f} ms [{res.status.value}{proof}] x{ratio:.1f}{gap}")
        print(line, flush=True)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[100, 300, 1000, 3000, 10000])
    ap.add_argument("--criterion", choices=["total", "average", "both"], default="both")
    ap.add_argument("--time-limit", type=float, default=60.0, help="seconds per MILP")
    ap.add_argument("--mip-gap", type=float, default=1e-9, help="relative gap (default: exact for HiGHS; the search stops at 1e-6 at the finest)")
    ap.add_argument("--methods", nargs="+", choices=METHODS, default=["auto"],
                    help="solve_constrained methods to time (e.g. auto milp: the search against HiGHS)")
    args = ap.parse_args(argv)
    for n in args.sizes:
        if args.criterion in ("total", "both"):
            bench(slippery_grid(n), "grid", args.time_limit, args.mip_gap, args.methods)
        if args.criterion in ("average", "both"):
            bench(patrol_ring(n), "patrol", args.time_limit, args.mip_gap, args.methods)
    return 0


if __name__ == "__main__":
    sys.exit(main())
