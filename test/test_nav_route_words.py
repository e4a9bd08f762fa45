"""Words on a lattice roadmap: routes as places and turns, intrusiveness in metres, alternatives by how
they differ, and what the masks make the route avoid; with and without a regions layer.

Checked against independent computations: the region each route point lies in by the floor's own
rectangles (not the polygon code), the metres by summing the corridors along the plan's states,
the shortest way by networkx's Dijkstra.
"""

from __future__ import annotations

import math
import re

import networkx as nx
import numpy as np
import pytest
import yaml

from explainable_nav.navigation import route_words as rw
from explainable_nav.navigation.builder import build
from explainable_nav.navigation.explanation import explain
from explainable_nav.navigation.mission import Mission
from explainable_nav.navigation.lattice_facts import is_lattice, route_ids
from explainable_nav.navigation.map import MapError
from explainable_nav.navigation.profiles import Price, PriceProfile
from explainable_nav.navigation.regions import Regions, load_regions
from explainable_nav.navigation.roadmap import RoadmapParams, build_roadmap
from explainable_nav.testing.floor_plan import floor, regions_yaml, room_of

PROFILE = PriceProfile({"travel_time": Price(1), "collision": Price(10, 0.1), "intrusiveness": Price(3)})


@pytest.fixture(scope="module")
def nav():
    occ, area, dens = floor(0.25)
    return build_roadmap(occ, RoadmapParams(spacing=1.0, refine=1), area, dens)  # the words / pictures of one lattice


@pytest.fixture(scope="module")
def regions():
    return Regions.from_data(yaml.safe_load(regions_yaml()))


@pytest.fixture(scope="module")
def north(nav):
    """Office 1 to office 4: the corridor (slow, no private area) against the rooms' side doors."""
    problem = build(nav, Mission("goal", PROFILE, "(5, 40)", "(80, 40)"))
    return problem, explain(problem).contrast


def _collapse(names):
    out = []
    for n in names:
        if n is not None and (not out or out[-1] != n):
            out.append(n)
    return out


def _route(problem, plan):
    ids = route_ids(problem.mdp, plan.policy)
    return ids, [(problem.nav.location(i).x, problem.nav.location(i).y) for i in ids]


def test_a_lattice_is_recognised_and_the_study_floor_is_not(nav):
    from explainable_nav.navigation.map import Location, NavMap

    assert is_lattice(nav)
    assert not is_lattice(NavMap.build([Location("L1", 0, 0), Location("L2", 1, 0)], []))


def test_routes_are_told_by_regions_and_turns_not_coordinates(north, regions):
    problem, contrast = north
    text = explain(problem, contrast=contrast, regions=regions).text
    assert "=>" not in text and "->" not in text
    assert not re.search(r"\(\d+, \d+\) [-=]>", text)
    ids, pts = _route(problem, contrast.solution)
    expected = _collapse(room_of(x, y) for x, y in pts)
    assert expected[0] == "office 1" and expected[-1] == "office 4"
    first = text.split("\n\n")[0]
    told = first[first.index("policy (") + 8:]
    # every region the route passes is named, in the order it passes them
    at = [told.index(n) for n in expected]
    assert at == sorted(at), (expected, told)
    length = sum(problem.nav.corridor(a, b).length for a, b in zip(ids, ids[1:]))
    assert f"({length:.0f} m)" in told


def test_an_alternative_is_told_by_the_regions_it_uses_instead(north, regions):
    problem, contrast = north
    assert contrast.alternatives, "the floor's mission has a tradeoff"
    text = explain(problem, contrast=contrast, regions=regions).text
    sol = set(_collapse(room_of(*p) for p in _route(problem, contrast.solution)[1]))
    for k, alt in enumerate(contrast.alternatives, start=1):
        theirs = _collapse(room_of(*p) for p in _route(problem, alt.plan)[1])
        extra = [n for n in dict.fromkeys(theirs) if n not in sol]
        para = text.split("\n\n")[k]
        # a room is told with its article where it takes one ("the kitchen", "office 2")
        assert extra and re.search(rf"it (also )?goes through (the )?{re.escape(extra[0])}", para), para


def test_intrusiveness_on_a_lattice_is_in_metres_both_criteria(nav):
    for mission in (Mission("goal", PROFILE, "(5, 40)", "(80, 40)"),
                    Mission("patrol", PROFILE, "(5, 10)", None, ("(5, 10)", "(80, 40)"))):
        problem = build(nav, mission)
        ex = explain(problem)
        ids, _ = _route(problem, ex.contrast.solution)
        semi = sum(problem.nav.corridor(a, b).length for a, b in zip(ids, ids[1:])
                   if problem.nav.location(b).area.value == "semi-private")
        # the route walked is the plan the numbers are of: its arrivals are the planner's count
        arrivals = sum(1 for b in ids[1:] if problem.nav.location(b).area.value == "semi-private")
        _, events = problem.values(ex.contrast.solution)
        assert math.isclose(events["intrusiveness"]["somewhat-intrusive"], arrivals, abs_tol=1e-6)
        first = ex.text.split("\n\n")[0]
        assert f"somewhat intrusive for {semi:.0f} metres" in first
        assert "locations" not in first
        if mission.is_patrol:
            assert first.count("Per patrol round") == 1


