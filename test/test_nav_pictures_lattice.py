"""Pictures of a large map (a lattice roadmap of an occupancy grid): what is drawn, by its artists.

The floor is explainable_nav/testing/floor_plan.py's (an office floor with a corridor, rooms, a private lab and a
dense stretch); routes are shortest paths found here by networkx, so the test does not depend on
the planner. Not pixels: the background image's extent, its colour where a mask says private, the
absence of per-location markers, each route as one line through its waypoints.
"""

from __future__ import annotations

import math

import networkx as nx
import numpy as np
import pytest
from matplotlib.collections import LineCollection, PathCollection
from matplotlib.colors import to_rgba
from matplotlib.image import AxesImage
from matplotlib.lines import Line2D

from explainable_nav.navigation import lattice_pictures as lp
from explainable_nav.navigation.pictures import DrawnPlan, Leg, render, render_png
from explainable_nav.navigation.roadmap import RoadmapParams, build_roadmap
from explainable_nav.testing.floor_plan import floor

SCALE = 0.25  # 0.2 m cells: 425 x 250, quick to build and draw


@pytest.fixture(scope="module")
def world():
    occ, area, dens = floor(SCALE)
    nav = build_roadmap(occ, RoadmapParams(spacing=1.0, refine=1), area, dens)  # the words / pictures of one lattice
    return nav, occ, area, dens


def _route(nav, a: str, b: str, avoid: set[str] = frozenset(), speed: float = 0.7) -> tuple[Leg, ...]:
    g = nav.graph.subgraph(n for n in nav.graph if n not in avoid)
    path = nx.shortest_path(g, a, b, weight=lambda u, v, d: d["corridor"].length)
    return tuple(Leg(u, v, speed) for u, v in zip(path, path[1:]))


def _plans(nav):
    # the solution along the corridor; the alternative through the rooms' side doors (y = 44 m)
    doors = {n for n in nav.graph if nav.location(n).y > 30 and any(abs(nav.location(n).x - x) <= 1 for x in (21, 42, 63))}
    sol = _route(nav, "(5, 40)", "(80, 40)", avoid=doors)
    alt = _route(nav, "(5, 40)", "(80, 40)")
    return [DrawnPlan("solution", sol, "travel time 170 seconds"), DrawnPlan("alternative 1", alt, "faster")]


def _gid(ax, prefix: str) -> list:
    return [a for a in ax.get_children() if (a.get_gid() or "").startswith(prefix)]


def test_the_grid_is_the_background_in_the_map_frame(world):
    nav, occ, area, dens = world
    fig = render(nav, _plans(nav), start="(5, 40)", goal="(80, 40)", grid=occ, area_mask=area, density_mask=dens)
    for ax in fig.axes:
        (bg,) = _gid(ax, "background")
        assert isinstance(bg, AxesImage) and bg.origin == "lower"
        left, right, bottom, top = bg.get_extent()
        # origin + cells x resolution (a reduced image may cover a few more cells at the top right)
        assert (left, bottom) == (occ.origin_x, occ.origin_y)
        assert occ.width * occ.resolution <= right - left < occ.width * occ.resolution + 8 * occ.resolution
        assert occ.height * occ.resolution <= top - bottom < occ.height * occ.resolution + 8 * occ.resolution


def _pixel(img: AxesImage, x: float, y: float) -> np.ndarray:
    arr = np.asarray(img.get_array())
    left, right, bottom, top = img.get_extent()
    col = int((x - left) / (right - left) * arr.shape[1])
    row = int((y - bottom) / (top - bottom) * arr.shape[0])
    return arr[row, col, :3].astype(float)


def test_masks_are_translucent_overlays_where_the_masks_say(world):
    nav, occ, area, dens = world
    fig = render(nav, _plans(nav)[:1], start="(5, 40)", grid=occ, area_mask=area, density_mask=dens)
    (bg,) = _gid(fig.axes[0], "background")
    a = lp.OVERLAY_ALPHA
    free = np.array([255.0, 255, 255])

    def blended(colour: str) -> np.ndarray:
        return free * (1 - a) + np.array(to_rgba(colour)[:3]) * 255 * a

    assert np.allclose(_pixel(bg, 50.5, 40.5), blended(lp.AREA_OVERLAY["private"]), atol=2)  # lab 3
    assert np.allclose(_pixel(bg, 10.5, 40.5), blended(lp.AREA_OVERLAY["semi-private"]), atol=2)  # office 1
    assert np.allclose(_pixel(bg, 40.5, 25.5), blended(lp.DENSITY_OVERLAY["dense"]), atol=2)  # the dense stretch
    assert np.allclose(_pixel(bg, 10.5, 10.5), free, atol=1)  # the store room: public, clear
    assert np.allclose(_pixel(bg, 0.05, 10.5), [26, 26, 26], atol=1)  # the outer wall
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert {"private area", "semi-private area", "dense obstacles", "wall / obstacle"} <= set(labels)


