"""Nav2 route server graphs (GeoJSON) as roadmaps (navigation/route_graph.py): metadata by the
documented table, the rest from the map along each edge, edges that do not fit reported and dropped."""

from __future__ import annotations

import json
import math
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml

import brute_clearance
from explainable_nav.navigation.formats import load_map
from explainable_nav.navigation.map import Area, Density, MapError
from explainable_nav.navigation.map_server import write_map_yaml
from explainable_nav.navigation.roadmap import Grid
from explainable_nav.navigation.route_graph import load_route_graph, route_graph


def node(i, x, y, **props):
    return {"type": "Feature", "properties": {"id": i, **props}, "geometry": {"type": "Point", "coordinates": [x, y]}}


def edge(i, s, e, pts, multi=False, **props):
    geom = {"type": "MultiLineString", "coordinates": [pts]} if multi else {"type": "LineString", "coordinates": pts}
    return {"type": "Feature", "properties": {"id": i, "startid": s, "endid": e, **props}, "geometry": geom}


def collection(*features):
    return {"type": "FeatureCollection", "name": "g", "features": list(features)}


def test_metadata_gives_names_areas_and_densities_by_the_table():
    doc = collection(
        node(0, 0.0, 0.0, metadata={"name": "dock"}),
        node(1, 3.0, 0.0, metadata={"name": "office", "class": "private"}),
        node(2, 3.0, 4.0, name="lab", metadata={"class": "keepout"}),
        node(3, 0.0, 4.0),
        edge(10, 0, 1, [[0, 0], [3, 0]], metadata={"speed_limit": 30}),  # 30 % -> dense
        edge(11, 1, 0, [[3, 0], [0, 0]], multi=True),
        edge(12, 1, 2, [[3, 0], [3, 2], [3, 4]], metadata={"speed_limit": 0.5}),  # a fraction, 50 % -> sparse
        edge(13, 2, 1, [[3, 4], [3, 0]]),
        edge(14, 2, 3, [[3, 4], [0, 4]], metadata={"abs_speed_limit": 0.7}),  # full speed -> clear
        edge(15, 3, 2, [[0, 4], [3, 4]], metadata={"penalty": 12}),  # -> dense
        edge(16, 3, 0, [[0, 4], [1, 2], [0, 0]], metadata={"class": "sparse"}),
    )
    r = route_graph(doc, "g.geojson")
    nav = r.nav
    assert sorted(nav.ids) == ["3", "dock", "lab", "office"]
    assert nav.location("office").area is Area.PRIVATE and nav.location("lab").area is Area.PRIVATE
    assert nav.location("dock").area is Area.PUBLIC
    assert nav.corridor("dock", "office").density is Density.DENSE
    assert nav.corridor("office", "lab").density is Density.SPARSE
    assert nav.corridor("office", "lab").length == pytest.approx(4.0)
    assert nav.corridor("lab", "3").density is Density.DENSE  # the denser of its two directions
    assert nav.corridor("3", "dock").length == pytest.approx(2 * math.hypot(1, 2))  # the polyline, not the chord
    assert any("no reverse edge" in line and "'3' -> 'dock'" in line for line in r.report)


def wall_floor() -> Grid:
    d = np.zeros((60, 100), dtype=np.int8)  # 5 x 3 m at 5 cm
    d[:, 50] = 100  # a wall at x = 2.50 .. 2.55
    d[40:50, 50] = 0  # a door from y = 2.0 to 2.5
    return Grid(d, 0.05)


