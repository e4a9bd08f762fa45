"""The problem context: what the explainer needs besides the typed plan, as one frozen record.

The planner builds it once per map and settings (:func:`problem_context`); the ROS shell carries
it as ``explainable_nav_msgs/Context`` (:mod:`explainable_nav.ros.context`: ``to_msg`` /
``from_msg``, the same concept at the wire's level); recordings, replay and the report read its
one JSON form (:meth:`ProblemContext.to_json` / :meth:`ProblemContext.from_json`), which is the
form recordings made before the typed message hold in a ``std_msgs/String``.

Here, not in ``ros/``: the words (:mod:`explainable_nav.ros.words`), replay and the report read
it without a node, and it is made of the navigation layer's records (:class:`QA`,
:class:`~explainable_nav.navigation.map.Location`, :class:`~explainable_nav.navigation.map.Corridor`).
One QA record: the core's frozen :class:`QA` (weight 1: the words do not depend on it), with its
one JSON form :func:`qa_json` / :func:`qa_of_json`.

``regions``: the named region each location is in (from the planner's ``regions_file``), so the
explainer tells a lattice route by its regions and turns as the CLI does with ``--regions``,
without the file; looked up by position (:meth:`ProblemContext.region_lookup`).

>>> from explainable_nav.navigation.map import Area, Location
>>> c = ProblemContext(plan_id=3, qas=(QA("travel_time", "standard", unit="second"),),
...                    locations=(Location("a", 0.0, 1.0, Area.PUBLIC),), regions={"a": "lab 3"})
>>> ProblemContext.from_json(c.to_json()) == c
True
>>> c.region_lookup().names_at([0.0, 5.0], [1.0, 1.0])
['lab 3', None]
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any, Mapping, Sequence

from explainable_nav.core.model import QA
from explainable_nav.navigation.map import Corridor, Location, NavMap, parse_area, parse_density


def qa_json(qa: QA) -> dict[str, Any]:
    """The one JSON form of a QA's vocabulary (the old recordings' context JSON too)."""
    return {"name": qa.name, "kind": qa.kind.value, "weight": qa.weight, "unit": qa.unit,
            "levels": [list(lv) for lv in qa.levels], "noun": qa.noun, "event": qa.event,
            "unit_plural": qa.unit_plural, "scale": qa.scale}


def qa_of_json(d: Mapping[str, Any]) -> QA:
    """The inverse of :func:`qa_json`."""
    return QA(name=d["name"], kind=d["kind"], weight=d.get("weight", 1.0), unit=d.get("unit"),
              levels=tuple((str(n), float(p)) for n, p in d.get("levels", ())), noun=d.get("noun"),
              event=d.get("event"), unit_plural=d.get("unit_plural"), scale=d.get("scale", 1.0))


class PlaceRegions:
    """The regions layer as the context carries it: a region name per location, looked up by the
    location's position (route words only ask at locations). Answers like
    :class:`~explainable_nav.navigation.regions.Regions` (``names_at``, ``name_at``)."""

    def __init__(self, by_position: Mapping[tuple[float, float], str]) -> None:
        self._by_position = dict(by_position)

    def names_at(self, xs: Sequence[float], ys: Sequence[float]) -> list[str | None]:
        return [self._by_position.get((float(x), float(y))) for x, y in zip(xs, ys)]

    def name_at(self, x: float, y: float) -> str | None:
        return self.names_at([x], [y])[0]


@dataclass(frozen=True)
class ProblemContext:
    """The QA vocabulary, the alternatives' settings and the roadmap a plan's words need.

    ``plan_id``: the first plan it applies to; ``fastest``: the top speed, which route texts mark
    with ``=>`` (None: not given); ``lattice``: a roadmap built from a grid (routes told by their
    runs, or by ``regions``); ``per``: the unit of a patrol's long-run averages, None for goal
    missions; ``improvement``: per QA the (relative, absolute) improvement rule, for a reader of the
    settings (each θ travels in the ``Explanation``); ``regions``: location id -> region name."""

    plan_id: int
    qas: tuple[QA, ...] = ()
    frame_id: str = "map"
    tolerance: float = 1e-6
    time_limit: float | None = None
    fastest: float | None = None
    lattice: bool = False
    per: str | None = None
    improvement: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    locations: tuple[Location, ...] = ()
    corridors: tuple[Corridor, ...] = ()
    regions: Mapping[str, str] = field(default_factory=dict)

    def same_as(self, other: "ProblemContext | None") -> bool:
        """Whether ``other`` holds the same context for another plan (the planner republishes
        only when the map or the settings changed)."""
        return other is not None and replace(other, plan_id=self.plan_id) == self

    @cached_property
    def positions(self) -> dict[str, tuple[float, float]]:
        """Each location's (x, y) in ``frame_id``."""
        return {loc.id: (loc.x, loc.y) for loc in self.locations}

    @cached_property
    def navmap(self) -> NavMap:
        """The roadmap the context holds (built once, when a sentence needs its corridors)."""
        return NavMap.build(self.locations, self.corridors, name="context")

    def region_lookup(self) -> PlaceRegions | None:
        """The regions layer, None when the planner has none."""
        if not self.regions:
            return None
        pos = self.positions
        return PlaceRegions({pos[i]: name for i, name in self.regions.items() if i in pos})

    def to_json(self) -> dict[str, Any]:
        """The one JSON form (``regions`` only when there are some: the form of old recordings)."""
        out = {"plan_id": int(self.plan_id), "frame_id": self.frame_id, "fastest": self.fastest,
               "lattice": bool(self.lattice), "per": self.per, "qas": [qa_json(q) for q in self.qas],
               "tolerance": self.tolerance, "time_limit": self.time_limit,
               "improvement": {q: [float(r), float(a)] for q, (r, a) in self.improvement.items()},
               "locations": [{"id": loc.id, "x": loc.x, "y": loc.y, "area": loc.area.value}
                             for loc in self.locations],
               "corridors": [{"a": c.a, "b": c.b, "length": c.length, "density": c.density.value}
                             for c in self.corridors]}
        if self.regions:
            out["regions"] = dict(self.regions)
        return out

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> "ProblemContext":
        """The context of its JSON form (a recording's, old or new)."""
        return cls(
            plan_id=int(d["plan_id"]), qas=tuple(qa_of_json(q) for q in d.get("qas", ())),
            frame_id=str(d.get("frame_id", "map")), tolerance=float(d.get("tolerance", 1e-6)),
            time_limit=_maybe(d.get("time_limit")), fastest=_maybe(d.get("fastest")), lattice=bool(d.get("lattice")),
            per=d.get("per") or None,
            improvement={q: (float(r), float(a)) for q, (r, a) in (d.get("improvement") or {}).items()},
            locations=tuple(Location(str(x["id"]), float(x["x"]), float(x["y"]), parse_area(x["area"]))
                            for x in d.get("locations", ())),
            corridors=tuple(Corridor(str(x["a"]), str(x["b"]), float(x["length"]), parse_density(x["density"]))
                            for x in d.get("corridors", ())),
            regions={str(k): str(v) for k, v in (d.get("regions") or {}).items()})


