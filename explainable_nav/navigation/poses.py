"""A robot's pose and a goal pose joined to the roadmap: the route starts where the robot is and ends
where it was sent, not at the nearest lattice point.

A pose is joined to the nearest location that a straight segment from it reaches with the robot's
disc (radius + inflation) on free cells all along -- the same exact swept-disc test as a corridor
(:mod:`~explainable_nav.navigation.clearance`). A pose farther than the tolerance from every such
location is refused, saying why: the disc does not fit at the pose itself, or no location within
the tolerance is reached by a free segment. Without a grid (a hand-made map, a route graph with no
map) there is no free space to check and the pose joins its nearest location.

>>> import numpy as np
>>> from explainable_nav.navigation.roadmap import Grid, RoadmapParams, build_roadmap
>>> data = np.zeros((40, 40), dtype=np.int8); data[:, 20] = 100        # a wall at x = 1.0 .. 1.05 m
>>> grid = Grid(data, 0.05); params = RoadmapParams(spacing=0.5, refine=1, robot_radius=0.1)
>>> joiner = PoseJoiner(build_roadmap(grid, params), FreeSpace.of(grid, params))
>>> j = joiner.join(1.2, 0.62, 1.0, "goal_pose")   # (1, 0.5) is nearer but behind the wall
>>> j.location, round(j.distance, 3)
('(1.5, 0.5)', 0.323)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from explainable_nav.core.model import ModelError
from explainable_nav.navigation.clearance import segments_clear, summed_area
from explainable_nav.navigation.map import NavMap
from explainable_nav.navigation.roadmap import Grid, RoadmapParams


@dataclass(frozen=True, eq=False)
class FreeSpace:
    """Where the robot's disc may go: the grid's cells that are not free, and the clearance."""

    blocked: np.ndarray
    resolution: float
    origin_x: float
    origin_y: float
    clearance: float
    sat: np.ndarray

    @classmethod
    def of(cls, grid: Grid, params: RoadmapParams) -> "FreeSpace":
        blocked = ~((grid.data >= 0) & (grid.data < int(params.occupied_threshold)))
        return cls(blocked, grid.resolution, grid.origin_x, grid.origin_y, params.clearance, summed_area(blocked))

    def clear(self, px: np.ndarray, py: np.ndarray, qx: np.ndarray, qy: np.ndarray) -> np.ndarray:
        """Per segment P-Q: whether the disc swept along it stays on free cells."""
        return segments_clear(self.blocked, self.resolution, self.origin_x, self.origin_y, px, py, qx, qy,
                              self.clearance, self.sat)


@dataclass(frozen=True)
class Joined:
    """A pose, the location it is joined to, and the join's length (metres)."""

    x: float
    y: float
    location: str
    distance: float


def _metres(v: float) -> str:
    """Centimetres as usual; an absurd coordinate (1e308) in a few digits, not 309."""
    return f"{v:.2f}" if abs(v) < 1e9 else f"{v:.3g}"


class PoseJoiner:
    """Joins poses to one roadmap (see the module docstring)."""

    def __init__(self, navmap: NavMap, space: FreeSpace | None = None) -> None:
        self.navmap = navmap
        self.space = space
        self._ids = [loc.id for loc in navmap.locations]
        self._xy = np.array([(loc.x, loc.y) for loc in navmap.locations], dtype=float).reshape(-1, 2)

    def join(self, x: float, y: float, tolerance: float, name: str = "goal_pose") -> Joined:
        """The pose joined to the nearest location a free segment reaches, within ``tolerance`` metres;
        a :class:`ModelError` naming ``name`` and the fix when there is none."""
        if not (math.isfinite(x) and math.isfinite(y)):
            raise ModelError(f"{name}: position ({x}, {y}) is not finite; send a real position")
        with np.errstate(over="ignore"):  # a pose at 1e308 is inf metres away: refused below
            d = np.hypot(self._xy[:, 0] - x, self._xy[:, 1] - y)
        near = np.nonzero(d <= tolerance)[0]
        if near.size == 0:
            i = int(np.argmin(d))
            raise ModelError(f"{name}: ({_metres(x)}, {_metres(y)}) is {_metres(d[i])} m from the nearest location "
                             f"'{self._ids[i]}', more than snap_tolerance = {tolerance:g} m; send a pose on the "
                             "roadmap (inside the map's free space) or raise snap_tolerance")
        near = near[np.argsort(d[near], kind="stable")]
        if self.space is not None:
            s = self.space
            here = np.array([x]), np.array([y])
            if not s.clear(*here, *here)[0]:
                raise ModelError(f"{name}: ({_metres(x)}, {_metres(y)}) is not free space for the robot (its disc "
                                 f"of {s.clearance:g} m, radius + inflation, meets an occupied or unknown cell); "
                                 "send a pose in the map's free space")
            n = near.size
            ok = s.clear(np.full(n, x), np.full(n, y), self._xy[near, 0], self._xy[near, 1])
            if not ok.any():
                raise ModelError(f"{name}: ({_metres(x)}, {_metres(y)}) cannot be joined to the roadmap: no location "
                                 f"within snap_tolerance = {tolerance:g} m is reached by a straight segment the "
                                 f"robot's disc ({s.clearance:g} m) fits along; send a pose nearer the roadmap or "
                                 "raise snap_tolerance")
            near = near[ok]
        i = int(near[0])
        return Joined(float(x), float(y), self._ids[i], float(d[i]))