def test_the_xplanning_style_keeps_the_per_location_counts(north):
    problem, contrast = north
    text = explain(problem, contrast=contrast, style="xplanning").text
    assert "locations (" in text and "metres" not in text


def test_without_regions_places_are_corners_headings_and_metres(north):
    problem, contrast = north
    text = explain(problem, contrast=contrast).text
    first = text.split("\n\n")[0]
    assert "from the north-west corner of the map (5, 40)" in first
    assert "to the north-east corner (80, 40)" in first
    runs = re.findall(r"(\d+(?:\.\d)?) m (east|west|north|south|north-east|north-west|south-east|south-west)\b", first)
    assert 2 <= len(runs) <= rw.MAX_RUNS
    _, pts = _route(problem, contrast.solution)
    # the runs add up to the straight-line pieces of the route: no longer than the route, not much shorter
    total = sum(float(m) for m, _ in runs)
    assert total <= rw.route_length(pts) + 0.5 * len(runs) and total >= 0.85 * rw.route_length(pts)
    alt = text.split("\n\n")[1]
    assert "it leaves my route at" in alt and "rejoins it at" in alt


def test_the_route_avoided_at_no_cost_is_said_with_the_shortest_way(north, regions):
    problem, contrast = north
    nav = problem.nav
    ids, _ = _route(problem, contrast.solution)
    short = nx.dijkstra_path(nav.graph, ids[0], ids[-1], weight=lambda u, v, d: d["corridor"].length)
    diff = sum(nav.corridor(a, b).length for a, b in zip(ids, ids[1:])) - \
        sum(nav.corridor(a, b).length for a, b in zip(short, short[1:]))
    assert diff > 1
    private = sum(nav.corridor(a, b).length for a, b in zip(short, short[1:])
                  if nav.location(b).area.value == "private")
    for r, named in ((None, None), (regions, "lab 3")):
        first = explain(problem, contrast=contrast, regions=r).text.split("\n\n")[0]
        assert f"which the shortest way, {diff:.0f} m shorter, passes through." in first
        assert f"{private:.0f} m of private area" in first
        if named:
            assert "My route keeps out of" in first and named in first


def test_no_avoid_sentence_when_the_plan_is_the_shortest_way(nav, regions):
    problem = build(nav, Mission("goal", PROFILE, "(5, 10)", "(80, 10)"))
    text = explain(problem, regions=regions).text
    assert "no tradeoff to explain" in text and "keeps out of" not in text
    assert "from the store room, through the kitchen and the loading dock" in text


def _obstacle_metres(problem, plan) -> dict[str, float]:
    """Summed here from the plan's own steps: metres per density, and at full speed (0.7 m/s)."""
    from explainable_nav.navigation.policy_io import plan_steps

    out: dict[str, float] = {}
    for st in plan_steps(problem.mdp, plan.policy):
        if st["action"] != "moveTo":
            continue
        c = problem.nav.corridor(st["location"], st["target"])
        d = c.density.value
        if d != "clear":
            out[d] = out.get(d, 0.0) + c.length
            if st["speed"] >= max(problem.domain.speeds):
                out[f"fast {d}"] = out.get(f"fast {d}", 0.0) + c.length
    return out


def test_an_alternative_is_told_by_the_obstacles_it_drives_at_full_speed(north, regions):
    """The floor's alternative avoids most of the dense stretch but drives some of it at full speed:
    that is where its collisions come from, and both are said, with or without regions."""
    problem, contrast = north
    mine, theirs = (_obstacle_metres(problem, p) for p in (contrast.solution, contrast.alternatives[0].plan))
    fast = theirs.get("fast dense", 0.0) - mine.get("fast dense", 0.0)
    dense = theirs.get("dense", 0.0) - mine.get("dense", 0.0)
    assert fast >= 0.5 and dense <= -0.5  # the case this test is about
    for r in (None, regions):
        para = explain(problem, contrast=contrast, regions=r).text.split("\n\n")[1]
        assert f"driving {rw.metres(fast)} more at full speed through dense obstacles" in para, para
        assert f"{rw.metres(-dense)} less of corridor dense with obstacles" in para, para
        assert "increase the expected number of collisions" in para


