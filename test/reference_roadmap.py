"""The roadmap's lattice graph built one segment at a time, whether the robot fits checked by the
brute-force geometry of brute_clearance: the reference the vectorised
navigation/roadmap.lattice_arrays must reproduce node for node and edge for edge."""

from __future__ import annotations

import math
from typing import Mapping

import networkx as nx
import numpy as np

import brute_clearance

from explainable_nav.navigation.map import Density, parse_area, parse_density
from explainable_nav.navigation.roadmap import (Grid, RoadmapParams, _lattice_cells, classify, lattice_offsets,
                                                location_id, refine_factor)


def _segment_cells(r1: int, c1: int, r2: int, c2: int) -> tuple[np.ndarray, np.ndarray]:
    n = max(abs(r2 - r1), abs(c2 - c1)) + 1
    return (np.rint(np.linspace(r1, r2, n)).astype(np.int64), np.rint(np.linspace(c1, c2, n)).astype(np.int64))


def refined_square(free: np.ndarray, grid: Grid, params: RoadmapParams, qi: int, qj: int) -> bool:
    """Whether the lattice square [qj s, (qj + 1) s] x [qi s, (qi + 1) s] is refined, cell by cell:
    a cell that is not free meets it grown by spacing + clearance (or the grown square leaves the
    grid), and a free cell meets the square itself."""
    s, res, ox, oy = params.spacing, grid.resolution, grid.origin_x, grid.origin_y
    m = s + params.clearance
    x0, x1, y0, y1 = qj * s, (qj + 1) * s, qi * s, (qi + 1) * s
    h, w = free.shape

    def meets(r: int, c: int, grow: float) -> bool:  # half-open cell square against the closed box
        return (ox + c * res <= x1 + grow and ox + (c + 1) * res > x0 - grow
                and oy + r * res <= y1 + grow and oy + (r + 1) * res > y0 - grow)

    leaves = not (ox <= x0 - m and oy <= y0 - m and ox + w * res > x1 + m and oy + h * res > y1 + m)
    near = leaves or any(not free[r, c] and meets(r, c, m) for r in range(h) for c in range(w))
    return near and any(free[r, c] and meets(r, c, 0.0) for r in range(h) for c in range(w))


def lattice_graph(grid: Grid, params: RoadmapParams = RoadmapParams(), area_mask: Grid | None = None,
                  density_mask: Grid | None = None) -> nx.Graph:
    """The roadmap as a plain graph.

    Nodes :func:`location_id` ``"(x, y)"`` with ``x``, ``y`` (metres, map frame), ``area`` and ``cell`` (row, col);
    edges with ``length`` (metres) and ``density`` (:class:`Area` / :class:`Density` members). No location is dropped for being in a
    small component: reachability is the mission's concern.
    """
    free = (grid.data >= 0) & (grid.data < int(params.occupied_threshold))
    k = refine_factor(grid, params)
    fine = params.spacing / k
    rows, ys, cols, xs = _lattice_cells(grid, fine)
    gi, gj = [int(round(v / fine)) for v in ys], [int(round(v / fine)) for v in xs]
    squares: dict = {}

    def refined(qi: int, qj: int) -> bool:
        if (qi, qj) not in squares:
            squares[qi, qj] = refined_square(free, grid, params, qi, qj)
        return squares[qi, qj]

    def coarse(i: int, j: int) -> bool:
        return gi[i] % k == 0 and gj[j] % k == 0

    def exists(i: int, j: int) -> bool:  # a lattice point, or on the closed square of a refined one
        if k == 1 or coarse(i, j):
            return True
        q_rows = {gi[i] // k, (gi[i] - 1) // k}
        q_cols = {gj[j] // k, (gj[j] - 1) // k}
        return any(refined(a, b) for a in q_rows for b in q_cols)

    areas = [parse_area(k) for k in params.area_values]
    # Rank densities clear < sparse < dense whatever order the parameters list them in.
    densities = [parse_density(k) for k in params.density_values]
    rank = np.array([list(Density).index(d) for d in densities])

    def kinds(mask: Grid | None, rr: np.ndarray, cc: np.ndarray, classes: Mapping[str, int]) -> np.ndarray:
        if mask is None:
            return np.zeros(rr.shape, dtype=np.int64)
        return classify(mask.values_at(*grid.position(rr, cc)), classes)

    g = nx.Graph()
    rr, cc = np.meshgrid(rows, cols, indexing="ij")
    res, ox, oy, radius = grid.resolution, grid.origin_x, grid.origin_y, params.clearance
    ok = np.array([[exists(i, j) and brute_clearance.fits(free, res, ox, oy, (float(x), float(y)), (float(x), float(y)),
                                                          radius)
                    for j, x in enumerate(xs)] for i, y in enumerate(ys)], dtype=bool).reshape(rr.shape)
    node_area = kinds(area_mask, rr, cc, params.area_values)

    def name(i: int, j: int) -> str:
        return location_id(float(xs[j]), float(ys[i]))

    for (i, j) in zip(*np.nonzero(ok)):
        g.add_node(name(i, j), x=float(xs[j]), y=float(ys[i]), area=areas[int(node_area[i, j])],
                   cell=(int(rr[i, j]), int(cc[i, j])))
    offsets = lattice_offsets(params)
    offsets = offsets + ([(di * k, dj * k) for di, dj in offsets] if k > 1 else [])
    for (i, j) in zip(*np.nonzero(ok)):
        r1, c1 = int(rr[i, j]), int(cc[i, j])
        for t, (di, dj) in enumerate(offsets):
            if k > 1 and t >= len(offsets) // 2 and not coarse(i, j):  # the lattice's own steps join its points
                continue
            i2, j2 = i + di, j + dj
            if not (0 <= i2 < ok.shape[0] and 0 <= j2 < ok.shape[1]) or not ok[i2, j2]:
                continue
            r2, c2 = int(rr[i2, j2]), int(cc[i2, j2])
            sr, sc = _segment_cells(r1, c1, r2, c2)
            if not brute_clearance.fits(free, res, ox, oy, (float(xs[j]), float(ys[i])), (float(xs[j2]), float(ys[i2])),
                                        radius):
                continue
            dens = kinds(density_mask, sr, sc, params.density_values)
            length = math.hypot(float(xs[j2] - xs[j]), float(ys[i2] - ys[i]))
            g.add_edge(name(i, j), name(i2, j2), length=length, density=densities[int(dens[np.argmax(rank[dens])])])
    return g


