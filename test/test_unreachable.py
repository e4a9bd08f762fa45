""""Why can't you get there?" (issue 25): the blocking sets are minimal against brute force over
every subset of removed elements (small maps) and of blocked cells (small grids), the plan once
they are opened is the optimum of the opened map, and the words, JSON and CLI say so."""

from __future__ import annotations

import itertools
import json

import networkx as nx
import numpy as np
import pytest

from explainable_nav.cli import main
from explainable_nav.core.solve import optimal_plan
from explainable_nav.navigation.builder import build
from explainable_nav.navigation.domain import find_config
from explainable_nav.navigation.formats import dump_yaml_map
from explainable_nav.navigation.mission import Mission, load_mission_and_map
from explainable_nav.navigation.map import Area, Corridor, Density, Location, NavMap
from explainable_nav.navigation.profiles import Price, PriceProfile
from explainable_nav.navigation.roadmap import Grid, RoadmapParams, build_roadmap
from explainable_nav.navigation.unreachable import UnreachableError, change_blockers, restored
from explainable_nav.navigation.unreachable_answer import (unreachable_json, unreachable_text,
                                                           why_unreachable_change, why_unreachable_grid)
from explainable_nav.navigation.unreachable_grid import cleared, grid_blockers

PROFILE = PriceProfile({"travel_time": Price(1), "collision": Price(10, 0.1), "intrusiveness": Price(11)})


def random_map(n: int, rng: np.random.Generator) -> NavMap:
    locs = [Location(f"L{i}", float(rng.uniform(0, 30)), float(rng.uniform(0, 30)),
                     list(Area)[int(rng.integers(3))]) for i in range(n)]
    pairs = {(i, i + 1) for i in range(n - 1)} | {tuple(sorted(rng.choice(n, 2, replace=False))) for _ in range(n)}
    cors = [Corridor(f"L{a}", f"L{b}", float(rng.uniform(1, 10)), list(Density)[int(rng.integers(3))])
            for a, b in sorted(pairs)]
    return NavMap.build(locs, cors)


