"""Occupancy grid + Nav2-style semantic masks -> roadmap (navigation/roadmap.py)."""

from __future__ import annotations

import math

import networkx as nx
import numpy as np
import pytest

import brute_clearance
from hypothesis import given, settings
from hypothesis import strategies as st

from explainable_nav.core.model import ModelError
from explainable_nav.navigation.map import Area, Corridor, Density, Location, NavMap
from explainable_nav.navigation.roadmap import (Grid, RoadmapParams, build_roadmap, classify, lattice_graph,
                                                rasterize)


def free_grid(h: int, w: int, res: float = 0.5, ox: float = 0.0, oy: float = 0.0) -> Grid:
    return Grid(np.zeros((h, w), dtype=np.int8), res, ox, oy)


def test_lattice_positions_follow_origin_and_resolution():
    g = lattice_graph(free_grid(5, 5, res=0.5, ox=-2.0, oy=10.0),
                      RoadmapParams(spacing=1.0, diagonal=False, knight=False, refine=1))
    xs = sorted({d["x"] for _, d in g.nodes(data=True)})
    ys = sorted({d["y"] for _, d in g.nodes(data=True)})
    # the whole metres inside the grid (columns/rows 0, 2, 4 at 0.5 m per cell)
    assert xs == pytest.approx([-2.0, -1.0, 0.0])
    assert ys == pytest.approx([10.0, 11.0, 12.0])
    assert sorted(d["cell"] for _, d in g.nodes(data=True))[:3] == [(0, 0), (0, 2), (0, 4)]
    for a, b, d in g.edges(data=True):
        pa, pb = g.nodes[a], g.nodes[b]
        assert d["length"] == pytest.approx(math.hypot(pa["x"] - pb["x"], pa["y"] - pb["y"]))
        assert d["length"] == pytest.approx(1.0)  # 4-neighbours only


def test_wall_cuts_corridors_and_unknown_is_not_free():
    data = np.zeros((5, 9), dtype=np.int8)
    data[:, 4] = 100  # a wall down the middle column
    data[0, 0] = -1  # an unknown cell under a lattice point
    g = lattice_graph(Grid(data, 0.5), RoadmapParams(spacing=1.0))
    cells = {d["cell"] for _, d in g.nodes(data=True)}
    assert (0, 0) not in cells
    assert (0, 4) not in cells and (2, 4) not in cells
    left = {n for n in g if g.nodes[n]["x"] < 2.0}
    right = set(g) - left
    assert left and right
    assert not any((a in left) != (b in left) for a, b in g.edges)
    assert nx.number_connected_components(g) == 2


def test_occupied_threshold_decides_free():
    data = np.full((3, 3), 50, dtype=np.int8)
    assert lattice_graph(Grid(data, 1.0), RoadmapParams(spacing=1.0)).number_of_nodes() == 9
    assert lattice_graph(Grid(data, 1.0), RoadmapParams(spacing=1.0, occupied_threshold=50)).number_of_nodes() == 0


def test_masks_give_area_kinds_and_densest_density_on_segment():
    grid = free_grid(1, 5, res=1.0)  # lattice points at columns 0, 2, 4 with spacing 2
    area = Grid(np.array([[100, 0, 50, 0, -1]], dtype=np.int8), 1.0)
    dens = Grid(np.array([[0, 60, 0, 0, 0]], dtype=np.int8), 1.0)
    g = lattice_graph(grid, RoadmapParams(spacing=2.0), area, dens)
    a, b, c = "(0, 0)", "(2, 0)", "(4, 0)"  # in the cells of columns 0, 2, 4
    assert [g.nodes[n]["area"] for n in (a, b, c)] == [Area.PRIVATE, Area.SEMI_PRIVATE, Area.PUBLIC]
    assert g.edges[a, b]["density"] is Density.SPARSE  # 60 is nearest to 50
    assert g.edges[b, c]["density"] is Density.CLEAR


def test_mask_with_other_geometry_is_looked_up_in_map_frame():
    grid = free_grid(4, 4, res=0.5)
    # a coarse mask, 1 m cells, shifted: only the map's top-right metre square is private
    mask = Grid(np.array([[0, 0], [0, 100]], dtype=np.int8), 1.0, 0.0, 0.0)
    g = lattice_graph(grid, RoadmapParams(spacing=0.5, diagonal=False), mask)
    private = {n for n in g if g.nodes[n]["area"] is Area.PRIVATE}
    assert private == {n for n in g if g.nodes[n]["x"] >= 1.0 and g.nodes[n]["y"] >= 1.0}
    assert len(private) == 4


