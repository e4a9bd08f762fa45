"""Routes on a large map told as a person would: the places passed and the turns, not lattice points.

A lattice roadmap's locations are unnamed points ("(30, 1)"), so a route of 40 of them says
nothing. Here a route is told

- with a regions layer (:mod:`~explainable_nav.navigation.regions`): as the regions it passes,
  with the turn taken into each ("from office 1, right into the west corridor, through the middle
  corridor and the east corridor, left into office 4 (96 m)");
- without: as its straight runs, by compass heading and length, and where it starts and ends on
  the map ("from the north-west of the map (5, 40): 5 m south-east, then left 50 m east, ...").

North is +y of the map frame, east +x (ROS's REP 103 map frame, as RViz shows it from above).

An alternative is told by how it differs from the plan (:func:`difference_words`): the regions it
uses instead, or, within the same regions, where it leaves and rejoins the plan's route and on
which side it keeps. :func:`avoided_words` says what the plan keeps out of that the shortest way
passes (private areas, obstacles), which is why a plan with no tradeoff can still be longer.

>>> pts = [(0, 0), (1, 0), (2, 0), (3, 0), (3, 1), (3, 2)]
>>> run_words(pts, (0, 0, 3, 2))
'3 m east, then left 2 m north'
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import networkx as nx
import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from explainable_nav.navigation.map import Area, Density

Point = tuple[float, float]
COMPASS = ("east", "north-east", "north", "north-west", "west", "south-west", "south", "south-east")
MIN_TURN_DEG = 30.0  # a change of heading below this is no turn (lattice staircases wobble by 45 deg)
MAX_RUNS = 6  # more straight runs than this are merged, shortest first, to keep a sentence short
TURN_NEAR_M = 2.5  # a turn this close to a region's entry is the turn into it


def compass(dx: float, dy: float) -> str:
    """The eight-point compass name of a heading (east = +x, north = +y)."""
    k = int(round(math.degrees(math.atan2(dy, dx)) / 45.0)) % 8
    return COMPASS[k]


def turn(h1: float, h2: float) -> str | None:
    """"left" / "right" / "sharp left" / "back" from heading ``h1`` to ``h2`` (radians); None when
    the change is below :data:`MIN_TURN_DEG`."""
    d = math.degrees((h2 - h1 + math.pi) % (2 * math.pi) - math.pi)
    if abs(d) < MIN_TURN_DEG:
        return None
    if abs(d) > 150:
        return "back"
    side = "left" if d > 0 else "right"
    return f"sharp {side}" if abs(d) > 110 else side


def simplify(points: Sequence[Point], tol: float) -> list[int]:
    """Indices of the corners of ``points`` (Douglas-Peucker): every point within ``tol`` of the
    straight line between kept corners is dropped, so a lattice staircase becomes one diagonal."""
    if len(points) <= 2:
        return list(range(len(points)))
    keep = {0, len(points) - 1}
    stack = [(0, len(points) - 1)]
    while stack:
        a, b = stack.pop()
        (x1, y1), (x2, y2) = points[a], points[b]
        seg = math.hypot(x2 - x1, y2 - y1)
        best, far = -1.0, -1
        for i in range(a + 1, b):
            x, y = points[i]
            d = (abs((x2 - x1) * (y1 - y) - (x1 - x) * (y2 - y1)) / seg) if seg > 1e-12 else math.hypot(x - x1, y - y1)
            if d > best:
                best, far = d, i
        if best > tol:
            keep.add(far)
            stack += [(a, far), (far, b)]
    return sorted(keep)


@dataclass(frozen=True)
class Run:
    """One straight run of a route: from ``a`` to ``b`` (map frame)."""

    a: Point
    b: Point

    @property
    def length(self) -> float:
        return math.hypot(self.b[0] - self.a[0], self.b[1] - self.a[1])

    @property
    def heading(self) -> float:
        return math.atan2(self.b[1] - self.a[1], self.b[0] - self.a[0])


def runs(points: Sequence[Point], tol: float | None = None) -> list[Run]:
    """The straight runs of a route; ``tol`` (default: 0.75 x its shortest leg) as :func:`simplify`.
    At most :data:`MAX_RUNS`: the shortest run is merged into its neighbours until that many."""
    pts = [p for i, p in enumerate(points) if i == 0 or p != points[i - 1]]
    if len(pts) < 2:
        return []
    if tol is None:
        tol = 0.75 * min(math.hypot(q[0] - p[0], q[1] - p[1]) for p, q in zip(pts, pts[1:]))
    corners = [pts[i] for i in simplify(pts, tol)]
    while len(corners) - 1 > MAX_RUNS:
        lengths = [math.hypot(q[0] - p[0], q[1] - p[1]) for p, q in zip(corners, corners[1:])]
        k = min(range(len(lengths)), key=lengths.__getitem__)
        del corners[k + 1 if k + 1 < len(corners) - 1 else k]  # drop an inner corner of the shortest run
    return [Run(p, q) for p, q in zip(corners, corners[1:])]


def metres(x: float) -> str:
    return f"{x:.0f} m" if x >= 9.5 else f"{x:.1f} m".replace(".0 m", " m")


def run_words(points: Sequence[Point], box: tuple[float, float, float, float] | None = None) -> str:
    """"5 m south-east, then left 50 m east, then left 8 m north" (``box`` is unused here and kept
    for symmetry with :func:`place`)."""
    rs: list[Run] = []
    for r in runs(points):  # runs that bend less than a turn read as one
        if rs and turn(rs[-1].heading, r.heading) is None:
            rs[-1] = Run(rs[-1].a, r.b)
        else:
            rs.append(r)
    out = []
    for i, r in enumerate(rs):
        head = compass(r.b[0] - r.a[0], r.b[1] - r.a[1])
        t = turn(rs[i - 1].heading, r.heading) if i else None
        out.append(f"{t + ' ' if t else ''}{metres(r.length)} {head}")
    return ", then ".join(out)


def place(x: float, y: float, box: tuple[float, float, float, float]) -> str:
    """Where a point is on the map, in thirds: "the north-west corner", "the middle", "the east side"."""
    x0, y0, x1, y1 = box

    def third(v: float, lo: float, hi: float) -> int:
        if hi - lo < 1e-9:
            return 1
        return min(2, max(0, int(3 * (v - lo) / (hi - lo))))

    col, row = third(x, x0, x1), third(y, y0, y1)
    ns = ("south", "", "north")[row]
    ew = ("west", "", "east")[col]
    if ns and ew:
        return f"the {ns}-{ew} corner"
    if ns or ew:
        return f"the {ns or ew} side"
    return "the middle"


def _the(name: str) -> str:
    """"the east corridor", but "office 1", "Lab 3" (a numbered or capitalised name is a proper name)."""
    if name[:1].isupper() or name.split()[-1][:1].isdigit() or name.lower().startswith("the "):
        return name
    return f"the {name}"


def _join(items: Sequence[str]) -> str:
    items = list(items)
    if len(items) <= 1:
        return "".join(items)
    return ", ".join(items[:-1]) + " and " + items[-1]


def route_length(points: Sequence[Point]) -> float:
    return sum(math.hypot(q[0] - p[0], q[1] - p[1]) for p, q in zip(points, points[1:]))


def region_sequence(points: Sequence[Point], regions: Any, min_length: float = 0.0) -> list[tuple[str, int]]:
    """The regions a route passes, in order, each with the index of the point where it is entered
    (points in no region are skipped; a region left and re-entered counts again). A region
    passed for less than ``min_length`` metres between the first and the last is left out: a
    route that clips a room's corner on a lattice does not go "into" it."""
    names = regions.names_at([p[0] for p in points], [p[1] for p in points])
    runs_: list[tuple[str | None, int]] = []
    for i, n in enumerate(names):
        if not runs_ or runs_[-1][0] != n:
            runs_.append((n, i))
    ends = [i for _, i in runs_[1:]] + [len(points) - 1]
    named = [(n, i, e) for (n, i), e in zip(runs_, ends) if n is not None]
    kept = [(n, i) for k, (n, i, e) in enumerate(named)
            if k in (0, len(named) - 1) or route_length(points[i:e + 1]) >= min_length]
    seq: list[tuple[str, int]] = []
    for n, i in kept:
        if not seq or seq[-1][0] != n:
            seq.append((n, i))
    return seq


