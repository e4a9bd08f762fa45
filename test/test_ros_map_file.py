"""The planner's map_file takes a map_server map YAML, built with its roadmap.* parameters (the robot's
radius among them): the same roadmap as the CLI's load_map and as the grid published on /map."""

from __future__ import annotations

import numpy as np
from rclpy.parameter import Parameter

from explainable_nav.navigation.formats import load_map
from explainable_nav.navigation.map_server import write_map_yaml
from explainable_nav.navigation.roadmap import Grid, RoadmapParams
from explainable_nav.ros import convert
from explainable_nav.ros.planner_node import PlannerNode
from test_ros_nodes_inprocess import closing


def floor() -> Grid:
    d = np.zeros((80, 120), dtype=np.int8)
    d[:, 60] = 100
    d[30:50, 60] = 0  # a 1 m door
    d[10, :40] = 100
    return Grid(d, 0.05, 40.0, 35.0)


def test_map_file_map_server_yaml_equals_the_cli_and_the_map_topic(rclpy_context, tmp_path):
    path = write_map_yaml(floor(), tmp_path / "floor.yaml")
    params = [Parameter("start", value="41,36"), Parameter("roadmap.robot_radius", value=0.2),
              Parameter("roadmap.spacing", value=0.5)]
    with closing(PlannerNode(context=rclpy_context, parameter_overrides=params + [
            Parameter("map_file", value=str(path))])) as from_file:
        nav = from_file.maps.navmap
    cli = load_map(path, RoadmapParams(spacing=0.5, robot_radius=0.2))
    with closing(PlannerNode(context=rclpy_context, parameter_overrides=params)) as over_ros:
        over_ros._grid_callback("map", "map")(convert.grid_msg(floor()))
        over_ros._work()
        topic = over_ros.maps.navmap
    for other in (cli, topic):
        assert nav.ids == other.ids
        assert [(c.a, c.b, c.length, c.density) for c in nav.corridors] == \
            [(c.a, c.b, c.length, c.density) for c in other.corridors]
    assert "(42, 36)" in nav.ids and "(40, 36)" not in nav.ids  # 0.2 m: not on the grid's edge