def test_a_region_clipped_for_under_two_metres_is_not_told():
    pts = [(float(x), 0.5) for x in range(21)]
    for nook, told in ((11, "from the hall, into the lab"), (13, "from the hall, through the nook, into the lab")):
        r = Regions.from_data({"regions": [
            {"name": "hall", "polygon": [[-0.5, 0], [9.5, 0], [9.5, 1], [-0.5, 1]]},
            {"name": "nook", "polygon": [[9.5, 0], [nook - 0.5, 0], [nook - 0.5, 1], [9.5, 1]]},
            {"name": "lab", "polygon": [[nook - 0.5, 0], [21, 0], [21, 1], [nook - 0.5, 1]]}]})
        # independent: the metres the route spends in the nook
        inside = [p for p in pts if 9.5 <= p[0] < nook - 0.5]
        assert (len(inside) < rw.MIN_REGION_M + 1) == (nook == 11)
        assert rw.region_words(pts, r) == told


def test_a_patrol_with_regions_names_its_rooms_per_round(nav, regions):
    problem = build(nav, Mission("patrol", PROFILE, "(5, 10)", None, ("(5, 10)", "(80, 40)")))
    ex = explain(problem, regions=regions)
    first = ex.text.split("\n\n")[0]
    _, pts = _route(problem, ex.contrast.solution)
    expected = _collapse(room_of(x, y) for x, y in pts)
    assert expected[0] == "store room" and "office 4" in expected
    told = first[first.index("policy (") + 8:first.index(" m))")]
    assert "Per patrol round" in first and "=>" not in first
    for name in ("store room", "office 4"):
        assert name in told
    # the metres said are the round's: the corridors along one round, summed here
    ids, _ = _route(problem, ex.contrast.solution)
    assert f"({sum(nav.corridor(a, b).length for a, b in zip(ids, ids[1:])):.0f} m)" in first
    for k, alt in enumerate(ex.contrast.alternatives, start=1):
        assert "per patrol round" in ex.text.split("\n\n")[k]


def test_the_masks_moving_the_route_at_no_cost_are_said():
    """A 3 x 3 lattice whose centre is private: every way from corner to corner is 4 m, so the plan
    keeps out of the centre at no cost and there is no tradeoff; the text still says what it avoids."""
    from explainable_nav.navigation.map import Area, Corridor, Location, NavMap
    from explainable_nav.navigation.roadmap import location_id

    locs = [Location(location_id(x, y), x, y, Area.PRIVATE if (x, y) == (1, 1) else Area.PUBLIC)
            for x in range(3) for y in range(3)]
    cors = [Corridor(location_id(x, y), location_id(x + dx, y + dy), 1.0)
            for x in range(3) for y in range(3) for dx, dy in ((1, 0), (0, 1)) if x + dx < 3 and y + dy < 3]
    nav = NavMap.build(locs, cors)
    assert is_lattice(nav)
    problem = build(nav, Mission("goal", PROFILE, "(0, 0)", "(2, 2)"))
    ex = explain(problem)
    ids, _ = _route(problem, ex.contrast.solution)
    assert "(1, 1)" not in ids and len(ids) == 5  # 4 m, around the centre
    # independent: some 4 m way passes the centre, one metre of it arriving in private area
    ways = list(nx.all_shortest_paths(nav.graph, "(0, 0)", "(2, 2)"))
    assert any("(1, 1)" in w for w in ways) and all(len(w) == 5 for w in ways)
    assert "no tradeoff to explain" in ex.text
    assert "My route keeps out of 1 m of private area, which a way just as short passes through." in ex.text


