"""Plans and area kinds as RViz pictures: ``nav_msgs/Path`` and ``visualization_msgs/MarkerArray``.

The messages and the words that were here are :mod:`explainable_nav.ros.messages` and
:mod:`explainable_nav.ros.words`; the problem context is :mod:`explainable_nav.ros.context`.
"""

from __future__ import annotations

import math
from typing import Any, Iterable, Mapping, Sequence

from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Point, PoseStamped
from nav_msgs.msg import Path
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from explainable_nav.ros.messages import route
from explainable_nav_msgs import msg as xmsg


# ---------------------------------------------------------------------------- path and markers

#: One colour per plan: the solution first, then each alternative (RGBA 0..1).
PLAN_COLOURS = [(0.1, 0.35, 0.9), (0.9, 0.45, 0.0), (0.15, 0.65, 0.2), (0.75, 0.1, 0.6), (0.55, 0.35, 0.1)]
AREA_COLOURS = {"public": (0.55, 0.8, 0.55), "semi-private": (0.95, 0.75, 0.2), "private": (0.9, 0.25, 0.25)}
#: Circles, squares and (for want of a pentagon list) larger squares, like the original's pictures.
AREA_SHAPES = {"public": (Marker.SPHERE_LIST, 1.0), "semi-private": (Marker.CUBE_LIST, 1.0),
               "private": (Marker.CUBE_LIST, 1.4)}


def path_msg(plan: "xmsg.Plan", positions: Mapping[str, Sequence[float]], header: Header) -> Path:
    """The plan's route as a ``nav_msgs/Path`` (locations without a known position are left out)."""
    path = Path(header=header)
    for loc in route(plan):
        if loc in positions:
            p = PoseStamped(header=header)
            p.pose.position.x, p.pose.position.y = float(positions[loc][0]), float(positions[loc][1])
            p.pose.orientation.w = 1.0
            path.poses.append(p)
    return path


def _segments(plan: "xmsg.Plan", positions: Mapping[str, Sequence[float]]) -> list[tuple[Point, Point, float]]:
    out = []
    for s in plan.policy:
        if s.action_type == xmsg.PolicyStep.ACTION_MOVE_TO and s.location in positions and s.target in positions:
            a, b = positions[s.location], positions[s.target]
            out.append((Point(x=float(a[0]), y=float(a[1])), Point(x=float(b[0]), y=float(b[1])), float(s.speed)))
    return out


def plan_markers(msg: "xmsg.Explanation", positions: Mapping[str, Sequence[float]],
                 base_width: float = 0.15) -> MarkerArray:
    """Solution and alternatives as line lists, one colour per plan; line width grows with speed
    (the fastest speed in the plans is drawn ``base_width`` wide, slower proportionally thinner)."""
    header = msg.header
    plans = [("solution", msg.solution)] + [(f"alternative_{a.improves}", a.plan) for a in msg.alternatives]
    segs = [_segments(p, positions) for _, p in plans]
    top = max([sp for ss in segs for *_, sp in ss] or [1.0]) or 1.0
    arr = clear_markers(header)
    mid = 0
    for k, ((ns, _), ss) in enumerate(zip(plans, segs)):
        r, g, b = PLAN_COLOURS[k % len(PLAN_COLOURS)]
        for speed in sorted({sp for *_, sp in ss}):
            m = Marker(header=header, ns=ns, id=mid, type=Marker.LINE_LIST, action=Marker.ADD,
                       lifetime=Duration(), frame_locked=False)
            mid += 1
            m.pose.orientation.w = 1.0
            m.scale.x = base_width * max(speed / top, 0.2)
            m.color = ColorRGBA(r=r, g=g, b=b, a=1.0 if speed >= top else 0.6)
            lift = 0.02 * k  # keep overlapping plans visible
            for a, bpt, sp in ss:
                if sp == speed:
                    m.points += [Point(x=a.x, y=a.y, z=lift), Point(x=bpt.x, y=bpt.y, z=lift)]
            m.text = f"{ns} at {speed:g} m/s"
            arr.markers.append(m)
    return arr


def area_markers(locations: Iterable[Mapping[str, Any]], header: Header, size: float = 0.3) -> list[Marker]:
    """One list marker per area kind (namespace ``areas``), each location a coloured shape;
    one marker per kind keeps a large roadmap cheap to draw."""
    by_kind: dict[str, list[Point]] = {}
    for loc in locations:
        by_kind.setdefault(str(loc.get("area", "public")), []).append(Point(x=float(loc["x"]), y=float(loc["y"])))
    out = []
    for i, (area, points) in enumerate(sorted(by_kind.items())):
        shape, grow = AREA_SHAPES.get(area, (Marker.SPHERE_LIST, 1.0))
        m = Marker(header=header, ns="areas", id=i, type=shape, action=Marker.ADD, points=points, text=area)
        m.pose.orientation.w = 1.0
        m.scale.x = m.scale.y = m.scale.z = size * grow
        r, g, b = AREA_COLOURS.get(area, (0.7, 0.7, 0.7))
        m.color = ColorRGBA(r=r, g=g, b=b, a=0.8)
        out.append(m)
    return out