def test_without_metadata_edges_take_the_map_and_those_that_do_not_fit_are_reported():
    occ = wall_floor()
    dens = np.zeros(occ.data.shape, dtype=np.int8)
    dens[:20, :] = 100  # the south strip is crowded
    area = np.zeros(occ.data.shape, dtype=np.int8)
    area[:, 80:] = 100
    doc = collection(node(0, 1.0, 0.5), node(1, 4.0, 0.5), node(2, 1.0, 2.25), node(3, 4.5, 2.25),
                     edge(1, 0, 1, [[1.0, 0.5], [4.0, 0.5]]),  # through the wall
                     edge(2, 0, 2, [[1.0, 0.5], [1.0, 2.25]]),  # leaves the crowd
                     edge(3, 2, 3, [[1.0, 2.25], [4.5, 2.25]]),  # through the door, 0.25 m each side
                     edge(4, 1, 3, [[4.0, 0.5], [4.5, 2.25]]))
    for radius, door in ((0.1, True), (0.2, True), (0.26, False)):
        r = route_graph(doc, "g", occ, Grid(area, 0.05), Grid(dens, 0.05), robot_radius=radius)
        nav = r.nav
        assert not nav.graph.has_edge("0", "1") and ("0", "1") in r.dropped
        assert any("'0' -> '1' dropped" in line for line in r.report)
        assert nav.graph.has_edge("2", "3") == door
        # every corridor kept is free for the disc, by the brute-force check
        for c in nav.corridors:
            a, b = nav.location(c.a), nav.location(c.b)
            assert brute_clearance.fits(occ.data == 0, 0.05, 0.0, 0.0, (a.x, a.y), (b.x, b.y), radius)
        assert nav.corridor("0", "2").density is Density.DENSE  # meets the crowd
        assert nav.location("3").area is Area.PRIVATE and nav.location("0").area is Area.PUBLIC


@pytest.mark.parametrize("doc,field", [
    (collection(node(0, 0, 0), edge(1, 0, 5, [[0, 0], [1, 1]])), "endid"),
    (collection(node(0, 0, 0), node(1, 1, 1), {"type": "Feature", "properties": {"id": 2, "startid": 0},
                                                "geometry": {"type": "LineString", "coordinates": [[0, 0], [1, 1]]}}),
     "endid"),
    (collection(node(0, 0, 0, name="a"), node(1, 1, 1, name="a"), edge(2, 0, 1, [[0, 0], [1, 1]])), "name"),
    (collection(node(0, 0, 0), node(1, 1, 1), edge(2, 0, 1, [[0, 0], [1, 1]], metadata={"speed_limit": "fast"})),
     "speed_limit"),
    (collection(node(0, 0, 0)), "no edges"),
])
def test_bad_graph_is_one_line_naming_the_field(doc, field):
    with pytest.raises(MapError, match=field) as e:
        route_graph(doc, "g.geojson")
    assert "\n" not in str(e.value)


def test_a_route_graph_is_a_map_file_and_its_names_reach_the_words(tmp_path, capsys):
    from explainable_nav.cli import main

    occ = wall_floor()
    write_map_yaml(occ, tmp_path / "floor.yaml")
    crowd = np.zeros(occ.data.shape, dtype=np.int8)
    crowd[:30, :] = 100
    write_map_yaml(Grid(crowd, 0.05), tmp_path / "crowd.yaml")
    doc = collection(node(0, 1.0, 0.5, name="dock"), node(1, 1.0, 2.25, name="hall"), node(2, 4.5, 2.25, name="lab"),
                     node(3, 2.0, 1.0, name="corner"),
                     edge(1, 0, 1, [[1.0, 0.5], [1.0, 2.25]]), edge(2, 1, 2, [[1.0, 2.25], [4.5, 2.25]]),
                     edge(3, 0, 3, [[1.0, 0.5], [2.0, 1.0]]), edge(4, 3, 1, [[2.0, 1.0], [1.0, 2.25]]))
    (tmp_path / "g.geojson").write_text(json.dumps(doc))
    (tmp_path / "route.yaml").write_text(yaml.safe_dump({"route_graph": {
        "graph": "g.geojson", "map": "floor.yaml", "density_mask": "crowd.yaml", "robot_radius": 0.2}}))
    nav = load_map(tmp_path / "route.yaml")
    assert set(nav.ids) == {"dock", "hall", "lab", "corner"}
    (tmp_path / "m.yaml").write_text(yaml.safe_dump({
        "mission": "goal", "map": "route.yaml", "start": "dock", "goal": "lab",
        "profile": {"prices": {"travel_time": {"cost": 1, "per": 1}, "collision": {"cost": 10, "per": 0.1},
                               "intrusiveness": {"cost": 11, "per": 1}}}}))
    assert main(["explain", "--mission", str(tmp_path / "m.yaml")]) == 0
    text = capsys.readouterr().out
    assert "dock" in text and "lab" in text and "hall" in text


