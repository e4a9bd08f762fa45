"""A corridor never crosses an area more intrusive than both its ends: intrusiveness is charged per
location reached, so such a corridor would drive through a keep-out zone uncharged. Checked cell by
cell (brute_clearance.cells_passed, each cell's kind looked up in the mask one by one) on random
grids with thin area bars in every direction, against the per-segment reference edge for edge, and on
Nav2's depot with its keep-out mask when the navigation2 mirror is present."""

from __future__ import annotations

import subprocess
from pathlib import Path

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import brute_clearance
import reference_roadmap
from explainable_nav.navigation.map import Area
from explainable_nav.navigation.map_server import read_map_yaml
from explainable_nav.navigation.roadmap import Grid, RoadmapParams, lattice_graph

NAV2 = Path("/work/.mirror/ros-navigation+navigation2/repo")


def bars(h: int, w: int, seed: int) -> np.ndarray:
    """An area mask of one-cell bars in every direction (a row, a column, both diagonals touching at
    corners only, a 4-connected staircase), each of a random kind, over a public or unknown floor."""
    rng = np.random.default_rng(seed)
    m = rng.choice(np.array([-1, 0], dtype=np.int8), size=(h, w), p=[0.3, 0.7])

    def kind() -> int:
        return int(rng.choice([50, 100]))

    m[rng.integers(0, h), :] = kind()
    m[:, rng.integers(0, w)] = kind()
    for direction in (1, -1):
        start, v = rng.integers(-h, w), kind()
        for r in range(h):
            if 0 <= start + direction * r < w:
                m[r, start + direction * r] = v
    start, v = rng.integers(0, w), kind()
    for r in range(h):
        for c in (start + r, start + r + 1):
            if 0 <= c < w:
                m[r, c] = v
    m[rng.random((h, w)) < 0.05] = 0  # gaps, so that some corridors cross where a bar was
    return m


def assert_no_uncharged_crossing(g, grid: Grid, params: RoadmapParams, mask: Grid) -> int:
    """Every corridor's cells (the centre line's, brute force) are no more intrusive than its more
    intrusive end; returns how many corridors were checked."""
    for a, b in g.edges():
        pa, pb = (g.nodes[a]["x"], g.nodes[a]["y"]), (g.nodes[b]["x"], g.nodes[b]["y"])
        top = max(list(Area).index(g.nodes[a]["area"]), list(Area).index(g.nodes[b]["area"]))
        for r, c in brute_clearance.cells_passed(grid.resolution, grid.origin_x, grid.origin_y, pa, pb):
            assert reference_roadmap.area_of_cell(mask, grid, params, r, c) <= top, (a, b, (r, c))
    return g.number_of_edges()


@settings(max_examples=15, deadline=None)
@given(st.integers(14, 30), st.integers(14, 30), st.sampled_from([0.05, 0.1, 0.25]), st.integers(0, 10_000),
       st.sampled_from([1.0, 2.0, 3.0]), st.sampled_from([1, 2, 4]), st.sampled_from([0.0, 0.0, 0.8]),
       st.floats(-3.0, 3.0), st.floats(-3.0, 3.0), st.booleans())
