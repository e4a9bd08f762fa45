"""Exact clearance of straight segments on a grid: does a disc of radius ``r`` swept along a segment
stay on free cells?

A cell is the square it covers (``res`` wide), not its centre: with ``r > 0`` a segment is blocked
when the Euclidean distance from it to the closed square of any blocked cell is at most ``r``. With
``r = 0`` (a point robot) it is blocked when it passes through a blocked cell taken half-open, as
``floor`` assigns points to cells: a point on an edge or a corner is in the cell above / right of
it, so a segment along a wall's edge is free while one through the corner where two blocked cells
of a diagonal wall meet is not. The test is exact, not sampled:
for each segment, every blocked cell whose square could be within ``r`` (the segment's bounding
box grown by ``r``) is measured, after a summed-area table has cleared at once the segments whose
grown box holds no blocked cell at all.

>>> import numpy as np
>>> blocked = np.zeros((4, 4), dtype=bool); blocked[1, 2] = True
>>> segments_clear(blocked, 1.0, 0.0, 0.0, np.array([0.5, 0.5, 2.0]), np.array([0.5, 3.5, 0.0]),
...                np.array([3.5, 3.5, 2.0]), np.array([0.5, 3.5, 4.0]), radius=0.0).tolist()
[True, True, False]
>>> segments_clear(blocked, 1.0, 0.0, 0.0, np.array([0.5]), np.array([0.5]), np.array([3.5]),
...                np.array([0.5]), radius=0.6).tolist()   # 0.5 m from the square at row 1
[False]
"""

from __future__ import annotations


import numpy as np

# A hit is a distance <= radius + TOUCH * res: a square met exactly at a corner or an edge counts
# although rounding puts the distance a hair above zero -- and a float32 resolution (0.05 ->
# 0.0500000007) moves a cell edge 1.8e-5 cells at 60 m from the origin: 1e-4 cells covers 300 m
# at 5 cm (5 micrometres), and the lattice snaps points to cells by the same amount.
TOUCH = 1e-4
# A point robot's cells are half-open, their edges moved down by TOUCH cells in x and by TOUCH_Y in
# y: the golden ratio between them keeps every lattice segment (its slope a small fraction) off the
# moved corners, where a segment through a true corner would otherwise be decided by rounding.
TOUCH_Y = TOUCH * 1.6180339887
# Cells measured per block of segments: bounds the temporaries to some tens of MB.
BLOCK_CELLS = 2_000_000


def segment_box_distance(px: np.ndarray, py: np.ndarray, qx: np.ndarray, qy: np.ndarray, x0: np.ndarray,
                         y0: np.ndarray, x1: np.ndarray, y1: np.ndarray) -> np.ndarray:
    """Euclidean distance from segments P-Q to axis-aligned boxes [x0, x1] x [y0, y1] (broadcast):
    0 when they meet (Liang-Barsky clip), else the least of the endpoints' distances to the box and
    the corners' distances to the segment (two disjoint convex sets are nearest at a vertex)."""
    dx, dy = qx - px, qy - py
    with np.errstate(divide="ignore", invalid="ignore"):
        lo, hi = np.zeros(np.broadcast(px, x0).shape), np.ones(np.broadcast(px, x0).shape)
        for d, p, a, b in ((dx, px, x0, x1), (dy, py, y0, y1)):
            t1, t2 = (a - p) / d, (b - p) / d
            flat = d == 0
            inside = (p >= a) & (p <= b)
            lo = np.where(flat, np.where(inside, lo, 2.0), np.maximum(lo, np.minimum(t1, t2)))
            hi = np.where(flat, hi, np.minimum(hi, np.maximum(t1, t2)))
    meet = lo <= hi

    def point_box(x, y):
        return np.hypot(np.maximum(np.maximum(x0 - x, x - x1), 0.0), np.maximum(np.maximum(y0 - y, y - y1), 0.0))

    best = np.minimum(point_box(px, py), point_box(qx, qy))
    ll = dx * dx + dy * dy
    for cx, cy in ((x0, y0), (x0, y1), (x1, y0), (x1, y1)):
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(ll > 0, ((cx - px) * dx + (cy - py) * dy) / np.where(ll > 0, ll, 1.0), 0.0)
        t = np.clip(t, 0.0, 1.0)
        best = np.minimum(best, np.hypot(px + t * dx - cx, py + t * dy - cy))
    return np.where(meet, 0.0, best)


