"""Pictures of plans on the navigation map, with matplotlib (Agg: no display needed).

Part of the navigation domain (areas, obstacle densities and speeds are its words); the
panel names and captions come from the domain-free verbaliser
(:func:`~explainable_nav.explain.captions.plan_caption`).

Drawn like the original study's pictures: locations as circles / squares / pentagons for
public / semi-private / private areas, bars beside a corridor for its obstacle density (two
for sparse, four for dense), the plan in blue at full speed and light blue at slower speeds,
start and goal ringed and labelled. One panel per plan (solution first, then each
alternative) with its QA values as the panel title, or all plans overlaid, one colour each.

The map argument only needs ``locations`` (``id``, ``x``, ``y``, ``area``) and ``corridors``
(``a``, ``b``, ``density``), as :class:`explainable_nav.navigation.map.NavMap` has.

>>> from explainable_nav.navigation.map import Location, Corridor, NavMap
>>> m = NavMap.build([Location("a", 0, 0), Location("b", 1, 0)], [Corridor("a", "b", 10.0)])
>>> fig = render(m, [DrawnPlan("plan", (Leg("a", "b", 0.7),))], start="a", goal="b")
>>> len(fig.axes)
1
"""

from __future__ import annotations

import math
import textwrap
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import matplotlib

matplotlib.use("Agg")  # before pyplot: renders to files on machines without a display

import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

from explainable_nav.explain.captions import plan_caption, plan_names  # noqa: E402
from explainable_nav.navigation import lattice_pictures as lp  # noqa: E402
from explainable_nav.navigation.lattice_pictures import is_large  # noqa: E402
from explainable_nav.navigation.wording import NAV_WORDING  # noqa: E402

AREA_STYLE = {  # area kind value -> (marker, face colour)
    "public": ("o", "#22dd22"),
    "semi-private": ("s", "#ffee00"),
    "private": ("p", "#ee1111"),
}
DENSITY_BARS = {"clear": 0, "sparse": 2, "dense": 4}
BAR_COLOURS = ("#d4a017", "#8b6508")
FULL_SPEED, SLOW_SPEED = "#0000ee", "#9fd3e6"
OVERLAY_COLOURS = ("#0000ee", "#e66100", "#5e3c99", "#1b9e77", "#d01c8b", "#666666")
FORMATS = (".png", ".svg")
# Words on the pictures: legend entries (area kinds, obstacle densities, speeds) and end labels.
PICTURE_WORDS: dict[str, str] = {
    "public": "public area", "semi-private": "semi-private area", "private": "private area",
    "sparse": "sparse obstacles", "dense": "dense obstacles",
    "full": "full speed", "half": "half speed", "slower": "slower speed",
    "start": "Start", "goal": "Goal",
    "old_route": "old route (before the change)", "changed": "changed on the old route",
}


@dataclass(frozen=True)
class Leg:
    """One move of a plan: from ``a`` to ``b`` at ``speed`` (m/s)."""

    a: str
    b: str
    speed: float


@dataclass(frozen=True)
class DrawnPlan:
    """A plan as drawn: a panel ``name`` ("solution"), its legs and a caption (QA values)."""

    name: str
    legs: tuple[Leg, ...]
    caption: str = ""


def legs_from_steps(steps: Iterable[Mapping[str, Any]]) -> tuple[Leg, ...]:
    """The legs of a plan given as steps ``{"location", "speed", "action", "target"}`` in path
    order (:func:`explainable_nav.navigation.policy_io.plan_steps`): one per moveTo."""
    return tuple(Leg(str(st["location"]), str(st["target"]), float(st["speed"]))
                 for st in steps if st.get("action") == "moveTo")


def drawn_plans(facts: Any, legs: Sequence[Sequence[Leg]]) -> list[DrawnPlan]:
    """The solution and each alternative of an :class:`~explainable_nav.explain.facts.ExplanationFacts`
    as panels named and captioned by the verbaliser; ``legs[0]`` is the solution's route."""
    plans = [facts.solution] + [a.plan for a in facts.alternatives]
    if len(legs) != len(plans):
        raise ValueError(f"legs: {len(legs)} routes for {len(plans)} plans; give one per plan")
    return [DrawnPlan(name, tuple(route), plan_caption(facts, pf, NAV_WORDING))
            for name, route, pf in zip(plan_names(facts, NAV_WORDING), legs, plans)]


