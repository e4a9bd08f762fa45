"""RViz markers of an explanation (no node, no I/O): the plans as lines, start and goal, area kinds.

Drawn as :mod:`~explainable_nav.navigation.lattice_pictures` draws a picture, so that RViz and
``explainable-nav render`` read alike:

- the occupancy grid is RViz's own Map display of ``/map``, and the masks are two more Map
  displays drawn translucently over it (``rviz/explainable_nav.rviz``): a grid is not redrawn
  as markers;
- each plan is one line list in a colour of its own and a namespace of its own (so RViz's
  display can hide it): the solution solid, each alternative dashed (RViz has no dashed line
  style, so its line list holds the "on" pieces of a dash pattern laid along the route); slower
  legs thinner;
- a label per plan where its route is farthest from the others' routes, so it names the stretch
  where that plan differs; start and goal marked and labelled;
- the area kinds of a small map (at most :data:`MAX_MARKED_LOCATIONS` locations, the study
  floor) one shape per location; above that none (on a lattice the area mask shows them, and a
  marker per location would hide the routes under a wall of shapes).
"""

from __future__ import annotations

import math
from typing import Iterable, Mapping, Sequence

from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Point, PoseStamped
from nav_msgs.msg import Path
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from explainable_nav.navigation.map import Location
from explainable_nav.ros.messages import route
from explainable_nav_msgs import msg as xmsg

#: One colour per plan: the solution first, then each alternative (RGB 0..1).
PLAN_COLOURS = [(0.1, 0.35, 0.9), (0.9, 0.45, 0.0), (0.15, 0.65, 0.2), (0.75, 0.1, 0.6), (0.55, 0.35, 0.1)]
AREA_COLOURS = {"public": (0.55, 0.8, 0.55), "semi-private": (0.95, 0.75, 0.2), "private": (0.9, 0.25, 0.25)}
#: Circles, squares and (for want of a pentagon list) larger squares, like the original's pictures.
AREA_SHAPES = {"public": (Marker.SPHERE_LIST, 1.0), "semi-private": (Marker.CUBE_LIST, 1.0),
               "private": (Marker.CUBE_LIST, 1.4)}
#: Above this many locations no marker is drawn per location: the pictures' threshold
#: (lattice_pictures.MAX_DRAWN_LOCATIONS, not imported: that module loads matplotlib, which a node
#: does not need; a test holds the two equal).
MAX_MARKED_LOCATIONS = 150
#: A dash and its gap together are this many line widths long.
DASH_PERIOD_WIDTHS = 18.0

Segment = tuple[tuple[float, float], tuple[float, float], float]  # (from, to, speed)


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


def segments(plan: "xmsg.Plan", positions: Mapping[str, Sequence[float]]) -> list[Segment]:
    """The plan's moves between known positions, in the plan's order, with their speeds."""
    out = []
    for s in plan.policy:
        if s.action_type == xmsg.PolicyStep.ACTION_MOVE_TO and s.location in positions and s.target in positions:
            a, b = positions[s.location], positions[s.target]
            out.append(((float(a[0]), float(a[1])), (float(b[0]), float(b[1])), float(s.speed)))
    return out


