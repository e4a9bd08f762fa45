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
                                                location_id)


def _segment_cells(r1: int, c1: int, r2: int, c2: int) -> tuple[np.ndarray, np.ndarray]:
    n = max(abs(r2 - r1), abs(c2 - c1)) + 1
    return (np.rint(np.linspace(r1, r2, n)).astype(np.int64), np.rint(np.linspace(c1, c2, n)).astype(np.int64))


def lattice_graph(grid: Grid, params: RoadmapParams = RoadmapParams(), area_mask: Grid | None = None,
                  density_mask: Grid | None = None) -> nx.Graph:
    """The roadmap as a plain graph.

    Nodes :func:`location_id` ``"(x, y)"`` with ``x``, ``y`` (metres, map frame), ``area`` and ``cell`` (row, col);
    edges with ``length`` (metres) and ``density`` (:class:`Area` / :class:`Density` members). No location is dropped for being in a
    small component: reachability is the mission's concern.
    """
    free = (grid.data >= 0) & (grid.data < int(params.occupied_threshold))
    rows, ys, cols, xs = _lattice_cells(grid, params.spacing)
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
    ok = np.array([[brute_clearance.fits(free, res, ox, oy, (float(x), float(y)), (float(x), float(y)), radius)
                    for x in xs] for y in ys], dtype=bool).reshape(rr.shape)
    node_area = kinds(area_mask, rr, cc, params.area_values)

    def name(i: int, j: int) -> str:
        return location_id(float(xs[j]), float(ys[i]))

    for (i, j) in zip(*np.nonzero(ok)):
        g.add_node(name(i, j), x=float(xs[j]), y=float(ys[i]), area=areas[int(node_area[i, j])],
                   cell=(int(rr[i, j]), int(cc[i, j])))
    offsets = lattice_offsets(params)
    for (i, j) in zip(*np.nonzero(ok)):
        r1, c1 = int(rr[i, j]), int(cc[i, j])
        for di, dj in offsets:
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


