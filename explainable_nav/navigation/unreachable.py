""""Why can't you get there?" after a map change (issue 25): the fewest elements to restore.

When the goal has no plan on the map as it is now (``after``) but had one on an earlier map
(``before``, as ``explain-change`` takes them), the answer names the fewest map elements removed
since whose restoring reconnects the start and the goal, and the cheapest plan once they are
restored. An *element* is a location of ``before`` missing from ``after`` (no longer free space)
or a corridor of ``before`` missing from ``after`` whose two ends are still there (a corridor
that went because one of its ends went comes back with that location, so it is not counted
twice).

The search is exact: every set of restored elements that reconnects the goal contains a whole
path of the union graph, so the fewest elements is a shortest path of the union graph with
weight 1 per removed element and 0 otherwise (0-1 BFS; ties broken by the shortest length in
metres, so among the minimal sets the one nearest to a plain shortest route is named). For a
patrol every waypoint must be connected: a minimum Steiner tree over the same weights
(Dreyfus-Wagner, exact, exponential only in the number of distinct waypoints).

>>> from explainable_nav.navigation.map import Corridor, Location, NavMap
>>> locs = [Location("a", 0, 0), Location("b", 5, 0), Location("c", 10, 0), Location("d", 5, 5)]
>>> before = NavMap.build(locs, [Corridor("a", "b", 5.0), Corridor("b", "c", 5.0), Corridor("a", "d", 7.0),
...                               Corridor("d", "c", 7.0)])
>>> after = NavMap.build(locs[:2] + locs[2:3], [Corridor("a", "b", 5.0)])
>>> [(e.kind, e.name) for e in change_blockers(before, after, ("a", "c")).elements]
[('corridor', 'b-c')]
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass
from typing import Sequence

import networkx as nx

from explainable_nav.errors import InputError
from explainable_nav.navigation.map import Corridor, Location, NavMap, suggest


class UnreachableError(InputError):
    """A why-unreachable question that names something neither map has."""


@dataclass(frozen=True)
class Element:
    """One blocking map element: ``kind`` ``location`` / ``corridor`` / ``cell``; ``name`` as the
    user reads it (a location id, a corridor ``a-b``, a cell's map-frame position ``(x, y)``);
    ``ends`` a corridor's two location ids, ``cell`` a grid cell's (row, col)."""

    kind: str
    name: str
    ends: tuple[str, ...] = ()
    cell: tuple[int, int] | None = None


@dataclass(frozen=True)
class Blockers:
    """The fewest elements to change (``elements``, empty when the targets already connect),
    and ``connected``: whether the targets connect once they are changed at all (False: even
    restoring every element leaves them apart); ``exact``: whether they are proven the fewest."""

    elements: tuple[Element, ...]
    connected: bool
    exact: bool = True  # proven the fewest (False: a grid search that gave up proving it; it still suffices)


def _union(before: NavMap, after: NavMap) -> tuple[nx.Graph, dict[str, int], dict[tuple[str, str], int]]:
    """The union graph, with per location and per corridor weight 1 when restoring it counts."""
    g = nx.Graph()
    g.add_nodes_from(before.graph.nodes)
    g.add_nodes_from(after.graph.nodes)
    g.add_edges_from((a, b, d) for a, b, d in before.graph.edges(data=True))
    g.add_edges_from((a, b, d) for a, b, d in after.graph.edges(data=True))
    node_w = {v: int(v not in after.graph) for v in g.nodes}
    edge_w = {}
    for a, b in g.edges:
        gone = not after.graph.has_edge(a, b)
        edge_w[(a, b)] = edge_w[(b, a)] = int(gone and a in after.graph and b in after.graph)
    return g, node_w, edge_w


def _length(g: nx.Graph, a: str, b: str) -> float:
    return float(g.edges[a, b]["corridor"].length)


def _dijkstra(g: nx.Graph, node_w: dict, edge_w: dict, source: str) -> tuple[dict, dict]:
    """Lexicographic (elements, metres) shortest paths from ``source``; the source's own weight counts."""
    dist = {source: (node_w[source], 0.0)}
    prev: dict[str, str | None] = {source: None}
    heap = [(node_w[source], 0.0, source)]
    while heap:
        k, m, v = heapq.heappop(heap)
        if (k, m) > dist[v]:
            continue
        for u in g.neighbors(v):
            cand = (k + edge_w[(v, u)] + node_w[u], m + _length(g, v, u))
            if u not in dist or cand < dist[u]:
                dist[u] = cand
                prev[u] = v
                heapq.heappush(heap, (cand[0], cand[1], u))
    return dist, prev


def _elements_of(before: NavMap, nodes: Sequence[str], edges: Sequence[tuple[str, str]],
                 node_w: dict, edge_w: dict) -> tuple[Element, ...]:
    out: list[Element] = []
    seen = set()
    for v in nodes:
        if node_w[v] and v not in seen:
            seen.add(v)
            out.append(Element("location", v))
    for a, b in edges:
        if edge_w[(a, b)] and frozenset((a, b)) not in seen:
            seen.add(frozenset((a, b)))
            out.append(Element("corridor", f"{a}-{b}", (a, b)))
    return tuple(out)


def change_blockers(before: NavMap, after: NavMap, targets: Sequence[str]) -> Blockers:
    """The fewest elements of ``before`` missing from ``after`` whose restoring connects every
    location of ``targets`` (start and goal; a patrol's waypoints), in route order."""
    targets = list(dict.fromkeys(targets))
    for t in targets:
        if t not in before.graph and t not in after.graph:
            raise UnreachableError(f"mission: location '{t}' is on neither map{suggest(t, before.ids)}; "
                                   "name a location of the map")
    g, node_w, edge_w = _union(before, after)
    if len(targets) <= 2:
        dist, prev = _dijkstra(g, node_w, edge_w, targets[0])
        if targets[-1] not in dist:
            return Blockers((), False)
        path = [targets[-1]]
        while prev[path[-1]] is not None:
            path.append(prev[path[-1]])
        path.reverse()
        return Blockers(_elements_of(before, path, list(zip(path, path[1:])), node_w, edge_w), True)
    return _steiner(before, g, node_w, edge_w, targets)


def _steiner(before: NavMap, g: nx.Graph, node_w: dict, edge_w: dict, targets: list[str]) -> Blockers:
    """Dreyfus-Wagner over the node- and edge-weighted union graph: ``best[S][v]`` is the fewest
    elements of a tree joining the targets in ``S`` and ``v`` (``v``'s own weight included once)."""
    if not all(nx.has_path(g, targets[0], t) for t in targets[1:]):
        return Blockers((), False)
    k = len(targets)
    full = (1 << k) - 1
    inf = (float("inf"), float("inf"))
    best: dict[int, dict[str, tuple]] = {}
    how: dict[tuple[int, str], tuple] = {}
    for i, t in enumerate(targets):
        best[1 << i] = {t: (node_w[t], 0.0)}
        how[(1 << i, t)] = ("leaf",)
    for mask in sorted(range(1, full + 1), key=lambda m: bin(m).count("1")):
        if bin(mask).count("1") > 1:
            cur: dict[str, tuple] = {}
            sub = (mask - 1) & mask
            while sub:
                rest = mask ^ sub
                if sub < rest:  # each split once
                    for v, (k1, m1) in best[sub].items():
                        k2, m2 = best[rest].get(v, inf)
                        cand = (k1 + k2 - node_w[v], m1 + m2)
                        if cand < cur.get(v, inf):
                            cur[v] = cand
                            how[(mask, v)] = ("split", sub, rest)
                sub = (sub - 1) & mask
            best[mask] = cur
        # grow: shortest paths from the current trees (multi-source Dijkstra)
        cur = best[mask]
        heap = [(c[0], c[1], v) for v, c in cur.items()]
        heapq.heapify(heap)
        while heap:
            kk, mm, v = heapq.heappop(heap)
            if (kk, mm) > cur[v]:
                continue
            for u in g.neighbors(v):
                cand = (kk + edge_w[(v, u)] + node_w[u], mm + _length(g, v, u))
                if cand < cur.get(u, inf):
                    cur[u] = cand
                    how[(mask, u)] = ("edge", v)
                    heapq.heappush(heap, (cand[0], cand[1], u))
    root = targets[0]
    nodes: list[str] = []
    edges: list[tuple[str, str]] = []
    stack = [(full, root)]
    while stack:
        mask, v = stack.pop()
        nodes.append(v)
        step = how[(mask, v)]
        if step[0] == "edge":
            edges.append((step[1], v))
            stack.append((mask, step[1]))
        elif step[0] == "split":
            stack.append((step[1], v))
            stack.append((step[2], v))
    return Blockers(_elements_of(before, nodes, edges, node_w, edge_w), True)


def restored(before: NavMap, after: NavMap, elements: Sequence[Element]) -> NavMap:
    """``after`` with ``elements`` put back as they were in ``before`` (a restored location with
    its corridors of ``before`` to locations that are there)."""
    locs = {v: after.location(v) for v in after.ids}
    for e in elements:
        if e.kind == "location":
            locs[e.name] = before.location(e.name)
    cors = {frozenset((c.a, c.b)): c for c in after.corridors}
    for e in elements:
        if e.kind == "corridor":
            a, b = e.ends
            cors[frozenset((a, b))] = before.corridor(a, b)
        elif e.kind == "location":
            for u in before.neighbours(e.name):
                if u in locs and frozenset((e.name, u)) not in cors:
                    cors[frozenset((e.name, u))] = before.corridor(e.name, u)
    return NavMap.build([Location(l.id, l.x, l.y, l.area) for l in locs.values()],
                        [Corridor(c.a, c.b, c.length, c.density) for c in cors.values()], name=after.name)

