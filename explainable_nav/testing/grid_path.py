"""An independent shortest collision-free path on a grid, to measure routes against: an 8-connected
Dijkstra (scipy.sparse.csgraph) over the cell centres of the grid inflated by the robot's radius,
then shortened by line of sight (string pulling: from each kept point, jump to the farthest later
point of the path the straight segment to which stays on inflated-free cells, sampled every
1/8 cell). Nothing here is shared with navigation/roadmap.py or navigation/clearance.py."""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp
from scipy.ndimage import binary_dilation
from scipy.sparse.csgraph import dijkstra


def inflated_free(free: np.ndarray, res: float, radius: float) -> np.ndarray:
    """Cells whose centre is farther than ``radius`` from every non-free cell's square (and from
    the grid's edge)."""
    k = int(math.ceil(radius / res)) + 1
    d = np.arange(-k, k + 1)
    dx = np.maximum(np.abs(d)[None, :] - 0.5, 0.0)
    dy = np.maximum(np.abs(d)[:, None] - 0.5, 0.0)
    disc = (dx ** 2 + dy ** 2) * res * res <= radius * radius + 1e-12
    padded = np.pad(~free, k, constant_values=False)
    hit = binary_dilation(padded, structure=disc)[k:-k, k:-k] if radius > 0 else ~free
    out = free & ~hit
    h, w = free.shape
    rows, cols = np.mgrid[0:h, 0:w]
    edge = np.minimum.reduce([cols + 0.5, w - cols - 0.5, rows + 0.5, h - rows - 0.5]) * res
    return out & (edge >= radius)


def shortest_length(free: np.ndarray, res: float, ox: float, oy: float, start: tuple[float, float],
                    goal: tuple[float, float], radius: float) -> float:
    """Metres of the shortest collision-free path from start to goal (map frame): start and goal
    joined straight to their cells' centres (or a neighbour's, see ``entry``); inf when there is none."""
    ok = inflated_free(free, res, radius)
    h, w = ok.shape
    idx = np.arange(h * w).reshape(h, w)
    rows, cols, vals = [], [], []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        a = ok[max(0, -dr):h - max(0, dr), max(0, -dc):w - max(0, dc)]
        b = ok[max(0, dr):h - max(0, -dr) or None, max(0, dc):w - max(0, -dc) or None]
        both = a & b
        ia = idx[max(0, -dr):h - max(0, dr), max(0, -dc):w - max(0, dc)][both]
        ib = idx[max(0, dr):h - max(0, -dr) or None, max(0, dc):w - max(0, -dc) or None][both]
        rows.append(ia)
        cols.append(ib)
        vals.append(np.full(ia.size, res * math.hypot(dr, dc)))
    g = sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(h * w, h * w))

    def cell(p):
        c, r = int((p[0] - ox) // res), int((p[1] - oy) // res)
        return r, c

    def entry(p):
        """The point's own cell when its centre is inflated-free, else the nearest of its 8 neighbours
        that is: a point on a cell's edge or corner (a lattice point) may fit while the centre of
        the cell ``floor`` gives it is nearer than the radius to an obstacle."""
        r0, c0 = cell(p)
        near = [(math.hypot(ox + (c + 0.5) * res - p[0], oy + (r + 0.5) * res - p[1]), r, c)
                for r in range(r0 - 1, r0 + 2) for c in range(c0 - 1, c0 + 2)
                if 0 <= r < h and 0 <= c < w and ok[r, c]]
        return min(near)[1:] if near else None

    ends = entry(start), entry(goal)
    if None in ends:
        return math.inf
    (rs, cs), (rg, cg) = ends
    dist, pred = dijkstra(g.tocsr(), directed=False, indices=idx[rs, cs], return_predecessors=True)
    if not math.isfinite(dist[idx[rg, cg]]):
        return math.inf
    path = [idx[rg, cg]]
    while path[-1] != idx[rs, cs]:
        path.append(pred[path[-1]])
    pts = [start] + [(ox + (n % w + 0.5) * res, oy + (n // w + 0.5) * res) for n in reversed(path)] + [goal]

    def visible(p, q):
        n = max(int(math.ceil(math.hypot(q[0] - p[0], q[1] - p[1]) / (res / 8))), 1)
        t = np.linspace(0.0, 1.0, n + 1)
        c = ((p[0] + t * (q[0] - p[0]) - ox) // res).astype(int)
        r = ((p[1] + t * (q[1] - p[1]) - oy) // res).astype(int)
        inside = (r >= 0) & (r < h) & (c >= 0) & (c < w)
        return bool(inside.all() and ok[r, c].all())

    length, i = 0.0, 0
    while i < len(pts) - 1:
        j = len(pts) - 1
        while j > i + 1 and not visible(pts[i], pts[j]):
            j -= 1
        length += math.hypot(pts[j][0] - pts[i][0], pts[j][1] - pts[i][1])
        i = j
    return length