def test_turns_and_headings():
    assert rw.compass(1, 0) == "east" and rw.compass(-1, 1) == "north-west" and rw.compass(0, -2) == "south"
    assert rw.turn(0.0, math.pi / 2) == "left" and rw.turn(0.0, -math.pi / 2) == "right"
    assert rw.turn(0.0, math.radians(20)) is None and rw.turn(0.0, math.pi) == "back"
    stair = [(i // 2 + i % 2, i // 2) for i in range(11)]  # a lattice staircase towards the north-east
    assert len(rw.runs(stair)) == 1
    assert rw.place(0, 0, (0, 0, 9, 9)) == "the south-west corner" and rw.place(4.5, 4.5, (0, 0, 9, 9)) == "the middle"


def test_regions_from_a_label_mask(tmp_path):
    from PIL import Image

    img = np.zeros((10, 20), dtype=np.uint8)  # row 0 is the top (+y edge), as map_server reads images
    img[:5, 10:] = 3  # the north-east quarter
    Image.fromarray(img).save(tmp_path / "labels.pgm")
    (tmp_path / "regions.yaml").write_text("label_mask: labels.pgm\nresolution: 0.5\norigin: [-5, 0, 0]\n"
                                           "names: {3: lab 3}\n")
    r = load_regions(tmp_path / "regions.yaml")
    # 20 x 10 pixels of 0.5 m from (-5, 0): x -5..5, y 0..5; the NE quarter is x 0..5, y 2.5..5
    assert r.names_at([1, 1, -1, 4.9], [4, 1, 4, 4.9]) == ["lab 3", None, None, "lab 3"]


@pytest.mark.parametrize("text, field", [
    ("regions: []", "regions.regions"),
    ("regions: [{polygon: [[0, 0], [1, 0], [1, 1]]}]", "regions[0].name"),
    ("regions: [{name: a, polygon: [[0, 0], [1, 0]]}]", "regions[0].polygon"),
    ("regions: [{name: a, polygon: [[0, 0], [1, x], [1, 1]]}]", "regions[0].polygon"),
    ("label_mask: nope.pgm\nresolution: 1\nnames: {1: a}", "label_mask"),
    ("[1, 2]", "--regions: expected a mapping"),
])
def test_bad_regions_files_are_one_clear_line(tmp_path, text, field):
    path = tmp_path / "r.yaml"
    path.write_text(text)
    with pytest.raises(MapError, match=re.escape(field)) as err:
        load_regions(path)
    assert "\n" not in str(err.value)
    with pytest.raises(MapError, match="no regions file"):
        load_regions(tmp_path / "missing.yaml")


@pytest.fixture(scope="module")
def lattice_files(nav, tmp_path_factory):
    from explainable_nav.navigation.formats import dump_yaml_map

    d = tmp_path_factory.mktemp("lattice")
    (d / "floor.yaml").write_text(dump_yaml_map(nav))
    (d / "regions.yaml").write_text(regions_yaml())
    (d / "mission.yaml").write_text('mission: goal\nmap: floor.yaml\nstart: "(5, 40)"\ngoal: "(80, 40)"\n'
                                    "profile:\n  prices:\n    travel_time: {cost: 1, per: 1}\n"
                                    "    collision: {cost: 10, per: 0.1}\n    intrusiveness: {cost: 3, per: 1}\n")
    return d


def test_cli_explain_and_render_take_a_regions_file(lattice_files, capsys, tmp_path):
    from explainable_nav.cli import main

    d = lattice_files
    assert main(["explain", "--mission", str(d / "mission.yaml"), "--regions", str(d / "regions.yaml")]) == 0
    out = capsys.readouterr().out
    assert "from office 1" in out and "into office 4" in out and "=>" not in out
    assert main(["explain", "--mission", str(d / "mission.yaml")]) == 0
    assert "north-west corner of the map" in capsys.readouterr().out
    png = tmp_path / "floor.png"
    assert main(["render", "--mission", str(d / "mission.yaml"), "--regions", str(d / "regions.yaml"),
                 "--overlay", "--out", str(png)]) == 0
    assert png.read_bytes().startswith(b"\x89PNG")
    capsys.readouterr()
    (tmp_path / "bad.yaml").write_text("regions: [{name: a}]\n")
    assert main(["explain", "--mission", str(d / "mission.yaml"), "--regions", str(tmp_path / "bad.yaml")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--regions.regions[0].polygon" in err


def test_shortest_way_is_a_shortest_route_with_exposure_breaking_ties():
    """The csgraph search against networkx with the same weights, on 150 random maps."""
    import random

    import networkx as nx

    from explainable_nav.navigation.map import Area, Corridor, Density, Location, NavMap
    from explainable_nav.navigation.route_words import shortest_way

    rng = random.Random(3)
    for _ in range(150):
        n = rng.randint(2, 40)
        locs = [Location(f"l{i}", rng.random() * 10, rng.random() * 10, rng.choice(list(Area))) for i in range(n)]
        edges = {(rng.randrange(i), i) for i in range(1, n)}
        for _ in range(rng.randint(0, 2 * n)):
            a, b = rng.sample(range(n), 2)
            edges.add((min(a, b), max(a, b)))
        nav = NavMap.build(locs, [Corridor(f"l{a}", f"l{b}", rng.choice([1.0, 1.5, 2.0, 0.1 + 3 * rng.random()]),
                                           rng.choice(list(Density))) for a, b in edges])

        def weight(u, v, d, nav=nav):
            exposed = nav.location(v).area is not Area.PUBLIC or d["corridor"].density is not Density.CLEAR
            return d["corridor"].length * (1 - 1e-6 if exposed else 1.0)

        s, g = (f"l{i}" for i in rng.sample(range(n), 2))
        way = shortest_way(nav, s, g)
        assert way[0] == s and way[-1] == g and all(nav.graph.has_edge(a, b) for a, b in zip(way, way[1:]))
        got = sum(weight(a, b, nav.graph.edges[a, b]) for a, b in zip(way, way[1:]))
        assert got == pytest.approx(nx.shortest_path_length(nav.graph, s, g, weight=weight), rel=1e-12)