def render(navmap: Any, plans: Sequence[DrawnPlan], *, start: str | Iterable[str] | None = None,
           goal: str | None = None, waypoints: Sequence[str] = (), overlay: bool = False,
           title: str | None = None, labels: bool = True, greyed: Sequence[DrawnPlan] = (),
           highlight: Sequence[tuple[str, str]] = (), gone: Any = None, grid: Any = None,
           area_mask: Any = None, density_mask: Any = None, roadmap: Any = None, regions: Any = None) -> Figure:
    """A figure of ``plans`` on ``navmap``: a panel per plan, or one panel if ``overlay``.

    A patrol has no ``goal``: give its ``waypoints`` (ringed and numbered in visiting order).
    A change of plan: ``greyed`` plans (the old route) are drawn grey under every panel's plans,
    ``highlight`` corridors (changed on the old route) in red; ``gone`` is the old map, whose
    locations the old route or a removed corridor may need where the new map lost them.

    A large map (more than :data:`~explainable_nav.navigation.lattice_pictures.MAX_DRAWN_LOCATIONS`
    locations) or one given its occupancy ``grid`` (a :class:`~explainable_nav.navigation.roadmap.Grid`)
    is drawn as a floor plan (:mod:`~explainable_nav.navigation.lattice_pictures`): the grid as the
    background, ``area_mask`` / ``density_mask`` as translucent overlays read with ``roadmap``'s
    (:class:`~explainable_nav.navigation.roadmap.RoadmapParams`) threshold and class values, each
    plan as one line; a regions layer (:class:`~explainable_nav.navigation.regions.Regions`) is outlined
    and named.
    """
    _check_plans(navmap, plans, start, goal, waypoints, greyed, gone)
    if grid is not None or is_large(navmap):
        return _render_large(navmap, plans, start=start, goal=goal, waypoints=waypoints, overlay=overlay,
                             title=title, greyed=greyed, highlight=highlight, gone=gone, grid=grid,
                             area_mask=area_mask, density_mask=density_mask, roadmap=roadmap,
                             regions=regions)
    locs = {loc.id: loc for loc in navmap.locations}
    ghosts = {loc.id: loc for loc in (gone.locations if gone is not None else ()) if loc.id not in locs}
    starts = [start] if isinstance(start, str) else list(start or [])
    xs = [loc.x for loc in [*locs.values(), *ghosts.values()]]
    ys = [loc.y for loc in [*locs.values(), *ghosts.values()]]
    span = max(max(xs) - min(xs), max(ys) - min(ys), 1e-9)
    pad = span * 0.07
    box = (min(xs) - pad, max(xs) + pad, min(ys) - pad, max(ys) + pad)
    n = 1 if overlay else len(plans)
    speeds = sorted({leg.speed for p in plans for leg in p.legs})
    groups = _legend_groups(navmap, plans, speeds, overlay)
    if greyed or highlight:
        groups.append(_change_legend(bool(greyed), bool(highlight)))
    w, h = _panel_size((box[1] - box[0]) / (box[3] - box[2]))
    titles = [] if overlay else [_panel_title(p, w) for p in plans]
    title_lines = max((t.count("\n") + 1 for t in titles), default=0)
    legend_lines = _legend_lines(groups)
    fig, axes = _layout(n, w, h, len(groups), legend_lines, title_lines, bool(title))
    full = speeds[-1] if speeds else None
    for i, ax in enumerate(axes):
        _draw_map(ax, navmap, locs, labels)
        _draw_change(ax, greyed, highlight, {**ghosts, **locs}, ghosts)
        shown = plans if overlay else [plans[i]]
        for j, p in enumerate(shown):
            colour = OVERLAY_COLOURS[j % len(OVERLAY_COLOURS)] if overlay else None
            offset = (j - (len(shown) - 1) / 2) * span * 0.014 if overlay else 0.0
            _draw_legs(ax, p, locs, full, colour, offset)
        _draw_ends(ax, locs, starts, goal, list(waypoints))
        if not overlay:
            ax.set_title(titles[i], fontsize=9.5, loc="left")
        ax.set_xlim(box[0], box[1])
        ax.set_ylim(box[2], box[3])
        ax.set_aspect("equal")
        ax.set_axis_off()
    # Column-major fill: one legend column per group (areas, obstacles, speeds / plans).
    rows = max(map(len, groups))
    handles = [h for g in groups for h in g + [_blank()] * (rows - len(g))]
    fig.legend(handles=handles, loc="lower center", ncol=len(groups), fontsize=8.5, frameon=False,
               handler_map={_Bars: _BarsHandler()}, columnspacing=1.5, bbox_to_anchor=(0.5, 0.0))
    if title:
        fig.suptitle(title, fontsize=11)
    return fig