def damaged(before: NavMap, rng: np.random.Generator, keep: set[str]) -> NavMap:
    """``before`` with some corridors and some locations (never those of ``keep``) removed."""
    g = before.graph.copy()
    edges = list(g.edges)
    g.remove_edges_from([edges[i] for i in rng.choice(len(edges), size=len(edges) // 3, replace=False)])
    others = [v for v in g.nodes if v not in keep]
    g.remove_nodes_from([others[i] for i in rng.choice(len(others), size=2, replace=False)])
    return NavMap(g, before.name)


def brute_force_blockers(before: NavMap, after: NavMap, targets) -> int | None:
    """The fewest removed elements by trying every subset, smallest first, each map rebuilt and
    checked with networkx."""
    locs = [v for v in before.graph if v not in after.graph]
    cors = [(a, b) for a, b in before.graph.edges
            if a in after.graph and b in after.graph and not after.graph.has_edge(a, b)]
    cands = [("location", v) for v in locs] + [("corridor", c) for c in cors]
    for r in range(len(cands) + 1):
        for subset in itertools.combinations(cands, r):
            h = after.graph.copy()
            back = {v for k, v in subset if k == "location"}
            h.add_nodes_from(back)
            # a restored location brings back its corridors to locations that are there
            h.add_edges_from((a, b) for a, b in before.graph.edges if (a in back or b in back) and a in h and b in h)
            h.add_edges_from(c for k, c in subset if k == "corridor")
            if _connected_graph(h, targets):
                return r
    return None


def _connected_graph(h: nx.Graph, targets) -> bool:
    return all(t in h for t in targets) and all(nx.has_path(h, targets[0], t) for t in targets[1:])


def _connected(nav: NavMap, targets) -> bool:
    return all(t in nav.graph for t in targets) and all(nx.has_path(nav.graph, targets[0], t) for t in targets[1:])


@pytest.mark.parametrize("seed", range(12))
def test_change_blockers_are_minimal_against_brute_force(seed):
    rng = np.random.default_rng(seed)
    before = random_map(8, rng)
    targets = ["L0", "L7"] if seed % 3 else ["L0", "L3", "L7"]
    after = damaged(before, rng, set(targets))
    found = change_blockers(before, after, targets)
    best = brute_force_blockers(before, after, targets)
    assert found.connected and best is not None  # before is connected, so restoring everything connects
    assert len(found.elements) == best
    assert _connected(restored(before, after, found.elements), targets)
    for e in found.elements:  # each named element was really removed
        if e.kind == "location":
            assert e.name in before.graph and e.name not in after.graph
        else:
            assert before.graph.has_edge(*e.ends) and not after.graph.has_edge(*e.ends)


def test_a_removed_goal_is_named_and_its_corridors_come_back_with_it():
    rng = np.random.default_rng(3)
    before = random_map(6, rng)
    g = before.graph.copy()
    g.remove_node("L5")
    found = change_blockers(before, NavMap(g), ["L0", "L5"])
    assert [(e.kind, e.name) for e in found.elements] == [("location", "L5")]


def test_the_plan_once_restored_is_the_optimum_of_the_restored_map():
    rng = np.random.default_rng(5)
    before = random_map(8, rng)
    mission = Mission("goal", PROFILE, "L0", "L7")
    after = damaged(before, rng, {"L0", "L7"})
    if _connected(after, ["L0", "L7"]):
        g = after.graph.copy()
        g.remove_edges_from(list(g.edges("L7")))
        after = NavMap(g)
    ans = why_unreachable_change(before, after, mission)
    assert ans.status == "blocked"
    problem = build(restored(before, after, ans.elements), mission)
    ref = optimal_plan(problem.mdp)
    assert ans.problem.cost(ans.plan) == pytest.approx(problem.cost(ref), rel=1e-9)
    # the figures: recomputed along the route, metres / speed summed
    assert ans.values["travel_time"] == pytest.approx(problem.values(ref)[0]["travel_time"], rel=1e-9)


def test_patrol_waypoints_are_all_reconnected():
    rng = np.random.default_rng(7)
    before = random_map(8, rng)
    after = damaged(before, rng, {"L0", "L3", "L6"})
    mission = Mission("patrol", PROFILE, "L0", waypoints=("L0", "L3", "L6"))
    ans = why_unreachable_change(before, after, mission)
    best = brute_force_blockers(before, after, ["L0", "L3", "L6"])
    assert len(ans.elements) == best
    assert ans.status == ("reachable" if best == 0 else "blocked")
    assert ans.plan is not None


# --- the study floor, by hand ----------------------------------------------------------------

def _hurry():
    return load_mission_and_map(find_config("missions/hurry.yaml"))


def _without(nav: NavMap, edges=(), nodes=()) -> NavMap:
    g = nav.graph.copy()
    g.remove_edges_from(edges)
    g.remove_nodes_from(nodes)
    return NavMap(g, nav.name)


def test_study_floor_words_name_the_corridor_and_the_location():
    mission, before = _hurry()
    after = _without(before, edges=[("s2", "lab")], nodes=["s3"])  # lab's only ways in: s2-lab and s3
    ans = why_unreachable_change(before, after, mission)
    assert ans.status == "blocked" and len(ans.elements) == 1
    text = unreachable_text(ans)
    # restoring s2-lab or s3 each reconnects lab; the metres tie-break picks the one nearer a shortest route
    assert text.startswith("I cannot get to lab: ")
    assert ("the corridor s2-lab is gone" in text) != ("s3 is no longer free" in text)
    assert "if it were open again I would take elevator" in text and text.endswith(").")
    assert ans.route in text and "seconds" in text


def test_study_floor_either_of_two_corridors_is_enough():
    mission, before = _hurry()
    after = _without(before, edges=[("s2", "lab"), ("lab", "s3")])
    ans = why_unreachable_change(before, after, mission)
    assert [e.kind for e in ans.elements] == ["corridor"] and ans.elements[0].name in ("s2-lab", "lab-s3")
    best = brute_force_blockers(before, after, ["elevator", "lab"])
    assert len(ans.elements) == best == 1  # restoring either corridor is enough


def test_regions_name_a_whole_set_of_locations():
    mission, before = _hurry()
    after = _without(before, nodes=["s2", "s3", "copy_room", "h5", "h4"])
    ans = why_unreachable_change(before, after, mission)
    names = {e.name for e in ans.elements}
    assert ans.status == "blocked" and names <= {"s2", "s3", "copy_room", "h5", "h4"}
    text = unreachable_text(ans, regions={"south wing": sorted(names)} if len(names) > 1 else None)
    assert ("south wing is no longer free" in text) == (len(names) > 1)


def test_json_is_plain_and_complete():
    mission, before = _hurry()
    after = _without(before, edges=[("s2", "lab")], nodes=["s3"])
    ans = why_unreachable_change(before, after, mission)
    out = json.loads(json.dumps(unreachable_json(ans), allow_nan=False))
    assert out["status"] == "blocked" and out["source"] == "change"
    assert [e["name"] for e in out["elements"]] == out["names"] == [e.name for e in ans.elements]
    assert out["plan"]["cost"] == pytest.approx(ans.problem.cost(ans.plan))
    assert out["values"]["travel_time"] == pytest.approx(ans.values["travel_time"])
    assert out["text"] == unreachable_text(ans)


def test_reachable_goal_says_so():
    mission, before = _hurry()
    ans = why_unreachable_change(before, before, mission)
    assert ans.status == "reachable" and ans.elements == ()
    assert unreachable_text(ans).startswith("I can get to lab; nothing blocks the way")


# --- grids -------------------------------------------------------------------------------------

def _grid_brute_force(grid: Grid, params: RoadmapParams, start: str, goal: str) -> int | None:
    """Fewest blocked cells whose clearing connects start and goal on the rebuilt roadmap."""
    blocked = list(zip(*np.nonzero(~((grid.data >= 0) & (grid.data < params.occupied_threshold)))))
    for r in range(len(blocked) + 1):
        for subset in itertools.combinations(blocked, r):
            try:
                nav = build_roadmap(cleared(grid, [tuple(int(x) for x in c) for c in subset]), params)
            except Exception:  # no free lattice point at all
                continue
            if start in nav.graph and goal in nav.graph and nx.has_path(nav.graph, start, goal):
                return r
    return None


@pytest.mark.parametrize("seed", range(10))
def test_grid_blockers_are_minimal_against_brute_force(seed):
    rng = np.random.default_rng(100 + seed)
    data = np.where(rng.random((3, 4)) < 0.5, 100, 0).astype(np.int8)
    data[rng.random((3, 4)) < 0.15] = -1  # unknown is blocked too
    grid = Grid(data, 1.0)
    params = RoadmapParams(spacing=1.0)
    start, goal = "(0, 0)", "(3, 2)"
    found = grid_blockers(grid, params, start, goal)
    assert found.connected
    assert len(found.elements) == _grid_brute_force(grid, params, start, goal)
    nav = build_roadmap(cleared(grid, found), params)
    assert nx.has_path(nav.graph, start, goal)


def test_grid_wall_on_a_coarse_lattice_opens_a_whole_segment():
    data = np.zeros((9, 9), dtype=np.int8)
    data[:, 4] = 100  # a wall one cell thick
    grid = Grid(data, 0.5)
    params = RoadmapParams(spacing=1.0)  # lattice points every other cell
    mission = Mission("goal", PROFILE, "(0, 2)", "(4, 2)")
    ans = why_unreachable_grid(grid, params, mission)
    assert ans.status == "blocked" and len(ans.elements) == 1
    assert all(v == 100 for v in ans.cell_values.values())
    text = unreachable_text(ans)
    assert text.startswith("I cannot get to (4, 2): the cell at (2.25, ") and "is occupied; if it were free" in text


def test_grid_mission_on_free_grid_is_reachable_and_bad_ids_are_refused():
    grid = Grid(np.zeros((5, 5), dtype=np.int8), 1.0)
    ans = why_unreachable_grid(grid, RoadmapParams(), Mission("goal", PROFILE, "(0, 0)", "(4, 4)"))
    assert ans.status == "reachable"
    with pytest.raises(UnreachableError, match="goal '\\(9, 9\\)' is not a point of the 1 m lattice"):
        grid_blockers(grid, RoadmapParams(), "(0, 0)", "(9, 9)")


# --- the command line --------------------------------------------------------------------------

def _write_maps(tmp_path):
    mission, before = _hurry()
    after = _without(before, edges=[("s2", "lab")], nodes=["s3"])
    (tmp_path / "before.yaml").write_text(dump_yaml_map(before))
    (tmp_path / "after.yaml").write_text(dump_yaml_map(after))
    return find_config("missions/hurry.yaml"), tmp_path / "before.yaml", tmp_path / "after.yaml"


def test_cli_exit_codes_and_json(tmp_path, capsys):
    mission, before, after = _write_maps(tmp_path)
    assert main(["why-unreachable", "--mission", str(mission), "--map", str(after), "--before", str(before)]) == 0
    assert capsys.readouterr().out.startswith("I cannot get to lab: ")
    assert main(["why-unreachable", "--mission", str(mission), "--map", str(after), "--before", str(before),
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["status"] == "blocked"
    assert main(["why-unreachable", "--mission", str(mission), "--map", str(before)]) == 1
    assert "nothing blocks the way" in capsys.readouterr().out
    assert main(["why-unreachable", "--mission", str(mission), "--map", str(after)]) == 2
    err = capsys.readouterr().err
    assert "--before" in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("seed", range(6))
def test_grid_blockers_on_a_coarse_lattice_open_the_way_and_match_brute_force(seed):
    rng = np.random.default_rng(200 + seed)
    data = np.zeros((5, 5), dtype=np.int8)
    cells = rng.choice(25, size=9, replace=False)
    data.flat[cells] = 100
    data[0, 0] = data[4, 4] = 0
    grid = Grid(data, 0.5)
    params = RoadmapParams(spacing=1.0)  # lattice points every other cell: segments cross a cell between
    found = grid_blockers(grid, params, "(0, 0)", "(2, 2)")
    nav = build_roadmap(cleared(grid, found), params)
    assert nx.has_path(nav.graph, "(0, 0)", "(2, 2)")
    assert len(found.elements) == _grid_brute_force(grid, params, "(0, 0)", "(2, 2)")


def test_words_join_two_elements():
    locs = [Location(v, 5.0 * i, 0.0) for i, v in enumerate("abcd")]
    before = NavMap.build(locs, [Corridor("a", "b", 5.0), Corridor("b", "c", 5.0), Corridor("c", "d", 5.0)])
    after = NavMap.build([locs[0], locs[1], locs[3]], [Corridor("a", "b", 5.0)])
    g = after.graph.copy()
    g.remove_edge("a", "b")
    ans = why_unreachable_change(before, NavMap(g), Mission("goal", PROFILE, "a", "d"))
    assert [(e.kind, e.name) for e in ans.elements] == [("location", "c"), ("corridor", "a-b")]
    text = unreachable_text(ans)
    assert text.startswith("I cannot get to d: c is no longer free and the corridor a-b is gone; "
                           "if they were open again I would take a ")
    assert ans.route.replace("=>", " ").replace("->", " ").split() == ["a", "b", "c", "d"]
    assert f"I would take {ans.route} (travel time " in text and "seconds" in text


def test_cli_unknown_goal_is_one_line_exit_2(tmp_path, capsys):
    mission, before, after = _write_maps(tmp_path)
    text = open(mission).read().replace("goal: lab", "goal: labb")
    (tmp_path / "m.yaml").write_text(text)
    assert main(["why-unreachable", "--mission", str(tmp_path / "m.yaml"), "--map", str(after),
                 "--before", str(before)]) == 2
    err = capsys.readouterr().err.strip()
    assert "'labb' is on neither map" in err and "did you mean 'lab'" in err and len(err.splitlines()) == 1


@pytest.mark.parametrize("seed", range(4))
def test_grid_blockers_with_a_robot_radius_open_the_way(seed):
    """With a radius one obstacle cell may stop several segments of the way, so the shortest path's
    union can be one too many (it is on seeds 0-2): the exact label search finds the fewest."""
    rng = np.random.default_rng(300 + seed)
    data = np.zeros((6, 6), dtype=np.int8)
    data.flat[rng.choice(36, size=7, replace=False)] = 100
    grid = Grid(data, 0.5)
    params = RoadmapParams(spacing=0.5, robot_radius=0.3)
    lattice = build_roadmap(Grid(np.zeros_like(data), 0.5), params)
    start, goal = sorted(lattice.ids)[0], sorted(lattice.ids)[-1]
    found = grid_blockers(grid, params, start, goal)
    nav = build_roadmap(cleared(grid, found), params)
    assert nx.has_path(nav.graph, start, goal)
    best = _grid_brute_force(grid, params, start, goal)
    assert found.exact and len(found.elements) == best


def test_a_search_that_gives_up_says_so():
    rng = np.random.default_rng(300)
    data = np.zeros((6, 6), dtype=np.int8)
    data.flat[rng.choice(36, size=7, replace=False)] = 100
    grid = Grid(data, 0.5)
    params = RoadmapParams(spacing=0.5, robot_radius=0.3)
    ids = sorted(build_roadmap(Grid(np.zeros_like(data), 0.5), params).ids)
    found = grid_blockers(grid, params, ids[0], ids[-1], label_limit=1)
    assert not found.exact
    assert nx.has_path(build_roadmap(cleared(grid, found), params).graph, ids[0], ids[-1])


def test_cli_on_a_map_server_grid_names_the_cells(tmp_path, capsys):
    import yaml

    from explainable_nav.navigation.map_server import write_map_yaml

    data = np.zeros((3, 5), dtype=np.int8)
    data[:, 2] = 100  # a wall across the middle
    write_map_yaml(Grid(data, 1.0), tmp_path / "grid.yaml")
    prices = {"travel_time": {"cost": 1, "per": 1}, "collision": {"cost": 10, "per": 0.1},
              "intrusiveness": {"cost": 11, "per": 1}}
    (tmp_path / "m.yaml").write_text(yaml.safe_dump({"mission": "goal", "map": "grid.yaml", "start": "(0, 1)",
                                                     "goal": "(4, 1)", "profile": {"prices": prices}}))
    assert main(["why-unreachable", "--mission", str(tmp_path / "m.yaml"), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["source"] == "grid" and out["exact"] and out["names"] == ["(2.5, 1.5)"]
    assert out["text"].startswith("I cannot get to (4, 1): the cell at (2.5, 1.5) is occupied; if it were free")
    assert main(["why-unreachable", "--mission", str(tmp_path / "m.yaml"), "--before", str(tmp_path / "grid.yaml")]) == 2
    assert "--before" in capsys.readouterr().err
