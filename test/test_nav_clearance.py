"""The robot's swept disc (navigation/clearance.py, roadmap.robot_radius / inflation): exact on cell
squares, checked against the brute-force geometry of brute_clearance on random walls."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import brute_clearance
from explainable_nav.core.model import ModelError
from explainable_nav.navigation.clearance import segments_clearance
from explainable_nav.navigation.roadmap import Grid, RoadmapParams, _lattice_cells, lattice_graph, lattice_offsets


def test_issue_reproducer_one_cell_diagonal_wall_cuts_the_anti_diagonal():
    data = np.zeros((40, 40), dtype=np.int8)
    for r in range(1, 40):
        data[r, r - 1] = 100
    g = lattice_graph(Grid(data, 0.05), RoadmapParams(spacing=1.0))
    assert "(1, 0)" in g and "(0, 1)" in g
    assert not g.has_edge("(1, 0)", "(0, 1)")


@pytest.mark.parametrize("cell,cut,kept", [((10, 9), ("(1, 0)", "(0, 1)"), None),  # the issue's two cells
                                           ((10, 10), ("(0, 0)", "(1, 1)"), None),
                                           ((11, 8), ("(1, 0)", "(0, 1)"), ("(0, 0)", "(1, 1)")),
                                           ((11, 11), ("(0, 0)", "(1, 1)"), ("(1, 0)", "(0, 1)"))])
def test_one_occupied_cell_on_a_diagonal_cuts_it_and_only_it(cell, cut, kept):
    # (10, 9) and (10, 10) touch the centre (0.5, 0.5) at a corner, so they cut both diagonals
    data = np.zeros((40, 40), dtype=np.int8)
    data[cell] = 100
    g = lattice_graph(Grid(data, 0.05), RoadmapParams(spacing=1.0))
    assert not g.has_edge(*cut)
    assert kept is None or g.has_edge(*kept)


def test_radius_keeps_the_disc_off_a_wall():
    data = np.zeros((80, 80), dtype=np.int8)
    data[:, 45] = 100  # a wall at x in [1.25, 1.30]
    grid = Grid(data, 0.05, -1.0, -1.0)
    near = lattice_graph(grid, RoadmapParams(spacing=1.0, robot_radius=0.2))
    far = lattice_graph(grid, RoadmapParams(spacing=1.0, robot_radius=0.2, inflation=0.1))
    assert "(1, 1)" in near  # 0.25 m from the wall's square
    assert "(1, 1)" not in far  # 0.3 m of clearance needed
    assert "(0, 1)" in far


@pytest.mark.parametrize("kwargs,field", [({"robot_radius": -0.1}, "robot_radius"),
                                          ({"inflation": float("nan")}, "inflation"),
                                          ({"robot_radius": True}, "robot_radius")])
def test_bad_radius_names_the_field(kwargs, field):
    with pytest.raises(ModelError, match=f"roadmap.{field}"):
        RoadmapParams(**kwargs)


def walls(h: int, w: int, draw_seed: int) -> np.ndarray:
    """A free grid crossed by one-cell walls in every direction: rows, columns, both diagonals
    (4-connected staircases and 8-connected corner-touching ones), some unknown cells."""
    rng = np.random.default_rng(draw_seed)
    d = np.zeros((h, w), dtype=np.int8)
    r0, c0 = rng.integers(0, h), rng.integers(0, w)
    d[r0, :] = 100
    d[:, c0] = 100
    for direction in (1, -1):
        start = rng.integers(-h, w)
        for r in range(h):
            c = start + direction * r
            if 0 <= c < w:
                d[r, c] = 100  # touching at corners only
    start = rng.integers(0, w)
    for r in range(h):  # a 4-connected staircase
        for c in (start + r, start + r + 1):
            if 0 <= c < w:
                d[r, c] = 100
    gaps = rng.random((h, w)) < 0.08
    d[gaps] = 0  # doors, so that some corridors cross where a wall was
    d[rng.random((h, w)) < 0.02] = -1
    return d


@settings(max_examples=30, deadline=None)
@given(st.integers(12, 30), st.integers(12, 30), st.sampled_from([0.05, 0.1, 0.25]), st.integers(0, 10_000),
       st.sampled_from([1.0, 2.0, 3.0, 2.5]), st.sampled_from([0.0, 0.0, 0.3, 0.77, 1.5]),
       st.floats(-3.0, 3.0), st.floats(-3.0, 3.0))
def test_every_corridor_and_location_is_exactly_the_brute_force_disc(h, w, res, seed, spacing_cells, radius_cells,
                                                                      ox, oy):
    data = walls(h, w, seed)
    free = (data >= 0) & (data < 65)
    grid = Grid(data, res, ox, oy)
    res = grid.resolution
    params = RoadmapParams(spacing=spacing_cells * res, robot_radius=radius_cells * res * 0.6,
                           inflation=radius_cells * res * 0.4)
    g = lattice_graph(grid, params)
    _, ys, _, xs = _lattice_cells(grid, params.spacing)
    r = params.clearance
    where = {(round(d["x"], 9), round(d["y"], 9)): n for n, d in g.nodes(data=True)}
    for i, y in enumerate(ys):
        for j, x in enumerate(xs):
            p = (float(x), float(y))
            fits = brute_clearance.fits(free, res, ox, oy, p, p, r)
            assert ((round(x, 9), round(y, 9)) in where) == fits, p
            if not fits:
                continue
            for di, dj in lattice_offsets(params):  # every lattice neighbour: built iff it fits
                if not (0 <= i + di < len(ys) and 0 <= j + dj < len(xs)):
                    continue
                q = (float(xs[j + dj]), float(ys[i + di]))
                if (round(q[0], 9), round(q[1], 9)) not in where:
                    continue
                built = g.has_edge(where[(round(x, 9), round(y, 9))], where[(round(q[0], 9), round(q[1], 9))])
                assert built == brute_clearance.fits(free, res, ox, oy, p, q, r), (p, q)
    for a, b in g.edges():  # every corridor, the refined lattice's near obstacles too, fits its disc
        pa, pb = (g.nodes[a]["x"], g.nodes[a]["y"]), (g.nodes[b]["x"], g.nodes[b]["y"])
        assert brute_clearance.fits(free, res, ox, oy, pa, pb, r), (pa, pb)
    for n, d in g.nodes(data=True):
        assert brute_clearance.fits(free, res, ox, oy, (d["x"], d["y"]), (d["x"], d["y"]), r), n


@settings(max_examples=8, deadline=None)
@given(st.integers(0, 10_000))
def test_clearance_figure_is_the_brute_force_distance(seed):
    rng = np.random.default_rng(seed)
    data = walls(15, 18, seed)
    free = (data >= 0) & (data < 65)
    res = 0.1
    p = rng.uniform(0.0, 1.8, size=(25, 2))
    q = np.clip(p + rng.normal(0, 0.4, size=(25, 2)), 0.0, 1.5)
    got = segments_clearance(~free, res, 0.0, 0.0, p[:, 0], p[:, 1], q[:, 0], q[:, 1], reach=10.0)
    for k in range(25):
        edge = min(min(p[k, 0], q[k, 0]), 1.8 - max(p[k, 0], q[k, 0]), min(p[k, 1], q[k, 1]),
                   1.5 - max(p[k, 1], q[k, 1]))
        want = min(brute_clearance.clearance(free, res, 0.0, 0.0, tuple(p[k]), tuple(q[k])), max(edge, 0.0))
        assert got[k] == pytest.approx(want, abs=1e-9), k


def test_float32_resolution_gives_the_same_cells_far_from_the_origin():
    # a floor from x = 35 m to 60 m at 5 cm: the float32 0.05 a message carries (0.0500000007)
    # moved cell edges by ~1e-5 cells there, and the lattice picked other cells
    rng = np.random.default_rng(3)
    data = np.where(rng.random((200, 500)) < 0.05, 100, 0).astype(np.int8)
    for r in range(200):
        data[r, (3 * r) % 500] = 100
    p = RoadmapParams(spacing=0.5, robot_radius=0.1)
    file_grid = Grid(data, 0.05, 35.0, 40.0)
    msg_grid = Grid(data, float(np.float32(0.05)), 35.0, 40.0)
    a, b = lattice_graph(file_grid, p), lattice_graph(msg_grid, p)
    assert a.number_of_nodes() > 100
    assert list(a.nodes(data=True)) == list(b.nodes(data=True))
    assert list(a.edges(data=True)) == list(b.edges(data=True))
    # and every location is where its cell says (the cell holds it, within the snap of 1e-4 cells)
    for _, d in a.nodes(data=True):
        row, col = d["cell"]
        x0, y0 = 35.0 + col * file_grid.resolution, 40.0 + row * file_grid.resolution
        assert x0 - 1e-4 * 0.05 <= d["x"] <= x0 + 0.05 * (1 + 1e-4) and math.isfinite(y0)
