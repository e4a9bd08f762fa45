"""Occupancy grid + semantic masks -> a roadmap of locations and corridors (a :class:`NavMap`).

This is how the ROS planner turns what nav2's map_server publishes into the navigation
domain, without importing ROS: every grid is a plain :class:`Grid` (row-major numpy array,
metres per cell, origin of cell (0, 0) in the map frame), exactly the fields of a
``nav_msgs/OccupancyGrid``.

- The occupancy grid uses map_server's trinary values: 0 free, 100 occupied, -1 unknown;
  a cell is free when ``0 <= value < occupied_threshold`` (unknown is never free).
- The two masks follow the Nav2 costmap-filter style: one OccupancyGrid per semantic, a
  cell value 0..100 encodes it, -1 means "no information". ``area_values`` maps each area
  kind to its mask value, ``density_values`` each obstacle density; a cell takes the kind
  whose value is nearest (ties: the earlier one), "no information" takes the first kind
  (public, clear). A mask may have its own resolution and origin: it is looked up at the
  cell's position in the map frame.
- The robot is a disc of ``robot_radius`` metres kept ``inflation`` metres further from
  anything not free (their sum is the clearance; both 0 by default: a point robot). A cell is
  the square it covers: a disc that touches a non-free square, or comes nearer than the
  clearance to the grid's edge, does not fit; a point robot does not fit where it passes a
  non-free cell, cells taken half-open as ``floor`` assigns points
  (:mod:`~explainable_nav.navigation.clearance`: exact, not sampled).
- Locations are the map-frame points whose x and y are whole multiples of ``spacing`` (a
  square lattice) where the disc fits, and near obstacles those of a lattice ``refine`` times
  finer (default 4: 0.25 m at the default 1 m): on every lattice square that holds a free cell and
  comes within ``spacing`` + clearance (in x and in y) of a cell that is not free or of the grid's
  edge, so that passages narrower than the spacing are kept and routes bend where they must
  (bench/bench_real_maps.py on Nav2's and the TurtleBots' maps: routes 0.99-1.04x the shortest
  free path, against up to 1.48x on the plain 1 m lattice; one run). A corridor joins two
  neighbours of the fine lattice, or two of the lattice itself (so the open floor stays sparse)
  -- neighbours in the 4-neighbourhood, plus diagonals when ``diagonal`` and the knight's moves
  (1, 2) when ``knight``: 16 directions -- when the disc swept along the whole straight segment
  between them fits. Its length is the distance between the two
  positions, its density the densest class (clear < sparse < dense) met on the cells the
  segment's centre line crosses. A location's area kind is the mask's kind at its cell.
- The resolution is taken as the float32 an OccupancyGrid carries
  (:func:`canonical_resolution`), so a map file and the same map over ROS give one roadmap.

>>> import numpy as np
>>> free = Grid(np.zeros((5, 9), dtype=np.int8), resolution=0.5)
>>> g = lattice_graph(free, RoadmapParams(spacing=1.0, refine=1))
>>> g.number_of_nodes(), g.number_of_edges()   # a 3 x 5 lattice (4-neighbours + diagonals + knight's moves)
(15, 58)
>>> lattice_graph(free, RoadmapParams(spacing=1.0)).number_of_nodes()  # near the edge: the 0.5 m lattice
45
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import networkx as nx
import numpy as np

from explainable_nav.core.gcpause import paused_gc
from explainable_nav.core.model import ModelError
from explainable_nav.navigation.clearance import TOUCH, TOUCH_Y, segments_clear, summed_area
from explainable_nav.navigation.map import Area, Density, MapError, NavMap, parse_area, parse_density

#: Default mask values per class, in the Nav2 costmap-filter style (0..100, -1 no information).
DEFAULT_AREA_VALUES: Mapping[str, int] = {"public": 0, "semi-private": 50, "private": 100}
DEFAULT_DENSITY_VALUES: Mapping[str, int] = {"clear": 0, "sparse": 50, "dense": 100}


def canonical_resolution(resolution: float) -> float:
    """The resolution as map_server publishes it: OccupancyGrid.resolution is a float32, so a map
    file's 0.05 reaches a node as 0.0500000007. A grid from a file is given that same float32, so
    that the file read in-process and the same map over ROS pick the same cells everywhere."""
    try:
        r32 = np.float32(resolution)
    except (TypeError, ValueError, OverflowError):
        return resolution
    if not np.isfinite(r32) or r32 <= 0:
        return resolution  # refused in Grid, with the value as given
    return float(r32)


@dataclass(frozen=True, eq=False)
class Grid:
    """One OccupancyGrid as numbers: ``data[row, col]``, row 0 at ``origin`` (map frame, metres).

    ``origin_yaw`` must be 0: rotated grids are not supported (map_server writes 0).
    """

    data: np.ndarray
    resolution: float
    origin_x: float = 0.0
    origin_y: float = 0.0
    origin_yaw: float = 0.0
    frame_id: str = "map"

    @classmethod
    def from_flat(cls, data: Sequence[int], width: int, height: int, resolution: float,
                  origin_x: float = 0.0, origin_y: float = 0.0, origin_yaw: float = 0.0,
                  frame_id: str = "map", name: str = "grid") -> "Grid":
        """Build from an OccupancyGrid's flat ``data`` (row-major), checking its shape."""
        if width <= 0 or height <= 0:
            raise MapError(f"{name}: width {width} x height {height} must both be > 0")
        flat = np.asarray(data, dtype=np.int16)
        if flat.size != width * height:
            raise MapError(f"{name}: data has {flat.size} cells but width x height = {width} x {height} "
                           f"= {width * height}; send a complete grid")
        return cls(flat.reshape(height, width), resolution, origin_x, origin_y, origin_yaw, frame_id)

    def __post_init__(self) -> None:
        arr = np.asarray(self.data)
        object.__setattr__(self, "data", arr)
        object.__setattr__(self, "resolution", canonical_resolution(self.resolution))
        if arr.ndim != 2 or arr.size == 0:
            raise MapError(f"grid: data must be a non-empty 2-D array, got shape {arr.shape}")
        if not (math.isfinite(self.resolution) and self.resolution > 0):
            raise MapError(f"grid: resolution {self.resolution!r} must be a finite number > 0 (metres per cell)")
        if not all(math.isfinite(v) for v in (self.origin_x, self.origin_y, self.origin_yaw)):
            raise MapError("grid: origin must be finite numbers")
        if abs(self.origin_yaw) > 1e-9:
            raise MapError(f"grid: origin yaw {self.origin_yaw!r} is not 0; rotated grids are not supported")

    @property
    def height(self) -> int:
        return int(self.data.shape[0])

    @property
    def width(self) -> int:
        return int(self.data.shape[1])

    def position(self, row: int, col: int) -> tuple[float, float]:
        """Centre of a cell (or, given arrays, of each cell) in the map frame."""
        return (self.origin_x + (col + 0.5) * self.resolution, self.origin_y + (row + 0.5) * self.resolution)

    def values_at(self, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
        """Cell values at map-frame positions; -1 (no information) outside the grid."""
        cols = np.floor((np.asarray(xs) - self.origin_x) / self.resolution).astype(np.int64)
        rows = np.floor((np.asarray(ys) - self.origin_y) / self.resolution).astype(np.int64)
        inside = (rows >= 0) & (rows < self.height) & (cols >= 0) & (cols < self.width)
        out = np.full(rows.shape, -1, dtype=np.int16)
        out[inside] = self.data[rows[inside], cols[inside]]
        return out


@dataclass(frozen=True)
class RoadmapParams:
    """How a grid becomes a roadmap; every default is documented in the module docstring."""

    spacing: float = 1.0  # metres between lattice locations
    occupied_threshold: int = 65  # map_server's occupied_thresh 0.65 -> a cell >= 65 is an obstacle
    diagonal: bool = True  # also join diagonal lattice neighbours
    # also join points a knight's move apart, (1, 2) lattice steps: 16 directions, so a route in the
    # open is at most 2.7 % longer than the straight line instead of 8.2 % with 8 directions
    knight: bool = True
    # a finer lattice, spacing / refine, on and in every lattice square within spacing + clearance of a
    # cell that is not free, so that passages between lattice points are kept and routes near
    # obstacles bend where they must (1: one lattice; capped so that the fine spacing >= a cell)
    refine: int = 4
    robot_radius: float = 0.0  # metres: the disc swept along a corridor must stay on free cells
    inflation: float = 0.0  # metres of margin beyond the radius (Nav2's inflation layer, as a hard clearance)
    area_values: Mapping[str, int] = field(default_factory=lambda: dict(DEFAULT_AREA_VALUES))
    density_values: Mapping[str, int] = field(default_factory=lambda: dict(DEFAULT_DENSITY_VALUES))

    @property
    def clearance(self) -> float:
        """Metres every location and corridor keeps from a non-free cell: radius + inflation."""
        return float(self.robot_radius) + float(self.inflation)

    def __post_init__(self) -> None:
        if not (isinstance(self.spacing, (int, float)) and math.isfinite(self.spacing) and self.spacing > 0):
            raise ModelError(f"roadmap.spacing: {self.spacing!r} must be a finite number of metres > 0")
        for name in ("robot_radius", "inflation"):
            v = getattr(self, name)
            if isinstance(v, bool) or not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ModelError(f"roadmap.{name}: {v!r} must be a finite number of metres >= 0")
        if isinstance(self.refine, bool) or not (isinstance(self.refine, (int, np.integer)) and 1 <= self.refine <= 16):
            raise ModelError(f"roadmap.refine: {self.refine!r} must be a whole number in 1..16 (1: no finer lattice)")
        if not 1 <= int(self.occupied_threshold) <= 101:
            raise ModelError(f"roadmap.occupied_threshold: {self.occupied_threshold!r} must be in 1..101")
        for name, values, parse in (("area_values", self.area_values, parse_area),
                                    ("density_values", self.density_values, parse_density)):
            if not values:
                raise ModelError(f"roadmap.{name}: give at least one class -> mask value")
            for k, v in values.items():
                parse(k, f"roadmap.{name}")
                if isinstance(v, bool) or not (isinstance(v, (int, np.integer)) and 0 <= int(v) <= 100):
                    raise ModelError(f"roadmap.{name}['{k}']: {v!r} must be an integer mask value in 0..100")


def classify(values: np.ndarray, classes: Mapping[str, int]) -> np.ndarray:
    """Index (into ``classes``' order) of the nearest class value; -1 cells get class 0."""
    ref = np.array(list(classes.values()), dtype=np.int16)
    vals = np.asarray(values, dtype=np.int16)
    idx = np.abs(vals[..., None] - ref).argmin(axis=-1)
    return np.where(vals < 0, 0, idx)


def _lattice_cells(grid: Grid, spacing: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(rows, ys, cols, xs) of the lattice: the map-frame points whose x and y are whole multiples of
    ``spacing`` (so the lattice does not move when the grid is cropped), and the cells holding them."""
    # OccupancyGrid.resolution is a float32 (0.1 arrives as 0.10000000149): allow for that.
    eps = 1e-5

    def axis(origin: float, n: int, touch: float) -> tuple[np.ndarray, np.ndarray]:
        lo = math.ceil(origin / spacing - eps)
        hi = math.floor((origin + n * grid.resolution) / spacing - eps)
        coords = np.arange(lo, hi + 1) * spacing
        idx = np.floor((coords - origin) / grid.resolution + touch).astype(np.int64)
        keep = (idx >= 0) & (idx < n)
        idx, first = np.unique(idx[keep], return_index=True)
        return idx, coords[keep][first]

    # points snap to cells as navigation/clearance.py's half-open cells do (TOUCH in x, TOUCH_Y in y)
    rows, ys = axis(grid.origin_y, grid.height, TOUCH_Y)
    cols, xs = axis(grid.origin_x, grid.width, TOUCH)
    return rows, ys, cols, xs


#: How far (in lattice spacings, beyond the clearance) from a cell that is not free a lattice square
#: is refined: one spacing lets a route leave the coarse lattice before an obstacle, not at it.
#: Half a spacing has 0.6x the locations on Nav2's warehouse and the same route lengths on
#: bench_real_maps' maps (one run), but a route 6 % long on test_nav_route_quality's rooms1.
REFINE_MARGIN = 1.0


def refine_factor(grid: Grid, params: RoadmapParams) -> int:
    """How many fine lattice steps make one lattice step: ``params.refine``, but no finer than a cell."""
    return max(1, min(int(params.refine), int(math.floor(params.spacing / grid.resolution + 1e-6))))


def coarse_points(ys: np.ndarray, xs: np.ndarray, fine: float, k: int) -> np.ndarray:
    """Which points of a fine lattice (coordinates ``ys`` x ``xs``, ``fine`` apart) are on the lattice
    ``k`` times coarser: both coordinates whole multiples of ``k * fine``."""
    gi, gj = np.rint(ys / fine).astype(np.int64), np.rint(xs / fine).astype(np.int64)
    return (gi % k == 0)[:, None] & (gj % k == 0)[None, :]


def lattice_points(grid: Grid, params: RoadmapParams) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                                                np.ndarray, int]:
    """(rows, ys, cols, xs, exists, k): the fine lattice (spacing / k) and its cells, ``exists[i, j]``
    where a point is a lattice point or lies on a refined lattice square: one within
    ``spacing + clearance`` of a cell that is not free (or of the grid's edge) that holds a free cell.
    Refining only there keeps the open floor's lattice sparse; the margin of one spacing lets a
    route leave the coarse lattice before an obstacle rather than at it."""
    k = refine_factor(grid, params)
    fine = params.spacing / k
    rows, ys, cols, xs = _lattice_cells(grid, fine)
    if k == 1:
        return rows, ys, cols, xs, np.ones((rows.size, cols.size), dtype=bool), 1
    gi, gj = np.rint(ys / fine).astype(np.int64), np.rint(xs / fine).astype(np.int64)  # global fine indices
    coarse = coarse_points(ys, xs, fine, k)
    free = (grid.data >= 0) & (grid.data < int(params.occupied_threshold))
    blocked_sat, free_sat = summed_area(~free), summed_area(free)
    qi = np.arange(gi.min() // k - 1, gi.max() // k + 1) if gi.size else np.zeros(0, dtype=np.int64)
    qj = np.arange(gj.min() // k - 1, gj.max() // k + 1) if gj.size else np.zeros(0, dtype=np.int64)
    s, res, h, w = params.spacing, grid.resolution, grid.height, grid.width
    margin = REFINE_MARGIN * s + params.clearance

    def span(q: np.ndarray, origin: float, n: int, grow: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        lo = np.floor((q * s - grow - origin) / res).astype(np.int64)
        hi = np.floor(((q + 1) * s + grow - origin) / res).astype(np.int64)
        return np.clip(lo, 0, n - 1), np.clip(hi, 0, n - 1), (lo < 0) | (hi > n - 1)

    def count(sat: np.ndarray, r: tuple, c: tuple) -> np.ndarray:
        (r0, r1), (c0, c1) = (r[0][:, None], r[1][:, None]), (c[0][None, :], c[1][None, :])
        return sat[r1 + 1, c1 + 1] - sat[r0, c1 + 1] - sat[r1 + 1, c0] + sat[r0, c0]

    r_out, c_out = span(qi, grid.origin_y, h, margin), span(qj, grid.origin_x, w, margin)
    r_in, c_in = span(qi, grid.origin_y, h, 0.0), span(qj, grid.origin_x, w, 0.0)
    near = (count(blocked_sat, r_out[:2], c_out[:2]) > 0) | r_out[2][:, None] | c_out[2][None, :]
    refined = near & (count(free_sat, r_in[:2], c_in[:2]) > 0)
    # a point is on the squares below/left of it too when it sits on their edge
    si0, sj0 = gi // k - qi[0], gj // k - qj[0]
    si1, sj1 = si0 - (gi % k == 0), sj0 - (gj % k == 0)
    on = np.zeros(coarse.shape, dtype=bool)
    for a in (si0, si1):
        for b in (sj0, sj1):
            on |= refined[np.ix_(a, b)]
    return rows, ys, cols, xs, coarse | on, k


def lattice_offsets(params: RoadmapParams) -> list[tuple[int, int]]:
    """The (row, col) lattice steps a corridor may take from a location, one of each opposite pair."""
    return ([(0, 1), (1, 0)] + ([(1, 1), (1, -1)] if params.diagonal else [])
            + ([(1, 2), (2, 1), (2, -1), (1, -2)] if params.knight else []))


def location_id(x: float, y: float) -> str:
    """A lattice location's id: its map-frame position in metres, e.g. ``(4, 10.5)``, so that a
    route in an explanation says where the robot goes."""
    return f"({round(x, 2):g}, {round(y, 2):g})"


#: Default memory budget of a roadmap and its MDP (bytes); see :func:`check_budget`.
DEFAULT_MEMORY_BUDGET = 2 * 1024 ** 3
# Bytes per lattice location for roadmap + NavMap + goal MDP + explanation (two speeds, diagonals):
# the peak-RSS growth measured on bench_scale's 2,000 x 2,000 floor (8,460 locations) is ~10 kB;
# rounded up for the solver's temporaries. Over-estimates a lattice with many blocked points.
BYTES_PER_LOCATION = 16_000


def check_budget(grid: Grid, params: RoadmapParams, budget: int = DEFAULT_MEMORY_BUDGET, name: str = "roadmap",
                 budget_name: str = "the memory budget") -> int:
    """The lattice's location count (an upper bound: every lattice point free) if a roadmap and MDP of
    it fit ``budget`` bytes; otherwise a :class:`ModelError` naming ``roadmap.spacing`` and the budget,
    raised before anything is built. ``budget_name``: how the user raises the budget (the planner
    node says its parameter, ``roadmap.memory_budget_mb``)."""
    n = int(lattice_points(grid, params)[4].sum())
    need = n * BYTES_PER_LOCATION
    if need > budget:
        coarser = params.spacing * math.sqrt(need / budget) * 1.01
        raise ModelError(f"{name}: a {params.spacing:g} m lattice on the {grid.width} x {grid.height} grid has up to "
                         f"{n:,} locations, ~{need / 1024 ** 2:,.0f} MiB against the memory budget of "
                         f"{budget / 1024 ** 2:,.0f} MiB; raise roadmap.spacing to >= {coarser:.3g} m or "
                         f"{budget_name}")
    return n


def check_mask_values(mask: Grid, what: str) -> None:
    """A mask must hold Nav2 costmap-filter values -1..100; anything else is refused, naming it."""
    lo, hi = int(mask.data.min()), int(mask.data.max())
    if lo < -1 or hi > 100:
        bad = lo if lo < -1 else hi
        raise MapError(f"{what}: cell value {bad} is outside -1..100 (-1 no information, 0..100 the "
                       f"class value); publish the mask as an OccupancyGrid of -1..100")


def lattice_arrays(grid: Grid, params: RoadmapParams = RoadmapParams(), area_mask: Grid | None = None,
                   density_mask: Grid | None = None) -> dict:
    """The roadmap as arrays: ``ids``, ``x``, ``y``, ``area`` (index into ``list(Area)``),
    ``cell`` (row, col) per location; ``a``, ``b``, ``length``, ``density`` (index into
    ``list(Density)``) per corridor. Whether a location or corridor exists is the exact swept-disc
    test of :mod:`~explainable_nav.navigation.clearance`; a corridor's density is sampled on the
    cells its centre line crosses (``rint`` of evenly spaced points, one per cell step)."""
    for mask, what in ((area_mask, "area_mask"), (density_mask, "density_mask")):
        if mask is not None:
            check_mask_values(mask, what)
    free = (grid.data >= 0) & (grid.data < int(params.occupied_threshold))
    rows, ys, cols, xs, exists, refine = lattice_points(grid, params)
    area_codes = np.array([list(Area).index(parse_area(k)) for k in params.area_values], dtype=np.int64)
    dens_codes = np.array([list(Density).index(parse_density(k)) for k in params.density_values], dtype=np.int64)
    rr, cc = np.meshgrid(rows, cols, indexing="ij")
    blocked = ~free
    reach = params.clearance
    sat = summed_area(blocked)  # once for the points and every offset's segments
    gx, gy = np.meshgrid(xs, ys)
    ok = np.zeros(rr.shape, dtype=bool)
    ok[exists] = segments_clear(blocked, grid.resolution, grid.origin_x, grid.origin_y, gx[exists], gy[exists],
                                gx[exists], gy[exists], reach, sat)
    node = np.full(ok.shape, -1, dtype=np.int64)
    ii, jj = np.nonzero(ok)
    node[ii, jj] = np.arange(ii.size)
    if area_mask is None:
        area = np.full(ii.size, area_codes[0])
    else:
        area = area_codes[classify(area_mask.values_at(*grid.position(rr[ii, jj], cc[ii, jj])), params.area_values)]
    # fine steps where the fine lattice is, and the lattice's own steps between its points everywhere
    offsets = lattice_offsets(params)
    if refine > 1:
        offsets = offsets + [(di * refine, dj * refine) for di, dj in offsets]
    a_all, b_all, len_all, den_all = [], [], [], []
    on_coarse = coarse_points(ys, xs, params.spacing / refine, refine)[ii, jj]
    fine_steps = len(lattice_offsets(params))
    for t, (di, dj) in enumerate(offsets):
        i1, j1 = (ii, jj) if t < fine_steps or refine == 1 else (ii[on_coarse], jj[on_coarse])
        i2, j2 = i1 + di, j1 + dj
        inside = (i2 >= 0) & (i2 < ok.shape[0]) & (j2 >= 0) & (j2 < ok.shape[1])
        i1, j1, i2, j2 = i1[inside], j1[inside], i2[inside], j2[inside]
        both = ok[i2, j2]
        i1, j1, i2, j2 = i1[both], j1[both], i2[both], j2[both]
        r1, c1, r2, c2 = rr[i1, j1], cc[i1, j1], rr[i2, j2], cc[i2, j2]
        steps = np.maximum(np.abs(r2 - r1), np.abs(c2 - c1))
        smax = int(steps.max()) if steps.size else 0
        k = np.arange(smax + 1)
        kk = np.minimum(k[None, :], steps[:, None])  # past its end a segment repeats its last cell
        div = np.maximum(steps, 1)[:, None]
        # as np.linspace(r1, r2, steps + 1): start + k * (delta / steps), the end exact
        sr = np.where(kk == steps[:, None], r2[:, None], r1[:, None] + kk * ((r2 - r1)[:, None] / div))
        sc = np.where(kk == steps[:, None], c2[:, None], c1[:, None] + kk * ((c2 - c1)[:, None] / div))
        sr, sc = np.rint(sr).astype(np.int64), np.rint(sc).astype(np.int64)
        # the sampled cells only give the density; whether the robot fits is the exact swept disc
        clear = segments_clear(blocked, grid.resolution, grid.origin_x, grid.origin_y, xs[j1], ys[i1], xs[j2],
                               ys[i2], reach, sat)
        a_all.append(node[i1[clear], j1[clear]])
        b_all.append(node[i2[clear], j2[clear]])
        len_all.append(np.hypot(xs[j2[clear]] - xs[j1[clear]], ys[i2[clear]] - ys[i1[clear]]))
        if density_mask is None:
            den_all.append(np.full(int(clear.sum()), dens_codes[0]))
        else:  # the densest class met (codes rank clear < sparse < dense)
            cls = classify(density_mask.values_at(*grid.position(sr[clear], sc[clear])), params.density_values)
            den_all.append(dens_codes[cls].max(axis=1))
    # one corridor list in the order the per-location loop added them: by first endpoint, then offset
    a = np.concatenate(a_all) if a_all else np.zeros(0, dtype=np.int64)
    b = np.concatenate(b_all) if b_all else np.zeros(0, dtype=np.int64)
    off = np.concatenate([np.full(x.size, t) for t, x in enumerate(a_all)]) if a_all else np.zeros(0, dtype=np.int64)
    order = np.lexsort((off, a))
    x, y = xs[jj], ys[ii]
    ids = [location_id(u, v) for u, v in zip(x.tolist(), y.tolist())]
    return {"ids": ids, "x": x, "y": y, "area": area, "cell": (rr[ii, jj], cc[ii, jj]),
            "a": a[order], "b": b[order], "length": np.concatenate(len_all)[order] if len_all else np.zeros(0),
            "density": np.concatenate(den_all)[order].astype(np.int64) if den_all else np.zeros(0, dtype=np.int64)}


def lattice_graph(grid: Grid, params: RoadmapParams = RoadmapParams(), area_mask: Grid | None = None,
                  density_mask: Grid | None = None) -> nx.Graph:
    """The roadmap as a plain graph.

    Nodes :func:`location_id` ``"(x, y)"`` with ``x``, ``y`` (metres, map frame), ``area`` and ``cell`` (row, col);
    edges with ``length`` (metres) and ``density`` (:class:`Area` / :class:`Density` members). No location is dropped for being in a
    small component: reachability is the mission's concern.
    """
    d = lattice_arrays(grid, params, area_mask, density_mask)
    areas, dens = list(Area), list(Density)
    g = nx.Graph()
    ids = d["ids"]
    g.add_nodes_from((n, {"x": float(x), "y": float(y), "area": areas[int(a)], "cell": (int(r), int(c))})
                     for n, x, y, a, r, c in zip(ids, d["x"], d["y"], d["area"], *d["cell"]))
    g.add_edges_from((ids[i], ids[j], {"length": float(ln), "density": dens[int(k)]})
                     for i, j, ln, k in zip(d["a"], d["b"], d["length"], d["density"]))
    return g


@paused_gc()  # many small acyclic objects: see core/gcpause.py
def build_roadmap(grid: Grid, params: RoadmapParams = RoadmapParams(), area_mask: Grid | None = None,
                  density_mask: Grid | None = None, name: str = "roadmap",
                  memory_budget: int = DEFAULT_MEMORY_BUDGET, budget_name: str = "the memory budget") -> NavMap:
    """The :class:`NavMap` of a grid and its masks (see the module docstring for the rules); a
    lattice over ``memory_budget`` bytes is refused before it is built (:func:`check_budget`)."""
    check_budget(grid, params, memory_budget, name, budget_name)
    d = lattice_arrays(grid, params, area_mask, density_mask)
    if not d["ids"]:
        raise ModelError(f"{name}: no free cell on the {params.spacing:g} m lattice of the "
                         f"{grid.width} x {grid.height} grid; send a map with free space (values 0..."
                         f"{int(params.occupied_threshold) - 1}) or lower roadmap.spacing")
    return NavMap.from_arrays(d["ids"], d["x"], d["y"], d["area"], d["a"], d["b"], d["length"], d["density"],
                              name=name)


def rasterize(navmap: NavMap, resolution: float = 0.1, width: float = 0.6, margin: float = 1.0,
              params: RoadmapParams = RoadmapParams()) -> tuple[Grid, Grid, Grid]:
    """Draw a :class:`NavMap` as (occupancy grid, area mask, density mask), as map_server would
    publish a floor plan of it: corridors are free strips ``width`` metres wide, the rest is
    occupied; the area mask paints a square of ``width`` around each location with its kind's
    value, the density mask paints each corridor's strip with its density's value.
    """
    xs = [loc.x for loc in navmap.locations]
    ys = [loc.y for loc in navmap.locations]
    ox, oy = min(xs) - margin, min(ys) - margin
    w = int(math.ceil((max(xs) - min(xs) + 2 * margin) / resolution))
    h = int(math.ceil((max(ys) - min(ys) + 2 * margin) / resolution))
    # Shift by half a cell so that cell centres fall on whole multiples of the resolution.
    ox, oy = ox - resolution / 2, oy - resolution / 2
    w, h = w + 1, h + 1
    occ = np.full((h, w), 100, dtype=np.int8)
    area = np.full((h, w), -1, dtype=np.int8)
    dens = np.full((h, w), -1, dtype=np.int8)
    area_v = {parse_area(k): int(v) for k, v in params.area_values.items()}
    dens_v = {parse_density(k): int(v) for k, v in params.density_values.items()}
    cy, cx = np.mgrid[0:h, 0:w]
    px, py = ox + (cx + 0.5) * resolution, oy + (cy + 0.5) * resolution
    half = width / 2.0
    for c in navmap.corridors:
        a, b = navmap.location(c.a), navmap.location(c.b)
        dx, dy = b.x - a.x, b.y - a.y
        t = np.clip(((px - a.x) * dx + (py - a.y) * dy) / max(dx * dx + dy * dy, 1e-12), 0.0, 1.0)
        near = np.hypot(px - (a.x + t * dx), py - (a.y + t * dy)) <= half
        occ[near] = 0
        dens[near] = np.maximum(dens[near], dens_v.get(c.density, -1))
    for loc in navmap.locations:
        sq = (np.abs(px - loc.x) <= half) & (np.abs(py - loc.y) <= half)
        occ[sq] = 0
        area[sq] = area_v.get(loc.area, -1)
    return (Grid(occ, resolution, ox, oy), Grid(area, resolution, ox, oy), Grid(dens, resolution, ox, oy))
