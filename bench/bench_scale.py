"""Building-scale maps and the public benchmark models: time per stage, in-process.

Usage: python bench/bench_scale.py [--sizes 1k,10k,100k|none] [--repeat 3] [--time-limit 30]
                                   [--grids 10k,100k|10k,100k,1m|none] [--no-milp] [--no-benchmarks]
                                   [--shared DIR]

Maps: a synthetic building floor as nav2's map_server publishes it (an OccupancyGrid of
0.05 m cells; 10 m x 10 m rooms with 0.1 m walls and a 2 m door in each wall; an area mask and
a density mask with one random class per room), 1 m lattice spacing with diagonals; start
and goal in opposite corners; prices travel time 1, collision 1 (scale 0.1), intrusiveness 1,
so that every QA gets an alternative. Per size (1k: 600 x 600 cells, 10k: 2,000 x 2,000,
100k: 6,400 x 6,400), in a fresh process each (so the peak memory is that size's):

- grid:  roadmap (grid + masks -> NavMap), MDP build, solution, each alternative, text, total;
- yaml:  the same roadmap written by dump_yaml_map (the compact layout), then parse (the readers'
         loader), build (data -> NavMap) and the whole first load_map; beside it the same map in
         the list layout (load_map, and libyaml's CSafeLoader alone) and as JSON
         (--yaml-sizes, default 1k and 10k);
- per alternative: its time, one csgraph dijkstra from the start on the same graph (the floor a
  constrained path cannot beat; timed back to back just before and just after the alternative,
  --repeat times each, at least 3) and the ratio of the medians; with --milp (default on up to 10k), HiGHS on
  eq. (1) (method milp) for the same problem, its time and objective beside the default's.

Checked grids (--grids; 1m, 1000 x 1000 locations, only when asked: minutes and ~GBs): the random
4-connected grid maps of test/scale_maps.py (2 m apart, each corridor kept with p = 0.85, random
areas and densities, corner to corner), written as a binary .npz map file, in a fresh process
each: map (load_map of that file), MDP build, solution, alternatives, text (prices travel time 1,
collision 1 at scale 0.1, intrusiveness 1: every QA's constrained problem is active), peak RSS,
each alternative's share of the alternatives stage (its best-value LP and its constrained solve,
timed inside that one call) against one csgraph Dijkstra from the start on the same graph, then
the check that does not use the engine (every move a corridor, start to goal, QAs recomputed
along the route, the solution's cost = a plain csgraph Dijkstra over the (location, speed) graph
built from the map's arrays, every alternative within its bound and not cheaper than the
optimum), printed beside the times. One run per size.

Benchmarks (../shared/benchmarks, skipped when absent): load, the weighted optimum's time and
value beside Storm's (read from that folder's README at run time), relative difference, and for
the total-cost models the same policy iteration with every solve by the general LU (the engine
before the SCC-order solve) and with every policy's values re-solved whole (before the re-solve of
the changed states' ancestors only), in the same run, taking turns with the engine's own.

Every figure is the median of --repeat runs (one run for 100k);
the machine is shared, so compare ratios measured in the same run rather than absolute times.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Iterator
from unittest import mock

import numpy as np

SIZES = {"1k": 600, "10k": 2000, "100k": 6400}
GRIDS = {"10k": 100, "100k": 316, "1m": 1000}  # locations per side of the checked grids
ROOT = Path(__file__).resolve().parents[1]


def building(n_cells: int, res: float = 0.05, seed: int = 0):
    """An n x n OccupancyGrid floor of 10 m rooms, with its area and density masks."""
    from explainable_nav.navigation.roadmap import Grid

    rng = np.random.default_rng(seed)
    occ = np.zeros((n_cells, n_cells), np.int8)
    room, wall, door = int(round(10 / res)), max(1, int(round(0.1 / res))), int(round(2 / res))
    for k in range(0, n_cells, room):
        occ[k:k + wall, :] = 100
        occ[:, k:k + wall] = 100
    nr = (n_cells + room - 1) // room
    for i in range(nr):
        for j in range(nr):
            r0, c0 = i * room, j * room
            d = rng.integers(wall + 1, room - door - 1)
            occ[r0:r0 + wall, c0 + d:c0 + d + door] = 0
            d = rng.integers(wall + 1, room - door - 1)
            occ[r0 + d:r0 + d + door, c0:c0 + wall] = 0
    occ[-wall:, :] = occ[:, -wall:] = occ[:wall, :] = occ[:, :wall] = 100
    area = np.full((n_cells, n_cells), -1, np.int8)
    dens = np.full((n_cells, n_cells), -1, np.int8)
    for i in range(nr):
        for j in range(nr):
            sl = np.s_[i * room:(i + 1) * room, j * room:(j + 1) * room]
            area[sl] = rng.choice([0, 0, 50, 100])
            dens[sl] = rng.choice([0, 0, 50, 100])
    return Grid(occ, res), Grid(area, res), Grid(dens, res)


def timed(fn, repeat: int):
    """(median seconds, last result) over ``repeat`` calls."""
    ts, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts), out


def one_size(label: str, repeat: int, time_limit: float, milp: bool, yaml_stage: bool = True) -> dict:
    import yaml

    from explainable_nav.core.alternatives import demoted_weights
    from explainable_nav.core.constrained.methods import solve_constrained
    from explainable_nav.core.constrained.paths import ReverseGraph
    from explainable_nav.core.results import Constraint
    from explainable_nav.core.solve import optimal_plan
    from explainable_nav.navigation.builder import build
    from explainable_nav.navigation.domain import read_data
    from explainable_nav.navigation.explanation import explain
    from explainable_nav.navigation.formats import dump_yaml_map, load_map, yaml_map
    from explainable_nav.navigation.mission import Mission
    from explainable_nav.navigation.profiles import Price, PriceProfile
    from explainable_nav.navigation.roadmap import RoadmapParams, build_roadmap
    from explainable_nav.core.alternatives import find_alternatives
    import dataclasses

    occ, area, dens = building(SIZES[label])
    out: dict = {"size": label, "cells": f"{occ.width} x {occ.height}"}
    out["roadmap"], nav = timed(lambda: build_roadmap(occ, RoadmapParams(), area, dens), repeat)
    arr = nav.arrays()
    start, goal = arr.ids[0], arr.ids[-1]
    prof = PriceProfile({"travel_time": Price(1), "collision": Price(1, 0.1), "intrusiveness": Price(1)})
    mission = Mission("goal", prof, start, goal)
    out["locations"], out["corridors"] = len(arr.ids), int(arr.dst.size // 2)
    out["build"], problem = timed(lambda: build(nav, mission), repeat)
    mdp = problem.mdp
    out["states"], out["rows"] = mdp.n_states, mdp.n_rows
    settings = dataclasses.replace(problem.settings(), time_limit=time_limit)

    def solve_all():
        # a fresh MDP each time: the per-MDP caches (proper rows, graph layouts) count too
        m = build(nav, mission).mdp
        t0 = time.perf_counter()
        sol = optimal_plan(m, time_limit=time_limit)
        t1 = time.perf_counter()
        c = find_alternatives(m, settings, solution=sol)
        t2 = time.perf_counter()
        p2 = dataclasses.replace(problem, mdp=m)
        explain(p2, contrast=c)
        t3 = time.perf_counter()
        return (t1 - t0, t2 - t1, t3 - t2), c

    runs = []
    for _ in range(repeat):
        runs.append(solve_all())
    out["solution"] = statistics.median(r[0][0] for r in runs)
    out["alternatives"] = statistics.median(r[0][1] for r in runs)
    out["text"] = statistics.median(r[0][2] for r in runs)
    out["total"] = out["roadmap"] + out["build"] + out["solution"] + out["alternatives"] + out["text"]
    contrast = runs[-1][1]
    out["skipped"] = [(s.qa, s.reason.value) for s in contrast.skipped]
    # per alternative: the default method again on its own, one dijkstra, HiGHS
    rows = np.flatnonzero(np.diff(mdp.P.indptr) == 1)
    g = ReverseGraph(mdp.n_states, np.array([int(np.flatnonzero(mdp.initial)[0])]),
                     mdp.P[rows].indices.astype(np.int64), mdp.sa_state[rows])  # forward, from the start
    w = mdp.cost()[rows]
    alts, dijkstras = [], []
    for a in contrast.alternatives:
        wts = demoted_weights(mdp, a.improves, settings.demote)
        cons = [Constraint(a.improves, a.threshold)]
        # the baseline just before and just after the alternative, so that a change of the
        # machine's speed during the run moves both; back to back, as the floor is a warm
        # Dijkstra (one right after an alternative runs up to 1.4x slower at 1k: cold caches)
        before = [timed(lambda: g.dijkstra(w), 1)[0] for _ in range(max(repeat, 3))]
        t_auto, r_auto = timed(lambda: solve_constrained(mdp, cons, wts, time_limit=time_limit, method="auto",
                                                         mip_start=contrast.solution.policy), max(repeat, 3))
        after = [timed(lambda: g.dijkstra(w), 1)[0] for _ in range(max(repeat, 3))]
        t_dij = statistics.median(before + after)
        dijkstras.append(t_dij)
        item = {"qa": a.improves, "seconds": t_auto, "dijkstra": t_dij, "ratio_dijkstra": t_auto / t_dij,
                "objective": r_auto.objective, "status": r_auto.status.value, "proven": r_auto.proven}
        if milp:
            t_m, r_m = timed(lambda: solve_constrained(mdp, cons, wts, time_limit=time_limit, method="milp",
                                                       mip_start=contrast.solution.policy), 1)
            item.update(milp_seconds=t_m, milp_objective=r_m.objective, milp_status=r_m.status.value)
        alts.append(item)
    out["per_alternative"] = alts
    out["dijkstra"] = statistics.median(dijkstras) if dijkstras else timed(lambda: g.dijkstra(w), 3)[0]
    out["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # before the YAML stage
    if not yaml_stage:
        return out
    # YAML: our map format as dump_yaml_map writes it (the compact layout), parse and build
    # separately and the whole first load_map; then the list layout of the same map (older files)
    # and the same map as JSON, each loaded in the same run.
    reps = 1 if label == "100k" else repeat
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "floor.yaml"
        path.write_text(dump_yaml_map(nav))
        out["yaml_mb"] = path.stat().st_size / 1e6
        t_parse, (_, data) = timed(lambda: read_data(path), reps)
        out["yaml_parse"] = t_parse
        out["yaml_build"], _ = timed(lambda: yaml_map(data, str(path), "floor"), repeat)
        out["yaml_load"], compact = timed(lambda: load_map(path), reps)
        listed = {"name": nav.name,
                  "locations": [{"id": v.id, "x": v.x, "y": v.y, "area": v.area.value} for v in nav.locations],
                  "corridors": [{"from": c.a, "to": c.b, "length": c.length, "density": c.density.value}
                                for c in nav.corridors]}
        lpath = Path(d) / "floor_list.yaml"
        lpath.write_text(yaml.safe_dump(listed, sort_keys=False))
        out["list_mb"] = lpath.stat().st_size / 1e6
        out["list_parse_csafe"], _ = timed(lambda: yaml.load(lpath.read_text(), Loader=yaml.CSafeLoader), reps)
        out["list_load"], loaded = timed(lambda: load_map(lpath), reps)
        assert loaded.graph.number_of_nodes() == compact.graph.number_of_nodes() == nav.graph.number_of_nodes()
        # the same map in JSON (load_map reads our schema from a .json file too)
        jpath = Path(d) / "floor.json"
        jpath.write_text(json.dumps(listed))
        out["json_mb"] = jpath.stat().st_size / 1e6
        out["json_load"], loaded = timed(lambda: load_map(jpath), reps)
        assert loaded.graph.number_of_nodes() == nav.graph.number_of_nodes()
    return out


GRID_PRICES = {"travel_time": (1.0, 1.0), "collision": (1.0, 0.1), "intrusiveness": (1.0, 1.0)}  # (price, scale)


@contextlib.contextmanager
def _timed_per_qa(seconds: dict) -> Iterator[None]:
    """Each QA's share of find_alternatives (its best-value LP and its constrained solve), timed
    inside the one call the stage makes: no second solve just to time it."""
    from explainable_nav.core import alternatives

    def wrap(fn, qa_of):
        def timed_fn(*a, **k):
            t0 = time.perf_counter()
            try:
                return fn(*a, **k)
            finally:
                q = qa_of(*a)
                seconds[q] = seconds.get(q, 0.0) + time.perf_counter() - t0
        return timed_fn

    with mock.patch.object(alternatives, "best_value", wrap(alternatives.best_value, lambda m, qa: qa)), \
            mock.patch.object(alternatives, "solve_constrained",
                              wrap(alternatives.solve_constrained, lambda m, cons, *_: cons[0].qa)):
        yield


def one_grid(label: str, time_limit: float) -> dict:
    """A checked grid (see the module's doc): seconds per stage, each alternative against one
    Dijkstra on the same graph, and what the check found."""
    import dataclasses

    from explainable_nav.core.alternatives import find_alternatives
    from explainable_nav.core.constrained.paths import ReverseGraph
    from explainable_nav.core.solve import optimal_plan
    from explainable_nav.navigation.builder import build
    from explainable_nav.navigation.explanation import explain
    from explainable_nav.navigation.formats import dump_npz_map, load_map
    from explainable_nav.navigation.mission import Mission
    from explainable_nav.navigation.profiles import Price, PriceProfile
    from explainable_nav.testing.scale_maps import check_contrast, grid_map

    out: dict = {"grid": label, "side": GRIDS[label]}
    with tempfile.TemporaryDirectory() as d:  # the map as a file: the explanation starts from it
        path = Path(d) / "grid.npz"
        dump_npz_map(grid_map(GRIDS[label]), path)
        out["map_mb"] = path.stat().st_size / 2**20
        clock = time.perf_counter()

        def lap(name: str) -> None:
            nonlocal clock
            now = time.perf_counter()
            out[name], clock = now - clock, now

        nav = load_map(path)
        lap("map")
    ids = nav.arrays().ids
    prof = PriceProfile({q: Price(p, sc) for q, (p, sc) in GRID_PRICES.items()})
    problem = build(nav, Mission("goal", prof, ids[0], ids[-1]))
    lap("build")
    out["locations"], out["corridors"] = len(ids), nav.n_corridors
    mdp = problem.mdp
    out["states"], out["rows"] = mdp.n_states, mdp.n_rows
    settings = dataclasses.replace(problem.settings(), time_limit=time_limit)
    solution = optimal_plan(mdp, time_limit=time_limit)
    lap("solution")
    per_qa: dict = {}
    with _timed_per_qa(per_qa):
        contrast = find_alternatives(mdp, settings, solution=solution)
    lap("alternatives")
    explain(problem, contrast=contrast)
    lap("text")
    out["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # the pipeline's, not the check's
    # the baseline: one csgraph Dijkstra from the start over the same graph (the MDP's sure moves)
    rows = np.flatnonzero(np.diff(mdp.P.indptr) == 1)
    g = ReverseGraph(mdp.n_states, np.array([int(np.flatnonzero(mdp.initial)[0])]),
                     mdp.P[rows].indices.astype(np.int64), mdp.sa_state[rows])
    w = mdp.cost()[rows]
    out["dijkstra"] = timed(lambda: g.dijkstra(w), 5)[0]
    out["per_qa"] = {q: {"seconds": t, "ratio_dijkstra": t / out["dijkstra"]} for q, t in per_qa.items()}
    lap("baseline")
    out["checked"] = check_contrast(problem, contrast)  # raises on any wrong figure
    lap("check")
    out["skipped"] = [(s.qa, s.reason.value) for s in contrast.skipped]
    out["proven"] = {a.improves: a.proven_optimal for a in contrast.alternatives}
    out["gap"] = {a.improves: a.gap for a in contrast.alternatives}
    return out


def print_grid(r: dict) -> None:
    c = r["checked"]
    print(f"\n== checked grid {r['grid']}: {r['side']} x {r['side']} -> {r['locations']:,} locations, "
          f"{r['corridors']:,} corridors; MDP {r['states']:,} states, {r['rows']:,} rows; "
          f"peak RSS {r['peak_rss_mb']:,.0f} MB (one run)")
    total = sum(r[k] for k in ("map", "build", "solution", "alternatives", "text"))
    print(f"  map file ({r['map_mb']:.1f} MB .npz) {r['map']:.2f}s  build {r['build']:.2f}s  solution {r['solution']:.2f}s  "
          f"alternatives {r['alternatives']:.2f}s  text {r['text']:.2f}s  = total {total:.2f}s; check {r['check']:.2f}s")
    print(f"  solution: {c['moves']} moves, cost {c['optimum']:.10g} = a plain csgraph Dijkstra's; every move a "
          f"corridor, QAs recomputed along the route equal the reported ones")
    print(f"  one csgraph dijkstra from the start on the same graph: {r['dijkstra'] * 1e3:.1f} ms (median of 5, after the stages)")
    for qa, a in c["alternatives"].items():
        t = r["per_qa"].get(qa, {"seconds": float("nan"), "ratio_dijkstra": float("nan")})
        gap = "" if r["proven"][qa] else f" (gap {r['gap'][qa]:.2%})" if r["gap"][qa] is not None else ""
        print(f"  alternative {qa:14s} {t['seconds']:.2f}s = {t['ratio_dijkstra']:5.1f}x dijkstra; {a['moves']} moves, "
              f"cost {a['cost']:.10g} >= {c['optimum']:.10g}, {qa} {a[qa]:.10g} <= bound {a['threshold']:.10g}, "
              f"{'proven optimal' if r['proven'][qa] else 'NOT proven' + gap}")
    for qa, reason in r["skipped"]:
        t = r["per_qa"].get(qa, {"seconds": 0.0})
        print(f"  no alternative for {qa}: {reason} ({t['seconds']:.2f}s)")


def storm_table(shared: Path) -> dict[str, tuple[float, float]]:
    """{file: (weighted optimum, Storm seconds)} from the benchmarks README's table."""
    out = {}
    for line in (shared / "README.md").read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) >= 6 and cells[0].endswith(".json"):
            out[cells[0]] = (float(cells[4].replace(",", "")), float(cells[5]))
    return out


