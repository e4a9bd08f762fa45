"""RViz markers that tell the plans apart: each alternative dashed, a label per plan, start and goal.

The dashes are checked against the route they are laid on (every dash lies on a leg of the
alternative, together they cover about half its length); the label sits on its own route.
"""

from __future__ import annotations

import math

from visualization_msgs.msg import Marker

from explainable_nav.ros import convert, messages
from test_ros_convert import POS, small_contrast


def _on_segment(p, a, b, tol=1e-9) -> bool:
    cross = (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
    dot = (p[0] - a[0]) * (b[0] - a[0]) + (p[1] - a[1]) * (b[1] - a[1])
    return abs(cross) <= tol and -tol <= dot <= (b[0] - a[0]) ** 2 + (b[1] - a[1]) ** 2 + tol


def test_alternatives_are_dashed_labelled_and_the_ends_marked():
    msg = messages.explanation_msg(small_contrast(), start="A", goal="G", position=POS.get)
    out = convert.route_markers(msg, POS, base_width=0.05)
    by = {}
    for m in out:
        by.setdefault(m.ns, []).append(m)
    assert set(by) == {"dashed", "labels", "ends"}
    (dash,) = by["dashed"]
    assert dash.type == Marker.LINE_LIST and len(dash.points) % 2 == 0 and dash.points
    legs = list(zip("ABC", "BCG"))
    on = 0.0
    for p, q in zip(dash.points[::2], dash.points[1::2]):
        assert any(_on_segment((p.x, p.y), POS[a], POS[b]) and _on_segment((q.x, q.y), POS[a], POS[b])
                   for a, b in legs)
        on += math.hypot(q.x - p.x, q.y - p.y)
    total = sum(math.dist(POS[a], POS[b]) for a, b in legs)
    assert 0.4 * total <= on <= 0.6 * total
    labels = {m.text: m for m in by["labels"]}
    assert set(labels) == {"solution", "alternative: lower travel time"}
    alt = labels["alternative: lower travel time"]
    # the alternative's label is on its own route, away from the solution's A-G line
    assert any(_on_segment((alt.pose.position.x, alt.pose.position.y), POS[a], POS[b]) for a, b in legs)
    texts = {m.text: (m.pose.position.x, m.pose.position.y) for m in by["ends"] if m.type == Marker.TEXT_VIEW_FACING}
    assert texts == {"Start": POS["A"], "Goal": POS["G"]}
    assert len({m.id for m in out}) == len(out)
