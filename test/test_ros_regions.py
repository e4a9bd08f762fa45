"""The planner's ``regions_file`` reaches the explainer's words on a lattice map (issue 21): routes
told by the regions they pass and their turns, as the CLI's ``--regions`` tells them, not as
lattice coordinates; a goal and a patrol (the long-run average criterion).

In-process nodes (no DDS): the planner's publishers hand their messages to the explainer's
callbacks, through a serialise / deserialise round trip, as the wire would. The regions each
location is in are checked against the floor's own layout (``room_of``: no polygon code), and the
route words against the CLI's functions on the planner's own solved plans.
"""

from __future__ import annotations

import re

import pytest
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message, serialize_message

from explainable_nav.testing import floor_plan
from explainable_nav.testing.floor_plan import floor, regions_yaml, room_of

from explainable_nav.navigation.lattice_facts import describer
from explainable_nav.navigation.regions import load_regions
from explainable_nav.ros import messages, words
from explainable_nav.ros.context import from_msg
from explainable_nav.ros.explainer_node import ExplainerNode
from explainable_nav.ros.planner_node import PlannerNode

START, GOAL = (5.0, 40.0), (80.0, 40.0)
COORDINATES = re.compile(r"\(\d+(\.\d+)?, \d+(\.\d+)?\)")  # a lattice location's id


def _wire(msg):
    return deserialize_message(serialize_message(msg), type(msg))


def _run(rclpy_context, tmp_path, with_regions=True, **params):
    """Plan on the generated floor with the regions file; the explainer's texts, the context on the
    wire, the planner's solved plan and the regions file's path."""
    path = tmp_path / "regions.yaml"
    path.write_text(regions_yaml())
    overrides = [Parameter("start", value=f"{START[0]},{START[1]}"), Parameter("snap_tolerance", value=1.0),
                 Parameter("regions_file", value=str(path) if with_regions else ""),
                 Parameter("roadmap.spacing", value=1.0)]
    overrides += [Parameter(k, value=v) for k, v in params.items()]
    planner = PlannerNode(context=rclpy_context, parameter_overrides=overrides)
    explainer = ExplainerNode(record_inputs=False, context=rclpy_context)
    texts, contexts = [], []
    try:
        planner.outputs.plan_pub.publish = lambda m: explainer._on_plan(_wire(m))
        planner.outputs.context_pub.publish = lambda m: (contexts.append(_wire(m)), explainer._on_context(contexts[-1]))
        explainer._text_pub.publish = lambda m: texts.append(m.data)
        occ, area, dens = floor(0.25)
        for key, topic, g in (("map", "/map", occ), ("area_mask", "/explainable_nav/area_mask", area),
                              ("density_mask", "/explainable_nav/density_mask", dens)):
            planner._grid_callback(key, topic)(messages.grid_msg(g))
        planner._work()
        if "patrol" not in params:
            planner._on_goal(messages.goal_pose(*GOAL))
            planner._work()
        solved = planner.missions.solved
        latest = explainer._latest
    finally:
        for node in (planner, explainer):
            node.close()
            node.destroy_node()
    return texts, contexts, solved, latest, load_regions(path) if with_regions else None


def _check_words(text: str, solved, latest, regions) -> None:
    # the CLI's route words (navigation.lattice_facts) on the planner's own plans, said by the explainer
    describe = describer(solved.problem, solved.contrast, regions)
    for plan in [solved.contrast.solution] + [a.plan for a in solved.contrast.alternatives]:
        told = describe(plan)
        assert told in text, (told, text)
    if regions is None:
        return
    # the regions the route passes, in order, by the floor's layout: each named, in that order
    nav = solved.navmap
    on_route = [room_of(nav.location(i).x, nav.location(i).y) for i in words.route_ids(latest.solution)]
    passed = [n for k, n in enumerate(on_route) if n is not None and (k == 0 or on_route[k - 1] != n)]
    first = text.split("\n\n")[0]
    at = 0
    for name in passed:
        hit = re.search(re.escape(name), first[at:])
        assert hit, (name, first)
        at += hit.end()


def test_a_goal_on_a_lattice_is_told_by_regions_and_turns(rclpy_context, tmp_path):
    texts, contexts, solved, latest, regions = _run(rclpy_context, tmp_path)
    assert solved is not None and latest is not None and texts
    [wire] = contexts[-1:]
    context = from_msg(wire)
    # the planner computed each location's region once; the wire carries them, checked by the layout
    assert context.lattice and len(wire.location_regions) == len(wire.locations)
    lo, hi = floor_plan.CORRIDOR
    edges_x, edges_y = set(floor_plan.ROOM_XS) | {30.0, 55.0}, {lo, hi}
    inside = [loc for loc in context.locations if loc.x not in edges_x and loc.y not in edges_y]  # no edge: no tie
    assert len(inside) > 0.8 * len(context.locations)
    for loc in inside:
        assert context.regions.get(loc.id) == room_of(loc.x, loc.y), loc
    text = texts[-1]
    _check_words(text, solved, latest, regions)
    first = text.split("\n\n")[0]
    assert "from office 1" in first and "office 4" in first
    # the route is not a list of lattice coordinates any more
    assert " => " not in first and not COORDINATES.search(first), first
    # the xplanning style keeps the original's file names on every map
    xplanning = words.explanation_text(latest, context, "xplanning")
    assert "solnPolicy.json" in xplanning and "office" not in xplanning


def test_a_patrol_on_a_lattice_is_told_by_regions(rclpy_context, tmp_path):
    texts, contexts, solved, latest, regions = _run(rclpy_context, tmp_path, patrol=["(5, 40)", "(80, 40)"])
    assert solved is not None and latest is not None and texts
    assert latest.criterion == "average" and from_msg(contexts[-1]).per == "patrol round"
    text = texts[-1]
    assert "Per patrol round" in text
    _check_words(text, solved, latest, regions)


def test_a_bad_regions_file_refuses_to_start_in_one_line(rclpy_context, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("regions: [{name: lab, polygon: [[0, 0], [1, 1]]}]\n")
    for path, says in ((bad, "regions_file.regions[0].polygon: 'lab' needs a list of at least three"),
                       (tmp_path / "gone.yaml", "regions_file: no regions file")):
        with pytest.raises(Exception) as refused:
            PlannerNode(context=rclpy_context, parameter_overrides=[Parameter("regions_file", value=str(path))])
        assert str(refused.value).startswith(says) and "\n" not in str(refused.value), refused.value


@pytest.mark.parametrize("patrol", [[], ["(5, 40)", "(80, 40)"]], ids=["goal", "patrol"])
def test_without_regions_a_lattice_route_is_told_by_the_map_s_parts_and_its_runs(rclpy_context, tmp_path, patrol):
    texts, contexts, solved, latest, _ = _run(rclpy_context, tmp_path, with_regions=False,
                                              **({"patrol": patrol} if patrol else {}))
    context = from_msg(contexts[-1])
    assert context.lattice and not context.regions and not list(contexts[-1].location_regions)
    text = texts[-1]
    _check_words(text, solved, latest, None)
    first = text.split("\n\n")[0]
    assert "of the map" in first and " => " not in first and "office" not in first