def _check_plans(navmap, plans, start, goal, waypoints, greyed, gone) -> None:
    """The checks :func:`render` makes of its arguments, for both drawings: each plan's legs on the
    map, the old plans' on it or on the map they were planned on (``gone``), the ends on the map."""
    if not plans:
        raise ValueError("plans: nothing to draw; give at least one plan")
    here = {loc.id for loc in navmap.locations}
    known = here | ({loc.id for loc in gone.locations} if gone is not None else set())
    for p in greyed:
        for leg in p.legs:
            for end in (leg.a, leg.b):
                if end not in known:
                    raise ValueError(f"old plan '{p.name}': leg {leg.a}->{leg.b} names unknown location '{end}'")
    starts = [start] if isinstance(start, str) else list(start or [])
    for which, ids in (("start", starts), ("goal", [goal] if goal else []), ("waypoints", list(waypoints))):
        for i in ids:
            if i not in here:
                raise ValueError(f"{which}: unknown location '{i}'")
    for p in plans:
        for leg in p.legs:
            for end in (leg.a, leg.b):
                if end not in here:
                    raise ValueError(f"plan '{p.name}': leg {leg.a}->{leg.b} names unknown location '{end}'")


def _render_large(navmap, plans: Sequence[DrawnPlan], *, start, goal, waypoints, overlay: bool, title,
                  greyed, highlight, gone, grid, area_mask, density_mask, roadmap, regions) -> Figure:
    """A large map as a floor plan: background, overlays, one line per plan (see lattice_pictures)."""
    from explainable_nav.navigation.roadmap import RoadmapParams

    params = roadmap or RoadmapParams()
    locs = {loc.id: loc for loc in navmap.locations}
    every = {**({loc.id: loc for loc in gone.locations} if gone is not None else {}), **locs}
    starts = [start] if isinstance(start, str) else list(start or [])
    xs = [loc.x for loc in every.values()]
    ys = [loc.y for loc in every.values()]
    box = (min(xs), max(xs), min(ys), max(ys))
    if grid is not None and (known := lp.known_box(grid)) is not None:
        box = (min(box[0], known[0]), max(box[1], known[1]), min(box[2], known[2]), max(box[3], known[3]))
    span = max(box[1] - box[0], box[3] - box[2], 1e-9)
    pad = span * 0.02
    box = (box[0] - pad, box[1] + pad, box[2] - pad, box[3] + pad)
    speeds = sorted({leg.speed for p in plans for leg in p.legs})
    full = speeds[-1] if speeds else None
    slow = any(leg.speed < full for p in plans for leg in p.legs) if full is not None else False
    # Every image is made once and drawn in each panel.
    masks = [(m, classes, palette, gid) for m, classes, palette, gid in (
        (area_mask, params.area_values, lp.AREA_OVERLAY, "mask-area"),
        (density_mask, params.density_values, lp.DENSITY_OVERLAY, "mask-density")) if m is not None]
    segments: dict = {}
    if grid is not None:
        layers = [lp.background_layer(grid, int(params.occupied_threshold), [m[:3] for m in masks])]
        if area_mask is None and (own := lp.location_area_layer(list(locs.values()))) is not None:
            layers.append(own)
        if density_mask is None:
            segments = lp.corridor_segments(navmap, locs, everything=False)
    else:  # the roadmap is the floor plan; masks given without their grid still show over it
        layers = [lp.lattice_layer(navmap)] + [lp.mask_layer(*m) for m in masks]
    shown = {c for layer in layers for c in layer.shows} | set(segments)
    areas = {a for a in shown if a in lp.AREA_OVERLAY}
    densities = {d for d in shown if d in lp.DENSITY_OVERLAY}
    groups = lp.legend_handles(grid is not None, areas, densities, plans, slow, overlay)
    if greyed or highlight:
        groups.append(_change_legend(bool(greyed), bool(highlight)))
    n = 1 if overlay else len(plans)
    w, h = _panel_size((box[1] - box[0]) / (box[3] - box[2]))
    titles = [] if overlay else [_panel_title(p, w) for p in plans]
    title_lines = max((t.count("\n") + 1 for t in titles), default=0)
    legend_lines = _legend_lines(groups)
    fig, axes = _layout(n, w, h, len(groups), legend_lines, title_lines, bool(title))
    for i, ax in enumerate(axes):
        for layer in layers:
            layer.draw(ax)
        lp.draw_corridors(ax, segments)
        if regions is not None:
            lp.draw_regions(ax, regions)
        if highlight:
            segs = [((every[a].x, every[a].y), (every[b].x, every[b].y)) for a, b in highlight
                    if a in every and b in every]
            from matplotlib.collections import LineCollection

            ax.add_collection(LineCollection(segs, colors=HIGHLIGHT, linewidths=9, alpha=0.45, zorder=1.5,
                                             gid="changed-corridor"))
        for p in greyed:
            pts = [(every[g.a].x, every[g.a].y) for g in p.legs[:1]] + [(every[g.b].x, every[g.b].y) for g in p.legs]
            if pts:
                ax.plot(*zip(*pts), color=GREYED, lw=5, ls=(0, (2.5, 1.5)), alpha=0.8, zorder=2, gid="old-route")
        shown = list(enumerate(plans)) if overlay else [(i, plans[i])]
        if not overlay and i > 0:  # the solution, for comparison, under each alternative
            lp.draw_route(ax, plans[0], locs, 0, reference=True)
        for k, p in shown:
            lp.draw_route(ax, p, locs, k, full=full)
        lp.draw_ends(ax, locs, starts, goal, list(waypoints))
        lp.scale_bar(ax, box, [(locs[i].x, locs[i].y) for i in [*starts, *([goal] if goal else []), *waypoints]])
        if not overlay:
            ax.set_title(titles[i], fontsize=9.5, loc="left")
        ax.set_xlim(box[0], box[1])
        ax.set_ylim(box[2], box[3])
        ax.set_aspect("equal")
        ax.set_axis_off()
    rows = max(map(len, groups))
    handles = [hd for g in groups for hd in g + [_blank()] * (rows - len(g))]
    fig.legend(handles=handles, loc="lower center", ncol=len(groups), fontsize=8.5, frameon=False,
               columnspacing=1.5, bbox_to_anchor=(0.5, 0.0))
    if title:
        fig.suptitle(title, fontsize=11)
    return fig


