"""Each distinct map of a run drawn once, as a small PNG, with the affine map from the map's
coordinates to the picture's pixels, so that routes are drawn over it as SVG (a few hundred
bytes a route instead of a picture per plan).

>>> from explainable_nav.report.data import MapData
>>> m = MapData((("a", 0.0, 0.0, "public"), ("b", 4.0, 2.0, "private")), (("a", "b", 4.5, "dense"),))
>>> p = draw(m)
>>> p.png[:4] == b"\\x89PNG" and p.width > 0 and p.height > 0
True
>>> x0, y0 = p.pixel(0.0, 0.0); x1, y1 = p.pixel(4.0, 2.0)
>>> bool(x1 > x0 and y1 < y0)  # east is right, north is up
True
"""

from __future__ import annotations

import io
from collections import namedtuple
from dataclasses import dataclass

from explainable_nav.navigation.pictures import AREA_STYLE, BAR_COLOURS, PICTURE_WORDS, DrawnPlan, render
from explainable_nav.report.data import MapData

#: Pictures stay small: the report holds one per distinct map, and a page may hold many maps.
MAX_WIDTH_PX, MAX_HEIGHT_PX, MAX_DPI = 900.0, 620.0, 100.0
#: Above this many locations (a lattice roadmap) the ids would hide the map: no labels.
MAX_LABELLED = 80

#: Above this many corridors (a lattice: 4 to 8 a location) ``render``'s one line and bars per
#: corridor take minutes (3844 locations: 72 s) and its 14 pt markers cover the map; such a map is
#: drawn by :func:`_dense_map`: corridors as one collection coloured by obstacle density
#: (:data:`DENSITY_COLOURS`), locations as small dots in their area's colour.
MAX_SINGLY_DRAWN = 400
DENSITY_COLOURS = {"clear": "#000000", "sparse": BAR_COLOURS[0], "dense": BAR_COLOURS[1]}

_Location = namedtuple("_Location", "id x y area")
_Corridor = namedtuple("_Corridor", "a b length density")


@dataclass(frozen=True)
class MapPicture:
    """A map as a PNG; ``pixel`` turns map coordinates into the PNG's pixels (y down)."""

    png: bytes
    width: int
    height: int
    scale_x: float
    offset_x: float
    scale_y: float
    offset_y: float
    box: tuple[float, float, float, float]  # the map panel in pixels: left, top, width, height

    def pixel(self, x: float, y: float) -> tuple[float, float]:
        return self.scale_x * x + self.offset_x, self.scale_y * y + self.offset_y


def draw(m: MapData) -> MapPicture:
    """The map alone (no route), with the legend of its areas and obstacles, downsampled."""
    import matplotlib.pyplot as plt

    if len(m.corridors) > MAX_SINGLY_DRAWN:
        fig = _dense_map(m)
    else:
        nav = _Nav(tuple(_Location(*loc) for loc in m.locations), tuple(_Corridor(*c) for c in m.corridors))
        fig = render(nav, [DrawnPlan("", ())], labels=len(m.locations) <= MAX_LABELLED)
    try:
        w_in, h_in = fig.get_size_inches()
        dpi = min(MAX_DPI, MAX_WIDTH_PX / w_in, MAX_HEIGHT_PX / h_in)
        fig.set_dpi(dpi)
        buffer = io.BytesIO()
        # After the save's draw, at the figure's own dpi, the axes sit where the PNG has them
        # (the equal aspect is applied while drawing): one draw, not two.
        fig.savefig(buffer, format="png", dpi=dpi)
        ax = fig.axes[0]
        height = fig.bbox.height
        (px0, py0), (px1, py1) = ax.transData.transform([(0.0, 0.0), (1.0, 1.0)])
        bb = ax.get_window_extent()
    finally:
        plt.close(fig)
    # matplotlib's y grows upwards from the bottom; the PNG's downwards from the top.
    return MapPicture(buffer.getvalue(), int(round(fig.bbox.width)), int(round(height)),
                      px1 - px0, px0, -(py1 - py0), height - py0,
                      (bb.x0, height - bb.y1, bb.width, bb.height))


@dataclass(frozen=True)
class _Nav:
    """What :func:`render` reads of a map: its locations and corridors."""

    locations: tuple
    corridors: tuple


def _dense_map(m: MapData):
    import math

    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D

    xs, ys = [x for _, x, _, _ in m.locations], [y for _, _, y, _ in m.locations]
    span = max(max(xs) - min(xs), max(ys) - min(ys), 1e-9)
    pad = span * 0.04
    w, h = max(xs) - min(xs) + 2 * pad, max(ys) - min(ys) + 2 * pad
    scale = 7.0 / max(w, h)  # inches per metre: the longer side 7 in
    fig = plt.figure(figsize=(w * scale, h * scale + 0.5))
    ax = fig.add_axes((0, 0.5 / (h * scale + 0.5), 1, h * scale / (h * scale + 0.5)))
    where = {i: (x, y) for i, x, y, _ in m.locations}
    ax.add_collection(LineCollection([(where[a], where[b]) for a, b, _, _ in m.corridors],
                                     colors=[DENSITY_COLOURS.get(d, "#000000") for *_, d in m.corridors],
                                     linewidths=[0.5 if d == "clear" else 2.0 for *_, d in m.corridors], zorder=1))
    dot = max(1.0, 0.35 * scale * 72 * span / math.sqrt(len(m.locations) or 1) / 2)  # points
    handles = []
    for area, (_, colour) in AREA_STYLE.items():
        pts = [(x, y) for _, x, y, a in m.locations if a == area]
        if pts:
            ax.scatter(*zip(*pts), s=dot ** 2, c=colour, linewidths=0, zorder=2)
            handles.append(Line2D([], [], ls="", marker="o", markerfacecolor=colour, markeredgecolor="none",
                                  label=PICTURE_WORDS[area]))
    handles += [Line2D([], [], color=c, lw=2, label=PICTURE_WORDS.get(d, "clear corridor"))
                for d, c in DENSITY_COLOURS.items() if any(k[3] == d for k in m.corridors)]
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=8.5, frameon=False)
    ax.set_xlim(min(xs) - pad, max(xs) + pad)
    ax.set_ylim(min(ys) - pad, max(ys) + pad)
    ax.set_aspect("equal")
    ax.set_axis_off()
    return fig
