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
from typing import Iterable

import networkx as nx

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


class NavMap:
    """A validated building floor. Build with :meth:`build`; read through the methods."""

    def __init__(self, graph: nx.Graph, name: str = "map") -> None:
        self.graph = graph
        self.name = name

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
        return list(self.graph.nodes)

    def location(self, loc_id: str) -> Location:
        self.require(loc_id)
        return self.graph.nodes[loc_id]["location"]

    def corridor(self, a: str, b: str) -> Corridor:
        try:
            return self.graph.edges[a, b]["corridor"]
        except KeyError:
            raise MapError(f"{self.name}: no corridor between '{a}' and '{b}'") from None

    def neighbours(self, loc_id: str) -> list[str]:
        return list(self.graph.neighbors(loc_id))

    @property
    def corridors(self) -> list[Corridor]:
        return [d["corridor"] for _, _, d in self.graph.edges(data=True)]

    @property
    def locations(self) -> list[Location]:
        return [d["location"] for _, d in self.graph.nodes(data=True)]

    def longest_corridor(self) -> float:
        return max((c.length for c in self.corridors), default=0.0)

    def require(self, loc_id: str, field: str = "location") -> None:
        if loc_id not in self.graph:
            raise MapError(f"{field}: unknown location '{loc_id}'{suggest(loc_id, self.graph.nodes)}; "
                           f"the map '{self.name}' has {len(self.graph)} locations")

    def require_path(self, start: str, goal: str, field: str = "goal") -> None:
        """Raise unless ``goal`` is reachable from ``start`` along corridors."""
        self.require(start, "start")
        self.require(goal, field)
        if not nx.has_path(self.graph, start, goal):
            raise MapError(f"{field}: '{goal}' is not reachable from '{start}' in map '{self.name}'; "
                           "add a corridor that connects them")


def suggest(name: str, known: Iterable[str]) -> str:
    close = difflib.get_close_matches(str(name), [str(k) for k in known], n=1)
    return f" (did you mean '{close[0]}'?)" if close else ""
