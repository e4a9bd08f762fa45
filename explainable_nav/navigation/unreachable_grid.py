""""Why can't you get there?" on an occupancy grid (issue 25): the fewest cells to clear.

The roadmap of a grid (:func:`~explainable_nav.navigation.roadmap.build_roadmap`) has a lattice
point as a location, and a lattice segment as a corridor, when the robot's disc (radius +
inflation; a point when 0) placed there or swept along it meets no blocked cell
(:mod:`~explainable_nav.navigation.clearance`, exact). So each element of the *full* lattice (every
point and segment, as on an empty grid) has the set of blocked cells that stop it, found with the
same exact test; clearing them opens it. The fewest cells is the smallest union of stopping
cells along a lattice path. A shortest path where a point costs its stopping cells and a segment
those that do not already stop one of its ends (Dijkstra, ties broken by metres) gives a union
that suffices, and the fewest when no cell stops two elements of the path that are not next to
each other (so for a point robot whose lattice spacing is the resolution: the 0-1 BFS over cells,
cost 1 for a blocked cell and 0 for a free one); but with a radius one obstacle cell may stop
several segments of the way. So an exact label-setting search over (point, cells cleared so far),
smallest sets first, a set dropped when another at the same point holds a subset of it, looks for
a smaller union; exhausting the sets below the path's size proves that one the fewest. It stops
after :data:`LABEL_LIMIT` sets and then says the answer is not proven (``exact`` False). Clearing
the cells named opens every element of a path, so the roadmap rebuilt on the cleared grid
connects the start and the goal (checked, not assumed). Lattice points and segments nearer the grid's outer edge than the robot's radius can never be
opened (nothing is known beyond the edge) and are left out.

Robot radius: accounted for as the roadmap does it. The cells named are the obstacle cells within
the robot's radius (plus inflation) of the way, the ones to clear for the robot to fit.

>>> import numpy as np
>>> from explainable_nav.navigation.roadmap import Grid, RoadmapParams
>>> data = np.zeros((3, 5), dtype=np.int8); data[:, 2] = 100      # a wall across the middle
>>> cells = grid_blockers(Grid(data, 1.0), RoadmapParams(spacing=1.0), "(0, 1)", "(4, 1)")
>>> [e.name for e in cells.elements]      # a cell is named by its centre in the map frame
['(2.5, 1.5)']
"""

from __future__ import annotations

import heapq
import math

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from explainable_nav.navigation.clearance import (TOUCH, segment_box_distance, segment_meets_cell, segments_clear,
                                                   summed_area)
from explainable_nav.navigation.map import NavMap, suggest
from explainable_nav.navigation.roadmap import Grid, RoadmapParams, build_roadmap, location_id
from explainable_nav.navigation.unreachable import Blockers, Element, UnreachableError


#: Labels the exact search may make before it gives up proving the path search's set the fewest.
LABEL_LIMIT = 200_000


def _fewest(point_cells: list, seg_full: dict, ptr: np.ndarray, dst: np.ndarray, s: int, t: int, bound: int,
            label_limit: int) -> tuple[frozenset | None, bool]:
    """The fewest cells whose clearing opens some lattice path from ``s`` to ``t``, when fewer than
    ``bound`` (the path search's union): a label-setting search over (point, cells cleared so far),
    smallest sets first, a label dropped when another at the same point holds a subset of its cells.
    (None, True) when ``bound`` is proven the fewest; (None, False) when it gave up."""
    empty: frozenset = frozenset()
    start = frozenset(point_cells[s])
    if len(start) >= bound:
        return None, True
    labels: dict[int, list[frozenset]] = {s: [start]}
    heap = [(len(start), 0, s, start)]
    made = 0
    while heap:
        k, _, v, cells = heapq.heappop(heap)
        if cells not in labels.get(v, ()):
            continue  # dominated since it was pushed
        if v == t:
            return cells, True
        for e in range(int(ptr[v]), int(ptr[v + 1])):
            u = int(dst[e])
            more = cells | seg_full.get(e, empty) | point_cells[u]
            if len(more) >= bound:
                continue
            here = labels.setdefault(u, [])
            if any(old <= more for old in here):
                continue
            here[:] = [old for old in here if not more <= old] + [more]
            made += 1
            if made > label_limit:
                return None, False
            heapq.heappush(heap, (len(more), made, u, more))
    return None, True


def blocked_cells(grid: Grid, params: RoadmapParams) -> np.ndarray:
    """Whether each cell stops the robot (occupied or unknown), as the roadmap reads it."""
    return ~((grid.data >= 0) & (grid.data < int(params.occupied_threshold)))


def stopping_cells(blocked: np.ndarray, grid: Grid, reach: float, px: float, py: float, qx: float,
                   qy: float) -> frozenset[tuple[int, int]]:
    """The blocked cells (row, col) that stop the robot's disc of radius ``reach`` on segment P-Q
    (a point when P = Q), by the roadmap's own exact test."""
    res, ox, oy = grid.resolution, grid.origin_x, grid.origin_y
    h, w = blocked.shape
    c_lo = max(int(math.floor((min(px, qx) - reach - ox) / res)) - 1, 0)
    c_hi = min(int(math.floor((max(px, qx) + reach - ox) / res)) + 1, w - 1)
    r_lo = max(int(math.floor((min(py, qy) - reach - oy) / res)) - 1, 0)
    r_hi = min(int(math.floor((max(py, qy) + reach - oy) / res)) + 1, h - 1)
    if c_lo > c_hi or r_lo > r_hi:
        return frozenset()
    rr, cc = np.nonzero(blocked[r_lo:r_hi + 1, c_lo:c_hi + 1])
    if rr.size == 0:
        return frozenset()
    rr, cc = rr + r_lo, cc + c_lo
    x0, y0 = ox + cc * res, oy + rr * res
    pxa, pya, qxa, qya = (np.full(rr.size, float(v)) for v in (px, py, qx, qy))
    if reach <= 0:
        hit = segment_meets_cell(pxa, pya, qxa, qya, x0, y0, res)
    else:
        hit = segment_box_distance(pxa, pya, qxa, qya, x0, y0, x0 + res, y0 + res) <= reach + TOUCH * res
    return frozenset(zip(rr[hit].tolist(), cc[hit].tolist()))


