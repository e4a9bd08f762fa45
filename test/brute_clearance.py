"""An independent, brute-force check of the robot's swept disc on a grid: for one segment, every
non-free cell's square is measured by the minimum of the point-to-square distance over a
candidate set of segment parameters (its ends, where it crosses the square's edge lines, where it
passes nearest each corner) -- not the clip-and-vertex formula navigation/clearance.py uses; a
point robot's cells are those ``floor`` gives the points between and at its edge crossings."""

from __future__ import annotations

import math

import numpy as np

TOUCH, TOUCH_Y = 1e-4, 1e-4 * 1.6180339887  # in cells, as the design: a square met exactly (distance 0 up to rounding) counts


def point_square(x: float, y: float, x0: float, y0: float, res: float) -> float:
    dx = max(x0 - x, 0.0, x - (x0 + res))
    dy = max(y0 - y, 0.0, y - (y0 + res))
    return math.hypot(dx, dy)


def segment_square(p: tuple[float, float], q: tuple[float, float], x0: float, y0: float, res: float) -> float:
    (px, py), (qx, qy) = p, q
    dx, dy = qx - px, qy - py
    ts = {0.0, 1.0}
    for edge in (x0, x0 + res):
        if dx:
            ts.add((edge - px) / dx)
    for edge in (y0, y0 + res):
        if dy:
            ts.add((edge - py) / dy)
    ll = dx * dx + dy * dy
    if ll:
        for cx in (x0, x0 + res):
            for cy in (y0, y0 + res):
                ts.add(((cx - px) * dx + (cy - py) * dy) / ll)
    return min(point_square(px + t * dx, py + t * dy, x0, y0, res) for t in ts if 0.0 <= t <= 1.0)


def cells_passed(res: float, ox: float, oy: float, p: tuple[float, float], q: tuple[float, float]) -> set:
    """The (row, col) cells a point moving from p to q is in, a point put in a cell by ``floor`` (an
    edge or corner point is in the cell above / right of it; edges moved by TOUCH cells as the
    design's): the cell of every point where it crosses a cell edge, of each midpoint between two
    crossings, and of both ends."""
    ts = {0.0, 1.0}
    for axis, o, e in ((0, ox, TOUCH * res), (1, oy, TOUCH_Y * res)):
        d = q[axis] - p[axis]
        if d:
            lo, hi = sorted((p[axis], q[axis]))
            k0, k1 = math.floor((lo - o + e) / res), math.floor((hi - o + e) / res)
            for k in range(k0, k1 + 2):
                t = (o + k * res - e - p[axis]) / d
                if 0.0 <= t <= 1.0:
                    ts.add(t)
    ts = sorted(ts)
    ts += [(a + b) / 2 for a, b in zip(ts, ts[1:])]
    out = set()
    for t in ts:
        x, y = p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])
        out.add((math.floor((y - oy) / res + TOUCH_Y), math.floor((x - ox) / res + TOUCH)))
    return out


def fits(free: np.ndarray, res: float, ox: float, oy: float, p: tuple[float, float], q: tuple[float, float],
         radius: float) -> bool:
    """Whether the disc of ``radius`` swept from p to q stays on free cells and inside the grid; a
    point robot (radius 0): every cell it passes is free."""
    h, w = free.shape
    if radius <= 0:
        return all(0 <= r < h and 0 <= c < w and free[r, c] for r, c in cells_passed(res, ox, oy, p, q))
    for x, y in (p, q):
        edge = min(x - ox, ox + w * res - x, y - oy, oy + h * res - y)
        if edge < radius - TOUCH * res:
            return False
    lo_c = max(int(math.floor((min(p[0], q[0]) - radius - ox) / res)) - 1, 0)
    hi_c = min(int(math.floor((max(p[0], q[0]) + radius - ox) / res)) + 1, w - 1)
    lo_r = max(int(math.floor((min(p[1], q[1]) - radius - oy) / res)) - 1, 0)
    hi_r = min(int(math.floor((max(p[1], q[1]) + radius - oy) / res)) + 1, h - 1)
    if lo_r > hi_r or lo_c > hi_c:
        return True
    rows, cols = np.nonzero(~free[lo_r:hi_r + 1, lo_c:hi_c + 1])
    rows, cols = rows + lo_r, cols + lo_c
    # only squares whose centre is within radius + half a diagonal can be within radius: the rest skip
    cx, cy = ox + (cols + 0.5) * res, oy + (rows + 0.5) * res
    dx, dy = q[0] - p[0], q[1] - p[1]
    ll = dx * dx + dy * dy
    t = np.clip(((cx - p[0]) * dx + (cy - p[1]) * dy) / ll, 0.0, 1.0) if ll else np.zeros(cx.shape)
    near = np.hypot(p[0] + t * dx - cx, p[1] + t * dy - cy) <= radius + res * 0.7072 + TOUCH * res
    for r, c in zip(rows[near], cols[near]):
        if segment_square(p, q, ox + c * res, oy + r * res, res) <= radius + TOUCH * res:
            return False
    return True


def clearance(free: np.ndarray, res: float, ox: float, oy: float, p: tuple[float, float],
              q: tuple[float, float]) -> float:
    """The distance from segment p-q to the nearest non-free square (every one is measured)."""
    rows, cols = np.nonzero(~free)
    return min((segment_square(p, q, ox + c * res, oy + r * res, res) for r, c in zip(rows, cols)), default=math.inf)
