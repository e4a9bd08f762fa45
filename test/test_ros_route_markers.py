"""RViz markers (ros/markers.py): what is drawn, checked against the routes it is drawn from.

The solution is one solid line list through exactly its legs; each alternative is dashed (every
dash lies on one of its legs, and together they cover about half its length); a label per plan
on its own route; start and goal marked and labelled; the area kind of each location only on a
map of at most the pictures' threshold of locations.
"""

from __future__ import annotations

import math

from visualization_msgs.msg import Marker

from explainable_nav.navigation.lattice_pictures import MAX_DRAWN_LOCATIONS
from explainable_nav.navigation.map import Area, Location
from explainable_nav.ros import markers, messages
from test_ros_convert import POS, small_contrast

LEGS = list(zip("ABC", "BCG"))  # the alternative's route; the solution is A -> G


def _on_segment(p, a, b, tol=1e-9) -> bool:
    cross = (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
    dot = (p[0] - a[0]) * (b[0] - a[0]) + (p[1] - a[1]) * (b[1] - a[1])
    return abs(cross) <= tol and -tol <= dot <= (b[0] - a[0]) ** 2 + (b[1] - a[1]) ** 2 + tol


def _msg():
    return messages.explanation_msg(small_contrast(), start="A", goal="G", position=POS.get)


def _locations(n: int) -> list[Location]:
    """The four named locations and n - 4 more along a line, half of them private."""
    out = [Location(k, x, y, Area.PUBLIC) for k, (x, y) in POS.items()]
    out += [Location(f"p{i}", 10.0 + i, -5.0, Area.PRIVATE if i % 2 else Area.SEMI_PRIVATE)
            for i in range(n - len(out))]
    return out


def _pairs(m: Marker) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    return [((p.x, p.y), (q.x, q.y)) for p, q in zip(m.points[::2], m.points[1::2])]


def test_the_solution_is_solid_and_each_alternative_dashed_along_its_own_legs():
    msg = _msg()
    assert messages.route(msg.alternatives[0].plan) == ["A", "B", "C", "G"]
    arr = markers.plan_markers(msg, POS, base_width=0.05)
    assert arr.markers[0].action == Marker.DELETEALL
    by = {}
    for m in arr.markers[1:]:
        by.setdefault(m.ns, []).append(m)
    assert set(by) == {"solution", "alternative_travel_time"}
    (sol,) = by["solution"]
    assert sol.type == Marker.LINE_LIST and _pairs(sol) == [(POS["A"], POS["G"])]  # solid: the leg itself
    (alt,) = by["alternative_travel_time"]
    on = 0.0
    for p, q in _pairs(alt):
        assert any(_on_segment(p, POS[a], POS[b]) and _on_segment(q, POS[a], POS[b]) for a, b in LEGS)
        on += math.dist(p, q)
    total = sum(math.dist(POS[a], POS[b]) for a, b in LEGS)
    assert len(_pairs(alt)) > len(LEGS) and 0.4 * total <= on <= 0.6 * total  # dashed, not solid
    assert (sol.color.r, sol.color.g, sol.color.b) != (alt.color.r, alt.color.g, alt.color.b)
    assert sol.scale.x < alt.scale.x  # the solution drives at half speed, drawn thinner


def test_each_plan_is_labelled_on_its_own_route_and_the_ends_marked():
    msg = _msg()
    out = markers.route_markers(msg, POS, base_width=0.05)
    by = {}
    for m in out:
        by.setdefault(m.ns, []).append(m)
    assert set(by) == {"labels", "ends"}
    labels = {m.text: (m.pose.position.x, m.pose.position.y) for m in by["labels"]}
    assert set(labels) == {"solution", "alternative: lower travel time"}
    # the alternative's label is on its own route, at its point farthest from the solution's A-G line
    alt = labels["alternative: lower travel time"]
    assert any(_on_segment(alt, POS[a], POS[b]) for a, b in LEGS) and alt == POS["C"]
    assert _on_segment(labels["solution"], POS["A"], POS["G"])
    texts = {m.text: (m.pose.position.x, m.pose.position.y) for m in by["ends"] if m.type == Marker.TEXT_VIEW_FACING}
    assert texts == {"Start": POS["A"], "Goal": POS["G"]}
    spheres = {(m.pose.position.x, m.pose.position.y) for m in by["ends"] if m.type == Marker.SPHERE}
    assert spheres == {POS["A"], POS["G"]}


def test_no_marker_per_location_above_the_threshold():
    assert markers.MAX_MARKED_LOCATIONS == MAX_DRAWN_LOCATIONS  # RViz and render draw alike
    msg = _msg()
    for n, marked in ((MAX_DRAWN_LOCATIONS, True), (MAX_DRAWN_LOCATIONS + 1, False), (5000, False)):
        locs = _locations(n)
        arr = markers.explanation_markers(msg, {loc.id: (loc.x, loc.y) for loc in locs}, locs, msg.header, 0.05, 0.3)
        ns = {m.ns for m in arr.markers if m.action == Marker.ADD}
        assert {"solution", "alternative_travel_time", "labels", "ends"} <= ns
        assert ("areas" in ns) is marked
        if not marked:  # no marker, of any kind, holds a point per location
            assert max(len(m.points) for m in arr.markers) < 40
        if marked:
            areas = {m.text: m for m in arr.markers if m.ns == "areas"}
            assert sum(len(m.points) for m in areas.values()) == n
            assert set(areas) == {"public", "private", "semi-private"}
            assert len({(m.type, m.scale.x) for m in areas.values()}) == 3
        assert len({(m.ns, m.id) for m in arr.markers if m.action == Marker.ADD}) == \
            sum(m.action == Marker.ADD for m in arr.markers)


def test_path_follows_the_route():
    msg = _msg()
    path = markers.path_msg(msg.alternatives[0].plan, POS, msg.header)
    assert [(p.pose.position.x, p.pose.position.y) for p in path.poses] == [POS[k] for k in "ABCG"]


def test_dashes_run_on_across_short_legs():
    # forty 0.1 m steps dashed with a 1 m period: four dashes of 0.5 m, not one per step
    segs = [((0.1 * i, 0.0), (0.1 * (i + 1), 0.0), 0.7) for i in range(40)]
    pieces = markers.dashes(segs, 1.0)
    on = [(a[0], b[0]) for a, b, _ in pieces]
    covered = sum(b - a for a, b in on)
    assert math.isclose(covered, 2.0, abs_tol=1e-9)
    starts = sorted({round(a, 9) for a, _ in on})
    assert [s for s in starts if math.isclose(s % 1.0, 0.0, abs_tol=1e-9)] == [0.0, 1.0, 2.0, 3.0]
    assert all(math.floor(a * 2 + 1e-9) % 2 == 0 for a, _ in on)  # every piece in an "on" half