def test_locations_are_not_drawn_one_by_one(world):
    nav, occ, area, dens = world
    assert len(nav.graph) > lp.MAX_DRAWN_LOCATIONS
    for kw in (dict(grid=occ, area_mask=area, density_mask=dens), {}):
        fig = render(nav, _plans(nav), start="(5, 40)", goal="(80, 40)", **kw)
        for ax in fig.axes:
            points = sum(len(c.get_offsets()) for c in ax.get_children() if isinstance(c, PathCollection))
            assert points == 2  # start and goal only
            assert not _gid(ax, "area-") and not _gid(ax, "leg-")
            assert not [c for c in ax.get_children() if c.get_gid() == "corridor"]  # the small map's per-corridor lines
            assert len([c for c in ax.get_children() if isinstance(c, Line2D)]) <= 4  # routes + scale bar
            assert len(ax.texts) <= 4  # Start, Goal, the scale bar's length


def test_without_a_grid_the_roadmap_is_the_floor_plan_one_cell_per_location(world):
    nav, *_ = world
    fig = render(nav, _plans(nav)[:1], start="(5, 40)")
    ax = fig.axes[0]
    (img,) = _gid(ax, "lattice")
    assert isinstance(img, AxesImage) and not _gid(ax, "corridors-")
    a = lp.OVERLAY_ALPHA
    free = np.array([255.0, 255, 255])
    lab = free * (1 - a) + np.array(to_rgba(lp.AREA_OVERLAY["private"])[:3]) * 255 * a
    assert np.allclose(_pixel(img, 50, 40), lab, atol=2)  # a location in lab 3
    assert np.allclose(_pixel(img, 10, 10), free, atol=1)  # a location in the store room
    assert "(40, 10)" not in nav.graph and np.allclose(_pixel(img, 40, 10), [200, 200, 200], atol=1)  # the pillar
    # one lattice cell per metre: the image spans the locations' x and y, half a cell beyond
    xs = [loc.x for loc in nav.locations]
    left, right, _, _ = img.get_extent()
    assert math.isclose(left, min(xs) - 0.5) and math.isclose(right, max(xs) + 0.5)


def test_each_route_is_one_line_through_its_waypoints_the_alternative_dashed(world):
    nav, occ, *_ = world
    plans = _plans(nav)
    fig = render(nav, plans, start="(5, 40)", goal="(80, 40)", grid=occ, overlay=True)
    ax = fig.axes[0]
    for k, p in enumerate(plans):
        (line,) = _gid(ax, f"route-{k}")
        ids = [p.legs[0].a] + [g.b for g in p.legs]
        assert np.allclose(line.get_xdata(), [nav.location(i).x for i in ids])
        assert np.allclose(line.get_ydata(), [nav.location(i).y for i in ids])
        assert line.get_label() == p.name
    assert _gid(ax, "route-0")[0].get_linestyle() == "-"
    assert _gid(ax, "route-1")[0].get_linestyle() == "--"
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert any(t.startswith("solution") for t in labels) and any(t.startswith("alternative 1") for t in labels)
    # the two routes really differ: the solution takes the corridor, the alternative the side doors
    assert min(nav.location(g.b).y for g in plans[0].legs) < 28 < min(nav.location(g.b).y for g in plans[1].legs)


def test_panels_show_the_solution_grey_under_each_alternative(world):
    nav, occ, *_ = world
    plans = _plans(nav)
    fig = render(nav, plans, start="(5, 40)", goal="(80, 40)", grid=occ)
    sol_ax, alt_ax = fig.axes
    assert not [a for a in _gid(sol_ax, "route-0") if a.get_color() == lp.REFERENCE]
    grey = [a for a in _gid(alt_ax, "route-0") if a.get_color() == lp.REFERENCE]
    assert len(grey) == 1 and len(_gid(alt_ax, "route-1")) == 1


def test_slower_legs_have_a_halo(world):
    nav, occ, *_ = world
    sol = _plans(nav)[0]
    legs = tuple(Leg(g.a, g.b, 0.35 if i < 5 else 0.7) for i, g in enumerate(sol.legs))
    fig = render(nav, [DrawnPlan("solution", legs)], start="(5, 40)", grid=occ)
    (halo,) = _gid(fig.axes[0], "slow-0")
    assert len(halo.get_segments()) == 5


def test_render_png_is_a_png_and_bad_input_a_clear_error(world):
    nav, occ, *_ = world
    data = render_png(nav, _plans(nav), start="(5, 40)", goal="(80, 40)", grid=occ, overlay=True)
    assert data.startswith(b"\x89PNG")
    with pytest.raises(ValueError, match="unknown location 'nowhere'"):
        render(nav, [DrawnPlan("x", (Leg("(5, 40)", "nowhere", 0.7),))], grid=occ)
    with pytest.raises(ValueError, match="plans: nothing to draw"):
        render(nav, [], grid=occ)
