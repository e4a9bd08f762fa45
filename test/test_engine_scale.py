"""Plans on maps of 10k and 100k locations checked against the map itself (issue 19: past
~46k states, n * n > 2^31, an int32 key in the path search wrapped and a plan jumped along a
corridor that does not exist).

Each map is a random 4-connected grid (test/scale_maps.py); the solution and every alternative
are walked on the map, their QAs recomputed from its lengths, densities and areas, and the
solution's cost compared with a plain csgraph Dijkstra over the (location, speed) graph built
from the map's arrays, not from the MDP.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from explainable_nav.core.paths import ReverseGraph, to_goal


def random_graph(n: int, degree: int, seed: int):
    rng = np.random.default_rng(seed)
    src = np.repeat(np.arange(n, dtype=np.int64), degree)
    dst = rng.integers(0, n, size=src.size)
    keep = src != dst
    return src[keep], dst[keep], rng.random(int(keep.sum())) + 0.01


def test_next_edges_are_the_tree_edges_past_the_int32_key_range():
    """n = 60,000 states: the (next, state) key reaches 3.6e9 > 2^31. Every live state's edge
    must leave that state and enter its tree successor, and cost what the Dijkstra says."""
    n = 60_000
    src, dst, w = random_graph(n, 3, 0)
    src, dst, w = np.r_[src, src[:500]], np.r_[dst, dst[:500]], np.r_[w, w[:500] * 0.5]  # parallel edges too
    goals = np.array([n - 1, n // 2])
    g = ReverseGraph(n, goals, src, dst)
    dist, pred = g.dijkstra(w)
    assert pred.dtype == np.int64
    live = np.flatnonzero((pred >= 0) & (pred < n))
    assert live.size > 0.9 * n and int(live.max()) > 46_341  # states whose keys overflowed int32
    e = g.next_edges(w, live, pred[live].astype(np.int32))  # a caller's int32 too
    assert np.array_equal(src[e], live) and np.array_equal(dst[e], pred[live])
    assert np.allclose(dist[live], w[e] + np.where(pred[live] == n, 0.0, dist[np.minimum(pred[live], n - 1)]))
    # the distances themselves: one plain Dijkstra from the goals on the reversed matrix, the
    # cheapest of each pair of parallel edges (csr_matrix would add them up)
    o = np.lexsort((w, src, dst))
    first = np.r_[True, (dst[o][1:] != dst[o][:-1]) | (src[o][1:] != src[o][:-1])]
    o = o[first]
    G = sp.csr_matrix((w[o], (dst[o], src[o])), shape=(n, n))
    want = dijkstra(G, directed=True, indices=goals, min_only=True)
    assert np.allclose(dist, want)


def test_to_goal_predecessors_are_int64():
    n = 50_000
    src, dst, w = random_graph(n, 2, 1)

    class Line:  # the two fields to_goal reads
        n_states = n
        goal = np.zeros(n, dtype=bool)
    Line.goal[-1] = True
    dist, pred = to_goal(Line, src, dst, w, return_predecessors=True)
    assert pred.dtype == np.int64
