"""A roadmap with both masks through the planner node against the same build in-process, in one run.

The node's path is what a /map + two masks publication costs it: each OccupancyGrid serialised
and deserialised as DDS does (rclpy.serialization), handed to the node's own grid callbacks, and
the roadmap built by its worker (``_work``), once with ``mask_wait`` (one build with every mask)
and once without (a build per grid, as before mask_wait). Printed beside the in-process
``build_roadmap`` of the same grids, as a ratio. The grids: Nav2's warehouse map (fetched git dir,
see bench_real_maps.py) with random area and density masks, or a generated floor of that size.
Figures are one run on a shared machine.

    .venv/bin/python bench/bench_ros_masks.py
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import rclpy
from nav_msgs.msg import OccupancyGrid
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message, serialize_message

from explainable_nav.navigation.map_server import read_map_yaml
from explainable_nav.navigation.roadmap import Grid, RoadmapParams, build_roadmap
from explainable_nav.ros import messages
from explainable_nav.ros.planner_node import PlannerNode

NAV2_GIT = Path("/work/.mirror/ros-navigation+navigation2/repo")


def floor() -> tuple[str, Grid]:
    with tempfile.TemporaryDirectory() as tmp:
        ok = (NAV2_GIT / "HEAD").is_file()
        for suffix in (".yaml", ".pgm"):
            blob = subprocess.run(["git", "--git-dir", str(NAV2_GIT), "show", f"HEAD:nav2_bringup/maps/warehouse{suffix}"],
                                  capture_output=True) if ok else None
            ok = ok and blob.returncode == 0
            if ok:
                (Path(tmp) / f"warehouse{suffix}").write_bytes(blob.stdout)
        if ok:
            return "nav2 warehouse", read_map_yaml(Path(tmp) / "warehouse.yaml")
    rng = np.random.default_rng(0)
    return "generated 1006x1674", Grid(np.where(rng.random((1674, 1006)) < 0.02, 100, 0).astype(np.int8), 0.03)


def through_node(grids: dict[str, Grid], wait: float) -> tuple[float, int]:
    """Seconds from the first message to the roadmap with every mask, and the number of builds."""
    node = PlannerNode(parameter_overrides=[Parameter("start", value="0,0"), Parameter("mask_wait", value=wait)])
    builds = []
    real = node.maps.rebuild
    node.maps.rebuild = lambda g: builds.append(1) or real(g)
    msgs = {k: messages.grid_msg(g) for k, g in grids.items()}
    t0 = time.perf_counter()
    for key in ("map", "area_mask", "density_mask"):
        wire = deserialize_message(serialize_message(msgs[key]), OccupancyGrid)
        node._grid_callback(key, key)(wire)
        node._work()
    seconds = time.perf_counter() - t0
    node.destroy_node()
    return seconds, len(builds)


def main() -> int:
    name, occ = floor()
    rng = np.random.default_rng(1)
    grids = {"map": occ,
             "area_mask": Grid(rng.choice(np.array([0, 50, 100], np.int8), size=occ.data.shape), occ.resolution),
             "density_mask": Grid(rng.choice(np.array([0, 50, 100], np.int8), size=occ.data.shape), occ.resolution)}
    t0 = time.perf_counter()
    build_roadmap(occ, RoadmapParams(), grids["area_mask"], grids["density_mask"])
    base = time.perf_counter() - t0
    rclpy.init()
    try:
        waited, n_waited = through_node(grids, 60.0)
        eager, n_eager = through_node(grids, 0.0)
    finally:
        rclpy.shutdown()
    print(f"# {name}, {occ.width} x {occ.height} cells, both masks; one run")
    print(f"in-process build_roadmap          {base:6.2f} s   1.00x")
    print(f"node, mask_wait 60 ({n_waited} build)      {waited:6.2f} s   {waited / base:.2f}x")
    print(f"node, mask_wait 0 ({n_eager} builds)      {eager:6.2f} s   {eager / base:.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