#: A region passed for less than this many metres between others is not told (see region_sequence).
MIN_REGION_M = 2.0


def region_words(points: Sequence[Point], regions: Any) -> str | None:
    """"from office 1, right into the west corridor, through the middle corridor, left into office 4";
    None when the route touches no region."""
    seq = region_sequence(points, regions, MIN_REGION_M)
    if not seq:
        return None
    if len(seq) == 1:
        return f"within {_the(seq[0][0])}"
    rs = runs(points)
    corners = [(r.a, rs[i - 1].heading, r.heading) for i, r in enumerate(rs) if i]
    parts: list[list[str]] = [["from", _the(seq[0][0])]]
    for k, (name, i) in enumerate(seq[1:], start=1):
        x, y = points[i]
        near = [turn(h1, h2) for (cx, cy), h1, h2 in corners if math.hypot(cx - x, cy - y) <= TURN_NEAR_M]
        t = next((w for w in near if w), None)
        verb = f"{t} into" if t else ("into" if k == len(seq) - 1 else "through")
        if verb == "through" and parts[-1][0] == "through":  # "through the middle and the east corridor"
            parts[-1].append(_the(name))
        else:
            parts.append([verb, _the(name)])
    return ", ".join(f"{p[0]} {_join(p[1:])}" for p in parts)