def full_lattice(grid: Grid, params: RoadmapParams) -> NavMap:
    """Every lattice point and segment, as on an empty grid of the same shape."""
    empty = Grid(np.zeros(grid.data.shape, dtype=np.int8), grid.resolution, grid.origin_x, grid.origin_y,
                 grid.origin_yaw, grid.frame_id)
    return build_roadmap(empty, params, name="lattice")


def grid_blockers(grid: Grid, params: RoadmapParams, start: str, goal: str,
                  lattice: NavMap | None = None, label_limit: int = LABEL_LIMIT) -> Blockers:
    """The fewest blocked cells to clear so that lattice locations ``start`` and ``goal`` (ids as
    :func:`~explainable_nav.navigation.roadmap.location_id` writes them) connect on the roadmap
    (see the module docstring for when it is the fewest)."""
    lattice = lattice or full_lattice(grid, params)
    for what, v in (("start", start), ("goal", goal)):
        if v not in lattice.graph:
            raise UnreachableError(f"mission: {what} '{v}' is not a point of the {params.spacing:g} m lattice"
                                   f"{suggest(v, lattice.ids)}; give a lattice location id '(x, y)' in metres, farther from "
                                   "the grid's edge than the robot's radius")
    blocked = blocked_cells(grid, params)
    reach = params.clearance
    ar = lattice.arrays()
    ids, n = ar.ids, len(ar.ids)
    index = {v: k for k, v in enumerate(ids)}
    xy = np.array([(lattice.location(v).x, lattice.location(v).y) for v in ids], dtype=float).reshape(-1, 2)
    src = np.repeat(np.arange(n), np.diff(ar.ptr))
    sat = summed_area(blocked)
    # only the elements the grid stops are measured cell by cell
    point_ok = segments_clear(blocked, grid.resolution, grid.origin_x, grid.origin_y, xy[:, 0], xy[:, 1],
                              xy[:, 0], xy[:, 1], reach, sat)
    seg_ok = segments_clear(blocked, grid.resolution, grid.origin_x, grid.origin_y, xy[src, 0], xy[src, 1],
                            xy[ar.dst, 0], xy[ar.dst, 1], reach, sat)
    empty: frozenset = frozenset()
    point_cells = [empty if point_ok[k] else stopping_cells(blocked, grid, reach, *xy[k], *xy[k]) for k in range(n)]
    seg_cells: dict[int, frozenset] = {}
    seg_full: dict[int, frozenset] = {}
    weight = np.array([len(c) for c in point_cells], dtype=np.int64)[ar.dst]
    for e in np.flatnonzero(~seg_ok).tolist():
        a, b = int(src[e]), int(ar.dst[e])
        seg_full[e] = stopping_cells(blocked, grid, reach, *xy[a], *xy[b])
        cells = seg_full[e] - point_cells[a] - point_cells[b]
        seg_cells[e] = cells
        weight[e] += len(cells)
    # one weight, cells first and metres to break ties: all metres stay below one cell's worth
    big = float(ar.length.sum()) + 1.0
    graph = csr_matrix((weight * big + ar.length, (src, ar.dst)), shape=(n, n))
    s, t = index[start], index[goal]
    dist, pred = dijkstra(graph, indices=s, return_predecessors=True)
    if not np.isfinite(dist[t]):
        return Blockers((), False)
    path = [t]
    while path[-1] != s:
        path.append(int(pred[path[-1]]))
    path.reverse()
    entry = {(int(a), int(b)): e for e, (a, b) in enumerate(zip(src.tolist(), ar.dst.tolist()))}
    found: list[tuple[int, int]] = sorted(point_cells[s])
    for a, b in zip(path, path[1:]):
        found += sorted(seg_cells.get(entry[(a, b)], empty)) + sorted(point_cells[b])
    found = list(dict.fromkeys(found))
    better, exact = _fewest(point_cells, seg_full, ar.ptr, ar.dst, s, t, len(found), label_limit)
    if better is not None:
        found = sorted(better)
    return Blockers(tuple(Element("cell", location_id(*grid.position(r, c)), cell=(r, c)) for r, c in found), True, exact)


def cleared(grid: Grid, cells: Blockers | list[tuple[int, int]]) -> Grid:
    """``grid`` with the cells marked free (0)."""
    data = np.array(grid.data, copy=True)
    for rc in (e.cell for e in cells.elements) if isinstance(cells, Blockers) else cells:
        data[rc] = 0
    return Grid(data, grid.resolution, grid.origin_x, grid.origin_y, grid.origin_yaw, grid.frame_id)


def roadmap_after_clearing(grid: Grid, params: RoadmapParams, blockers: Blockers,
                           area_mask: Grid | None = None, density_mask: Grid | None = None,
                           **kwargs: object) -> NavMap:
    """The roadmap rebuilt with the blocking cells cleared."""
    return build_roadmap(cleared(grid, blockers), params, area_mask, density_mask, **kwargs)
