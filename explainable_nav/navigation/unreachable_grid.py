""""Why can't you get there?" on an occupancy grid (issue 25): the fewest cells to clear.

The roadmap of a grid (:func:`~explainable_nav.navigation.roadmap.build_roadmap`) joins two
lattice neighbours when every cell of the straight segment between them is free, and a lattice
point is a location when its own cell is free. So the fewest occupied or unknown cells to clear
so that the start and the goal connect is a shortest path over the *full* lattice (every lattice
point and segment, as on an empty grid) where a point costs 1 when its cell is blocked and a
segment the number of blocked cells strictly between its ends (Dijkstra on these small integer
weights; ties broken by metres). When the lattice spacing equals the grid's resolution a segment
has no cells between its ends and this is exactly the 0-1 BFS over 8-connected cells (cost 1 for
a blocked cell, 0 for a free one); on a coarser lattice a cell shared by two crossing diagonals of
the path would be counted twice, so the set is minimal among the sets that open whole segments.
Clearing the cells named makes every segment of that path a corridor, so the roadmap rebuilt on
the cleared grid connects the start and the goal (checked, not assumed).

Robot radius: the search reads the grid the way ``build_roadmap`` does (free: ``0 <= value <
occupied_threshold``). When obstacles are inflated by the robot's radius, pass the inflated grid:
the cells named are then the inflated cells in the way, i.e. the places where the robot does not
fit; clearing one means removing whatever obstacle's inflation covers it.

>>> import numpy as np
>>> from explainable_nav.navigation.roadmap import Grid, RoadmapParams
>>> data = np.zeros((3, 5), dtype=np.int8); data[:, 2] = 100      # a wall across the middle
>>> cells = grid_blockers(Grid(data, 1.0), RoadmapParams(spacing=1.0), "(0, 1)", "(4, 1)")
>>> [e.name for e in cells.elements]      # a cell is named by its centre in the map frame
['(2.5, 1.5)']
"""

from __future__ import annotations

import math

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from explainable_nav.navigation.map import NavMap, suggest
from explainable_nav.navigation.roadmap import Grid, RoadmapParams, build_roadmap, location_id
from explainable_nav.navigation.unreachable import Blockers, Element, UnreachableError

_EPS = 1e-5  # as the roadmap's lattice: OccupancyGrid.resolution is a float32


def blocked_cells(grid: Grid, params: RoadmapParams) -> np.ndarray:
    """Whether each cell stops the robot (occupied or unknown), as the roadmap reads it."""
    return ~((grid.data >= 0) & (grid.data < int(params.occupied_threshold)))


def _cell_of(grid: Grid, x: float, y: float) -> tuple[int, int]:
    return (int(math.floor((y - grid.origin_y) / grid.resolution + _EPS)),
            int(math.floor((x - grid.origin_x) / grid.resolution + _EPS)))


def _segment_cells(r1: int, c1: int, r2: int, c2: int) -> list[tuple[int, int]]:
    """The cells the roadmap samples on a segment (``rint`` of one point per cell step), ends excluded."""
    steps = max(abs(r2 - r1), abs(c2 - c1))
    return [(int(np.rint(r1 + k * ((r2 - r1) / steps))), int(np.rint(c1 + k * ((c2 - c1) / steps))))
            for k in range(1, steps)]


def _interior_blocked(blocked: np.ndarray, r1: np.ndarray, c1: np.ndarray, r2: np.ndarray,
                      c2: np.ndarray) -> np.ndarray:
    """Per segment, the blocked cells strictly between its ends (all segments at once, sampled as
    :func:`_segment_cells` samples one)."""
    steps = np.maximum(np.abs(r2 - r1), np.abs(c2 - c1))
    out = np.zeros(steps.size, dtype=np.int64)
    for k in range(1, int(steps.max()) if steps.size else 0):
        on = steps > k
        div = steps[on]
        rr = np.rint(r1[on] + k * ((r2[on] - r1[on]) / div)).astype(np.int64)
        cc = np.rint(c1[on] + k * ((c2[on] - c1[on]) / div)).astype(np.int64)
        out[on] += blocked[rr, cc]
    return out


def full_lattice(grid: Grid, params: RoadmapParams) -> NavMap:
    """Every lattice point and segment, as on an empty grid of the same shape."""
    empty = Grid(np.zeros(grid.data.shape, dtype=np.int8), grid.resolution, grid.origin_x, grid.origin_y,
                 grid.origin_yaw, grid.frame_id)
    return build_roadmap(empty, params, name="lattice")


def grid_blockers(grid: Grid, params: RoadmapParams, start: str, goal: str,
                  lattice: NavMap | None = None) -> Blockers:
    """The fewest blocked cells to clear so that lattice locations ``start`` and ``goal`` (ids as
    :func:`~explainable_nav.navigation.roadmap.location_id` writes them) connect on the roadmap."""
    lattice = lattice or full_lattice(grid, params)
    for what, v in (("start", start), ("goal", goal)):
        if v not in lattice.graph:
            raise UnreachableError(f"mission: {what} '{v}' is not a point of the {params.spacing:g} m lattice"
                                   f"{suggest(v, lattice.ids)}; give a lattice location id '(x, y)' in metres")
    blocked = blocked_cells(grid, params)
    ar = lattice.arrays()
    index = {v: i for i, v in enumerate(ar.ids)}
    locs = [lattice.location(v) for v in ar.ids]
    rows, cols = (np.array(a, dtype=np.int64) for a in zip(*(_cell_of(grid, loc.x, loc.y) for loc in locs)))
    node_w = blocked[rows, cols].astype(np.int64)
    src = np.repeat(np.arange(len(ar.ids)), np.diff(ar.ptr))
    cells_w = _interior_blocked(blocked, rows[src], cols[src], rows[ar.dst], cols[ar.dst]) + node_w[ar.dst]
    # one weight, cells first and metres to break ties: metres stay below one cell's worth
    big = float(ar.length.sum()) + 1.0
    n = len(ar.ids)
    graph = csr_matrix((cells_w * big + ar.length, (src, ar.dst)), shape=(n, n))
    s, t = index[start], index[goal]
    dist, pred = dijkstra(graph, indices=s, return_predecessors=True)
    if not np.isfinite(dist[t]):
        return Blockers((), False)
    ids = ar.ids
    path_idx = [t]
    while path_idx[-1] != s:
        path_idx.append(int(pred[path_idx[-1]]))
    path = [ids[i] for i in reversed(path_idx)]
    cell = {v: (int(rows[index[v]]), int(cols[index[v]])) for v in path}

    def node_cells(v: str) -> tuple:
        return (cell[v],) if blocked[cell[v]] else ()

    def edge_cells(a: str, b: str) -> tuple:
        return tuple(c for c in _segment_cells(*cell[a], *cell[b]) if blocked[c])

    cells: list[tuple[int, int]] = list(node_cells(path[0]))
    for a, b in zip(path, path[1:]):
        cells += list(edge_cells(a, b)) + list(node_cells(b))
    cells = list(dict.fromkeys(cells))
    return Blockers(tuple(Element("cell", location_id(*grid.position(r, c)), cell=(r, c)) for r, c in cells), True)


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