def render_png(navmap: Any, plans: Sequence[DrawnPlan], dpi: float = 100, **kwargs: Any) -> bytes:
    """The PNG bytes of :func:`render` ``(navmap, plans, **kwargs)`` (for pages that embed a picture)."""
    import io

    fig = render(navmap, plans, **kwargs)
    buf = io.BytesIO()
    try:
        fig.savefig(buf, format="png", dpi=dpi)
    finally:
        plt.close(fig)
    return buf.getvalue()


MAX_PANEL_WIDTH = 7.0
PANEL_HEIGHT = 7.0  # inches of map per panel (a wide map gets less, see _layout)
TITLE_LINE, LEGEND_ROW, GAP = 0.19, 0.2, 0.35


def _panel_size(aspect: float) -> tuple[float, float]:
    """Inches (width, height) of one map panel with the map's aspect (width / height)."""
    h = PANEL_HEIGHT
    w = h * aspect
    if w > MAX_PANEL_WIDTH:  # a wide map: cap the width instead
        w, h = MAX_PANEL_WIDTH, MAX_PANEL_WIDTH / aspect
    return w, h


def _layout(n: int, w: float, h: float, columns: int, legend_lines: int, title_lines: int,
            suptitle: bool) -> tuple[Figure, list]:
    """A figure whose panels have exactly the map's aspect, so no space is wasted around it.

    Tall maps (like the original's floor) sit side by side; wide maps are stacked."""
    cols = n if w <= 1.2 * h else 1
    rows = math.ceil(n / cols)
    legend_h = legend_lines * LEGEND_ROW + 0.25
    title_h = title_lines * TITLE_LINE + 0.15
    head = 0.35 if suptitle else 0.0
    fig_w = max(cols * w + (cols + 1) * GAP, columns * 2.1)
    fig_h = head + rows * (title_h + h) + (rows - 1) * GAP * 0.5 + legend_h
    fig = plt.figure(figsize=(fig_w, fig_h))
    left0 = (fig_w - (cols * w + (cols - 1) * GAP)) / 2
    axes = []
    for i in range(n):
        r, c = divmod(i, cols)
        bottom = fig_h - head - (r + 1) * (title_h + h) - r * GAP * 0.5
        axes.append(fig.add_axes(((left0 + c * (w + GAP)) / fig_w, bottom / fig_h, w / fig_w, h / fig_h)))
    return fig, axes


