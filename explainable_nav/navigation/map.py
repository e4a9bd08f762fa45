"""The navigation map: locations with an area kind, corridors with a length and an obstacle density.

A :class:`NavMap` wraps an undirected :class:`networkx.Graph` whose nodes are location
ids (node attribute ``location``: :class:`Location`) and whose edges are corridors
(edge attribute ``corridor``: :class:`Corridor`). Every check raises :class:`MapError`
(a :class:`~explainable_nav.errors.ModelError`, so the CLI prints it as one line).

>>> m = NavMap.build([Location("a", 0, 0), Location("b", 3, 4, Area.PRIVATE)],
...                  [Corridor("a", "b", 5.0, Density.DENSE)])
>>> m.corridor("b", "a").length, m.location("b").area.value
(5.0, 'private')
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass
from enum import Enum
from typing import Iterable, Sequence

import networkx as nx
import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from explainable_nav.core.limits import clip
from explainable_nav.core.model import ModelError


class MapError(ModelError):
    """A map or mission that cannot be used; the message names the place and the fix."""


class Area(str, Enum):
    PUBLIC = "public"
    SEMI_PRIVATE = "semi-private"
    PRIVATE = "private"


class Density(str, Enum):
    CLEAR = "clear"
    SPARSE = "sparse"  # the original's PARTIALLY_OCCLUDED
    DENSE = "dense"  # the original's OCCLUDED


# The original's spellings, accepted wherever our own names are.
_AREA_ALIASES = {"semi_private": Area.SEMI_PRIVATE, "semiprivate": Area.SEMI_PRIVATE}
_DENSITY_ALIASES = {"occluded": Density.DENSE, "partially_occluded": Density.SPARSE,
                    "partially-occluded": Density.SPARSE}


def _parse_enum(enum: type[Enum], aliases: dict, value: object, where: str) -> Enum:
    text = str(value).strip().lower()
    for member in enum:
        if text == member.value:
            return member
    if text in aliases:
        return aliases[text]
    valid = [m.value for m in enum]
    hint = suggest(text, valid + list(aliases))
    raise MapError(f"{where}: unknown name '{value}'{hint}; use one of {', '.join(valid)}")


def parse_area(value: object, where: str = "area") -> Area:
    """``public`` / ``semi-private`` / ``private`` (or the original's ``SEMI_PRIVATE`` etc.)."""
    return _parse_enum(Area, _AREA_ALIASES, value, where)


def parse_density(value: object, where: str = "density") -> Density:
    """``clear`` / ``sparse`` / ``dense`` (or the original's ``PARTIALLY_OCCLUDED`` / ``OCCLUDED``)."""
    return _parse_enum(Density, _DENSITY_ALIASES, value, where)


@dataclass(frozen=True)
class Location:
    id: str
    x: float
    y: float
    area: Area = Area.PUBLIC


@dataclass(frozen=True)
class Corridor:
    """An undirected corridor; ``length`` in metres."""

    a: str
    b: str
    length: float
    density: Density = Density.CLEAR


@dataclass(frozen=True, eq=False)
class MapArrays:
    """The map as arrays, for builders that work on thousands of locations at once.

    Locations in the graph's order (``ids``; ``area``: index into ``list(Area)``). Directed
    corridor entries grouped by source in the graph's neighbour order: the neighbours of
    location ``i`` are ``dst[ptr[i]:ptr[i+1]]``, with ``length`` and ``density`` (index into
    ``list(Density)``) per entry.
    """

    ids: list[str]
    area: np.ndarray
    ptr: np.ndarray
    dst: np.ndarray
    length: np.ndarray
    density: np.ndarray


_AREAS, _DENSITIES = list(Area), list(Density)


class NavMap:
    """A validated building floor. Build with :meth:`build` or :meth:`from_arrays`; read through
    the methods.

    A map made from arrays (a roadmap, a large file) keeps only its arrays: every look-up below
    reads them, and :attr:`graph` (the networkx view the map-editing and picture APIs use) is
    built on first use. Why: at a million locations the graph alone took ~2 minutes and GBs,
    while no stage of planning or explaining needs it.
    """

    def __init__(self, graph: nx.Graph | None, name: str = "map", arrays: MapArrays | None = None,
                 xy: tuple[np.ndarray, np.ndarray] | None = None, edges: np.ndarray | None = None) -> None:
        if graph is None and (arrays is None or xy is None or edges is None):
            raise ValueError("NavMap without a graph needs its arrays, coordinates and corridor ends")
        self._graph = graph
        self.name = name
        self._arrays = arrays
        self._source = arrays  # what the graph is built from (kept if the view is recomputed from it)
        self._xy = xy
        # per directed entry of the arrays, its corridor (index into the corridors as given)
        self._edges = edges
        self._index: dict[str, int] | None = None
        self._component: np.ndarray | None = None

    @property
    def graph(self) -> nx.Graph:
        """The map as an undirected networkx graph (built on first use for a map made from arrays:
        the same graph :meth:`build` makes, nodes and each node's neighbours in the arrays' order)."""
        if self._graph is None:
            arr, (x, y) = self._source, self._xy
            ids = arr.ids
            g = nx.Graph()
            g.add_nodes_from((v, {"location": Location(v, xx, yy, _AREAS[k])})
                             for v, xx, yy, k in zip(ids, x.tolist(), y.tolist(), arr.area.tolist()))
            a, b, ln, dn = self.corridor_arrays()
            g.add_edges_from((ids[i], ids[j], {"corridor": Corridor(ids[i], ids[j], w, _DENSITIES[d])})
                             for i, j, w, d in zip(a.tolist(), b.tolist(), ln.tolist(), dn.tolist()))
            self._graph = g
        return self._graph

    def corridor_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(a, b, length, density code) per corridor, ends as indices into :meth:`arrays`' ids: in
        the order given to :meth:`from_arrays`, or the graph's edge order for a built map."""
        arr = self.arrays() if self._edges is None else self._source
        if self._edges is None:
            pos = self.index
            cs = self.corridors
            return (np.array([pos[c.a] for c in cs], dtype=np.int64), np.array([pos[c.b] for c in cs], dtype=np.int64),
                    np.array([c.length for c in cs], dtype=float),
                    np.array([_DENSITIES.index(c.density) for c in cs], dtype=np.int64))
        src = np.repeat(np.arange(len(arr.ids), dtype=np.int64), np.diff(arr.ptr))
        n_c = int(arr.dst.size // 2)
        a = np.empty(n_c, dtype=np.int64)
        b = np.empty(n_c, dtype=np.int64)
        ln = np.empty(n_c)
        dn = np.empty(n_c, dtype=np.int64)
        fwd = np.flatnonzero(self._edges >= 0)  # the entry a -> b of each corridor
        e = self._edges[fwd]
        a[e], b[e], ln[e], dn[e] = src[fwd], arr.dst[fwd], arr.length[fwd], arr.density[fwd]
        return a, b, ln, dn

    def coordinates(self) -> tuple[np.ndarray, np.ndarray]:
        """(x, y) per location, in :meth:`arrays`' order."""
        if self._xy is None:
            locs = [self._graph.nodes[v]["location"] for v in self.arrays().ids]
            self._xy = (np.array([c.x for c in locs], dtype=float), np.array([c.y for c in locs], dtype=float))
        return self._xy

    def arrays(self) -> MapArrays:
        """The :class:`MapArrays` view (computed once; the map is not changed after building)."""
        if self._arrays is None:
            ids = list(self.graph.nodes)
            pos = {v: i for i, v in enumerate(ids)}
            dst, length, dens, deg = [], [], [], []
            for v in ids:
                row = self.graph.adj[v]
                deg.append(len(row))
                for nb, d in row.items():
                    c = d["corridor"]
                    dst.append(pos[nb])
                    length.append(c.length)
                    dens.append(_DENSITIES.index(c.density))
            area = np.array([_AREAS.index(self.graph.nodes[v]["location"].area) for v in ids], dtype=np.int64)
            self._arrays = MapArrays(ids, area, np.r_[0, np.cumsum(deg)].astype(np.int64),
                                     np.array(dst, dtype=np.int64), np.array(length, dtype=float),
                                     np.array(dens, dtype=np.int64))
        return self._arrays

    @classmethod
    def from_arrays(cls, ids: Sequence[str], x: np.ndarray, y: np.ndarray, area: np.ndarray, a: np.ndarray,
                    b: np.ndarray, length: np.ndarray, density: np.ndarray, name: str = "map") -> "NavMap":
        """A map from arrays made by a program (the roadmap): locations ``ids`` at (``x``, ``y``) with
        ``area`` codes, corridors ``a``-``b`` (indices into ``ids``, each pair once) with ``length``
        and ``density`` codes; the same map as :meth:`build` would make from them, without the
        per-item checks a hand-written file needs (only the ones an array can fail)."""
        n = len(ids)
        a, b = np.asarray(a, dtype=np.int64), np.asarray(b, dtype=np.int64)
        length = np.asarray(length, dtype=float)
        density = np.asarray(density, dtype=np.int64)
        area = np.asarray(area, dtype=np.int64)
        if n == 0:
            raise MapError(f"{name}: no locations; add at least two")
        if length.size and not (np.all(np.isfinite(length)) and length.min() > 0):
            raise MapError(f"{name}: every corridor length must be a number > 0 (metres)")
        if a.size and (min(a.min(), b.min()) < 0 or max(a.max(), b.max()) >= n):
            raise MapError(f"{name}: a corridor names a location index outside 0 .. {n - 1}; fix the corridor ends")
        if np.any(a == b):
            raise MapError(f"{name}: a corridor connects a location to itself; remove it")
        if area.size != n or (n and (area.min() < 0 or area.max() >= len(_AREAS))):
            raise MapError(f"{name}: every location needs an area code 0 .. {len(_AREAS) - 1}")
        if density.size != a.size or (a.size and (density.min() < 0 or density.max() >= len(_DENSITIES))):
            raise MapError(f"{name}: every corridor needs a density code 0 .. {len(_DENSITIES) - 1}")
        ids = list(ids)
        index = {v: i for i, v in enumerate(ids)}
        if len(index) != n:
            raise MapError(f"{name}: duplicate location ids; give every location its own id")
        pair = np.sort(np.minimum(a, b) * n + np.maximum(a, b))  # (a sort: np.unique hashes, ~10x slower here)
        if np.any(pair[1:] == pair[:-1]):
            raise MapError(f"{name}: a corridor is given twice; list each corridor once")
        # networkx lists a node's neighbours in the order its edges were added: the same here
        src, dst = np.r_[a, b], np.r_[b, a]
        edge = np.arange(a.size, dtype=np.int64)
        order = np.lexsort((np.r_[edge, edge], src))
        arrays = MapArrays(ids, area, np.searchsorted(src[order], np.arange(n + 1)).astype(np.int64), dst[order],
                           np.r_[length, length][order], np.r_[density, density][order])
        # the entry b -> a of corridor e is stored as ~e (< 0), so each corridor keeps its own ends
        nav = cls(None, name, arrays, (np.asarray(x, dtype=float), np.asarray(y, dtype=float)),
                  np.r_[edge, ~edge][order])
        nav._index = index
        return nav

    @classmethod
    def build(cls, locations: Iterable[Location], corridors: Iterable[Corridor], name: str = "map",
              where: str = "map") -> "NavMap":
        g = nx.Graph()
        for loc in locations:
            if not isinstance(loc.id, str) or not loc.id:
                raise MapError(f"{where}: location id {loc.id!r} must be a non-empty string")
            if loc.id in g:
                raise MapError(f"{where}: duplicate location id '{loc.id}'; give every location its own id")
            for axis in ("x", "y"):
                if not isinstance(getattr(loc, axis), (int, float)) or not math.isfinite(getattr(loc, axis)):
                    raise MapError(f"{where}: location '{loc.id}' {axis} = {getattr(loc, axis)!r} must be a finite number")
            g.add_node(loc.id, location=loc)
        if not g:
            raise MapError(f"{where}: no locations; add at least two")
        for c in corridors:
            for end in (c.a, c.b):
                if end not in g:
                    raise MapError(f"{where}: corridor {c.a}-{c.b} names unknown location '{end}'"
                                   f"{suggest(end, g.nodes)}; add it to the locations or fix the id")
            if c.a == c.b:
                raise MapError(f"{where}: corridor {c.a}-{c.b} connects a location to itself; remove it")
            if not isinstance(c.length, (int, float)) or not math.isfinite(c.length) or c.length <= 0:
                raise MapError(f"{where}: corridor {c.a}-{c.b} length {c.length!r} must be a number > 0 (metres)")
            if g.has_edge(c.a, c.b):
                raise MapError(f"{where}: corridor {c.a}-{c.b} is given twice; list each corridor once")
            g.add_edge(c.a, c.b, corridor=c)
        return cls(g, name)

    # --- look-ups ---------------------------------------------------------------
    @property
    def ids(self) -> list[str]:
        return list(self.graph.nodes) if self._graph is not None else list(self.arrays().ids)

    @property
    def index(self) -> dict[str, int]:
        """Location id -> its position in :meth:`arrays` (computed once)."""
        if self._index is None:
            self._index = {v: i for i, v in enumerate(self.arrays().ids)}
        return self._index

    @property
    def n_locations(self) -> int:
        return len(self.arrays().ids) if self._graph is None else len(self._graph)

    @property
    def n_corridors(self) -> int:
        return int(self.arrays().dst.size // 2) if self._graph is None else self._graph.number_of_edges()

    def has_location(self, loc_id: str) -> bool:
        return loc_id in self.index if self._graph is None else loc_id in self._graph

    def location(self, loc_id: str) -> Location:
        self.require(loc_id)
        if self._graph is not None:
            return self._graph.nodes[loc_id]["location"]
        i = self.index[loc_id]
        return Location(loc_id, float(self._xy[0][i]), float(self._xy[1][i]), _AREAS[int(self.arrays().area[i])])

    def corridor(self, a: str, b: str) -> Corridor:
        if self._graph is not None:
            try:
                return self._graph.edges[a, b]["corridor"]
            except KeyError:
                raise MapError(f"{self.name}: no corridor between '{a}' and '{b}'") from None
        arr, i, j = self.arrays(), self.index.get(a), self.index.get(b)
        if i is not None and j is not None:
            hit = np.flatnonzero(arr.dst[arr.ptr[i]:arr.ptr[i + 1]] == j)
            if hit.size:
                k = int(arr.ptr[i] + hit[0])
                ends = (a, b) if self._edges[k] >= 0 else (b, a)
                return Corridor(*ends, float(arr.length[k]), _DENSITIES[int(arr.density[k])])
        raise MapError(f"{self.name}: no corridor between '{a}' and '{b}'")

    def neighbours(self, loc_id: str) -> list[str]:
        if self._graph is not None:
            return list(self._graph.neighbors(loc_id))
        arr, i = self.arrays(), self.index[loc_id]
        return [arr.ids[j] for j in arr.dst[arr.ptr[i]:arr.ptr[i + 1]].tolist()]

    @property
    def corridors(self) -> list[Corridor]:
        return [d["corridor"] for _, _, d in self.graph.edges(data=True)]

    @property
    def locations(self) -> list[Location]:
        if self._graph is not None:
            return [d["location"] for _, d in self._graph.nodes(data=True)]
        arr, (x, y) = self.arrays(), self._xy
        return [Location(v, xx, yy, _AREAS[k]) for v, xx, yy, k in zip(arr.ids, x.tolist(), y.tolist(), arr.area.tolist())]

    def longest_corridor(self) -> float:
        ln = self.arrays().length
        return float(ln.max()) if ln.size else 0.0

    def require(self, loc_id: str, field: str = "location") -> None:
        if not self.has_location(loc_id):
            raise MapError(f"{field}: unknown location '{clip(loc_id)}'{suggest(loc_id, self.ids)}; "
                           f"the map '{self.name}' has {self.n_locations} locations")

    def connected(self, a: str, b: str) -> bool:
        """Whether ``b`` is reachable from ``a`` along corridors (the components computed once, by csgraph)."""
        if self._component is None:
            arr = self.arrays()
            n = len(arr.ids)
            adj = sp.csr_matrix((np.ones(arr.dst.size, dtype=np.int8), arr.dst, arr.ptr), shape=(n, n))
            self._component = connected_components(adj, directed=False)[1]
        return bool(self._component[self.index[a]] == self._component[self.index[b]])

    def require_path(self, start: str, goal: str, field: str = "goal") -> None:
        """Raise unless ``goal`` is reachable from ``start`` along corridors."""
        self.require(start, "start")
        self.require(goal, field)
        if not self.connected(start, goal):
            raise MapError(f"{field}: '{goal}' is not reachable from '{start}' in map '{self.name}'; "
                           "add a corridor that connects them")


def suggest(name: str, known: Iterable[str]) -> str:
    close = difflib.get_close_matches(str(name), [str(k) for k in known], n=1)
    return f" (did you mean '{close[0]}'?)" if close else ""