def summed_area(blocked: np.ndarray) -> np.ndarray:
    """The summed-area table of a blocked-cell grid, for :func:`segments_clearance`'s ``sat``: build
    it once per grid when checking segments in several calls."""
    sat = np.zeros((blocked.shape[0] + 1, blocked.shape[1] + 1), dtype=np.int32)
    np.cumsum(blocked, axis=0, dtype=np.int32, out=sat[1:, 1:])
    np.cumsum(sat[1:, 1:], axis=1, out=sat[1:, 1:])
    return sat


def segment_meets_cell(px: np.ndarray, py: np.ndarray, qx: np.ndarray, qy: np.ndarray, x0: np.ndarray,
                       y0: np.ndarray, res: float) -> np.ndarray:
    """Whether segments P-Q hold a point of the half-open cells [x0, x0 + res) x [y0, y0 + res)
    (broadcast), the edges moved down by TOUCH (x) and TOUCH_Y (y) cells as the lattice snaps
    points: a point on the edge between two cells is in the upper one, as ``floor`` puts it."""
    lo_v = np.zeros(np.broadcast(px, x0).shape)
    hi_v = np.ones(lo_v.shape)
    lo_open = np.zeros(lo_v.shape, dtype=bool)
    hi_open = np.zeros(lo_v.shape, dtype=bool)
    empty = np.zeros(lo_v.shape, dtype=bool)
    for p, q, a, e in ((px, qx, x0, TOUCH * res), (py, qy, y0, TOUCH_Y * res)):
        d = q - p
        a0, a1 = a - e, a + res - e  # closed below, open above
        flat = d == 0
        empty |= flat & ~((p >= a0) & (p < a1))
        with np.errstate(divide="ignore", invalid="ignore"):
            t0, t1 = (a0 - p) / d, (a1 - p) / d
        up = d > 0  # t0 closed lower bound, t1 open upper; moving down: t1 open lower, t0 closed upper
        for lv, lopen, active in ((np.where(up, t0, t1), ~up, ~flat),):
            more = active & (lv > lo_v)
            same = active & (lv == lo_v)
            lo_open = np.where(more, lopen, lo_open | (same & lopen))
            lo_v = np.where(more, lv, lo_v)
        for hv, hopen, active in ((np.where(up, t1, t0), up, ~flat),):
            less = active & (hv < hi_v)
            same = active & (hv == hi_v)
            hi_open = np.where(less, hopen, hi_open | (same & hopen))
            hi_v = np.where(less, hv, hi_v)
    return ~empty & ((lo_v < hi_v) | ((lo_v == hi_v) & ~lo_open & ~hi_open))


def segments_clear(blocked: np.ndarray, res: float, origin_x: float, origin_y: float, px: np.ndarray,
                   py: np.ndarray, qx: np.ndarray, qy: np.ndarray, radius: float = 0.0,
                   sat: np.ndarray | None = None) -> np.ndarray:
    """Per segment P-Q (map frame, metres): True when no blocked cell's square is within ``radius``
    of it, and the grid's outer edge is not nearer than ``radius`` (nothing is known beyond it)."""
    if radius <= 0:  # a point robot: no cell the segment passes holds an obstacle (cells half-open)
        return segments_clearance(blocked, res, origin_x, origin_y, px, py, qx, qy, 0.0, sat, point=True) > 0
    return segments_clearance(blocked, res, origin_x, origin_y, px, py, qx, qy, radius, sat) > radius + TOUCH * res


