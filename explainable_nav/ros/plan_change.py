"""A re-plan's contrast on the wire: core :class:`~explainable_nav.navigation.change.PlanChange` <->
``explainable_nav_msgs/PlanChange``, its words, and its markers (no node, no I/O).

The planner fills the message (:func:`plan_change_msg`); the explainer turns it into words with the
QA vocabulary of the planner's context (:func:`change_text`) and draws the old route greyed with the
changed corridors highlighted (:func:`change_markers`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Callable, Mapping, Sequence

from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from explainable_nav.core.model import QA
from explainable_nav.navigation.problem_context import ProblemContext
from explainable_nav.explain.facts import ChangedElement, ChangeFacts
from explainable_nav.navigation.map import NavMap
from explainable_nav.ros.messages import qa_value_msg
from explainable_nav_msgs import msg as xmsg

if TYPE_CHECKING:
    from explainable_nav.navigation.change import PlanChange

#: Marker namespaces of a change: the old route, greyed, and the corridors that changed on it.
OLD_ROUTE_NS, CHANGED_NS = "old_route", "changed_corridors"
GREY, RED = (0.55, 0.55, 0.55), (0.9, 0.1, 0.1)


def _points(legs: Sequence[tuple[str, str, float]], *maps: NavMap) -> list[Point]:
    """A route's polyline: its first location, then each target; positions from the first map that has it."""
    def at(loc: str) -> Point | None:
        for m in maps:
            if loc in m.graph:
                place = m.location(loc)
                return Point(x=float(place.x), y=float(place.y), z=0.0)
        return None

    ids = ([legs[0][0]] if legs else []) + [b for _, b, _ in legs]
    return [p for p in map(at, ids) if p is not None]


def _values(qas: Sequence[QA], values: Mapping[str, float] | None) -> list["xmsg.QAValue"]:
    return [] if values is None else [qa_value_msg(q, values[q.name]) for q in qas]


def plan_change_msg(change: "PlanChange", qas: Sequence[QA], old_nav: NavMap, new_nav: NavMap, *,
                    criterion: str = "total", per: str | None = None,
                    header: Header | None = None) -> "xmsg.PlanChange":
    """The message of a core :class:`PlanChange`; positions come from the new map, else the old
    one (a location the new map lost); ``style`` and ``text`` are left to the explainer."""
    segments: list[Point] = []
    for a, b in change.changed_corridors:
        ends = _points([(a, b, 0.0)], new_nav, old_nav)
        if len(ends) == 2:
            segments += ends
    return xmsg.PlanChange(
        header=header or Header(frame_id="map"), previous_plan_id=int(change.previous_plan_id),
        new_plan_id=int(change.new_plan_id), reason=change.reason.value, criterion=criterion, per=per or "",
        changes=[xmsg.ChangedElement(kind=c.kind.value, element=c.element, before=c.before, after=c.after,
                                     ends=list(c.ends)) for c in change.changes],
        changes_elsewhere=int(change.changes_elsewhere), old_route=change.old_route, new_route=change.new_route,
        old_before=_values(qas, change.old_before), old_executable=change.old_after is not None,
        not_executable=change.not_executable, old_after=_values(qas, change.old_after),
        new_values=_values(qas, change.new), same_plan=bool(change.same_plan), off_route=bool(change.off_route),
        old_route_points=_points(change.old_legs, old_nav, new_nav),
        new_route_points=_points(change.new_legs, new_nav), changed_segments=segments)


def facts_from_change_msg(msg: "xmsg.PlanChange", qas: Sequence[QA], tolerance: float = 1e-6) -> ChangeFacts:
    """What :func:`~explainable_nav.explain.change_words.verbalize_change` needs, from the message."""
    def values(items: Sequence[Any]) -> dict[str, float]:
        return {v.name: float(v.value) for v in items}

    return ChangeFacts(criterion=msg.criterion or "total", qas=tuple(qas), old_route=msg.old_route,
                       new_route=msg.new_route,
                       changes=tuple(ChangedElement(c.kind, c.element, c.before, c.after, tuple(c.ends))
                                     for c in msg.changes),
                       old_before=values(msg.old_before),
                       old_after=values(msg.old_after) if msg.old_executable else None,
                       new=values(msg.new_values), not_executable=msg.not_executable, same_plan=bool(msg.same_plan),
                       changes_elsewhere=int(msg.changes_elsewhere), per=msg.per or None, tolerance=tolerance,
                       off_route=bool(msg.off_route))


def change_text(msg: "xmsg.PlanChange", context: ProblemContext, style: str = "paper") -> str:
    """The words of a re-plan; empty when the plan stayed the same."""
    from explainable_nav.explain.change_words import verbalize_change
    from explainable_nav.navigation.wording import NAV_WORDING

    facts = facts_from_change_msg(msg, context.qas, context.tolerance)
    return verbalize_change(facts, style, wording=NAV_WORDING)


def change_markers(msg: "xmsg.PlanChange", width: float = 0.15,
                   stamp_header: Callable[[], Header] | None = None) -> MarkerArray:
    """The old route as a grey, translucent line strip under the plan markers, and the corridors
    that changed on it as wide red segments; both replaced by the next change (same ids)."""
    header = stamp_header() if stamp_header else msg.header
    old = Marker(header=header, ns=OLD_ROUTE_NS, id=0, type=Marker.LINE_STRIP, action=Marker.ADD,
                 lifetime=Duration(), points=[Point(x=p.x, y=p.y, z=-0.02) for p in msg.old_route_points])
    old.pose.orientation.w = 1.0
    old.scale.x = width * 1.6
    old.color = ColorRGBA(r=GREY[0], g=GREY[1], b=GREY[2], a=0.6)
    old.text = f"old route: {msg.old_route}"
    changed = Marker(header=header, ns=CHANGED_NS, id=0, type=Marker.LINE_LIST, action=Marker.ADD,
                     lifetime=Duration(), points=[Point(x=p.x, y=p.y, z=-0.04) for p in msg.changed_segments])
    changed.pose.orientation.w = 1.0
    changed.scale.x = width * 3.0
    changed.color = ColorRGBA(r=RED[0], g=RED[1], b=RED[2], a=0.5)
    changed.text = ", ".join(c.element for c in msg.changes if c.ends)
    out = []
    for m in (old, changed):
        if len(m.points) < 2:  # nothing to draw: remove what an earlier change drew
            m.action, m.points = Marker.DELETE, []
        out.append(m)
    return MarkerArray(markers=out)