def route_words(points: Sequence[Point], box: tuple[float, float, float, float], regions: Any = None,
                ends: tuple[str, str] | None = None) -> str:
    """A route for a person: by its regions when ``regions`` names any place it passes, else by its
    runs between where it starts and ends on the map (``box``: the map's x0, y0, x1, y1); its length
    last. ``ends``: how to name the start and end points (default: their coordinates)."""
    if len(points) < 2:
        return "staying where I am"
    total = metres(route_length(points))
    if regions is not None and (told := region_words(points, regions)) is not None:
        return f"{told} ({total})"
    a, b = points[0], points[-1]
    start, end = ends or (_xy(a), _xy(b))
    return (f"from {place(*a, box)} of the map {start}: {run_words(points)}, to {place(*b, box)} {end}"
            f" ({total})")


def _xy(p: Point) -> str:
    return f"({p[0]:g}, {p[1]:g})"


def _diverge(a: Sequence[str], b: Sequence[str]) -> tuple[int, int, int]:
    """(i, ja, jb): ``a`` and ``b`` share ``a[:i]`` and their tails ``a[ja:]`` == ``b[jb:]``."""
    i = 0
    while i < min(len(a), len(b)) and a[i] == b[i]:
        i += 1
    ja, jb = len(a), len(b)
    while ja > i and jb > i and a[ja - 1] == b[jb - 1]:
        ja, jb = ja - 1, jb - 1
    return i, ja, jb


def difference_words(plan_ids: Sequence[str], alt_ids: Sequence[str], pos: Any, regions: Any = None,
                     navmap: Any = None, speeds: tuple[Sequence[float], Sequence[float]] | None = None,
                     full: float | None = None) -> str:
    """How an alternative's route differs from the plan's: the regions it uses instead, else where it
    leaves and rejoins the plan's route and on which side it keeps ("it leaves my route at (53, 21),
    keeps about 2 m north of it for 12 m and rejoins it at (64, 27)"); with ``navmap``, also the
    metres of private areas and obstacles it drives more or less than the plan, and with the
    moves' ``speeds`` (plan's, alternative's) the metres at ``full`` speed through obstacles
    (:func:`exposure_words`): what its tradeoff is made of."""
    told = _where_words(plan_ids, alt_ids, pos, regions)
    if navmap is not None:
        mine, theirs = (exposure(navmap, ids, sp, full)
                        for ids, sp in zip((plan_ids, alt_ids), speeds or (None, None)))
        if more := exposure_words(mine, theirs):
            told += f", {more}"
    return told


