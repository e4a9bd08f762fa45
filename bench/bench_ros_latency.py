"""Goal -> Explanation latency through the ROS graph: planner and explainer as separate processes,
a client that publishes a goal on /goal_pose (as RViz does) and waits for the typed Explanation on
/explainable_nav/explanation. Prints median / p95 / max per case.

Cases: the embedded default floor read from its map file (target: median <= 150 ms), the same floor
published as /map + masks (lattice roadmap), large roadmaps built from a 200 x 200 grid
(0.1 m cells, 20 m x 20 m; spacing 1 m and 0.5 m), and a building: bench_scale.py's 2,000 x 2,000
floor (0.05 m cells, 100 m x 100 m, both masks) at a 1 m lattice, ~8,500 locations (target:
median <= 1.5 s), start and goals in the corners.

    python bench/bench_ros_latency.py [--repeats 20] [--large-repeats 3] [--skip-large]
                                      [--building-repeats 3] [--skip-building] [--only-building]

Runs on a random ROS_DOMAIN_ID on localhost unless ROS_DOMAIN_ID is set.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def large_floor(n: int = 200, res: float = 0.1):
    """A 20 m x 20 m floor: four walls across with two doors each, a private and a semi-private
    block, a dense and a sparse band."""
    from explainable_nav.navigation.roadmap import Grid

    occ = np.zeros((n, n), np.int8)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = 100
    for k in range(1, 5):
        occ[k * 40, :] = 100
        door = (k * 37) % 180 + 5
        occ[k * 40, door:door + 15] = 0
        occ[k * 40, 100:115] = 0
    area = np.full((n, n), -1, np.int8)
    area[40:80, 0:100] = 100
    area[120:160, 100:200] = 50
    dens = np.full((n, n), -1, np.int8)
    dens[:, 60:80] = 100
    dens[:, 140:150] = 50
    return Grid(occ, res), Grid(area, res), Grid(dens, res)


def measure(name: str, params: list[str], grids, start, goals, repeats: int, warmup: int = 1) -> list[float]:
    import rclpy
    from explainable_nav.testing.ros_graph import Client, start_node, stop_node

    tmp = Path(tempfile.mkdtemp(prefix="bench_ros_"))
    env = dict(os.environ)
    procs = [start_node("planner_node", tmp / "planner.log", env, *params),
             start_node("explainer_node", tmp / "explainer.log", env)]
    context = rclpy.context.Context()
    rclpy.init(context=context)
    client = Client(context)
    times: list[float] = []
    try:
        client.wait_for_subscribers(30, grids=grids is not None)
        if grids is not None:
            client.publish_floor(grids)
            ready = client.wait_roadmap(timeout=120).message
        else:
            ready = "map file"
        if start is not None:
            client.set_start(start)
        for i in range(warmup + repeats):
            last = client.last_plan_id
            t0 = time.perf_counter()
            client.send_goal(goals[i % len(goals)])
            ex = client.next_explanation(last, timeout=600)
            dt = time.perf_counter() - t0
            if i >= warmup:
                times.append(dt)
        print(f"{name}: {ready}; last plan {ex.start} -> {ex.goal}, {len(ex.alternatives)} alternative(s)")
    finally:
        for p in procs:
            stop_node(p)
        client.node.destroy_node()
        rclpy.shutdown(context=context)
    a = np.array(times) * 1000
    print(f"  goal -> Explanation over {len(a)} goals: median {np.median(a):.0f} ms, p95 "
          f"{np.percentile(a, 95):.0f} ms, max {a.max():.0f} ms", flush=True)
    return times


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--large-repeats", type=int, default=3)
    ap.add_argument("--skip-large", action="store_true")
    ap.add_argument("--building-repeats", type=int, default=3)
    ap.add_argument("--skip-building", action="store_true")
    ap.add_argument("--only-building", action="store_true", help="only the 2,000 x 2,000 building floor")
    args = ap.parse_args()
    from explainable_nav.navigation.domain import find_config
    from explainable_nav.navigation.formats import load_map
    from explainable_nav.navigation.roadmap import rasterize
    from explainable_nav.ros.demo import isolate_ros_environment

    print(isolate_ros_environment())
    if not args.skip_building:
        sys.path.insert(0, str(ROOT / "bench"))
        from bench_scale import building

        measure("building, 2,000 x 2,000 grid + both masks, 1 m lattice", ["roadmap.spacing:=1.0", "snap_tolerance:=1.0"],
                building(2000), (1.0, 1.0), [(99.0, 99.0), (99.0, 1.0), (1.0, 99.0)], args.building_repeats)
    if args.only_building:
        return 0
    floor_file = find_config("maps/default_floor.yaml")
    nav = load_map(floor_file)
    xy = {n: (nav.location(n).x, nav.location(n).y) for n in ("lobby", "server_room", "office_6", "lab")}
    goals = [xy["server_room"], xy["office_6"], xy["lab"]]
    measure("default floor, map file", [f"map_file:={floor_file}", "start:=lobby"], None, None, goals, args.repeats)
    measure("default floor, /map + masks (1 m lattice)", ["snap_tolerance:=1.0"], rasterize(nav, 0.1, width=1.2),
            xy["lobby"], goals, args.repeats)
    if not args.skip_large:
        big = large_floor()
        for spacing in (1.0, 0.5):
            measure(f"200 x 200 grid, {spacing:g} m lattice", [f"roadmap.spacing:={spacing}", "snap_tolerance:=1.0"],
                    big, (1.0, 1.0), [(19.0, 19.0), (19.0, 1.0)], args.large_repeats)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