def test_no_corridor_crosses_a_more_intrusive_area_cell_by_cell(h, w, res, seed, spacing_cells, refine, radius_cells,
                                                                ox, oy, own_cells):
    rng = np.random.default_rng(seed + 1)
    occ = np.where(rng.random((h, w)) < 0.03, 100, 0).astype(np.int8)
    grid = Grid(occ, res, ox, oy)
    # the mask on the map's own cells (Nav2's masks) or on cells of its own, offset and coarser
    mask = (Grid(bars(h, w, seed), res, ox, oy) if own_cells
            else Grid(bars(h // 2 + 1, w // 2 + 1, seed), 2 * res, ox - 0.3 * res, oy + 0.45 * res))
    params = RoadmapParams(spacing=spacing_cells * grid.resolution, refine=refine,
                           robot_radius=radius_cells * grid.resolution)
    g = lattice_graph(grid, params, mask)
    assert_no_uncharged_crossing(g, grid, params, mask)
    want = reference_roadmap.lattice_graph(grid, params, mask)
    assert list(g.nodes(data=True)) == list(want.nodes(data=True))
    assert list(g.edges(data=True)) == list(want.edges(data=True))


def test_a_thin_private_bar_is_crossed_through_a_charged_location_not_over_it():
    """A one-cell private bar across an open floor: the coarse corridor over it is gone, the refined
    lattice has locations in it, so the floor stays connected and every crossing reaches the bar."""
    occ = Grid(np.zeros((60, 60), np.int8), 0.05)
    m = np.zeros((60, 60), np.int8)
    m[:, 30] = 100  # x in [1.5, 1.55): the fine 0.25 m lattice has points at x = 1.5 in it
    mask = Grid(m, 0.05)
    params = RoadmapParams(spacing=1.0)
    g = lattice_graph(occ, params, mask)
    plain = lattice_graph(occ, params)
    assert plain.has_edge("(1, 1)", "(2, 1)")  # without the mask the coarse step crosses x = 1.5
    assert not g.has_edge("(1, 1)", "(2, 1)")
    assert g.nodes["(1.5, 1)"]["area"] is Area.PRIVATE
    assert nx.is_connected(g)
    left = {n for n, d in g.nodes(data=True) if d["x"] < 1.5}
    for a, b in g.edges():
        if (a in left) != (b in left):  # a corridor from one side of the bar to the other
            assert Area.PRIVATE in (g.nodes[a]["area"], g.nodes[b]["area"]), (a, b)
    assert_no_uncharged_crossing(g, occ, params, mask)


def test_a_bar_between_fine_points_blocks_rather_than_leaks():
    """A bar thinner than the fine lattice and missing its points: no location in it, so no route
    crosses it -- never one that crosses it uncharged (the model errs towards honesty)."""
    occ = Grid(np.zeros((60, 60), np.int8), 0.05)
    m = np.zeros((60, 60), np.int8)
    m[:, 32] = 100  # x in [1.6, 1.65): between the fine points 1.5 and 1.75
    mask = Grid(m, 0.05)
    g = lattice_graph(occ, RoadmapParams(spacing=1.0), mask)
    assert all(d["area"] is Area.PUBLIC for _, d in g.nodes(data=True))
    assert not any((g.nodes[a]["x"] < 1.6) != (g.nodes[b]["x"] < 1.6) for a, b in g.edges())


def nav2_map(tmp_path: Path, stem: str) -> Path:
    for suffix in (".yaml", ".pgm"):
        blob = subprocess.run(["git", "--git-dir", str(NAV2), "show", f"HEAD:nav2_bringup/maps/{stem}{suffix}"],
                              capture_output=True, check=True)
        (tmp_path / f"{stem}{suffix}").write_bytes(blob.stdout)
    return tmp_path / f"{stem}.yaml"


@pytest.mark.skipif(not (NAV2 / "HEAD").is_file(),
                    reason=f"the navigation2 mirror is absent ({NAV2}): fetch github:ros-navigation/navigation2")
def test_depot_keepout_mask_is_never_crossed_uncharged(tmp_path):
    """The case found on a render: the corridor (16, 9) -> (18, 10) crossed a keep-out bar at about
    (17, 9.5) between two public locations. Now no corridor on depot crosses a keep-out cell with
    both ends public, checked cell by cell on the corridors near the zones; and the roadmap is in as
    many connected parts as without the mask."""
    grid = read_map_yaml(nav2_map(tmp_path, "depot"))
    mask = read_map_yaml(nav2_map(tmp_path, "depot_keepout"))
    params = RoadmapParams(robot_radius=0.2)
    g = lattice_graph(grid, params, mask)
    assert not g.has_edge("(16, 9)", "(18, 10)")
    keep = mask.data >= 50  # keep-out cells, as area_values reads them (nearest of 0 / 50 / 100)
    assert keep.any()
    kr, kc = np.nonzero(keep)
    kx, ky = mask.origin_x + (kc + 0.5) * mask.resolution, mask.origin_y + (kr + 0.5) * mask.resolution
    lo_x, hi_x, lo_y, hi_y = kx.min() - 1, kx.max() + 1, ky.min() - 1, ky.max() + 1
    near = g.edge_subgraph([(a, b) for a, b in g.edges() if all(
        lo_x <= g.nodes[n]["x"] <= hi_x and lo_y <= g.nodes[n]["y"] <= hi_y for n in (a, b))]).copy()
    assert near.number_of_edges() > 100
    assert assert_no_uncharged_crossing(near, grid, params, mask) == near.number_of_edges()
    assert any(d["area"] is not Area.PUBLIC for _, d in g.nodes(data=True))  # locations in the zones
    # passages through the zones stay possible: the mask cuts the roadmap into no more parts
    plain = lattice_graph(grid, params)
    assert nx.number_connected_components(g) == nx.number_connected_components(plain)
