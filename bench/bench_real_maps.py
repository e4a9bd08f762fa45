"""Real and generated map_server maps: locations, build, explain, clearance and route length, in one run.

For each map -- Nav2's depot, warehouse and TurtleBot3 sandbox (nav2_bringup/maps), the TurtleBot3
world (turtlebot3_navigation2/map), the TurtleBot4 maze, and two generated floors -- the map is read
from its map_server YAML, its lattice roadmap built for a robot of radius ``--radius`` at each
``--spacing`` and ``--refine`` (the default settings first, then the plain lattice as the baseline),
and a mission from one end of its largest connected part to the other explained. Then Nav2's
bringup route graphs on their maps (and the route server's sample graph, which has no map): the
edges dropped because the disc does not fit them, and the same figures for a mission across each.
Printed per map and spacing: locations, corridors, the build's seconds, the explain's seconds
(MDP + solution + alternatives + words), the solution route's clearance (exact distance from
its corridors to the nearest non-free cell, by navigation/clearance.py, which must be >= the radius)
and its length against the independent shortest free path of test/grid_path.py (an 8-connected
Dijkstra on the inflated grid, line-of-sight shortened) between the same two points: the ratio.

Real maps are read from git directories made by the `fetch` tool (never committed; the repositories
are public): --nav2-git, --tb3-git, --tb4-git (defaults: /work/.mirror/<owner>+<name>/repo); a
missing one is said and skipped. Figures are one run on a shared machine.

    .venv/bin/python bench/bench_real_maps.py [--spacing 1.0] [--refine 4 1] [--radius 0.2]
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import networkx as nx
import numpy as np

from explainable_nav.navigation.builder import build  # noqa: E402
from explainable_nav.navigation.clearance import segments_clearance  # noqa: E402
from explainable_nav.navigation.domain import DomainConstants  # noqa: E402
from explainable_nav.navigation.explanation import explain  # noqa: E402
from explainable_nav.navigation.mission import Mission# noqa: E402
from explainable_nav.navigation.map_server import read_map_yaml, write_map_yaml  # noqa: E402
from explainable_nav.navigation.policy_io import plan_steps  # noqa: E402
from explainable_nav.navigation.profiles import profile_from_mapping  # noqa: E402
from explainable_nav.navigation.roadmap import Grid, RoadmapParams, build_roadmap  # noqa: E402
from explainable_nav.navigation.route_graph import load_route_graph  # noqa: E402
from explainable_nav.testing.grid_path import shortest_length  # noqa: E402

MIRROR = Path("/work/.mirror")
REAL = [  # (name, git option, path of the map YAML and its image in that repository)
    ("nav2 depot", "nav2", "nav2_bringup/maps/depot"),
    ("nav2 warehouse", "nav2", "nav2_bringup/maps/warehouse"),
    ("nav2 tb3_sandbox", "nav2", "nav2_bringup/maps/tb3_sandbox"),
    ("turtlebot3 world", "tb3", "turtlebot3_navigation2/map/map"),
    ("turtlebot4 maze", "tb4", "turtlebot4_navigation/maps/maze"),
]
GRAPHS = [  # (name, its graph and the map_server map it was drawn on, in Nav2's repository)
    ("route depot", "nav2_bringup/graphs/depot_graph.geojson", "nav2_bringup/maps/depot"),
    ("route warehouse", "nav2_bringup/graphs/warehouse_graph.geojson", "nav2_bringup/maps/warehouse"),
    ("route tb3", "nav2_bringup/graphs/turtlebot3_graph.geojson", "nav2_bringup/maps/tb3_sandbox"),
    ("route sample", "nav2_route/graphs/sample_graph.geojson", None),
]
PRICES = {"prices": {"travel_time": {"cost": 1, "per": 1}, "collision": {"cost": 10, "per": 0.1},
                     "intrusiveness": {"cost": 11, "per": 1}}}


def fetched(git: Path, stem: str, out: Path) -> Path | None:
    if not (git / "HEAD").is_file():
        return None
    yaml_path = out / (stem.replace("/", "_") + ".yaml")
    for suffix in (".yaml", ".pgm"):
        blob = subprocess.run(["git", "--git-dir", str(git), "show", f"HEAD:{stem}{suffix}"], capture_output=True)
        if blob.returncode:
            return None
        (out / (stem.replace("/", "_") + suffix)).write_bytes(blob.stdout)
    text = yaml_path.read_text().replace(Path(stem).name + ".pgm", stem.replace("/", "_") + ".pgm")
    yaml_path.write_text(text)
    return yaml_path


def generated(out: Path) -> list[tuple[str, Path]]:
    rng = np.random.default_rng(0)
    d = np.zeros((300, 400), np.int8)
    d[0, :] = d[-1, :] = d[:, 0] = d[:, -1] = 100
    for c in (130, 260):
        d[:, c:c + 2] = 100
        for _ in range(2):
            r = rng.integers(20, 260)
            d[r:r + 24, c:c + 2] = 0
    for _ in range(25):
        r, c = rng.integers(10, 280), rng.integers(10, 380)
        d[r:r + rng.integers(4, 30), c:c + rng.integers(4, 30)] = 100
    p = np.zeros((200, 200), np.int8)
    p[0, :] = p[-1, :] = p[:, 0] = p[:, -1] = 100
    for r in range(40, 170, 30):
        for c in range(40, 170, 30):
            p[r:r + 8, c:c + 8] = 100
    return [("generated rooms", write_map_yaml(Grid(d, 0.05), out / "rooms.yaml")),
            ("generated pillars", write_map_yaml(Grid(p, 0.05), out / "pillars.yaml"))]


def route_graph_file(git: Path, graph: str, stem: str | None, radius: float, out: Path) -> Path | None:
    """Our route-graph file naming the fetched graph and its map (None: not in the repository)."""
    blob = subprocess.run(["git", "--git-dir", str(git), "show", f"HEAD:{graph}"], capture_output=True)
    if blob.returncode:
        return None
    (out / Path(graph).name).write_bytes(blob.stdout)
    spec = {"graph": Path(graph).name, "robot_radius": radius}
    if stem is not None:
        map_yaml = fetched(git, stem, out)
        if map_yaml is None:
            return None
        spec["map"] = map_yaml.name
    path = out / (Path(graph).stem + "_route.yaml")
    path.write_text(json.dumps({"route_graph": spec}))
    return path


def measure_graph(name: str, path: Path, radius: float, constants: DomainConstants) -> str:
    """A Nav2 route graph on its map: its nodes, corridors kept, edges dropped (the disc does not fit),
    and the explained mission's route between its two farthest nodes, as for a lattice."""
    t0 = time.perf_counter()
    r = load_route_graph(path, robot_radius=radius)
    t_build = time.perf_counter() - t0
    spec = json.loads(path.read_text())["route_graph"]
    grid = read_map_yaml(path.parent / spec["map"]) if "map" in spec else None
    return measure_nav(name, r.nav, grid, radius, t_build, constants, f"{'drop':>5} {len(r.dropped):>3}")