def save(fig: Figure, path: str | Path, dpi: float = 100) -> Path:
    """Write ``fig`` as PNG or SVG (by suffix) and close it; ``dpi``: pixels per inch of a PNG."""
    path = Path(path)
    if path.suffix.lower() not in FORMATS:
        raise ValueError(f"--out: '{path.name}' must end in .png or .svg")
    try:
        fig.savefig(path, dpi=dpi)
    finally:
        plt.close(fig)
    return path


def _label(handle: Any) -> str:
    return handle.get_label()


def _legend_lines(groups: Sequence[Sequence[Any]]) -> int:
    """Text lines the legend takes: its columns are filled side by side, so each row is as tall as
    its tallest entry (a plan's caption beside a one-line key entry makes the row three lines)."""
    rows = max(map(len, groups))
    return sum(max(_label(g[r]).count("\n") + 1 if r < len(g) else 1 for g in groups) for r in range(rows))


def _panel_title(p: DrawnPlan, width_in: float) -> str:
    # About 13 characters per inch at 9.5 pt keeps a caption inside its own panel.
    lines = textwrap.wrap(p.caption, max(int(width_in * 13), 20)) if p.caption else []
    return "\n".join([p.name] + lines)


def _draw_map(ax, navmap, locs, labels: bool) -> None:
    for c in navmap.corridors:
        a, b = locs[c.a], locs[c.b]
        ax.plot([a.x, b.x], [a.y, b.y], color="black", lw=0.9, zorder=1, gid="corridor")
        bars = DENSITY_BARS.get(_value(c.density), 0)
        if bars:
            _draw_bars(ax, (a.x, a.y), (b.x, b.y), bars)
    for area, (marker, colour) in AREA_STYLE.items():
        pts = [loc for loc in locs.values() if _value(loc.area) == area]
        if pts:
            ax.scatter([p.x for p in pts], [p.y for p in pts], s=MARKER_SIZE ** 2, marker=marker, c=colour,
                       edgecolors="black", linewidths=0.8, zorder=4, gid=f"area-{area}")
    if not labels:
        return
    # Short ids (the original's "L12") fit inside a marker; longer names go beneath it.
    inside = max(len(i) for i in locs) <= 3
    for loc in locs.values():
        if inside:
            ax.annotate(loc.id, (loc.x, loc.y), ha="center", va="center", fontsize=6.5, zorder=5)
        else:
            ax.annotate(loc.id, (loc.x, loc.y), xytext=(0, -MARKER_SIZE * 0.55 - 1), textcoords="offset points",
                        ha="center", va="top", fontsize=6.5, zorder=5,
                        bbox=dict(boxstyle="square,pad=0.05", fc="white", ec="none", alpha=0.55))


MARKER_SIZE = 14  # points
_BAR = [(-0.5, -1.0), (0.5, -1.0), (0.5, 1.0), (-0.5, 1.0), (-0.5, -1.0)]