def segments_clearance(blocked: np.ndarray, res: float, origin_x: float, origin_y: float, px: np.ndarray,
                       py: np.ndarray, qx: np.ndarray, qy: np.ndarray, reach: float,
                       sat: np.ndarray | None = None, point: bool = False) -> np.ndarray:
    """Per segment, the distance to the nearest blocked square or to the grid's outer edge (nothing
    is known beyond it), exact up to ``reach`` metres (``inf`` stands for "more than ``reach``");
    a segment leaving the grid has clearance 0. Unlike a blocked square, the edge only counts
    when it is nearer than the radius: with ``radius`` 0 a point on the edge is clear."""
    px, py, qx, qy = (np.asarray(v, dtype=np.float64).ravel() for v in (px, py, qx, qy))
    n = px.size
    out = np.full(n, np.inf)
    if n == 0:
        return out
    h, w = blocked.shape
    edge = np.minimum.reduce([np.minimum(px, qx) - origin_x, origin_x + w * res - np.maximum(px, qx),
                              np.minimum(py, qy) - origin_y, origin_y + h * res - np.maximum(py, qy)])
    # strictly nearer than reach (see above); just inside an edge at reach 0 stays clear
    near_edge = edge < reach - TOUCH * res
    out[near_edge] = np.maximum(edge[near_edge], 0.0)
    if sat is None:
        sat = summed_area(blocked)

    def cell(v, o, size):
        return np.clip(np.floor((v - o) / res).astype(np.int64) , -1, size)

    c_lo = np.maximum(cell(np.minimum(px, qx) - reach, origin_x, w) - 1, 0)
    c_hi = np.minimum(cell(np.maximum(px, qx) + reach, origin_x, w) + 1, w - 1)
    r_lo = np.maximum(cell(np.minimum(py, qy) - reach, origin_y, h) - 1, 0)
    r_hi = np.minimum(cell(np.maximum(py, qy) + reach, origin_y, h) + 1, h - 1)
    empty = (c_lo > c_hi) | (r_lo > r_hi)
    c_hi, r_hi = np.maximum(c_hi, c_lo), np.maximum(r_hi, r_lo)
    count = sat[r_hi + 1, c_hi + 1] - sat[r_lo, c_hi + 1] - sat[r_hi + 1, c_lo] + sat[r_lo, c_lo]
    todo = np.nonzero((count > 0) & ~empty)[0]
    if todo.size == 0:
        return out
    nr, nc = r_hi - r_lo + 1, c_hi - c_lo + 1
    # segments of the same window shape are measured together (a lattice has a few shapes)
    shapes = nr[todo] * (w + 1) + nc[todo]
    for key in np.unique(shapes):
        group = todo[shapes == key]
        wr, wc = int(nr[group[0]]), int(nc[group[0]])
        dr, dc = np.arange(wr), np.arange(wc)
        step = max(1, BLOCK_CELLS // (wr * wc))
        for s in range(0, group.size, step):
            g = group[s:s + step]
            rows = r_lo[g][:, None, None] + dr[None, :, None]
            cols = c_lo[g][:, None, None] + dc[None, None, :]
            k, i, j = np.nonzero(blocked[rows, cols])
            if k.size == 0:
                continue
            rr, cc = rows[k, i, 0], cols[k, 0, j]
            x0, y0 = origin_x + cc * res, origin_y + rr * res
            if point:  # 0 where the segment passes the half-open cell, else "more than 0"
                d = np.where(segment_meets_cell(px[g][k], py[g][k], qx[g][k], qy[g][k], x0, y0, res), 0.0, np.inf)
            else:
                d = segment_box_distance(px[g][k], py[g][k], qx[g][k], qy[g][k], x0, y0, x0 + res, y0 + res)
            best = np.full(g.size, np.inf)
            np.minimum.at(best, k, d)
            best = np.where(best <= reach + TOUCH * res, best, np.inf)
            out[g] = np.minimum(out[g], best)
    return out
