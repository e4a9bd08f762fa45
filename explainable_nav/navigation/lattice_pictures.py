"""Pictures of plans on a large map (a lattice roadmap, a route graph): the map as a picture, the
plans as lines.

Above :data:`MAX_DRAWN_LOCATIONS` locations a marker per location hides the route under a wall of
circles, so a large map is drawn as a person reads a floor plan:

- the occupancy grid as the background image (free white, occupied black, unknown grey), in the
  map frame: ``imshow`` with ``origin="lower"`` and the grid's extent (origin + cells x resolution);
- the area and density masks as translucent overlays, blended into that image where they are read
  (a mask may have its own resolution and origin); without a grid, the roadmap itself is the floor
  plan: a lattice-spaced image, free where a location is, tinted by its area and obstacles; over
  a grid without masks, the locations' area kinds as a translucent lattice image and the
  corridors with obstacles as one line collection;
- each plan as one line through its waypoints: the solution solid, each alternative dashed in a
  colour of its own, all named in the legend; slower legs under a light halo; start and goal
  marked and labelled.

Every artist carries a ``gid`` (``background``, ``mask-area``, ``mask-density``, ``areas``,
``corridors``, ``route-<k>``, ``slow``, ``end-start`` ...) so tests can check what is drawn.
"""

from __future__ import annotations

import math
import textwrap
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.colors import ListedColormap, to_rgba
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

#: Above this many locations, locations are not drawn one by one (see the module docstring).
MAX_DRAWN_LOCATIONS = 150
#: The background is reduced to about this many pixels along its longer side before drawing: a
#: 1,700-cell map in a 7-inch panel shows at most ~700 pixels, and occupied wins in a reduced block
#: so that thin walls stay visible.
MAX_IMAGE_SIDE = 800
#: The masks are wide regions, read at every k-th cell (no block reduction) to about this many pixels.
MAX_MASK_SIDE = 500
ROUTE_COLOURS = ("#1f4fe0", "#e66100", "#7b2cbf", "#1b9e77", "#d01c8b", "#555555")
AREA_OVERLAY = {"semi-private": "#f2c200", "private": "#e0201b"}  # public is left clear
DENSITY_OVERLAY = {"sparse": "#b08850", "dense": "#6b4210"}
OVERLAY_ALPHA = 0.38
REFERENCE = "#777777"  # the solution under an alternative's panel
BACKGROUND = ListedColormap(["#c8c8c8", "#ffffff", "#1a1a1a"])  # unknown, free, occupied
WORDS = {"location": "free (roadmap locations)", "no location": "no location (wall, unknown)",
         "free": "free space", "occupied": "wall / obstacle", "unknown": "unknown",
         "semi-private": "semi-private area", "private": "private area",
         "sparse": "sparse obstacles", "dense": "dense obstacles", "slow": "slower speed",
         "start": "Start", "goal": "Goal"}


def is_large(navmap: Any) -> bool:
    """Whether ``navmap`` is drawn as a picture (background, lines) rather than location by location."""
    return len(navmap.locations) > MAX_DRAWN_LOCATIONS  # render's maps need only locations and corridors


def _stride(data: np.ndarray, limit: int = MAX_MASK_SIDE) -> tuple[np.ndarray, int]:
    """Every k-th cell of ``data`` so that its longer side is at most ``limit``; and k."""
    k = max(1, math.ceil(max(data.shape) / limit))
    return data[::k, ::k], k


