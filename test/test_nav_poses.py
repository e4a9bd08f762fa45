"""Poses joined to a roadmap (navigation/poses.py) against brute force: the location chosen is the
nearest one whose straight segment from the pose the robot's disc fits along, checked cell by cell
by brute_clearance; a refusal happens exactly when no location within the tolerance has one."""

from __future__ import annotations

import math

import numpy as np
import pytest

import brute_clearance
from explainable_nav.core.model import ModelError
from explainable_nav.navigation.drive import dense_route, joined_moves
from explainable_nav.navigation.poses import FreeSpace, PoseJoiner
from explainable_nav.navigation.roadmap import Grid, RoadmapParams, build_roadmap


def walls(seed: int) -> Grid:
    """4 x 4 m at 0.1 m: one-cell walls in random directions and a few unknown cells."""
    rng = np.random.default_rng(seed)
    d = np.zeros((40, 40), dtype=np.int8)
    for _ in range(6):
        r, c = rng.integers(0, 40, size=2)
        dr, dc = [(0, 1), (1, 0), (1, 1), (1, -1)][rng.integers(4)]
        for t in range(rng.integers(5, 20)):
            if 0 <= r + t * dr < 40 and 0 <= c + t * dc < 40:
                d[r + t * dr, c + t * dc] = 100
    d[rng.integers(0, 40, 8), rng.integers(0, 40, 8)] = -1
    return Grid(d, 0.1, 1.3, -2.2)


@pytest.mark.parametrize("seed,radius", [(0, 0.0), (1, 0.12), (2, 0.2), (3, 0.07)])
def test_a_pose_joins_the_nearest_location_a_free_segment_reaches(seed, radius):
    grid = walls(seed)
    params = RoadmapParams(spacing=0.5, refine=1, robot_radius=radius)
    nav = build_roadmap(grid, params)
    joiner = PoseJoiner(nav, FreeSpace.of(grid, params))
    free = (grid.data >= 0) & (grid.data < 65)
    rng = np.random.default_rng(seed + 10)
    tol = 0.8
    joined = refused = 0
    for x, y in zip(rng.uniform(1.3, 5.3, 60), rng.uniform(-2.2, 1.8, 60)):
        fits_here = brute_clearance.fits(free, 0.1, 1.3, -2.2, (x, y), (x, y), radius)
        reach = sorted((math.dist((x, y), (loc.x, loc.y)), loc.id) for loc in nav.locations
                       if math.dist((x, y), (loc.x, loc.y)) <= tol and fits_here
                       and brute_clearance.fits(free, 0.1, 1.3, -2.2, (x, y), (loc.x, loc.y), radius))
        try:
            j = joiner.join(float(x), float(y), tol, "goal_pose")
        except ModelError as exc:
            assert not reach, (x, y, reach[:1], exc)
            assert str(exc).startswith("goal_pose: (")
            refused += 1
            continue
        assert reach, (x, y, j)
        assert j.distance == pytest.approx(reach[0][0])  # the nearest (a tie may pick either)
        loc = nav.location(j.location)
        assert brute_clearance.fits(free, 0.1, 1.3, -2.2, (x, y), (loc.x, loc.y), radius)
        joined += 1
    assert joined and refused  # both outcomes met


def test_refusals_say_why():
    d = np.zeros((40, 40), dtype=np.int8)
    d[:, 20] = 100  # a wall at x = 1.0 .. 1.1
    grid = Grid(d, 0.05)
    params = RoadmapParams(spacing=0.5, refine=1, robot_radius=0.1)
    joiner = PoseJoiner(build_roadmap(grid, params), FreeSpace.of(grid, params))
    with pytest.raises(ModelError, match=r"initialpose: \(1\.02, 0\.50\) is not free space for the robot"):
        joiner.join(1.02, 0.5, 1.0, "initialpose")
    d = np.zeros((40, 40), dtype=np.int8)
    d[:, 30] = 100  # a wall at x = 1.5 .. 1.55: no lattice point fits beyond it, before the edge at 2 m
    strip = Grid(d, 0.05)
    behind = PoseJoiner(build_roadmap(strip, params), FreeSpace.of(strip, params))
    with pytest.raises(ModelError, match=r"goal_pose: \(1\.78, 0\.50\) cannot be joined to the roadmap: no location "
                                         r"within snap_tolerance = 0\.9 m is reached by a straight segment"):
        behind.join(1.78, 0.5, 0.9, "goal_pose")  # free, and (1, 0.5) is 0.78 m away behind the wall
    with pytest.raises(ModelError, match=r"more than snap_tolerance = 0\.01 m"):
        joiner.join(1.3, 0.3, 0.01, "goal_pose")
    plain = PoseJoiner(build_roadmap(grid, params))  # no free space known: the nearest location
    assert plain.join(1.2, 0.3, 0.4).location == "(1.5, 0.5)"


def test_the_driven_route_starts_and_ends_at_the_poses():
    moves = [((0.0, 0.0), (1.0, 0.0), 0.7, "a", "b"), ((1.0, 0.0), (1.0, 1.0), 0.35, "b", "c")]
    route = dense_route(joined_moves(moves, (-0.2, 0.1), (1.1, 1.2)), 0.05)
    assert route.poses[0][:2] == (-0.2, 0.1) and route.poses[-1][:2] == (1.1, 1.2)
    assert [(leg.source, leg.target, leg.speed) for leg in route.legs] == [
        ("start pose", "a", 0.7), ("a", "b", 0.7), ("b", "c", 0.35), ("c", "goal pose", 0.35)]
    assert joined_moves(moves, (0.0, 0.0), None) == moves  # a pose on its location adds no leg