def _maybe(value: Any) -> float | None:
    return None if value is None else float(value)


def problem_context(*, plan_id: int, problem: Any, settings: Any, frame_id: str = "map", lattice: bool = False,
                    regions: Any = None) -> ProblemContext:
    """The context of a built :class:`~explainable_nav.navigation.builder.NavProblem` solved with
    ``settings`` (:class:`~explainable_nav.core.results.Settings`); ``regions``
    (:class:`~explainable_nav.navigation.regions.Regions`): each location's region, computed here once."""
    qas = tuple(replace(q, weight=1.0) for q in problem.mdp.qas)
    nav = problem.nav
    locations = tuple(nav.locations)
    named: dict[str, str] = {}
    if regions is not None and locations:
        found = regions.names_at([loc.x for loc in locations], [loc.y for loc in locations])
        named = {loc.id: n for loc, n in zip(locations, found) if n is not None}
    return ProblemContext(
        plan_id=int(plan_id), qas=qas, frame_id=frame_id, tolerance=float(settings.tolerance),
        time_limit=_maybe(settings.time_limit), fastest=float(max(problem.domain.speeds)), lattice=bool(lattice),
        per=problem.per,
        improvement={q.name: (float(settings.improvement_for(q.name).relative),
                              float(settings.improvement_for(q.name).absolute)) for q in qas},
        locations=locations, corridors=tuple(nav.corridors), regions=named)


__all__: Sequence[str] = ("ProblemContext", "PlaceRegions", "problem_context", "qa_json", "qa_of_json")