def measure(name: str, path: Path, spacing: float, radius: float, refine: int, constants: DomainConstants) -> str:
    grid = read_map_yaml(path)
    t0 = time.perf_counter()
    nav = build_roadmap(grid, RoadmapParams(spacing=spacing, robot_radius=radius, refine=refine))
    t_build = time.perf_counter() - t0
    return measure_nav(name, nav, grid, radius, t_build, constants, f"{spacing:>5.2f} {refine:>3}")


def measure_nav(name: str, nav, grid: Grid | None, radius: float, t_build: float, constants: DomainConstants,
                how: str) -> str:
    comp = max(nx.connected_components(nav.graph), key=len)
    # the two ends of the largest part: farthest from a corner, then farthest from that
    first = max(comp, key=lambda n: nav.location(n).x + nav.location(n).y)
    far = nx.single_source_dijkstra_path_length(nav.graph, first, weight=lambda u, v, d: d["corridor"].length)
    last = max(far, key=far.get)
    mission = Mission("goal", profile_from_mapping(PRICES, "bench"), first, last, name=name)
    t0 = time.perf_counter()
    problem = build(nav, mission, constants)
    ex = explain(problem)
    t_explain = time.perf_counter() - t0
    steps = plan_steps(problem.mdp, ex.contrast.solution.policy)
    route = [first] + [s["target"] for s in steps if s["action"] == "moveTo"]
    length = sum(nav.corridor(u, v).length for u, v in zip(route, route[1:]))
    if grid is None:  # a graph without a map: nothing to measure clearance or a free path on
        return (f"{name:<18} {'no map':>11} {how} {len(nav.ids):>7,} {len(nav.corridors):>8,} "
                f"{t_build:>7.2f} {t_explain:>8.2f} {'-':>9} {length:>8.1f} {'-':>8} {'-':>6}")
    xy = np.array([(nav.location(n).x, nav.location(n).y) for n in route])
    free = (grid.data >= 0) & (grid.data < 65)
    clear = segments_clearance(~free, grid.resolution, grid.origin_x, grid.origin_y, xy[:-1, 0], xy[:-1, 1],
                               xy[1:, 0], xy[1:, 1], reach=5.0).min()
    a, b = nav.location(first), nav.location(last)
    ref = shortest_length(free, grid.resolution, grid.origin_x, grid.origin_y, (a.x, a.y), (b.x, b.y), radius)
    ratio = length / ref if ref > 0 and math.isfinite(ref) else float("nan")
    return (f"{name:<18} {grid.width:>5}x{grid.height:<5} {how} {len(nav.ids):>7,} {len(nav.corridors):>8,} "
            f"{t_build:>7.2f} {t_explain:>8.2f} {clear:>9.3f} {length:>8.1f} {ref:>8.1f} {ratio:>6.3f}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spacing", type=float, nargs="+", default=[RoadmapParams().spacing])
    ap.add_argument("--radius", type=float, default=0.2)
    ap.add_argument("--refine", type=int, nargs="+", default=[RoadmapParams().refine, 1],
                    help="roadmap.refine values (the default first; 1: the plain lattice, the baseline)")
    ap.add_argument("--nav2-git", type=Path, default=MIRROR / "ros-navigation+navigation2" / "repo")
    ap.add_argument("--tb3-git", type=Path, default=MIRROR / "ROBOTIS-GIT+turtlebot3" / "repo")
    ap.add_argument("--tb4-git", type=Path, default=MIRROR / "turtlebot+turtlebot4" / "repo")
    args = ap.parse_args()
    gits = {"nav2": args.nav2_git, "tb3": args.tb3_git, "tb4": args.tb4_git}
    constants = DomainConstants.load(None)
    print(f"# one run; robot radius {args.radius} m; clearance must be >= the radius; ratio = solution route "
          "length / independent grid path")
    print(f"{'map':<18} {'cells':>11} {'space':>5} {'ref':>3} {'locs':>7} {'corrid.':>8} {'build s':>7} "
          f"{'explain s':>8} "
          f"{'clear m':>9} {'route m':>8} {'grid m':>8} {'ratio':>6}")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        maps = []
        for name, key, stem in REAL:
            p = fetched(gits[key], stem, out)
            if p is None:
                print(f"{name:<18} skipped: {stem}.yaml not in {gits[key]} (fetch the repository first)")
            else:
                maps.append((name, p))
        maps += generated(out)
        for name, p in maps:
            for spacing, refine in ((s, r) for s in args.spacing for r in args.refine):
                try:
                    print(measure(name, p, spacing, args.radius, refine, constants), flush=True)
                except Exception as exc:  # one map's failure is a line of the table, not the end of the run
                    print(f"{name:<18} {spacing:>5.2f} failed: {type(exc).__name__}: {exc}", flush=True)
        print("# Nav2 route graphs on their maps: 'drop' = edges reported and not used (the disc does not fit); "
              "the ratio is against the free path, which a sparse graph need not follow")
        for name, graph, stem in GRAPHS:
            p = route_graph_file(gits["nav2"], graph, stem, args.radius, out)
            if p is None:
                print(f"{name:<18} skipped: {graph} not in {gits['nav2']} (fetch the repository first)")
                continue
            try:
                print(measure_graph(name, p, args.radius, constants), flush=True)
            except Exception as exc:  # noqa: BLE001 - as above
                print(f"{name:<18} failed: {type(exc).__name__}: {exc}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
