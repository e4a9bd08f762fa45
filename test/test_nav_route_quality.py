"""Route quality on generated floors like the issue's (rooms with doors and boxes, a pillar hall):
the roadmap's shortest route against an independent grid path (explainable_nav/testing/grid_path.py) for the same radius.

On a floor with no masks every corridor is clear and public, so the solution is the time-optimal
route: the roadmap's shortest one, measured here with networkx."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest

import brute_clearance
from explainable_nav.testing.grid_path import shortest_length
from explainable_nav.navigation.roadmap import Grid, RoadmapParams, build_roadmap


def rooms(seed: int) -> Grid:
    """15 x 20 m at 5 cm: three rooms joined by 1.2 m doors, boxes scattered."""
    rng = np.random.default_rng(seed)
    d = np.zeros((300, 400), np.int8)
    d[0, :] = d[-1, :] = d[:, 0] = d[:, -1] = 100
    for c in (130, 260):
        d[:, c:c + 2] = 100
        for _ in range(2):
            r = rng.integers(20, 260)
            d[r:r + 24, c:c + 2] = 0
    for _ in range(25):
        r, c = rng.integers(10, 280), rng.integers(10, 380)
        d[r:r + rng.integers(4, 30), c:c + rng.integers(4, 30)] = 100
    return Grid(d, 0.05)


def pillars() -> Grid:
    """A 10 x 10 m hall of 0.4 m pillars 1.1 m apart (the TurtleBot3 world's kind)."""
    d = np.zeros((200, 200), np.int8)
    d[0, :] = d[-1, :] = d[:, 0] = d[:, -1] = 100
    for r in range(40, 170, 30):
        for c in range(40, 170, 30):
            d[r:r + 8, c:c + 8] = 100
    return Grid(d, 0.05)


@pytest.mark.parametrize("floor", [rooms(0), rooms(1), pillars()], ids=["rooms0", "rooms1", "pillars"])
def test_routes_are_within_5_percent_of_the_shortest_free_path(floor):
    radius = 0.2
    # the default settings (a 1 m lattice refined to 0.25 m near obstacles); the plain 1 m lattice
    # ran 6-47 % long here (bench/bench_real_maps.py prints both)
    nav = build_roadmap(floor, RoadmapParams(robot_radius=radius))
    free = (floor.data >= 0) & (floor.data < 65)
    comp = max(nx.connected_components(nav.graph), key=len)
    ids = sorted(comp, key=lambda n: (nav.location(n).x + nav.location(n).y, n))
    for a, b in ((ids[0], ids[-1]), (ids[len(ids) // 3], ids[-len(ids) // 4])):
        route = nx.shortest_path(nav.graph, a, b, weight=lambda u, v, d: d["corridor"].length)
        length = sum(nav.corridor(u, v).length for u, v in zip(route, route[1:]))
        pa, pb = nav.location(a), nav.location(b)
        ref = shortest_length(free, floor.resolution, floor.origin_x, floor.origin_y, (pa.x, pa.y), (pb.x, pb.y),
                              radius)
        assert length <= 1.05 * ref, (a, b, length, ref)
        for u, v in zip(route, route[1:]):  # and the whole route is drivable
            lu, lv = nav.location(u), nav.location(v)
            assert brute_clearance.fits(free, floor.resolution, 0.0, 0.0, (lu.x, lu.y), (lv.x, lv.y), radius)


def test_a_passage_the_robot_fits_is_kept_and_one_it_does_not_is_not():
    d = np.zeros((100, 100), np.int8)
    d[:, 50:52] = 100
    d[44:56, 50:52] = 0  # a 0.6 m gap from y = 2.2 to 2.8, centred on y = 2.5
    grid = Grid(d, 0.05)
    for radius, passes in ((0.25, True), (0.31, False)):  # at the default 1 m lattice, refined near the wall
        nav = build_roadmap(grid, RoadmapParams(robot_radius=radius))
        west = [n for n in nav.ids if nav.location(n).x < 2.5]
        east = [n for n in nav.ids if nav.location(n).x > 2.6]
        joined = any(nx.has_path(nav.graph, west[0], e) for e in east[:1])
        assert joined == passes, radius
    # the plain lattice has no point in the gap's line (y = 2.5 is no whole metre) and loses it
    nav = build_roadmap(grid, RoadmapParams(robot_radius=0.25, refine=1))
    west = [n for n in nav.ids if nav.location(n).x < 2.5]
    assert not any(nx.has_path(nav.graph, west[0], n) for n in nav.ids if nav.location(n).x > 2.6)
