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
- Locations are the map-frame points whose x and y are whole multiples of ``spacing`` (a
  square lattice) and whose cell is free; a corridor joins
  two lattice neighbours (4-neighbourhood, plus diagonals when ``diagonal``) when every
  cell on the straight segment between them is free. Its length is the distance between
  the two positions, its density the densest class (clear < sparse < dense) met along the
  segment. A location's
  area kind is the mask's kind at its cell.

>>> import numpy as np
>>> free = Grid(np.zeros((5, 9), dtype=np.int8), resolution=0.5)
>>> g = lattice_graph(free, RoadmapParams(spacing=1.0))
>>> g.number_of_nodes(), g.number_of_edges()   # a 3 x 5 lattice (4-neighbours + diagonals)
(15, 38)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import networkx as nx
import numpy as np

from explainable_nav.core.model import ModelError
from explainable_nav.navigation.map import Corridor, Density, Location, NavMap, parse_area, parse_density

#: Default mask values per class, in the Nav2 costmap-filter style (0..100, -1 no information).
DEFAULT_AREA_VALUES: Mapping[str, int] = {"public": 0, "semi-private": 50, "private": 100}
DEFAULT_DENSITY_VALUES: Mapping[str, int] = {"clear": 0, "sparse": 50, "dense": 100}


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
            raise ModelError(f"{name}: width {width} x height {height} must both be > 0")
        flat = np.asarray(data, dtype=np.int16)
        if flat.size != width * height:
            raise ModelError(f"{name}: data has {flat.size} cells but width x height = {width} x {height} "
                             f"= {width * height}; send a complete grid")
        return cls(flat.reshape(height, width), resolution, origin_x, origin_y, origin_yaw, frame_id)

    def __post_init__(self) -> None:
        arr = np.asarray(self.data)
        object.__setattr__(self, "data", arr)
        if arr.ndim != 2 or arr.size == 0:
            raise ModelError(f"grid: data must be a non-empty 2-D array, got shape {arr.shape}")
        if not (math.isfinite(self.resolution) and self.resolution > 0):
            raise ModelError(f"grid: resolution {self.resolution!r} must be a finite number > 0 (metres per cell)")
        if not all(math.isfinite(v) for v in (self.origin_x, self.origin_y, self.origin_yaw)):
            raise ModelError("grid: origin must be finite numbers")
        if abs(self.origin_yaw) > 1e-9:
            raise ModelError(f"grid: origin yaw {self.origin_yaw!r} is not 0; rotated grids are not supported")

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
    area_values: Mapping[str, int] = field(default_factory=lambda: dict(DEFAULT_AREA_VALUES))
    density_values: Mapping[str, int] = field(default_factory=lambda: dict(DEFAULT_DENSITY_VALUES))

    def __post_init__(self) -> None:
        if not (isinstance(self.spacing, (int, float)) and math.isfinite(self.spacing) and self.spacing > 0):
            raise ModelError(f"roadmap.spacing: {self.spacing!r} must be a finite number of metres > 0")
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

    def axis(origin: float, n: int) -> tuple[np.ndarray, np.ndarray]:
        lo = math.ceil(origin / spacing - eps)
        hi = math.floor((origin + n * grid.resolution) / spacing - eps)
        coords = np.arange(lo, hi + 1) * spacing
        idx = np.floor((coords - origin) / grid.resolution + eps).astype(np.int64)
        keep = (idx >= 0) & (idx < n)
        idx, first = np.unique(idx[keep], return_index=True)
        return idx, coords[keep][first]

    rows, ys = axis(grid.origin_y, grid.height)
    cols, xs = axis(grid.origin_x, grid.width)
    return rows, ys, cols, xs


def _segment_cells(r1: int, c1: int, r2: int, c2: int) -> tuple[np.ndarray, np.ndarray]:
    n = max(abs(r2 - r1), abs(c2 - c1)) + 1
    return (np.rint(np.linspace(r1, r2, n)).astype(np.int64), np.rint(np.linspace(c1, c2, n)).astype(np.int64))


def location_id(x: float, y: float) -> str:
    """A lattice location's id: its map-frame position in metres, e.g. ``(4, 10.5)``, so that a
    route in an explanation says where the robot goes."""
    return f"({round(x, 2):g}, {round(y, 2):g})"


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
    ok = free[rr, cc]
    node_area = kinds(area_mask, rr, cc, params.area_values)

    def name(i: int, j: int) -> str:
        return location_id(float(xs[j]), float(ys[i]))

    for (i, j) in zip(*np.nonzero(ok)):
        g.add_node(name(i, j), x=float(xs[j]), y=float(ys[i]), area=areas[int(node_area[i, j])],
                   cell=(int(rr[i, j]), int(cc[i, j])))
    offsets = [(0, 1), (1, 0)] + ([(1, 1), (1, -1)] if params.diagonal else [])
    for (i, j) in zip(*np.nonzero(ok)):
        r1, c1 = int(rr[i, j]), int(cc[i, j])
        for di, dj in offsets:
            i2, j2 = i + di, j + dj
            if not (0 <= i2 < ok.shape[0] and 0 <= j2 < ok.shape[1]) or not ok[i2, j2]:
                continue
            r2, c2 = int(rr[i2, j2]), int(cc[i2, j2])
            sr, sc = _segment_cells(r1, c1, r2, c2)
            if not free[sr, sc].all():
                continue
            dens = kinds(density_mask, sr, sc, params.density_values)
            length = math.hypot(float(xs[j2] - xs[j]), float(ys[i2] - ys[i]))
            g.add_edge(name(i, j), name(i2, j2), length=length, density=densities[int(dens[np.argmax(rank[dens])])])
    return g


def build_roadmap(grid: Grid, params: RoadmapParams = RoadmapParams(), area_mask: Grid | None = None,
                  density_mask: Grid | None = None, name: str = "roadmap") -> NavMap:
    """The :class:`NavMap` of a grid and its masks (see the module docstring for the rules)."""
    g = lattice_graph(grid, params, area_mask, density_mask)
    if g.number_of_nodes() == 0:
        raise ModelError(f"{name}: no free cell on the {params.spacing:g} m lattice of the "
                         f"{grid.width} x {grid.height} grid; send a map with free space (values 0..."
                         f"{int(params.occupied_threshold) - 1}) or lower roadmap.spacing")
    locations = [Location(n, d["x"], d["y"], d["area"]) for n, d in g.nodes(data=True)]
    corridors = [Corridor(a, b, d["length"], d["density"]) for a, b, d in g.edges(data=True)]
    return NavMap.build(locations, corridors, name=name, where=name)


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