@contextlib.contextmanager
def _general_lu_solves() -> Iterator[None]:
    """Every chain solve of the engine by SuperLU's general (COLAMD) LU, as policy iteration did
    before the SCC-order solve: the baseline measured in the same run."""
    from explainable_nav.core import chain, policy, solve

    lu = chain.solve_transient_lu
    with mock.patch.object(solve, "solve_transient", lu), mock.patch.object(policy, "solve_transient", lu):
        yield


@contextlib.contextmanager
def _whole_re_solves() -> Iterator[None]:
    """Policy iteration re-solving every policy's values whole, as before ``solve.revalue``
    solved only the changed states' ancestors: the baseline measured in the same run."""
    from explainable_nav.core import solve

    with mock.patch.object(solve, "revalue", lambda mdp, pol, cost, J, changed: solve.policy_values(mdp, pol, cost)):
        yield


def benchmarks(shared: Path, time_limit: float, repeat: int = 3) -> list[dict]:
    """Per model: the optimum's time (median of ``repeat``, each on a freshly loaded model, so no
    per-model cache helps) and, for the total-cost ones, the same with every solve by the
    general LU and with every policy re-solved whole; the three take turns, so that the
    machine's drift moves them alike."""
    from explainable_nav.core.mdp_file import load_mdp
    from explainable_nav.core.model import ModelError
    from explainable_nav.core.solve import optimal_plan

    def run(m):
        t0 = time.perf_counter()
        try:
            return optimal_plan(m, time_limit=time_limit).cost, "", time.perf_counter() - t0
        except ModelError as exc:
            return float("nan"), str(exc), time.perf_counter() - t0

    baselines = {"lu": _general_lu_solves, "whole": _whole_re_solves}  # total cost only
    rows = []
    for name, (value, storm_s) in storm_table(shared).items():
        t0 = time.perf_counter()
        mf = load_mdp(shared / name)
        t_load = time.perf_counter() - t0
        ways = {"ours": contextlib.nullcontext, **(baselines if mf.mdp.criterion.value == "total" else {})}
        runs: dict[str, list] = {key: [] for key in ways}
        for i in range(repeat):
            for key, way in ways.items():
                m = mf.mdp if i == 0 and key == "ours" else load_mdp(shared / name).mdp
                with way():
                    runs[key].append(run(m))
        ours, note, _ = runs["ours"][-1]
        t = statistics.median(r[2] for r in runs["ours"])
        row = {"file": name, "states": mf.mdp.n_states, "rows": mf.mdp.n_rows, "load": t_load,
               "seconds": t, "storm_seconds": storm_s, "ratio_storm": t / storm_s, "value": ours,
               "storm_value": value, "rel_diff": abs(ours - value) / abs(value), "note": note}
        for key in ways.keys() - {"ours"}:
            row[f"{key}_seconds"] = statistics.median(r[2] for r in runs[key])
            row[f"{key}_value"] = runs[key][-1][0]
        rows.append(row)
    return rows