# --- Nav2's own graphs and maps, fetched (never committed): skipped when absent ---------------
NAV2_GIT = Path(os.environ.get("EXPLAINABLE_NAV_NAV2_GIT", "/work/.mirror/ros-navigation+navigation2/repo"))


def nav2_files(tmp: Path, *paths: str) -> list[Path]:
    if not (NAV2_GIT / "HEAD").is_file():
        pytest.skip(f"no navigation2 git directory at {NAV2_GIT} (set EXPLAINABLE_NAV_NAV2_GIT to a clone's .git; "
                    "CI has no network)")
    out = []
    for p in paths:
        blob = subprocess.run(["git", "--git-dir", str(NAV2_GIT), "show", f"HEAD:{p}"], capture_output=True)
        if blob.returncode:
            pytest.skip(f"{p} is not in {NAV2_GIT}")
        (tmp / Path(p).name).write_bytes(blob.stdout)
        out.append(tmp / Path(p).name)
    return out


def test_nav2_route_sample_graph(tmp_path):
    (g,) = nav2_files(tmp_path, "nav2_route/graphs/sample_graph.geojson")
    r = load_route_graph(g)
    assert len(r.nav.ids) == 9 and len(r.nav.corridors) == 12  # a 3 x 3 grid, every edge both ways
    assert r.nav.corridor("0", "1").density is Density.CLEAR  # speed_limit 0.85: a fraction, 85 %


@pytest.mark.parametrize("graph,image", [("depot", "depot"), ("warehouse", "warehouse"),
                                         ("turtlebot3", "tb3_sandbox")])
def test_nav2_bringup_graphs_on_their_maps(tmp_path, graph, image):
    files = nav2_files(tmp_path, f"nav2_bringup/graphs/{graph}_graph.geojson", f"nav2_bringup/maps/{image}.yaml",
                       f"nav2_bringup/maps/{image}.pgm")
    (tmp_path / "route.yaml").write_text(yaml.safe_dump({"route_graph": {
        "graph": files[0].name, "map": files[1].name, "robot_radius": 0.22}}))
    r = load_route_graph(tmp_path / "route.yaml")
    from explainable_nav.navigation.map_server import read_map_yaml

    occ = read_map_yaml(files[1])
    free = (occ.data >= 0) & (occ.data < 65)
    doc = json.loads(files[0].read_text())
    points = [f for f in doc["features"] if f["geometry"]["type"] == "Point"]
    assert len(r.nav.ids) == len(points)
    # every edge (its whole geometry, by brute force) is dropped exactly when the disc does not fit on it
    for f in doc["features"]:
        geom, props = f["geometry"], f["properties"]
        if geom["type"] not in ("LineString", "MultiLineString"):
            continue
        lines = [geom["coordinates"]] if geom["type"] == "LineString" else geom["coordinates"]
        fits = all(brute_clearance.fits(free, occ.resolution, occ.origin_x, occ.origin_y, tuple(p), tuple(q), 0.22)
                   for line in lines for p, q in zip(line, line[1:]))
        dropped = (str(props["startid"]), str(props["endid"])) in r.dropped
        assert fits != dropped, props
        if fits:
            assert r.nav.graph.has_edge(str(props["startid"]), str(props["endid"]))