def test_custom_class_values_map_mask_cells():
    params = RoadmapParams(area_values={"private": 10, "public": 90, "semi-private": 50})
    assert list(classify(np.array([-1, 12, 88, 47]), params.area_values)) == [0, 0, 1, 2]


@pytest.mark.parametrize("kwargs, field", [
    ({"spacing": 0.0}, "roadmap.spacing"),
    ({"spacing": float("nan")}, "roadmap.spacing"),
    ({"occupied_threshold": 0}, "roadmap.occupied_threshold"),
    ({"area_values": {"lobby": 0}}, "roadmap.area_values"),
    ({"density_values": {"clear": 150}}, "roadmap.density_values"),
])
def test_bad_params_name_the_field(kwargs, field):
    with pytest.raises(ModelError, match=field):
        RoadmapParams(**kwargs)


def test_malformed_grid_is_one_clear_error():
    with pytest.raises(ModelError, match="data has 5 cells but width x height"):
        Grid.from_flat([0] * 5, 2, 3, 0.1)
    with pytest.raises(ModelError, match="resolution"):
        Grid(np.zeros((2, 2)), 0.0)
    with pytest.raises(ModelError, match="yaw"):
        Grid(np.zeros((2, 2)), 0.1, origin_yaw=0.5)
    with pytest.raises(ModelError, match="no free cell"):
        build_roadmap(Grid(np.full((4, 4), 100), 0.5))


def test_build_roadmap_is_a_valid_navmap():
    nav = build_roadmap(free_grid(10, 10, res=0.25), RoadmapParams(spacing=0.5, refine=1))
    assert len(nav.ids) == 25
    assert all(c.length > 0 for c in nav.corridors)
    nav.require_path(nav.ids[0], nav.ids[-1])


def test_rasterize_then_roadmap_keeps_topology_and_semantics():
    locs = [Location("a", 0.0, 0.0), Location("b", 4.0, 0.0, Area.PRIVATE), Location("c", 4.0, 3.0)]
    nav = NavMap.build(locs, [Corridor("a", "b", 4.0, Density.DENSE), Corridor("b", "c", 3.0)])
    occ, area, dens = rasterize(nav, resolution=0.1, width=0.6)
    road = build_roadmap(occ, RoadmapParams(spacing=0.5), area, dens)
    # the roadmap connects a to c only through b's neighbourhood, along the two corridors
    def nearest(x, y):
        return min(road.ids, key=lambda n: math.hypot(road.location(n).x - x, road.location(n).y - y))
    ra, rb, rc = nearest(0, 0), nearest(4, 0), nearest(4, 3)
    path = nx.shortest_path(road.graph, ra, rc, weight=lambda u, v, d: d["corridor"].length)
    length = sum(road.corridor(u, v).length for u, v in zip(path, path[1:]))
    assert length == pytest.approx(7.0, abs=0.8)
    assert road.location(rb).area is Area.PRIVATE
    on_ab = [road.corridor(u, v).density for u, v in zip(path, path[1:])
             if abs(road.location(u).y) < 0.3 and abs(road.location(v).y) < 0.3]
    assert on_ab and Density.DENSE in on_ab
    # no straight shortcut from a to c through the occupied block
    assert not road.graph.has_edge(ra, rc)


@settings(max_examples=25, deadline=None)
@given(st.integers(3, 12), st.integers(3, 12), st.floats(0.05, 1.0), st.floats(0.5, 3.0))
def test_every_corridor_runs_over_free_cells(h, w, res, spacing_cells):
    rng = np.random.default_rng(h * 100 + w)
    data = np.where(rng.random((h, w)) < 0.3, 100, 0).astype(np.int8)
    grid = Grid(data, res)
    g = lattice_graph(grid, RoadmapParams(spacing=spacing_cells * res))
    for n, d in g.nodes(data=True):
        r, c = d["cell"]
        assert data[r, c] == 0
    for a, b, d in g.edges(data=True):
        # every cell the segment's line touches (its squares, measured by brute force) is free
        pa, pb = (g.nodes[a]["x"], g.nodes[a]["y"]), (g.nodes[b]["x"], g.nodes[b]["y"])
        assert brute_clearance.fits(data == 0, grid.resolution, 0.0, 0.0, pa, pb, 0.0)
        assert d["length"] > 0


def test_float32_resolution_keeps_the_lattice_on_whole_multiples():
    # OccupancyGrid.resolution is a float32: 0.1 arrives as 0.10000000149...
    res = float(np.float32(0.1))
    g = lattice_graph(Grid(np.zeros((21, 21), dtype=np.int8), res), RoadmapParams(spacing=1.0, diagonal=False, knight=False, refine=1))
    assert sorted({d["cell"][1] for _, d in g.nodes(data=True)}) == list(range(0, 21, 10))