def _reduce(data: np.ndarray, limit: int = MAX_IMAGE_SIDE, fill: int = -1) -> tuple[np.ndarray, int]:
    """Block-maximum of an image so that its longer side is at most ``limit`` (padded with ``fill``
    at the top and right); and the block size."""
    k = max(1, math.ceil(max(data.shape) / limit))
    if k == 1:
        return data, 1
    h, w = data.shape
    pad = np.full((math.ceil(h / k) * k, math.ceil(w / k) * k), fill, dtype=data.dtype)
    pad[:h, :w] = data
    return pad.reshape(pad.shape[0] // k, k, pad.shape[1] // k, k).max(axis=(1, 3)), k


def grid_extent(grid: Any) -> tuple[float, float, float, float]:
    """(left, right, bottom, top) of a grid in the map frame, metres."""
    return (grid.origin_x, grid.origin_x + grid.width * grid.resolution,
            grid.origin_y, grid.origin_y + grid.height * grid.resolution)


@dataclass(frozen=True, eq=False)
class _Cells:
    data: np.ndarray


def background_codes(grid: Any, occupied_threshold: int) -> np.ndarray:
    """0 unknown, 1 free, 2 occupied per cell (map_server's trinary reading)."""
    d = np.asarray(grid.data)
    return np.where(d < 0, 0, np.where(d >= occupied_threshold, 2, 1)).astype(np.int8)


def known_box(grid: Any) -> tuple[float, float, float, float] | None:
    """The map-frame box of the grid's known cells (a map_server map is often mostly unknown margin)."""
    known = np.asarray(grid.data) >= 0
    rows, cols = np.flatnonzero(known.any(axis=1)), np.flatnonzero(known.any(axis=0))
    if not rows.size:
        return None
    r = grid.resolution
    return (grid.origin_x + cols[0] * r, grid.origin_x + (cols[-1] + 1) * r,
            grid.origin_y + rows[0] * r, grid.origin_y + (rows[-1] + 1) * r)


@dataclass(frozen=True, eq=False)
class Layer:
    """An image to draw in the map frame: ``image`` (8-bit RGB or RGBA),
    its ``extent`` (left, right, bottom, top), its ``gid``, and the classes it shows."""

    image: np.ndarray
    extent: tuple[float, float, float, float]
    gid: str
    shows: frozenset[str] = frozenset()

    def draw(self, ax) -> None:
        ax.imshow(self.image, origin="lower", extent=self.extent, interpolation="nearest",
                  zorder=0 if self.gid == "background" else 1, gid=self.gid)


def background_layer(grid: Any, occupied_threshold: int,
                     masks: Sequence[tuple[Any, Mapping[str, int], Mapping[str, str]]] = ()) -> Layer:
    """The occupancy grid as one 8-bit RGB image, each mask ``(grid, class values, palette)`` blended
    in translucently on the free pixels: a mask is read at the centre of each drawn pixel, as the roadmap reads it at
    a location (:meth:`~explainable_nav.navigation.roadmap.Grid.values_at`). One image for all keeps
    a 1,700-cell map quick to draw; ``shows`` names the mask classes that appear."""
    from explainable_nav.navigation.roadmap import classify

    # The trinary code rises with the cell value (unknown -1 < free < occupied), so the block maximum
    # of the raw values gives the block's highest code: a thin wall stays visible when reduced.
    raw, k = _reduce(np.asarray(grid.data))
    codes = background_codes(_Cells(raw), occupied_threshold)
    left, _, bottom, _ = grid_extent(grid)
    # the reduced image covers whole k-cell blocks (padded at the top and right): its extent too
    step = k * grid.resolution
    extent = (left, left + codes.shape[1] * step, bottom, bottom + codes.shape[0] * step)
    rgb = (np.array([to_rgba(c)[:3] for c in BACKGROUND.colors]) * 255)[codes]
    shows: set[str] = set()
    if masks:
        xs = left + (np.arange(codes.shape[1]) + 0.5) * step
        ys = bottom + (np.arange(codes.shape[0]) + 0.5) * step
        X, Y = np.meshgrid(xs, ys)
    free = codes == 1  # a mask is drawn on free space only: walls stay black, and the legend names
    for mask, classes, palette in masks:  # only classes a route could meet (a speed mask marks walls too)
        names = list(classes)
        idx = classify(mask.values_at(X, Y), classes)
        shows |= {names[i] for i in np.flatnonzero(np.bincount(idx[free], minlength=len(names)))
                  if names[i] in palette}
        for i, name in enumerate(names):
            if name in palette:
                on = (idx == i) & free
                rgb[on] = rgb[on] * (1 - OVERLAY_ALPHA) + np.array(to_rgba(palette[name])[:3]) * 255 * OVERLAY_ALPHA
    return Layer(np.round(rgb).astype(np.uint8), extent, "background", frozenset(shows))


def _overlay(codes: np.ndarray, colours: Sequence[str | None], extent, gid: str, shows: set[str]) -> Layer:
    """``codes`` index ``colours``; a None colour is transparent (8-bit RGBA: a quarter of the floats
    matplotlib would otherwise resample)."""
    rgba = np.zeros((len(colours), 4), dtype=np.uint8)
    for i, c in enumerate(colours):
        if c is not None:
            rgba[i] = np.round(np.array(to_rgba(c, OVERLAY_ALPHA)) * 255)
    return Layer(rgba[codes], extent, gid, frozenset(shows))


def mask_layer(mask: Any, classes: Mapping[str, int], palette: Mapping[str, str], gid: str) -> Layer:
    """A Nav2-style mask as a translucent overlay: each cell the colour of its nearest class value
    (:func:`~explainable_nav.navigation.roadmap.classify`, as the roadmap reads it)."""
    from explainable_nav.navigation.roadmap import classify

    names = list(classes)
    left, right, bottom, top = grid_extent(mask)
    data, k = _stride(np.asarray(mask.data))
    idx = classify(data, classes).astype(np.int8)
    shows = {names[i] for i in np.unique(idx) if names[i] in palette}
    # the strided image covers whole k-cell blocks: its extent grows to match
    right = left + data.shape[1] * k * mask.resolution
    top = bottom + data.shape[0] * k * mask.resolution
    return _overlay(idx, [palette.get(n) for n in names], (left, right, bottom, top), gid, shows)


def lattice_spacing(xs: np.ndarray, ys: np.ndarray) -> float:
    """The smallest gap between distinct coordinates: a lattice's spacing (1 for a single point)."""
    gaps = [np.diff(np.unique(np.round(v, 6))) for v in (xs, ys)]
    gaps = [g[g > 1e-6] for g in gaps]
    return float(min((g.min() for g in gaps if g.size), default=1.0))


def _lattice_cells(locations: Sequence[Any]) -> tuple[np.ndarray, np.ndarray, float, float, float]:
    """(rows, cols, spacing, x0, y0): each location's cell on an image with the lattice's spacing."""
    xs = np.array([loc.x for loc in locations])
    ys = np.array([loc.y for loc in locations])
    s = lattice_spacing(xs, ys)
    x0, y0 = xs.min() - s / 2, ys.min() - s / 2
    return np.floor((ys - y0) / s).astype(int), np.floor((xs - x0) / s).astype(int), s, x0, y0


def location_area_layer(locations: Sequence[Any]) -> Layer | None:
    """Over a grid without an area mask: each location's area kind painted translucently on an image
    with the lattice's spacing as its cell (one artist for any number of locations); None when all
    are public."""
    kinds = [str(getattr(loc.area, "value", loc.area)) for loc in locations]
    shown = {k for k in kinds if k in AREA_OVERLAY}
    if not shown:
        return None
    rows, cols, s, x0, y0 = _lattice_cells(locations)
    names = ["public", *AREA_OVERLAY]
    img = np.zeros((rows.max() + 1, cols.max() + 1), dtype=np.int8)
    code = np.array([names.index(k) if k in names else 0 for k in kinds], dtype=np.int8)
    np.maximum.at(img, (rows, cols), code)
    return _overlay(img, [None, *AREA_OVERLAY.values()], (x0, x0 + img.shape[1] * s, y0, y0 + img.shape[0] * s),
                    "areas", shown)


def lattice_layer(navmap: Any) -> Layer:
    """Without a grid: the roadmap itself as the floor plan, one lattice cell per location: free
    (white) where a location is, grey where none is (walls, unknown), each cell blended with its
    location's area colour and with the densest obstacles of its corridors."""
    locations = navmap.locations
    rows, cols, s, x0, y0 = _lattice_cells(locations)
    h, w = rows.max() + 1, cols.max() + 1
    base = np.array([to_rgba(c)[:3] for c in BACKGROUND.colors]) * 255
    rgb = np.tile(base[0], (h, w, 1))
    rgb[rows, cols] = base[1]
    index = {loc.id: k for k, loc in enumerate(locations)}
    rank = {"clear": 0, "sparse": 1, "dense": 2}
    dens = np.zeros(len(locations), dtype=np.int8)
    for c in navmap.corridors:
        r = rank.get(str(getattr(c.density, "value", c.density)), 0)
        for end in (c.a, c.b):
            dens[index[end]] = max(dens[index[end]], r)
    kinds = np.array([str(getattr(loc.area, "value", loc.area)) for loc in locations])
    shows: set[str] = set()
    for name, colour, on in [(k, AREA_OVERLAY[k], kinds == k) for k in AREA_OVERLAY] + \
            [(d, DENSITY_OVERLAY[d], dens == rank[d]) for d in DENSITY_OVERLAY]:
        if on.any():
            shows.add(name)
            cell = (rows[on], cols[on])
            rgb[cell] = rgb[cell] * (1 - OVERLAY_ALPHA) + np.array(to_rgba(colour)[:3]) * 255 * OVERLAY_ALPHA
    return Layer(np.round(rgb).astype(np.uint8), (x0, x0 + w * s, y0, y0 + h * s), "lattice", frozenset(shows))


def corridor_segments(navmap: Any, locs: Mapping[str, Any], everything: bool) -> dict[str, list]:
    """Corridor segments by density: every corridor when there is no background to show free space
    (``everything``), else only those with obstacles."""
    by: dict[str, list] = {}
    for c in navmap.corridors:
        d = str(getattr(c.density, "value", c.density))
        if d in DENSITY_OVERLAY or everything:
            a, b = locs[c.a], locs[c.b]
            by.setdefault(d, []).append(((a.x, a.y), (b.x, b.y)))
    return by


def draw_corridors(ax, by: Mapping[str, list]) -> None:
    """:func:`corridor_segments` as line collections, one artist per density."""
    for d, segs in by.items():
        colour, lw = (DENSITY_OVERLAY[d], 2.0) if d in DENSITY_OVERLAY else ("#b0b0b0", 0.5)
        ax.add_collection(LineCollection(segs, colors=colour, linewidths=lw, zorder=1,
                                         alpha=0.55 if d in DENSITY_OVERLAY else 1.0, gid=f"corridors-{d}"))


def waypoints_of(plan: Any) -> list[str]:
    """The locations a plan's legs pass, in order (a leg that does not start where the last ended
    starts a new piece, marked by None)."""
    out: list[str | None] = []
    for leg in plan.legs:
        if not out or out[-1] != leg.a:
            if out:
                out.append(None)
            out.append(leg.a)
        out.append(leg.b)
    return out


def draw_route(ax, plan: Any, locs: Mapping[str, Any], k: int, *, reference: bool = False,
               full: float | None = None) -> Line2D:
    """Plan ``k`` as one line through its waypoints: ``k == 0`` (the solution) solid, alternatives
    dashed; ``reference``: the solution drawn thin and grey under an alternative's panel."""
    pts = [(locs[i].x, locs[i].y) if i is not None else (np.nan, np.nan) for i in waypoints_of(plan)]
    xs, ys = (np.array(v, dtype=float) for v in zip(*pts)) if pts else (np.zeros(0), np.zeros(0))
    if reference:
        style = dict(color=REFERENCE, lw=2.0, ls="-", alpha=0.8, zorder=2, label=f"{plan.name} (for comparison)")
    else:
        style = dict(color=ROUTE_COLOURS[k % len(ROUTE_COLOURS)], lw=3.2 if k == 0 else 2.6,
                     ls="-" if k == 0 else (0, (4.0, 2.0)), zorder=3 + 0.1 * k, label=plan.name)
    (line,) = ax.plot(xs, ys, solid_capstyle="round", dash_capstyle="round", gid=f"route-{k}", **style)
    if not reference:
        draw_direction(ax, xs, ys, style["color"], style["zorder"], k)
    if not reference and full is not None:
        slow = [((locs[g.a].x, locs[g.a].y), (locs[g.b].x, locs[g.b].y)) for g in plan.legs if g.speed < full]
        if slow:
            ax.add_collection(LineCollection(slow, colors=style["color"], linewidths=10, alpha=0.22, zorder=2.5,
                                             capstyle="round", gid=f"slow-{k}"))
    return line


DIRECTION_MARKS = 5  # arrowheads along each route, evenly spaced: which way it is driven (a patrol's loop)


def direction_marks(xs: np.ndarray, ys: np.ndarray, count: int = DIRECTION_MARKS
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(x, y, dx, dy) of ``count`` points evenly spaced along a polyline (NaN breaks its pieces),
    each with the unit heading of the leg it lies on.

    >>> [np.round(v, 9).tolist() for v in direction_marks(np.array([0.0, 10.0]), np.array([0.0, 0.0]), 2)]
    [[1.5, 6.5], [0.0, 0.0], [1.0, 1.0], [0.0, 0.0]]
    """
    pts = np.column_stack([xs, ys])
    legs = [(p, q) for p, q in zip(pts, pts[1:]) if np.all(np.isfinite(p)) and np.all(np.isfinite(q))
            and np.hypot(*(q - p)) > 1e-9]
    if not legs:
        return (np.zeros(0),) * 4
    lengths = np.array([np.hypot(*(q - p)) for p, q in legs])
    ends = np.cumsum(lengths)
    # off the middle of each share: a loop that comes back the way it went (a patrol) gets no two
    # opposite heads on one spot
    at = (np.arange(count) + 0.3) / count * ends[-1]
    i = np.minimum(np.searchsorted(ends, at), len(legs) - 1)
    out = np.array([legs[j][0] + (legs[j][1] - legs[j][0]) * (1 - (ends[j] - s) / lengths[j]) for j, s in zip(i, at)])
    head = np.array([(legs[j][1] - legs[j][0]) / lengths[j] for j in i])
    return out[:, 0], out[:, 1], head[:, 0], head[:, 1]


def draw_direction(ax, xs: np.ndarray, ys: np.ndarray, colour: str, zorder: float, k: int) -> None:
    """Arrowheads along a route (one quiver artist), a fixed size on the page whatever the map's scale."""
    x, y, u, v = direction_marks(xs, ys)
    if x.size:
        ax.quiver(x, y, u, v, color=colour, angles="xy", scale_units="inches", scale=1 / 0.22, units="inches",
                  width=0.06, headwidth=3.0, headlength=3.6, headaxislength=3.6, pivot="mid",
                  zorder=zorder + 0.05, edgecolor="white", linewidth=0.5, gid=f"direction-{k}")


def draw_ends(ax, locs: Mapping[str, Any], starts: Sequence[str], goal: str | None, waypoints: Sequence[str]) -> None:
    marks = [("start", i, "o", "#22aa22") for i in starts] + ([("goal", goal, "*", "#dd1111")] if goal else [])
    marks += [(str(n), w, "D", "#333333") for n, w in enumerate(waypoints, start=1)]
    for kind, i, marker, colour in marks:
        loc = locs[i]
        gid = f"end-{kind}" if kind in ("start", "goal") else "end-waypoint"
        ax.scatter([loc.x], [loc.y], s=(16 if marker == "*" else 11) ** 2, marker=marker, c=colour,
                   edgecolors="black", linewidths=1.0, zorder=6, gid=gid)
        ax.annotate(WORDS.get(kind, kind), (loc.x, loc.y), xytext=(0, 10), textcoords="offset points", ha="center",
                    fontsize=9, fontweight="bold", zorder=7,
                    bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.8))


def legend_handles(background: bool, areas: set[str], densities: set[str], plans: Sequence[Any],
                   slow: bool, overlay: bool = True) -> list[list]:
    """Legend columns: the map's key (free, walls, areas, obstacles; ``background``: drawn from the
    occupancy grid, else from the roadmap), then the plans (with their
    captions when all share one panel, else the grey solution drawn for comparison)."""
    key: list = []
    if background:
        key += [Patch(fc="#ffffff", ec="#888888", label=WORDS["free"]),
                Patch(fc="#1a1a1a", label=WORDS["occupied"]), Patch(fc="#c8c8c8", label=WORDS["unknown"])]
    else:  # the roadmap as the floor plan: a cell is free where a location is
        key += [Patch(fc="#ffffff", ec="#888888", label=WORDS["location"]),
                Patch(fc="#c8c8c8", label=WORDS["no location"])]
    key += [Patch(fc=AREA_OVERLAY[a], alpha=OVERLAY_ALPHA + 0.2, label=WORDS[a]) for a in AREA_OVERLAY if a in areas]
    key += [Patch(fc=DENSITY_OVERLAY[d], alpha=OVERLAY_ALPHA + 0.2, label=WORDS[d])
            for d in DENSITY_OVERLAY if d in densities]
    def label(p: Any) -> str:
        return "\n".join([p.name] + textwrap.wrap(p.caption, 48)) if overlay and p.caption else p.name

    lines = [Line2D([], [], color=ROUTE_COLOURS[k % len(ROUTE_COLOURS)], lw=3.2 if k == 0 else 2.6,
                    ls="-" if k == 0 else (0, (4.0, 2.0)), label=label(p)) for k, p in enumerate(plans)]
    if not overlay and len(plans) > 1:
        lines.append(Line2D([], [], color=REFERENCE, lw=2.0, label=f"{plans[0].name}, under each alternative"))
    if slow:
        lines.append(Line2D([], [], color="#1f4fe0", lw=10, alpha=0.22, label=WORDS["slow"]))
    return [g for g in (key, lines) if g]


def scale_bar(ax, box: tuple[float, float, float, float], clear_of: Sequence[tuple[float, float]] = ()) -> None:
    """A bar of a round length (1, 2, 5 x 10^k m) about a fifth of the map's width, in the lower
    corner farther from the points ``clear_of`` (start, goal: their labels would overlap it)."""
    width, height = box[1] - box[0], box[3] - box[2]
    raw = width / 5
    mag = 10 ** math.floor(math.log10(raw))
    length = max(m * mag for m in (1, 2, 5) if m * mag <= raw)
    y0 = box[2] + height * 0.04
    corners = (box[0] + width * 0.04, box[1] - width * 0.04 - length)

    def room(x: float) -> float:
        return min((math.hypot(px - (x + length / 2), py - y0) for px, py in clear_of), default=math.inf)

    x0 = max(corners, key=room) if clear_of and room(corners[0]) < 0.1 * width else corners[0]
    ax.plot([x0, x0 + length], [y0, y0], color="black", lw=3, solid_capstyle="butt", zorder=8, gid="scale-bar")
    ax.annotate(f"{length:g} m", (x0 + length / 2, y0), xytext=(0, 4), textcoords="offset points", ha="center",
                fontsize=8, zorder=8, bbox=dict(boxstyle="square,pad=0.1", fc="white", ec="none", alpha=0.7))


def draw_regions(ax, regions: Any) -> None:
    """A regions layer's polygons as thin outlines with their names (a label mask: names only, at
    the centre of each label's pixels), so the words' places can be found on the picture."""
    from matplotlib.collections import PolyCollection

    if regions.polygons:
        verts = [poly.vertices[:-1] for poly in regions.polygons]
        ax.add_collection(PolyCollection(verts, facecolors="none", edgecolors="#3a6ea5", linewidths=0.8,
                                         linestyles=(0, (3, 2)), zorder=1.8, gid="regions"))
        centres = [(name, v[:, 0].mean(), v[:, 1].mean()) for name, v in zip(regions.names, verts)]
    else:
        grid, centres = regions.labels, []
        data = np.asarray(grid.data)
        for label, name in regions.label_names.items():
            rows, cols = np.nonzero(data == label)
            if rows.size:
                x, y = grid.position(rows.mean(), cols.mean())
                centres.append((name, x, y))
    for name, x, y in centres:
        ax.annotate(name, (x, y), ha="center", va="center", fontsize=7.5, color="#1d3f66", zorder=5,
                    gid="region-name", bbox=dict(boxstyle="round,pad=0.12", fc="white", ec="none", alpha=0.6))
