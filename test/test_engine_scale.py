"""Plans on maps of 10k and 100k locations checked against the map itself (issue 19: past
~46k states, n * n > 2^31, an int32 key in the path search wrapped and a plan jumped along a
corridor that does not exist).

Each map is a random 4-connected grid (test/scale_maps.py); the solution and every alternative
are walked on the map, their QAs recomputed from its lengths, densities and areas, and the
solution's cost compared with a plain csgraph Dijkstra over the (location, speed) graph built
from the map's arrays, not from the MDP.
"""

from __future__ import annotations

from unittest import mock

import numpy as np
import scipy.sparse as sp
import yaml
from scipy.sparse.csgraph import dijkstra

from explainable_nav.core import paths
from explainable_nav.core.alternatives import find_alternatives
from explainable_nav.core.paths import ReverseGraph, to_goal
from explainable_nav.navigation.builder import build
from explainable_nav.navigation.formats import Mission, dump_yaml_map, load_map
from explainable_nav.navigation.map import NavMap
from explainable_nav.navigation.policy_io import plan_steps
from explainable_nav.navigation.profiles import Price, PriceProfile
from scale_maps import check_contrast, grid_map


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


# --- whole plans on random grid maps (test/scale_maps.py) ---------------------------------------

PROFILE = PriceProfile({"travel_time": Price(1), "collision": Price(10, 0.1), "intrusiveness": Price(11)})


def solve_grid(nav: NavMap):
    """(problem, contrast, which path-search steps ran) for the corner-to-corner mission."""
    ids = nav.arrays().ids
    problem = build(nav, Mission("goal", PROFILE, ids[0], ids[-1]))
    ran: list[str] = []

    def spy(name: str):
        inner = getattr(paths, name)

        def wrapper(*args, **kwargs):
            ran.append(name)
            return inner(*args, **kwargs)
        return mock.patch.object(paths, name, wrapper)

    with spy("_splices"), spy("_hull"), spy("_labels_one"):
        contrast = find_alternatives(problem.mdp, problem.settings())
    return problem, contrast, ran


def route(problem, plan) -> list[tuple]:
    return [tuple(s.values()) for s in plan_steps(problem.mdp, plan.policy, limit=10**6)]


def test_10k_locations_from_both_yaml_layouts(tmp_path):
    """100 x 100 locations, ~20k states: written in the compact layout and in the list layout,
    loaded, solved; both give the same plans, and every one checks out on the map."""
    nav = grid_map(100, seed=3)
    compact = tmp_path / "compact.yaml"
    compact.write_text(dump_yaml_map(nav))
    assert "locations: |" in compact.read_text()
    listed = tmp_path / "list.yaml"
    listed.write_text(yaml.dump({  # libyaml's emitter: the pure-Python one takes ~5 s here
        "name": nav.name,
        "locations": [{"id": v.id, "x": v.x, "y": v.y, "area": v.area.value} for v in nav.locations],
        "corridors": [{"from": c.a, "to": c.b, "length": c.length, "density": c.density.value} for c in nav.corridors]},
        Dumper=yaml.CSafeDumper, sort_keys=False))
    results = [solve_grid(load_map(p)) for p in (compact, listed)]
    for problem, contrast, ran in results:
        check_contrast(problem, contrast)
        assert [a.improves for a in contrast.alternatives] == ["travel_time", "intrusiveness"]
        assert {"_splices", "_hull", "_labels_one"} <= set(ran)  # the exact search's every step ran
    (p1, c1, _), (p2, c2, _) = results
    assert route(p1, c1.solution) == route(p2, c2.solution)
    assert [route(p1, a.plan) for a in c1.alternatives] == [route(p2, a.plan) for a in c2.alternatives]


def test_100k_locations():
    """316 x 316 locations, ~200k states: (n + 1)^2 > 2^35, far past where the int32 key wrapped
    (46k states); the solution, both alternatives and every step of the exact search at that size."""
    problem, contrast, ran = solve_grid(grid_map(316, seed=0))
    assert problem.mdp.n_states > 150_000
    checked = check_contrast(problem, contrast)
    assert [a.improves for a in contrast.alternatives] == ["travel_time", "intrusiveness"]
    assert {"_splices", "_hull", "_labels_one"} <= set(ran)
    assert checked["moves"] >= 2 * 315  # corner to corner: at least the Manhattan distance
