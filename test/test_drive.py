"""Dense routes (explainable_nav.navigation.drive), checked against the corridors they follow:
spacing, ends, lengths, orientations and leg speeds recomputed independently."""

from __future__ import annotations

import math

import pytest

from explainable_nav.errors import InputError
from explainable_nav.navigation.drive import dense_route, yaw_quaternion

MOVES = [((0.0, 0.0), (3.0, 0.0), 0.7, "a", "b"), ((3.0, 0.0), (3.0, 0.0), 0.7, "b", "b"),
         ((3.0, 0.0), (5.0, 2.0), 0.35, "b", "c"), ((5.0, 2.0), (4.9, 2.0), 0.7, "c", "d")]


@pytest.mark.parametrize("resolution", [0.05, 0.3, 1.0, 10.0])
def test_poses_are_dense_along_the_corridors_facing_along_the_route(resolution):
    r = dense_route(MOVES, resolution)
    legs = [m for m in MOVES if m[0] != m[1]]
    assert [(leg.source, leg.target, leg.speed) for leg in r.legs] == [(m[3], m[4], m[2]) for m in legs]
    xy = [(x, y) for x, y, _ in r.poses]
    assert xy[0] == (0.0, 0.0) and xy[-1] == pytest.approx((4.9, 2.0))
    gaps = [math.dist(p, q) for p, q in zip(xy, xy[1:])]
    assert max(gaps) <= resolution + 1e-9 and min(gaps) > 0
    # the poses lie on the corridors: the path is exactly as long as the corridors
    assert sum(gaps) == pytest.approx(sum(math.dist(m[0], m[1]) for m in legs))
    for leg, m in zip(r.legs, legs):
        assert xy[leg.start_index] == pytest.approx(m[0]) and xy[leg.end_index] == pytest.approx(m[1])
        want = math.atan2(m[1][1] - m[0][1], m[1][0] - m[0][0])
        assert all(r.poses[i][2] == pytest.approx(want) for i in range(leg.start_index, leg.end_index))
    assert [leg.start_index for leg in r.legs[1:]] == [leg.end_index for leg in r.legs[:-1]]
    assert r.poses[-1][2] == pytest.approx(math.pi)


def test_refusals_and_the_quaternion():
    with pytest.raises(InputError, match="path_resolution: 0 must be a number of metres > 0"):
        dense_route(MOVES, 0)
    with pytest.raises(InputError, match="does not start where the last ended"):
        dense_route([MOVES[0], MOVES[3]], 0.1)
    assert dense_route([], 0.05).poses == ()
    x, y, z, w = yaw_quaternion(math.pi / 2)
    assert (x, y) == (0.0, 0.0) and z == pytest.approx(math.sqrt(0.5)) and w == pytest.approx(math.sqrt(0.5))
