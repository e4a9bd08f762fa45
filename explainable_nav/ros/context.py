"""The problem context on the wire: ``explainable_nav_msgs/Context`` <->
:class:`~explainable_nav.navigation.problem_context.ProblemContext`.

The same concept as :mod:`explainable_nav.navigation.problem_context`, at the wire's level: the
topic carries the context typed, so any ROS tool and ``rosbags`` read it from the MCAP's embedded
schema. Recordings made before the type existed hold its JSON form in a ``std_msgs/String``:
:func:`from_msg` reads both.

>>> from explainable_nav.core.model import QA
>>> from explainable_nav.navigation.map import Area, Corridor, Density, Location
>>> c = ProblemContext(plan_id=3, qas=(QA("travel_time", "standard", unit="second", unit_plural="seconds"),),
...                    fastest=0.7, time_limit=30.0, improvement={"travel_time": (0.01, 0.0)},
...                    locations=(Location("a", 0.0, 1.0, Area.PUBLIC), Location("b", 7.0, 1.0, Area.PRIVATE)),
...                    corridors=(Corridor("a", "b", 7.0, Density.DENSE),), regions={"b": "lab 3"})
>>> from_msg(to_msg(c)) == c
True
"""

from __future__ import annotations

import json
import math
from typing import Any

from std_msgs.msg import Header

from explainable_nav.navigation.map import Corridor, Location, parse_area, parse_density
from explainable_nav.navigation.problem_context import ProblemContext, problem_context
from explainable_nav.core.model import QA
from explainable_nav_msgs import msg as xmsg


def _text(value: Any) -> str:
    return "" if value is None else str(value)


def _optional(value: str) -> str | None:
    return value or None


def _number(value: float | None) -> float:
    return math.nan if value is None else float(value)


def _maybe(value: float) -> float | None:
    return None if math.isnan(value) else float(value)


def to_msg(context: ProblemContext, header: Header | None = None) -> "xmsg.Context":
    """The typed message of a context (``header``'s stamp kept, its frame the context's)."""
    qas = []
    for q in context.qas:
        rule = context.improvement.get(q.name)
        qas.append(xmsg.QADefinition(
            name=q.name, kind=q.kind.value, unit=_text(q.unit), unit_plural=_text(q.unit_plural),
            noun=_text(q.noun), event=_text(q.event), level_names=[n for n, _ in q.levels],
            level_penalties=[float(p) for _, p in q.levels], scale=float(q.scale),
            has_improvement=rule is not None, improvement_relative=float(rule[0]) if rule else 0.0,
            improvement_absolute=float(rule[1]) if rule else 0.0))
    msg = xmsg.Context(
        header=header or Header(), plan_id=int(context.plan_id), fastest=_number(context.fastest),
        lattice=bool(context.lattice), per=_text(context.per), tolerance=float(context.tolerance),
        time_limit=_number(context.time_limit), qas=qas,
        locations=[xmsg.Location(id=loc.id, x=float(loc.x), y=float(loc.y), area=loc.area.value)
                   for loc in context.locations],
        corridors=[xmsg.Corridor(a=c.a, b=c.b, length=float(c.length), density=c.density.value)
                   for c in context.corridors],
        location_regions=[context.regions.get(loc.id, "") for loc in context.locations]
        if context.regions else [])
    msg.header.frame_id = context.frame_id
    return msg


def from_msg(msg: Any) -> ProblemContext:
    """The context of a typed ``Context`` or of an old recording's ``std_msgs/String`` JSON."""
    if isinstance(getattr(msg, "data", None), str):  # std_msgs/String: a recording from before the type
        return ProblemContext.from_json(json.loads(msg.data))
    areas = {a: parse_area(a) for a in {d.area for d in msg.locations}}  # each kind parsed once, not per location
    densities = {k: parse_density(k) for k in {d.density for d in msg.corridors}}
    locations = tuple(Location(d.id, float(d.x), float(d.y), areas[d.area]) for d in msg.locations)
    named = list(getattr(msg, "location_regions", ()) or ())  # a recording made before the field: none
    return ProblemContext(
        plan_id=int(msg.plan_id), frame_id=msg.header.frame_id or "map", fastest=_maybe(msg.fastest),
        lattice=bool(msg.lattice), per=_optional(msg.per),
        qas=tuple(QA(name=q.name, kind=q.kind, unit=_optional(q.unit), noun=_optional(q.noun),
                     event=_optional(q.event), unit_plural=_optional(q.unit_plural), scale=float(q.scale),
                     levels=tuple((n, float(p)) for n, p in zip(q.level_names, q.level_penalties)))
                  for q in msg.qas),
        tolerance=float(msg.tolerance), time_limit=_maybe(msg.time_limit),
        improvement={q.name: (float(q.improvement_relative), float(q.improvement_absolute))
                     for q in msg.qas if q.has_improvement},
        locations=locations,
        corridors=tuple(Corridor(d.a, d.b, float(d.length), densities[d.density]) for d in msg.corridors),
        regions={loc.id: str(n) for loc, n in zip(locations, named) if n})


def context_of(solved: Any, frame_id: str = "map", lattice: bool = False, regions: Any = None) -> ProblemContext:
    """The context of a :class:`~explainable_nav.ros.planning.Solved` problem (``regions``: the
    planner's regions layer, each location's region computed once here)."""
    return problem_context(plan_id=solved.plan_id, problem=solved.problem, settings=solved.contrast.settings,
                           frame_id=frame_id, lattice=lattice, regions=regions)


#: The type name recordings hold the typed context under.
CONTEXT_TYPE = "explainable_nav_msgs/msg/Context"


def cdr_before_regions(data: bytes) -> bytes:
    """A ``Context``'s CDR recorded before ``location_regions`` existed, as the type is now: the same
    bytes with that list empty. A CDR sequence is its uint32 length, aligned to 4 within the body
    (after the 4-byte encapsulation header), and the field is the last one."""
    body = len(data) - 4
    return data + b"\0" * (-body % 4) + b"\0" * 4