def print_size(r: dict) -> None:
    print(f"\n== {r['size']}: {r['cells']} cells -> {r['locations']:,} locations, {r['corridors']:,} corridors; "
          f"MDP {r['states']:,} states, {r['rows']:,} rows; peak RSS {r['peak_rss_mb']:,.0f} MB")
    print(f"  grid:  roadmap {r['roadmap']:.3f}s  build {r['build']:.3f}s  solution {r['solution']:.3f}s  "
          f"alternatives {r['alternatives']:.3f}s  text {r['text']:.3f}s  = total {r['total']:.3f}s")
    if "yaml_mb" in r:
        print(f"  yaml, compact layout ({r['yaml_mb']:.1f} MB, dump_yaml_map): parse {r['yaml_parse']:.3f}s  "
              f"build {r['yaml_build']:.3f}s  first load_map {r['yaml_load']:.3f}s")
        print(f"  yaml, list layout ({r['list_mb']:.1f} MB, same map): load_map {r['list_load']:.3f}s "
              f"(CSafeLoader alone {r['list_parse_csafe']:.3f}s); compact = {r['yaml_load'] / r['list_load']:.2f}x")
        print(f"  json ({r['json_mb']:.1f} MB, same map): load_map {r['json_load']:.3f}s; "
              f"compact yaml = {r['yaml_load'] / r['json_load']:.2f}x")
    else:
        print("  yaml: skipped (--yaml-sizes)")
    print(f"  one csgraph dijkstra from the start: {r['dijkstra'] * 1e3:.1f} ms (median; each alternative's "
          f"ratio is to the dijkstras timed just before and after it)")
    for a in r["per_alternative"]:
        line = (f"  alternative {a['qa']:14s} {a['seconds'] * 1e3:8.1f} ms = {a['ratio_dijkstra']:5.1f}x dijkstra "
                f"({a['dijkstra'] * 1e3:.1f} ms), {a['status']}, objective {a['objective']:.10g}")
        if "milp_seconds" in a:
            mo = a["milp_objective"]
            line += (f" | milp {a['milp_seconds'] * 1e3:8.1f} ms ({a['milp_seconds'] / a['seconds']:.0f}x), "
                     f"{a['milp_status']}, objective {mo:.10g}" if mo is not None else
                     f" | milp {a['milp_seconds'] * 1e3:8.1f} ms, {a['milp_status']}")
        print(line)
    if r["skipped"]:
        print(f"  skipped: {r['skipped']}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="1k,10k,100k")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--time-limit", type=float, default=30.0)
    ap.add_argument("--no-milp", action="store_true", help="skip HiGHS per alternative")
    ap.add_argument("--no-benchmarks", action="store_true")
    ap.add_argument("--yaml-sizes", default="1k,10k",
                    help="sizes that also get the YAML stage (default 1k,10k: 100k's 30 MB YAML takes minutes to parse)")
    ap.add_argument("--shared", type=Path, default=Path(os.environ.get("EXPLAINABLE_NAV_SHARED", ROOT.parent / "shared")))
    ap.add_argument("--grids", default="10k,100k",
                    help="checked random grids (10k, 100k, 1m; none); 1m takes minutes and several GB")
    ap.add_argument("--one", help=argparse.SUPPRESS)  # internal: run one size, print JSON
    ap.add_argument("--one-grid", help=argparse.SUPPRESS)  # internal: run one checked grid, print JSON
    args = ap.parse_args(argv)
    if args.one_grid:
        print(json.dumps(one_grid(args.one_grid, args.time_limit)))
        return 0
    grids = [] if args.grids == "none" else args.grids.split(",")
    unknown = [g for g in grids if g not in GRIDS]
    if unknown:
        ap.error(f"--grids: unknown size '{unknown[0]}'; use some of {','.join(GRIDS)} or none")
    failed = 0
    if args.one:
        r = one_size(args.one, 1 if args.one == "100k" else args.repeat, args.time_limit,
                     milp=not args.no_milp and args.one != "100k", yaml_stage=args.one in args.yaml_sizes.split(","))
        print(json.dumps(r))
        return 0
    for label in [] if args.sizes == "none" else args.sizes.split(","):  # none: the benchmark models only
        cmd = [sys.executable, __file__, "--one", label, "--repeat", str(args.repeat), "--time-limit",
               str(args.time_limit), "--yaml-sizes", args.yaml_sizes] + (["--no-milp"] if args.no_milp else [])
        done = subprocess.run(cmd, capture_output=True, text=True)
        if done.returncode != 0:
            print(f"\n== {label}: failed\n{done.stderr[-2000:]}")
            continue
        print_size(json.loads(done.stdout.strip().splitlines()[-1]))
    for label in grids:
        cmd = [sys.executable, __file__, "--one-grid", label, "--time-limit", str(args.time_limit)]
        done = subprocess.run(cmd, capture_output=True, text=True)
        if done.returncode != 0:
            print(f"\n== checked grid {label}: FAILED\n{done.stderr[-2000:]}")
            failed += 1
            continue
        print_grid(json.loads(done.stdout.strip().splitlines()[-1]))
    bench_dir = args.shared / "benchmarks"
    if args.no_benchmarks:
        return 1 if failed else 0
    if not (bench_dir / "README.md").exists():
        print(f"\nbenchmark models: skipped ({bench_dir} is absent)")
        return 1 if failed else 0
    print(f"\n== benchmark models (median of {args.repeat}, each on a fresh load; time limit {args.time_limit:g} s), "
          f"Storm 2.0 from {bench_dir}/README.md")
    for b in benchmarks(bench_dir, args.time_limit, args.repeat):
        print(f"  {b['file']:26s} {b['states']:6,} states {b['rows']:6,} rows  load {b['load']:.2f}s  "
              f"optimum {b['seconds']:.3f}s vs Storm {b['storm_seconds']:.3f}s ({b['ratio_storm']:.1f}x)  "
              f"value {b['value']:.10g} vs {b['storm_value']:.10g} (rel. diff {b['rel_diff']:.1e}) {b['note']}")
        if "lu_seconds" in b:
            print(f"  {'':26s} the same with every solve by the general LU: {b['lu_seconds']:.3f}s "
                  f"({b['lu_seconds'] / b['storm_seconds']:.1f}x Storm; SCC order = {b['seconds'] / b['lu_seconds']:.2f}x it), "
                  f"value {b['lu_value']:.10g}")
            print(f"  {'':26s} the same re-solving every policy whole: {b['whole_seconds']:.3f}s "
                  f"({b['whole_seconds'] / b['storm_seconds']:.1f}x Storm; changed states' ancestors only = "
                  f"{b['seconds'] / b['whole_seconds']:.2f}x it), value {b['whole_value']:.10g}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