def _draw_bars(ax, p, q, count: int) -> None:
    """``count`` upright bars beside the corridor's midpoint, like the original's obstacle marks.

    Offsets are in points, not map units, so the bars sit next to their corridor on any map."""
    from matplotlib.transforms import ScaledTranslation

    mx, my = (p[0] + q[0]) / 2, (p[1] + q[1]) / 2
    dx, dy = q[0] - p[0], q[1] - p[1]
    norm = math.hypot(dx, dy) or 1.0
    ux, uy = dx / norm, dy / norm
    # The side above the corridor (right of a vertical one), clear of a path drawn on it.
    px, py = -uy, ux
    if py < 0 or (py == 0 and px < 0):
        px, py = -px, -py
    gap = 4.75  # points between bar centres: the bars touch, like the original's
    half_row = count * gap / 2
    dist = 8.0 + half_row * abs(px)  # a horizontal row beside a vertical corridor needs more room
    for k in range(count):
        ox = px * dist + (k - (count - 1) / 2) * gap
        oy = py * dist
        shift = ScaledTranslation(ox / 72, oy / 72, ax.figure.dpi_scale_trans)
        ax.plot([mx], [my], ls="", marker=_BAR, markersize=9.5, markerfacecolor=BAR_COLOURS[k % 2],
                markeredgewidth=0, zorder=2, transform=ax.transData + shift, gid="obstacle")


def _draw_legs(ax, p: DrawnPlan, locs, full: float | None, colour: str | None, offset: float) -> None:
    for leg in p.legs:
        a, b = locs[leg.a], locs[leg.b]
        dx, dy = b.x - a.x, b.y - a.y
        norm = math.hypot(dx, dy) or 1.0
        ox, oy = -dy / norm * offset, dx / norm * offset
        fast = full is not None and leg.speed >= full
        if colour is None:
            c, style = (FULL_SPEED if fast else SLOW_SPEED), "-"
        else:  # overlay: the colour is the plan, so speed shows as solid vs dashed
            c, style = colour, ("-" if fast else (0, (2, 1.2)))
        ax.plot([a.x + ox, b.x + ox], [a.y + oy, b.y + oy], color=c, lw=4.5 if colour is None else 3.2, ls=style,
                zorder=3, solid_capstyle="round", gid=f"leg-{'full' if fast else 'slow'}")
        # An arrowhead mid-leg (no visible shaft) shows the direction of travel.
        ax.annotate("", xy=(a.x + ox + dx * 0.53, a.y + oy + dy * 0.53),
                    xytext=(a.x + ox + dx * 0.5, a.y + oy + dy * 0.5),
                    arrowprops=dict(arrowstyle="-|>", color="#111111", lw=0.6, mutation_scale=13,
                                    shrinkA=0, shrinkB=0), zorder=3)


def _draw_ends(ax, locs, starts: list[str], goal: str | None, waypoints: list[str]) -> None:
    marks = [("start", i) for i in starts] + ([("goal", goal)] if goal else [])
    marks += [(str(k), w) for k, w in enumerate(waypoints, start=1)]
    for kind, i in marks:
        loc = locs[i]
        which = PICTURE_WORDS.get(kind, kind)
        kind = kind if kind in ("start", "goal") else "waypoint"
        ax.scatter([loc.x], [loc.y], s=25 ** 2, facecolors="none", edgecolors="black", linewidths=1.2,
                   zorder=4, gid=f"end-{kind}")
        ax.annotate(which, (loc.x, loc.y), xytext=(0, 15), textcoords="offset points", ha="center",
                    fontsize=9, fontweight="bold", zorder=5)


GREYED, HIGHLIGHT = "#9a9a9a", "#e41a1c"


