"""A plan's route as a controller drives it: dense poses along the corridors, each leg's speed.

A plan moves between roadmap locations that may be metres apart; a path follower (Nav2's
controllers) wants a pose every few centimetres, each facing along the route, as Nav2's
planners produce them. :func:`dense_route` puts a pose at most ``resolution`` apart along each
leg (a corridor driven at one speed), facing the leg's direction; consecutive legs share their
meeting pose, which faces along the next leg (the last pose faces along the last leg).

>>> r = dense_route([((0, 0), (0.2, 0), 0.7, "a", "b"), ((0.2, 0), (0.2, 0.1), 0.35, "b", "c")], 0.1)
>>> [(round(x, 2), round(y, 2), round(yaw, 2)) for x, y, yaw in r.poses]
[(0.0, 0.0, 0.0), (0.1, 0.0, 0.0), (0.2, 0.0, 1.57), (0.2, 0.1, 1.57)]
>>> [(leg.start_index, leg.end_index, leg.speed) for leg in r.legs]
[(0, 2, 0.7), (2, 3, 0.35)]
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from explainable_nav.errors import InputError

Point = Sequence[float]
#: One move of a plan: from, to, speed (m/s), and the two locations' ids.
Move = tuple[Point, Point, float, str, str]

#: Nav2's planners give a pose every 5 cm (a costmap cell).
DEFAULT_RESOLUTION = 0.05


@dataclass(frozen=True)
class Leg:
    """Poses ``start_index .. end_index`` of the dense route are driven at ``speed``."""

    start_index: int
    end_index: int
    speed: float
    source: str
    target: str


@dataclass(frozen=True)
class DenseRoute:
    poses: tuple[tuple[float, float, float], ...]  # x, y, yaw (radians, from the x axis)
    legs: tuple[Leg, ...]


def check_resolution(resolution: float, name: str = "path_resolution") -> float:
    if isinstance(resolution, bool) or not isinstance(resolution, (int, float)) or \
            not (math.isfinite(resolution) and resolution > 0):
        raise InputError(f"{name}: {resolution!r} must be a number of metres > 0 (Nav2's planners use 0.05)")
    return float(resolution)


def dense_route(moves: Sequence[Move], resolution: float = DEFAULT_RESOLUTION) -> DenseRoute:
    """The poses and legs of ``moves`` driven in order (a move of length 0 is no leg)."""
    step = check_resolution(resolution)
    poses: list[tuple[float, float, float]] = []
    legs: list[Leg] = []
    for a, b, speed, source, target in moves:
        (ax, ay), (bx, by) = (float(a[0]), float(a[1])), (float(b[0]), float(b[1]))
        length = math.hypot(bx - ax, by - ay)
        if length == 0.0:
            continue
        yaw = math.atan2(by - ay, bx - ax)
        n = max(1, math.ceil(length / step - 1e-9))  # spacing <= step, not one pose more than needed
        if poses and (abs(poses[-1][0] - ax) > 1e-9 or abs(poses[-1][1] - ay) > 1e-9):
            raise InputError(f"route: the move {source} -> {target} does not start where the last ended; "
                             "give the moves in the order they are driven")
        if poses:
            poses[-1] = (ax, ay, yaw)  # the meeting pose faces where the robot goes next
        else:
            poses.append((ax, ay, yaw))
        first = len(poses) - 1
        poses.extend((ax + (bx - ax) * k / n, ay + (by - ay) * k / n, yaw) for k in range(1, n))
        poses.append((bx, by, yaw))  # exactly the location, so a route's poses can be found by its locations
        legs.append(Leg(first, len(poses) - 1, float(speed), source, target))
    return DenseRoute(tuple(poses), tuple(legs))


def joined_moves(moves: Sequence[Move], start: Point | None = None, goal: Point | None = None) -> list[Move]:
    """``moves`` with a first leg from the ``start`` pose and a last one to the ``goal`` pose (each at
    the speed of the leg it joins; none where the pose is the location): the route as driven from
    where the robot is to where it was sent (navigation/poses.py checked the joins are free).

    >>> [m[:2] for m in joined_moves([((0, 0), (1, 0), 0.7, "a", "b")], (0, 0.2), (1.1, 0))]
    [((0, 0.2), (0, 0)), ((0, 0), (1, 0)), ((1, 0), (1.1, 0))]
    """
    out = list(moves)
    if not out:
        return out
    first, last = out[0], out[-1]
    if start is not None and (float(start[0]), float(start[1])) != (float(first[0][0]), float(first[0][1])):
        out.insert(0, (start, first[0], first[2], "start pose", first[3]))
    if goal is not None and (float(goal[0]), float(goal[1])) != (float(last[1][0]), float(last[1][1])):
        out.append((last[1], goal, last[2], last[4], "goal pose"))
    return out


def yaw_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation by ``yaw`` about the z axis."""
    return 0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0)