def dashes(segs: Sequence[Segment], period: float) -> list[Segment]:
    """The "on" halves of a dash pattern of ``period`` metres laid along the moves in order: the
    pieces of each move inside [n, n + 1) x half a period of the distance along the route, n even;
    each piece keeps its move's speed. The pattern runs on across moves, so a route of short
    lattice steps is dashed as one line."""
    half = period / 2
    out, s0 = [], 0.0
    for (x1, y1), (x2, y2), speed in segs:
        seg = math.hypot(x2 - x1, y2 - y1)
        s1 = s0 + seg
        if seg > 1e-12:
            for n in range(int(s0 // half), int(s1 // half) + 1):
                lo, hi = max(s0, n * half), min(s1, (n + 1) * half)
                if n % 2 == 0 and hi - lo > 1e-12:
                    a, b = (lo - s0) / seg, (hi - s0) / seg
                    out.append(((x1 + a * (x2 - x1), y1 + a * (y2 - y1)),
                                (x1 + b * (x2 - x1), y1 + b * (y2 - y1)), speed))
        s0 = s1
    return out


def plan_names(msg: "xmsg.Explanation") -> list[tuple[str, str]]:
    """(namespace, label) of each plan, the solution first."""
    return [("solution", "solution")] + [(f"alternative_{a.improves}",
                                          f"alternative: lower {a.improves.replace('_', ' ')}")
                                         for a in msg.alternatives]


def plan_markers(msg: "xmsg.Explanation", positions: Mapping[str, Sequence[float]],
                 base_width: float = 0.15) -> MarkerArray:
    """DELETEALL, then each plan as line lists in its own namespace and colour, one per speed:
    the solution solid, each alternative dashed; the fastest speed in the plans is drawn
    ``base_width`` wide, slower proportionally thinner."""
    header = msg.header
    plans = [msg.solution] + [a.plan for a in msg.alternatives]
    segs = [segments(p, positions) for p in plans]
    top = max([sp for ss in segs for *_, sp in ss] or [1.0]) or 1.0
    arr = clear_markers(header)
    mid = 0
    for k, ((ns, _), ss) in enumerate(zip(plan_names(msg), segs)):
        r, g, b = PLAN_COLOURS[k % len(PLAN_COLOURS)]
        pieces = dashes(ss, DASH_PERIOD_WIDTHS * base_width) if k else ss
        lift = 0.02 * k  # keep overlapping plans visible
        for speed in sorted({sp for *_, sp in ss}):
            m = Marker(header=header, ns=ns, id=mid, type=Marker.LINE_LIST, action=Marker.ADD,
                       lifetime=Duration(), frame_locked=False)
            mid += 1
            m.pose.orientation.w = 1.0
            m.scale.x = base_width * max(speed / top, 0.2) * (1.0 if k == 0 else 1.2)
            m.color = ColorRGBA(r=r, g=g, b=b, a=1.0 if speed >= top else 0.7)
            for (ax, ay), (bx, by), sp in pieces:
                if sp == speed:
                    m.points += [Point(x=ax, y=ay, z=lift), Point(x=bx, y=by, z=lift)]
            m.text = f"{ns} at {speed:g} m/s{' (dashed)' if k else ''}"
            arr.markers.append(m)
    return arr


def area_markers(locations: Iterable[Location], header: Header, size: float = 0.3) -> list[Marker]:
    """One list marker per area kind (namespace ``areas``), each location a coloured shape."""
    by_kind: dict[str, list[Point]] = {}
    for loc in locations:
        by_kind.setdefault(loc.area.value, []).append(Point(x=float(loc.x), y=float(loc.y)))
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


def route_markers(msg: "xmsg.Explanation", positions: Mapping[str, Sequence[float]], base_width: float = 0.15,
                  text_size: float = 0.6) -> list[Marker]:
    """A label per plan where its route is farthest from the others' (namespace ``labels``), in
    the plan's colour; start and goal marked and labelled (namespace ``ends``)."""
    header = msg.header
    routes = [[tuple(positions[loc][:2]) for loc in route(p) if loc in positions]
              for p in [msg.solution] + [a.plan for a in msg.alternatives]]
    out: list[Marker] = []
    mid = 0
    for k, ((_, name), pts) in enumerate(zip(plan_names(msg), routes)):
        if len(pts) < 2:
            continue
        r, g, b = PLAN_COLOURS[k % len(PLAN_COLOURS)]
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


def explanation_markers(msg: "xmsg.Explanation", positions: Mapping[str, Sequence[float]],
                        locations: Sequence[Location], header: Header, base_width: float = 0.15,
                        location_size: float = 0.3) -> MarkerArray:
    """Everything RViz draws of one explanation, in one array (it starts with DELETEALL): the
    plans (:func:`plan_markers`), their labels and the ends (:func:`route_markers`), and on a
    small map the area kind of each location (:func:`area_markers`): above
    :data:`MAX_MARKED_LOCATIONS` a lattice's areas show in its mask's Map display instead."""
    arr = plan_markers(msg, positions, base_width)
    arr.markers += route_markers(msg, positions, base_width)
    if len(locations) <= MAX_MARKED_LOCATIONS:
        arr.markers += area_markers(locations, header, location_size)
    return arr