def _draw_change(ax, greyed: Sequence[DrawnPlan], highlight: Sequence[tuple[str, str]], locs, ghosts) -> None:
    """The old route grey and dashed under the plans, changed corridors red beneath everything,
    locations the new map lost as grey crosses."""
    for a_id, b_id in highlight:
        if a_id in locs and b_id in locs:
            a, b = locs[a_id], locs[b_id]
            ax.plot([a.x, b.x], [a.y, b.y], color=HIGHLIGHT, lw=11, alpha=0.45, zorder=0.5,
                    solid_capstyle="round", gid="changed-corridor")
    for p in greyed:
        for leg in p.legs:
            a, b = locs[leg.a], locs[leg.b]
            ax.plot([a.x, b.x], [a.y, b.y], color=GREYED, lw=6.5, ls=(0, (2.5, 1.5)), alpha=0.8, zorder=2.5,
                    gid="old-route")
    if ghosts:
        ax.scatter([g.x for g in ghosts.values()], [g.y for g in ghosts.values()], s=MARKER_SIZE ** 2, marker="x",
                   c=GREYED, linewidths=1.5, zorder=4, gid="gone-location")


def _change_legend(greyed: bool, highlight: bool) -> list:
    out = []
    if greyed:
        out.append(Line2D([], [], color=GREYED, lw=6.5, ls=(0, (2.5, 1.5)), label=PICTURE_WORDS["old_route"]))
    if highlight:
        out.append(Line2D([], [], color=HIGHLIGHT, lw=9, alpha=0.45, label=PICTURE_WORDS["changed"]))
    return out


class _Bars:
    """A legend proxy for obstacle bars."""

    def __init__(self, count: int, label: str) -> None:
        self.count = count
        self.label = label

    def get_label(self) -> str:
        return self.label


class _BarsHandler:
    def legend_artist(self, legend, orig_handle, fontsize, handlebox):
        x0, y0 = handlebox.xdescent, handlebox.ydescent
        w, h = handlebox.width, handlebox.height
        bw = w / 6
        for k in range(orig_handle.count):
            handlebox.add_artist(Rectangle((x0 + k * bw + (w - orig_handle.count * bw) / 2, y0 + h * 0.35),
                                           bw * 0.9, h * 0.65, color=BAR_COLOURS[k % 2],
                                           transform=handlebox.get_transform()))
        line = Line2D([x0, x0 + w], [y0 + h * 0.15] * 2, color="black", lw=0.9, transform=handlebox.get_transform())
        handlebox.add_artist(line)
        return line


def _blank() -> Line2D:
    return Line2D([], [], ls="", label=" ")


def _legend_groups(navmap, plans: Sequence[DrawnPlan], speeds: list[float], overlay: bool) -> list[list]:
    used_areas = {_value(loc.area) for loc in navmap.locations}
    areas: list = [Line2D([], [], ls="", marker=m, markersize=10, markerfacecolor=c, markeredgecolor="black",
                          label=PICTURE_WORDS[a]) for a, (m, c) in AREA_STYLE.items() if a in used_areas]
    used_density = {_value(c.density) for c in navmap.corridors}
    bars = [_Bars(DENSITY_BARS[d], PICTURE_WORDS[d]) for d in ("sparse", "dense") if d in used_density]
    full = speeds[-1] if speeds else None
    speed_lines = []
    for v in reversed(speeds):
        fast = v >= full
        name = PICTURE_WORDS["full" if fast else ("half" if math.isclose(v, full / 2) else "slower")]
        if overlay:  # the colour is the plan: speed shows as solid vs dashed
            style = dict(color="black", lw=2.5, ls="-" if fast else (0, (2, 1.2)))
        else:
            style = dict(color=FULL_SPEED if fast else SLOW_SPEED, lw=4.5)
        speed_lines.append(Line2D([], [], label=f"{name} ({_speed(v)})", **style))
    if not overlay:
        return [g for g in (areas, bars, speed_lines) if g]
    plan_lines = [Line2D([], [], color=OVERLAY_COLOURS[j % len(OVERLAY_COLOURS)], lw=4.5,
                         label="\n".join([p.name] + textwrap.wrap(p.caption, 40)) if p.caption else p.name)
                  for j, p in enumerate(plans)]
    return [g for g in (areas, bars, plan_lines, speed_lines if len(speeds) > 1 else []) if g]


def _speed(v: float) -> str:
    return f"{v:g} m/s"


def _value(x: Any) -> str:
    return str(getattr(x, "value", x))