def _where_words(plan_ids: Sequence[str], alt_ids: Sequence[str], pos: Any, regions: Any) -> str:
    def pts(ids):
        return [pos(i) for i in ids]

    if regions is not None:
        # told: the regions one passes for a while that the other does not touch at all
        mine, theirs = (region_sequence(pts(ids), regions, MIN_REGION_M) for ids in (plan_ids, alt_ids))
        touched_mine, touched_theirs = ({n for n, _ in region_sequence(pts(ids), regions)}
                                        for ids in (plan_ids, alt_ids))
        extra = [n for n in dict.fromkeys(n for n, _ in theirs) if n not in touched_mine]
        skipped = [n for n in dict.fromkeys(n for n, _ in mine) if n not in touched_theirs]
        if extra and skipped:
            return f"it goes through {_join([_the(n) for n in extra])} instead of {_join([_the(n) for n in skipped])}"
        if extra:
            return f"it also goes through {_join([_the(n) for n in extra])}"
        if skipped:
            return f"it keeps out of {_join([_the(n) for n in skipped])}"
    i, ja, jb = _diverge(plan_ids, alt_ids)
    if i == len(plan_ids) == len(alt_ids):
        return "it takes the same way"
    leave = pos(alt_ids[max(i - 1, 0)])
    rejoin = pos(alt_ids[min(jb, len(alt_ids) - 1)])
    mine, theirs = pts(plan_ids[max(i - 1, 0):ja + 1]), pts(alt_ids[max(i - 1, 0):jb + 1])
    (mx, my), (tx, ty) = _centre(mine), _centre(theirs)
    where = ""
    if regions is not None and (n := regions.name_at(*leave)) is not None:
        where = f" in {_the(n)}"
    side = math.hypot(tx - mx, ty - my)
    keeps = f"keeps about {metres(side)} {compass(tx - mx, ty - my)} of it" if side >= 0.5 else "runs beside it"
    return (f"it leaves my route at {_xy(leave)}{where}, {keeps} for {metres(route_length(theirs))} "
            f"and rejoins it at {_xy(rejoin)}")


def _centre(points: Sequence[Point]) -> Point:
    """The length-weighted centre of a polyline (its points' mean when it has no length)."""
    total = route_length(points)
    if total <= 1e-12:
        return (sum(p[0] for p in points) / len(points), sum(p[1] for p in points) / len(points))
    cx = cy = 0.0
    for p, q in zip(points, points[1:]):
        w = math.hypot(q[0] - p[0], q[1] - p[1]) / total
        cx += w * (p[0] + q[0]) / 2
        cy += w * (p[1] + q[1]) / 2
    return cx, cy


#: What a route may drive through that a person minds, the cause of collisions first: key -> how
#: its metres read after "5 m more" / "5 m less".
EXPOSURE_WORDS = {"fast:dense": "at full speed through dense obstacles",
                  "fast:sparse": "at full speed through sparse obstacles",
                  "area:private": "of private area", "area:semi-private": "of semi-private area",
                  "density:dense": "of corridor dense with obstacles",
                  "density:sparse": "of corridor partly blocked by obstacles"}


def exposure(navmap: Any, ids: Sequence[str], speeds: Sequence[float] | None = None,
             full: float | None = None) -> dict[str, float]:
    """Metres of the route ``ids`` in each :data:`EXPOSURE_WORDS` kind: a move counts in the area it
    arrives in (as the planner's intrusiveness counts it) and in its corridor's density; given the
    moves' ``speeds``, a move at ``full`` speed through obstacles also counts as ``fast:``, which
    is where collisions come from."""
    out: dict[str, float] = {}

    def add(key: str, metres_: float) -> None:
        out[key] = out.get(key, 0.0) + metres_

    for k, (a, b) in enumerate(zip(ids, ids[1:])):
        c = navmap.corridor(a, b)
        area = str(navmap.location(b).area.value)
        if area != "public":
            add(f"area:{area}", c.length)
        if c.density.value != "clear":
            add(f"density:{c.density.value}", c.length)
            if speeds is not None and full is not None and speeds[k] >= full:
                add(f"fast:{c.density.value}", c.length)
    return out


