"""The vectorised roadmap equals the per-segment one; masks out of -1..100 and lattices over the
memory budget are refused before anything is built, naming the field and the fix."""

from __future__ import annotations

import numpy as np
import pytest

import reference_roadmap
from explainable_nav.core.model import ModelError
from explainable_nav.navigation import roadmap
from explainable_nav.navigation.roadmap import Grid, RoadmapParams, build_roadmap, lattice_graph


def floor(n: int, seed: int):
    rng = np.random.default_rng(seed)
    occ = np.where(rng.random((n, n)) < 0.04, 100, 0).astype(np.int8)
    occ[n // 3, : n - 5] = 100  # a wall with a gap
    area = rng.choice(np.array([-1, 0, 30, 50, 100], dtype=np.int8), size=(n // 2, n // 2))
    dens = rng.choice(np.array([-1, 0, 50, 70, 100], dtype=np.int8), size=(n, n))
    return Grid(occ, 0.1, 0.37, -1.2), Grid(area, 0.2, 0.0, -1.0), Grid(dens, 0.1, 0.37, -1.2)


# the reference checks each segment by brute-force geometry in Python: a fine lattice on two floors only
def boxes(seed: int):
    """20 x 20 m at 0.1 m with a few boxes: lattice squares far from them stay coarse, so the
    refined lattice has borders between the two spacings."""
    rng = np.random.default_rng(seed)
    occ = np.zeros((200, 200), dtype=np.int8)
    for _ in range(4):
        r, c = rng.integers(5, 180, size=2)
        occ[r:r + rng.integers(2, 15), c:c + rng.integers(2, 15)] = 100
    occ[rng.integers(0, 200, 30), rng.integers(0, 200, 30)] = -1
    dens = rng.choice(np.array([-1, 0, 50, 100], dtype=np.int8), size=(200, 200))
    return Grid(occ, 0.1, -0.33, 0.41), None, Grid(dens, 0.1, -0.33, 0.41)


@pytest.mark.parametrize("seed,spacing,diagonal,refine", [(s, 1.0, True, 1) for s in range(4)]
                         + [(s, 0.7, False, 1) for s in range(4)] + [(s, 0.33, True, 1) for s in range(2)]
                         + [(s, 1.0, True, 3) for s in range(2)] + [(4, 0.5, False, 2)])
def test_vectorised_roadmap_equals_per_segment(seed, spacing, diagonal, refine):
    occ, area, dens = floor(120, seed)
    p = RoadmapParams(spacing=spacing, diagonal=diagonal, refine=refine)
    got = lattice_graph(occ, p, area, dens)
    want = reference_roadmap.lattice_graph(occ, p, area, dens)
    assert list(got.nodes(data=True)) == list(want.nodes(data=True))
    assert list(got.edges(data=True)) == list(want.edges(data=True))
    assert all(list(got.adj[v]) == list(want.adj[v]) for v in got)  # neighbour order: the MDP's row order


@pytest.mark.parametrize("seed,radius", [(0, 0.0), (1, 0.25)])
def test_refined_lattice_equals_per_segment_where_it_has_borders(seed, radius):
    occ, area, dens = boxes(seed)
    p = RoadmapParams(spacing=2.0, robot_radius=radius)  # the default refine: a 0.5 m fine lattice
    got = lattice_graph(occ, p, area, dens)
    want = reference_roadmap.lattice_graph(occ, p, area, dens)
    coarse = [n for n, d in got.nodes(data=True) if abs(d["x"] / 2 - round(d["x"] / 2)) < 1e-9
              and abs(d["y"] / 2 - round(d["y"] / 2)) < 1e-9]
    assert 0 < len(coarse) < got.number_of_nodes() < 41 * 41  # both spacings are there
    assert list(got.nodes(data=True)) == list(want.nodes(data=True))
    assert list(got.edges(data=True)) == list(want.edges(data=True))
    assert all(list(got.adj[v]) == list(want.adj[v]) for v in got)


def test_navmap_from_arrays_equals_graph_view():
    occ, area, dens = floor(80, 7)
    nav = build_roadmap(occ, RoadmapParams(spacing=0.5), area, dens)
    fast = nav.arrays()
    nav._arrays = None  # recompute the view from the networkx graph
    slow = nav.arrays()
    assert fast.ids == slow.ids
    for f in ("area", "ptr", "dst", "length", "density"):
        np.testing.assert_array_equal(getattr(fast, f), getattr(slow, f))


@pytest.mark.parametrize("bad", [-2, 101, 127])
@pytest.mark.parametrize("which", ["area_mask", "density_mask"])
def test_mask_values_outside_range_are_refused(bad, which):
    occ = Grid(np.zeros((20, 20), np.int8), 0.1)
    mask = np.zeros((20, 20), np.int16)
    mask[3, 4] = bad
    kw = {which: Grid(mask, 0.1)}
    with pytest.raises(ModelError, match=rf"{which}: cell value {bad} is outside -1\.\.100"):
        build_roadmap(occ, RoadmapParams(spacing=0.5), **kw)


def test_lattice_over_budget_is_refused_before_it_is_built(monkeypatch):
    occ = Grid(np.zeros((2000, 2000), np.int8), 0.05)  # 100 m square: 10,000 locations at 1 m

    def never(*a, **k):
        raise AssertionError("the lattice was built")

    monkeypatch.setattr(roadmap, "lattice_arrays", never)
    with pytest.raises(ModelError, match=r"roadmap\.spacing.*memory budget|memory budget.*roadmap\.spacing"):
        build_roadmap(occ, RoadmapParams(spacing=1.0), memory_budget=10 * 1024 ** 2)


def test_lattice_within_budget_is_built():
    occ = Grid(np.zeros((40, 40), np.int8), 0.05)
    nav = build_roadmap(occ, RoadmapParams(spacing=0.5, refine=1), memory_budget=10 * 1024 ** 2)
    assert len(nav.ids) == 16
    # refined: the 0.125 m lattice on the squares within 0.5 m of the edge; the centre 1 m square
    # (7 x 7 fine points inside it, one of them its lattice point) is not
    nav = build_roadmap(occ, RoadmapParams(spacing=0.5), memory_budget=10 * 1024 ** 2)
    assert len(nav.ids) == 16 * 16 - (7 * 7 - 1)
