"""A made-up office floor as map_server would publish it, with its masks and a regions file.

``floor(scale)``: an occupancy grid of an 85 m x 50 m floor at 0.05 m per cell (1,700 x 1,000 cells
at ``scale=1``): a main corridor from west to east across the middle, four rooms north of it and
four south, each with a door onto the corridor and one into its neighbour; the area mask makes
the north rooms offices (semi-private) and "lab 3" private; the density mask makes the corridor's
middle stretch dense with obstacles (boxes by the loading dock). ``REGIONS_YAML`` names the same
places as polygons in the map frame. Used by the picture and route-word tests and bench_render.
"""

from __future__ import annotations

import numpy as np

from explainable_nav.navigation.roadmap import Grid

WIDTH_M, HEIGHT_M, RES = 85.0, 50.0, 0.05
CORRIDOR = (22.0, 28.0)  # y band of the main corridor
ROOM_XS = (0.0, 21.0, 42.0, 63.0, 85.0)  # room walls along x
DENSE_X = (30.0, 55.0)  # the corridor's dense stretch
NORTH = ("office 1", "office 2", "lab 3", "office 4")
SOUTH = ("store room", "kitchen", "loading dock", "workshop")


def room_of(x: float, y: float) -> str | None:
    """Which room or corridor of the floor (x, y) is in, by its layout, independent of the regions'
    polygon code (the tests' reference); None on a wall."""
    lo, hi = CORRIDOR
    if lo < y < hi:
        return "west corridor" if x < 30 else "middle corridor" if x < 55 else "east corridor"
    names = NORTH if y >= hi else SOUTH
    for name, x0, x1 in zip(names, ROOM_XS, ROOM_XS[1:]):
        if x0 <= x < x1:
            return name
    return None


def floor(scale: float = 1.0) -> tuple[Grid, Grid, Grid]:
    """(occupancy grid, area mask, density mask); ``scale`` shrinks the cell count (res / scale)."""
    res = RES / scale
    w, h = int(round(WIDTH_M / res)), int(round(HEIGHT_M / res))
    xs = (np.arange(w) + 0.5) * res
    ys = (np.arange(h) + 0.5) * res
    X, Y = np.meshgrid(xs, ys)
    occ = np.zeros((h, w), np.int8)
    t = 0.2  # wall thickness, metres

    def wall(mask):
        occ[mask] = 100

    wall((X < t) | (X > WIDTH_M - t) | (Y < t) | (Y > HEIGHT_M - t))
    lo, hi = CORRIDOR
    wall((abs(Y - lo) < t / 2) | (abs(Y - hi) < t / 2))
    for x in ROOM_XS[1:-1]:
        wall((abs(X - x) < t / 2) & ((Y < lo) | (Y > hi)))
    for x0, x1 in zip(ROOM_XS[:-1], ROOM_XS[1:]):
        mid = (x0 + x1) / 2
        door = abs(X - mid) < 1.0
        occ[door & (abs(Y - lo) < t)] = 0
        occ[door & (abs(Y - hi) < t)] = 0
    for x in ROOM_XS[1:-1]:  # doors between neighbouring rooms, near the outer wall
        side = abs(X - x) < t
        occ[side & (abs(Y - 6.0) < 1.0)] = 0
        occ[side & (abs(Y - 44.0) < 1.0)] = 0
    occ[(X > 40) & (X < 41) & (Y > 8) & (Y < 14)] = 100  # a pillar in the kitchen
    area = np.zeros((h, w), np.int8)
    area[Y > hi] = 50  # the north offices
    lab = (Y > hi) & (X > ROOM_XS[2]) & (X < ROOM_XS[3])
    area[lab] = 100
    dens = np.zeros((h, w), np.int8)
    dens[(Y > lo) & (Y < hi) & (X > DENSE_X[0]) & (X < DENSE_X[1])] = 100
    return Grid(occ, res), Grid(area, res), Grid(dens, res)


def _box(x0: float, y0: float, x1: float, y1: float) -> str:
    return f"[[{x0:g}, {y0:g}], [{x1:g}, {y0:g}], [{x1:g}, {y1:g}], [{x0:g}, {y1:g}]]"


def regions_yaml() -> str:
    lo, hi = CORRIDOR
    lines = ["frame_id: map", "regions:"]
    lines.append(f"  - {{name: west corridor, polygon: {_box(0, lo, 30, hi)}}}")
    lines.append(f"  - {{name: middle corridor, polygon: {_box(30, lo, 55, hi)}}}")
    lines.append(f"  - {{name: east corridor, polygon: {_box(55, lo, WIDTH_M, hi)}}}")
    for names, (y0, y1) in ((NORTH, (hi, HEIGHT_M)), (SOUTH, (0, lo))):
        for name, x0, x1 in zip(names, ROOM_XS[:-1], ROOM_XS[1:]):
            lines.append(f"  - {{name: {name}, polygon: {_box(x0, y0, x1, y1)}}}")
    return "\n".join(lines) + "\n"