def exposure_words(mine: dict[str, float], theirs: dict[str, float], tol: float = 0.5) -> str | None:
    """"driving 2.2 m more at full speed through dense obstacles and 20 m less of corridor dense
    with obstacles" than ``mine`` (differences under ``tol`` metres are not told); None when
    nothing differs.

    >>> exposure_words({"area:private": 2.0}, {"density:sparse": 5.1})
    'driving 5.1 m more of corridor partly blocked by obstacles and 2 m less of private area'
    """
    diff = {k: theirs.get(k, 0.0) - mine.get(k, 0.0) for k in EXPOSURE_WORDS}
    # all the extra obstacle metres at full speed: said once, as full speed
    more = [(k, d) for k, d in diff.items() if not (k.startswith("density:") and abs(d) >= tol
                                                      and abs(diff["fast:" + k.split(":")[1]] - d) < tol)]
    told = [f"{metres(d)} more {EXPOSURE_WORDS[k]}" for k, d in more if d >= tol] + \
        [f"{metres(-d)} less {EXPOSURE_WORDS[k]}" for k, d in more if d <= -tol]
    return f"driving {_join(told)}" if told else None


def shortest_way(navmap: Any, start: str, goal: str) -> list[str]:
    """The shortest route by length alone (what the robot would drive if nothing else counted); of
    routes equally short, one through private areas and obstacles (a millionth off their length),
    so that a plan the masks moved at no cost is compared with the way they moved it from.

    One csgraph Dijkstra over the map's arrays: this runs with every explanation on a lattice,
    whose maps reach 10^5-10^6 locations (a networkx search with a Python weight per edge took
    tens of seconds there).
    """
    arr = navmap.arrays()
    n = len(arr.ids)
    src = np.repeat(np.arange(n, dtype=np.int64), np.diff(arr.ptr))
    exposed = (arr.area[arr.dst] != list(Area).index(Area.PUBLIC)) | (arr.density != list(Density).index(Density.CLEAR))
    # A zero-length corridor stays an edge (an explicit zero would be one, but a floor keeps it).
    w = np.maximum(arr.length * np.where(exposed, 1 - 1e-6, 1.0), 1e-12)
    pos = navmap.index
    s, g = pos[start], pos[goal]
    _, pred = dijkstra(csr_matrix((w, (src, arr.dst)), shape=(n, n)), indices=s, return_predecessors=True)
    if g != s and pred[g] < 0:
        raise nx.NetworkXNoPath(f"no route from {start} to {goal}")
    path = [g]
    while path[-1] != s:
        path.append(int(pred[path[-1]]))
    return [arr.ids[i] for i in reversed(path)]


def avoided_words(navmap: Any, plan_ids: Sequence[str], regions: Any = None) -> str | None:
    """"My route keeps out of lab 3 (private) and 10 m of corridor dense with obstacles, which the
    shortest way, 12 m shorter, passes through." ("... which a way just as short passes through":
    the masks moved the route at no cost.) None when the shortest ways pass nothing the plan keeps
    out of."""
    if len(plan_ids) < 2:
        return None
    short = shortest_way(navmap, plan_ids[0], plan_ids[-1])
    plan_len = sum(navmap.corridor(a, b).length for a, b in zip(plan_ids, plan_ids[1:]))
    short_len = sum(navmap.corridor(a, b).length for a, b in zip(short, short[1:]))
    if plan_len - short_len < -1e-6:  # a plan shorter than the shortest way: not a road map's path
        return None
    mine, theirs = exposure(navmap, plan_ids), exposure(navmap, short)
    amounts = [f"{metres(theirs.get(k, 0.0) - mine.get(k, 0.0))} {EXPOSURE_WORDS[k]}" for k in EXPOSURE_WORDS
               if theirs.get(k, 0.0) - mine.get(k, 0.0) >= 0.5]
    names: list[str] = []
    if regions is not None:
        pos = _pos(navmap)
        used = {n for n, _ in region_sequence([pos(i) for i in plan_ids], regions)}
        names = list(dict.fromkeys(n for n, _ in region_sequence([pos(i) for i in short], regions, MIN_REGION_M)
                                   if n not in used))
    if not amounts and not names:
        return None
    what = _join([_the(n) for n in names]) + (f" ({_join(amounts)})" if amounts else "") if names else _join(amounts)
    if plan_len - short_len < 0.5:  # the masks moved the route at no cost
        return f"My route keeps out of {what}, which a way just as short passes through."
    return (f"My route keeps out of {what}, which the shortest way, {metres(plan_len - short_len)} "
            f"shorter, passes through.")


def _pos(navmap: Any):
    def pos(i: str) -> Point:
        loc = navmap.location(i)
        return (loc.x, loc.y)
    return pos
