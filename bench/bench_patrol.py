"""Patrols at building scale: a 3- and a 5-waypoint patrol explained on a random lattice floor,
beside one goal explanation on the same map (the ratio), in-process.

Usage: python bench/bench_patrol.py [--sizes 1k,10k] [--seed 0]

Maps: an n x n lattice, 1 m apart, with 10 % of the cells missing (kept connected: the first
row and column stay), random areas, densities and corridor lengths (1, 1.5 or 2 m); the study's
prices (travel time 1, collision 10 at scale 0.1, intrusiveness 11) and the default limits. The
patrols visit the map's corners and centre; the goal mission goes from the first waypoint to
the second. Printed per size: the locations, the build and explanation times of each mission
(patrols on the round graph, navigation/rounds.py), the ratio of each patrol's total to the goal's,
each alternative (proven, or its gap), and the peak RSS of the process. Figures are one run on a
shared machine: compare the ratios, measured in the same run, rather than the absolute times.
"""

from __future__ import annotations

import argparse
import resource
import sys
import time

import numpy as np

from explainable_nav.navigation.builder import build
from explainable_nav.navigation.explanation import explain
from explainable_nav.navigation.mission import Mission
from explainable_nav.navigation.map import NavMap
from explainable_nav.navigation.profiles import Price, PriceProfile

PRICES = PriceProfile({"travel_time": Price(1), "collision": Price(10, 0.1), "intrusiveness": Price(11)})
SIZES = {"1k": 32, "10k": 105, "100k": 333}  # lattice side: ~1k, ~10k, ~100k locations after the holes


def lattice(side: int, seed: int) -> NavMap:
    """The random floor of the module docstring, from arrays."""
    rng = np.random.default_rng(seed)
    keep = rng.random((side, side)) >= 0.1
    keep[0, :] = keep[:, 0] = True
    idx = np.full((side, side), -1, dtype=np.int64)
    idx[keep] = np.arange(int(keep.sum()))
    ii, jj = np.nonzero(keep)
    a, b = [], []
    for di, dj in ((1, 0), (0, 1)):
        src = idx[:side - di, :side - dj]
        dst = idx[di:, dj:]
        ok = (src >= 0) & (dst >= 0)
        a.append(src[ok])
        b.append(dst[ok])
    a, b = np.concatenate(a), np.concatenate(b)
    ids = [f"c{i}_{j}" for i, j in zip(ii.tolist(), jj.tolist())]
    return NavMap.from_arrays(ids, ii.astype(float), jj.astype(float), rng.integers(0, 3, ii.size), a, b,
                              rng.choice([1.0, 1.5, 2.0], a.size), rng.integers(0, 3, a.size), name=f"lattice{side}")


def waypoints(nav: NavMap, side: int, k: int) -> tuple[str, ...]:
    """k of: the corner at the origin, the far end of the first row, the centre, the far end of the
    first column, and the location nearest the far corner."""
    far = max(nav.graph.nodes, key=lambda v: sum(map(int, v[1:].split("_"))))
    near_centre = min(nav.graph.nodes, key=lambda v: sum(abs(int(p) - side // 2) for p in v[1:].split("_")))
    return ("c0_0", f"c{side - 1}_0", near_centre, f"c0_{side - 1}", far)[:k]


def timed_explain(nav: NavMap, mission: Mission) -> tuple[float, float, object]:
    t0 = time.perf_counter()
    problem = build(nav, mission)
    t1 = time.perf_counter()
    ex = explain(problem)
    return t1 - t0, time.perf_counter() - t1, ex


def one_size(label: str, seed: int) -> None:
    side = SIZES[label]
    t0 = time.perf_counter()
    nav = lattice(side, seed)
    print(f"{label}: {len(nav.graph):,} locations, {nav.graph.number_of_edges():,} corridors "
          f"(map {time.perf_counter() - t0:.2f} s)")
    wps = waypoints(nav, side, 5)
    gb, ge, _ = timed_explain(nav, Mission("goal", PRICES, wps[0], goal=wps[1]))
    goal = gb + ge
    print(f"  goal {wps[0]} -> {wps[1]}: build {gb:.2f} s, explain {ge:.2f} s, total {goal:.2f} s (1.00x)")
    for k in (3, 5):
        b, e, ex = timed_explain(nav, Mission("patrol", PRICES, wps[0], waypoints=wps[:k]))
        p = ex.problem
        what = "round graph" if p.rounds is not None else "clocked model"
        print(f"  patrol of {k} ({what}, {p.mdp.n_states:,} states): build {b:.2f} s, explain {e:.2f} s, "
              f"total {b + e:.2f} s ({(b + e) / goal:.2f}x the goal)")
        c = ex.contrast
        sol = p.values(c.solution)[0]
        print("    solution per round: " + ", ".join(f"{q} {v:.4g}" for q, v in sol.items()))
        for a in c.alternatives:
            v = p.values(a.plan)[0]
            print(f"    alternative for {a.improves}: {a.improves} {v[a.improves]:.4g} per round, {a.optimality}")
        for s in c.skipped:
            print(f"    {s.qa}: {s.reason.value}")
    print(f"  peak RSS so far {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="1k,10k", help="comma-separated of " + ", ".join(SIZES))
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    sizes = [s for s in args.sizes.split(",") if s]
    bad = [s for s in sizes if s not in SIZES]
    if bad:
        print(f"--sizes: unknown size {bad[0]!r}; use {', '.join(SIZES)}", file=sys.stderr)
        return 2
    print("one run each; times on a shared 2-core machine, compare the ratios")
    for s in sizes:
        one_size(s, args.seed)
    return 0


if __name__ == "__main__":
    sys.exit(main())
