"""The planner's map_file takes a map_server map YAML, built with its roadmap.* parameters (the robot's
radius among them): the same roadmap as the CLI's load_map and as the grid published on /map."""

from __future__ import annotations

import numpy as np
from rclpy.parameter import Parameter

from explainable_nav.navigation.formats import load_map
from explainable_nav.navigation.map_server import write_map_yaml
from explainable_nav.navigation.roadmap import Grid, RoadmapParams
from explainable_nav.ros import messages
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
        assert from_file.outputs.lattice(nav)  # a grid map_file is told as a lattice, as /map is
    cli = load_map(path, RoadmapParams(spacing=0.5, robot_radius=0.2))
    with closing(PlannerNode(context=rclpy_context, parameter_overrides=params)) as over_ros:
        over_ros._grid_callback("map", "map")(messages.grid_msg(floor()))
        over_ros._work()
        topic = over_ros.maps.navmap
    for other in (cli, topic):
        assert nav.ids == other.ids
        assert [(c.a, c.b, c.length, c.density) for c in nav.corridors] == \
            [(c.a, c.b, c.length, c.density) for c in other.corridors]
    assert "(42, 36)" in nav.ids and "(40, 36)" not in nav.ids  # 0.2 m: not on the grid's edge


def test_a_roadmap_file_with_masks_and_the_same_grids_on_topics_give_one_explanation(rclpy_context, tmp_path):
    """Far from the origin (x = 40-60 m, where a float32 resolution moves cell edges): the roadmap
    file read by the planner, the same file in-process (the CLI's way) and its three grids received
    as messages give the same locations, areas, corridors and the same explanation."""
    import yaml

    from explainable_nav.navigation.domain import DomainConstants
    from explainable_nav.navigation.explanation import explain

    d = np.zeros((80, 400), dtype=np.int8)
    d[0, :] = d[-1, :] = d[:, 0] = d[:, -1] = 100
    d[:, 200] = 100
    d[25:55, 200] = 0  # a 1.5 m door at x = 50 m
    d[10:30, 300:310] = 100
    occ = Grid(d, 0.05, 40.0, 35.0)
    keep = np.zeros_like(d)
    keep[40:80, 100:180] = 100  # a private room
    speed = np.zeros_like(d)
    speed[0:40, 240:330] = 50  # a crowded hall
    area, dens = Grid(keep, 0.05, 40.0, 35.0), Grid(speed, 0.05, 40.0, 35.0)
    for g, name in ((occ, "floor"), (area, "keepout")):
        write_map_yaml(g, tmp_path / f"{name}.yaml")
    from PIL import Image  # the speed mask as Nav2's depot_speed.yaml: scale, thresholds 0 and 1

    Image.fromarray(np.round(255 * (1 - speed[::-1] / 100)).astype(np.uint8)).save(tmp_path / "speed.pgm")
    (tmp_path / "speed.yaml").write_text(yaml.safe_dump({"image": "speed.pgm", "mode": "scale", "resolution": 0.05,
                                                         "origin": [40.0, 35.0, 0], "negate": 0,
                                                         "occupied_thresh": 1.0, "free_thresh": 0.0}))
    from explainable_nav.navigation.map_server import read_map_yaml

    assert (read_map_yaml(tmp_path / "speed.yaml").data == speed).all()
    (tmp_path / "roadmap.yaml").write_text(yaml.safe_dump({"roadmap": {
        "map": "floor.yaml", "area_mask": "keepout.yaml", "density_mask": "speed.yaml", "robot_radius": 0.2}}))
    params = [Parameter("start", value="41.3,36.4"), Parameter("roadmap.robot_radius", value=0.2)]
    start, goal = (41.3, 36.4), (59.1, 37.6)
    texts, navs = [], []
    with closing(PlannerNode(context=rclpy_context, parameter_overrides=params + [
            Parameter("map_file", value=str(tmp_path / "roadmap.yaml"))])) as from_file:
        navs.append(from_file.maps.navmap)
        solved = from_file.planning.solve_joined(from_file.maps.snapper, start, goal, 1.5, "/initialpose")
        texts.append(explain(solved.problem, contrast=solved.contrast).text)
    with closing(PlannerNode(context=rclpy_context, parameter_overrides=params)) as over_ros:
        for key, g in (("map", occ), ("area_mask", area), ("density_mask", dens)):
            over_ros._grid_callback(key, key)(messages.grid_msg(g))
        over_ros._work()
        navs.append(over_ros.maps.navmap)
        solved = over_ros.planning.solve_joined(over_ros.maps.snapper, start, goal, 1.5, "/initialpose")
        texts.append(explain(solved.problem, contrast=solved.contrast).text)
    cli = load_map(tmp_path / "roadmap.yaml")
    navs.append(cli)
    problem = solved.problem
    from explainable_nav.navigation.builder import build

    cli_problem = build(cli, problem.mission, DomainConstants.load(None))
    texts.append(explain(cli_problem).text)
    assert max(loc.x for loc in navs[0].locations) > 58  # the lattice reaches x = 58-60 m
    kinds = {loc.area.value for loc in navs[0].locations} | {c.density.value for c in navs[0].corridors}
    assert {"private", "public", "clear", "sparse"} <= kinds  # both masks reached the roadmap
    for other in navs[1:]:
        assert navs[0].ids == other.ids
        assert [loc.area for loc in navs[0].locations] == [loc.area for loc in other.locations]
        assert [(c.a, c.b, c.length, c.density) for c in navs[0].corridors] == \
            [(c.a, c.b, c.length, c.density) for c in other.corridors]
    assert texts[0] == texts[1] == texts[2] and texts[0].strip()


def test_a_hand_made_map_file_is_not_told_as_a_lattice(rclpy_context):
    from explainable_nav.navigation.domain import find_config

    floor_map = find_config("maps/default_floor.yaml")
    with closing(PlannerNode(context=rclpy_context, parameter_overrides=[
            Parameter("map_file", value=str(floor_map)), Parameter("start", value="lobby")])) as node:
        assert not node.outputs.lattice(node.maps.navmap)