def clear_markers(header: Header) -> MarkerArray:
    """A MarkerArray that deletes every marker shown (RViz's DELETEALL): the plan is stale."""
    return MarkerArray(markers=[Marker(header=header, action=Marker.DELETEALL)])


#: Above this many locations the area kinds are not drawn per location (the masks, published as
#: OccupancyGrids, show them in RViz's Map display) — the pictures' threshold.
MAX_MARKED_LOCATIONS = 150


def route_markers(msg: "xmsg.Explanation", positions: Mapping[str, Sequence[float]], base_width: float = 0.15,
                  text_size: float = 0.6) -> list[Marker]:
    """What RViz needs to tell the plans apart at a glance: each alternative also as a dashed line
    (namespace ``dashed``: RViz has no dashed style, so a LINE_LIST of dash segments), a label per
    plan where its route is farthest from the others' (namespace ``labels``), start and goal marked
    and labelled (namespace ``ends``)."""
    header = msg.header
    plans = [("solution", msg.solution)] + [(f"alternative: lower {a.improves.replace('_', ' ')}", a.plan)
                                            for a in msg.alternatives]
    routes = [[tuple(positions[loc][:2]) for loc in route(p) if loc in positions] for _, p in plans]
    out: list[Marker] = []
    mid = 0
    for k, ((name, _), pts) in enumerate(zip(plans, routes)):
        if len(pts) < 2:
            continue
        r, g, b = PLAN_COLOURS[k % len(PLAN_COLOURS)]
        if k:
            dash = Marker(header=header, ns="dashed", id=mid, type=Marker.LINE_LIST, action=Marker.ADD)
            dash.pose.orientation.w = 1.0
            dash.scale.x = base_width * 1.4
            dash.color = ColorRGBA(r=r, g=g, b=b, a=1.0)
            for p, q in _dashes(pts, 6 * base_width * 3):
                dash.points += [Point(x=p[0], y=p[1], z=0.05 + 0.02 * k), Point(x=q[0], y=q[1], z=0.05 + 0.02 * k)]
            out.append(dash)
            mid += 1
        others = [q for j, rt in enumerate(routes) if j != k for q in rt]
        x, y = max(pts, key=lambda p: min((math.hypot(p[0] - q[0], p[1] - q[1]) for q in others), default=0.0)) \
            if others else pts[len(pts) // 2]
        label = Marker(header=header, ns="labels", id=mid, type=Marker.TEXT_VIEW_FACING, action=Marker.ADD, text=name)
        label.pose.position.x, label.pose.position.y, label.pose.position.z = float(x), float(y), 0.5
        label.pose.orientation.w = 1.0
        label.scale.z = text_size
        label.color = ColorRGBA(r=r, g=g, b=b, a=1.0)
        out.append(label)
        mid += 1
    for word, loc, colour in (("Start", msg.start, (0.1, 0.7, 0.1)), ("Goal", msg.goal, (0.85, 0.1, 0.1))):
        if loc not in positions:
            continue
        x, y = (float(v) for v in positions[loc][:2])
        for kind in (Marker.SPHERE, Marker.TEXT_VIEW_FACING):
            m = Marker(header=header, ns="ends", id=mid, type=kind, action=Marker.ADD,
                       text=word if kind == Marker.TEXT_VIEW_FACING else "")
            m.pose.position.x, m.pose.position.y = x, y
            m.pose.position.z = 0.8 if kind == Marker.TEXT_VIEW_FACING else 0.1
            m.pose.orientation.w = 1.0
            m.scale.x = m.scale.y = m.scale.z = text_size if kind == Marker.TEXT_VIEW_FACING else 4 * base_width
            m.color = ColorRGBA(r=colour[0], g=colour[1], b=colour[2], a=1.0)
            out.append(m)
            mid += 1
    return out


def _dashes(pts: Sequence[tuple[float, float]], period: float) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    """The "on" halves of a dash pattern of ``period`` metres laid along a polyline: the pieces of
    each leg inside [n, n + 1) x half a period of the distance along the route, n even."""
    half = period / 2
    out, s0 = [], 0.0
    for (x1, y1), (x2, y2) in zip(pts, pts[1:]):
        seg = math.hypot(x2 - x1, y2 - y1)
        s1 = s0 + seg
        if seg > 1e-12:
            for n in range(int(s0 // half), int(s1 // half) + 1):
                lo, hi = max(s0, n * half), min(s1, (n + 1) * half)
                if n % 2 == 0 and hi - lo > 1e-12:
                    a, b = (lo - s0) / seg, (hi - s0) / seg
                    out.append(((x1 + a * (x2 - x1), y1 + a * (y2 - y1)), (x1 + b * (x2 - x1), y1 + b * (y2 - y1))))
        s0 = s1
    return out
