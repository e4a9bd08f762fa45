"""Map, mission and profile files: loading both formats and one clear error line per mistake."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from explainable_nav.navigation.builder import build
from explainable_nav.navigation.formats import dump_yaml_map, load_map
from explainable_nav.navigation.mission import load_mission, load_mission_and_map, load_profile
from explainable_nav.navigation.map import Area, Density, MapError
from explainable_nav.navigation.profiles import CostProfile, PriceProfile

REPO = Path(__file__).resolve().parents[1]

GOOD_MAP = """\
name: tiny
locations:
  - {id: a, x: 0, y: 0}
  - {id: b, x: 3, y: 4, area: semi-private}
  - {id: c, x: 3, y: 0, area: private}
corridors:
  - {from: a, to: b, density: dense}
  - {from: b, to: c, length: 2.5}
"""

GOOD_MISSION = """\
mission: goal
map: map.yaml
start: a
goal: c
profile:
  prices:
    travel_time: {cost: 1, per: 1}
    collision: {cost: 10, per: 0.1}
    intrusiveness: {cost: 11, per: 1}
"""


def write(tmp: Path, name: str, text: str) -> Path:
    p = tmp / name
    p.write_text(textwrap.dedent(text))
    return p


def test_yaml_map_loads_with_lengths_areas_and_densities(tmp_path: Path) -> None:
    m = load_map(write(tmp_path, "map.yaml", GOOD_MAP))
    assert m.corridor("a", "b").length == pytest.approx(5.0)  # Euclidean by default
    assert m.corridor("c", "b").length == 2.5  # given length wins, corridors are undirected
    assert m.corridor("a", "b").density is Density.DENSE
    assert m.location("b").area is Area.SEMI_PRIVATE and m.location("a").area is Area.PUBLIC


def test_yaml_map_round_trips_through_dump(tmp_path: Path) -> None:
    m = load_map(write(tmp_path, "map.yaml", GOOD_MAP))
    again = load_map(write(tmp_path, "again.yaml", dump_yaml_map(m)))
    assert {(c.a, c.b, round(c.length, 6), c.density) for c in again.corridors} == \
        {(c.a, c.b, round(c.length, 6), c.density) for c in m.corridors}


def test_original_json_map_uses_mur_and_obstacles(tmp_path: Path) -> None:
    data = {"mur": 10, "map": [
        {"node-id": "L1", "coords": {"x": 0, "y": 0}, "connected-to": ["L2"]},
        {"node-id": "L2", "coords": {"x": 0.3, "y": 0.4}, "area": "SEMI_PRIVATE", "connected-to": ["L1", "L3"]},
        {"node-id": "L3", "coords": {"x": 0.3, "y": 1.4}, "area": "PRIVATE", "connected-to": []}],
        "obstacles": [{"from-id": "L3", "to-id": "L2", "occlusion": "PARTIALLY_OCCLUDED"}]}
    p = tmp_path / "m.json"
    p.write_text(json.dumps(data))
    m = load_map(p)
    assert m.corridor("L1", "L2").length == pytest.approx(5.0)
    assert m.corridor("L2", "L3").length == pytest.approx(10.0)
    assert m.corridor("L2", "L3").density is Density.SPARSE and m.corridor("L1", "L2").density is Density.CLEAR
    assert m.location("L3").area is Area.PRIVATE


def test_yaml_mission_resolves_its_map_relative_to_itself(tmp_path: Path) -> None:
    write(tmp_path, "map.yaml", GOOD_MAP)
    sub = tmp_path / "missions"
    sub.mkdir()
    mis = write(sub, "m.yaml", GOOD_MISSION.replace("map: map.yaml", "map: ../map.yaml"))
    mission, nav = load_mission_and_map(mis)
    assert (mission.kind, mission.start, mission.goal, nav.name) == ("goal", "a", "c", "tiny")
    assert isinstance(mission.profile, PriceProfile) and mission.profile.order == ("travel_time", "collision", "intrusiveness")


def test_profile_files_in_every_form(tmp_path: Path) -> None:
    prices = load_profile(write(tmp_path, "p.yaml", "prices: {collision: {cost: 10, per: 0.1}, travel_time: 2, "
                                                   "intrusiveness: {cost: 11}}\n"))
    assert prices.order == ("collision", "travel_time", "intrusiveness")
    assert prices.prices["collision"].per_unit == pytest.approx(100.0)
    simple = tmp_path / "simple.json"
    simple.write_text(json.dumps({"collision": {"unit": "0.1 expected collision", "cost": "10"},
                                  "travelTime": {"unit": "1 second of travel time", "cost": "1"},
                                  "intrusiveness": {"unit": "1 intrusiveness-penalty", "cost": "11"}}))
    s = load_profile(simple)
    assert s.prices["collision"].per_unit == pytest.approx(100.0) and s.prices["travel_time"].per_unit == 1.0
    pref = load_profile(write(tmp_path, "k.yaml", "preference:\n"
                              "  - {qa: travel_time, k: 20, lo: 0, hi: 40}\n"
                              "  - {qa: collision, k: 100, hi: 1}\n"
                              "  - {qa: intrusiveness, k: 33}\n"))
    assert isinstance(pref, CostProfile) and pref.objective("travel_time").scale == 40
    assert pref.objective("intrusiveness").hi is None  # filled from the domain when built


def test_cost_and_price_profiles_convert_both_ways() -> None:
    hi = {"travel_time": 34.4, "collision": 1.0, "intrusiveness": 3.0}
    cost = PriceProfile.from_mapping({"travel_time": {"cost": 1, "per": 1}, "collision": {"cost": 10, "per": 0.1},
                                      "intrusiveness": {"cost": 11, "per": 1}}).to_cost_profile(hi)
    assert [o.k for o in cost.objectives] == pytest.approx([34.4, 100.0, 33.0])
    back = cost.to_prices()
    assert [(q, p.per) for q, p in back.prices.items()] == [("travel_time", 1.0), ("collision", 0.1),
                                                             ("intrusiveness", 1.0)]
    assert [p.cost for p in back.prices.values()] == pytest.approx([1.0, 10.0, 11.0])
    again = CostProfile.from_preference_info(cost.to_preference_info())
    assert again == cost


# --- one clear error per mistake ----------------------------------------------------------------
BAD_MAPS = {
    "unknown id in a corridor": (GOOD_MAP.replace("{from: b, to: c,", "{from: b, to: cc,"),
                                 ["corridor b-cc", "unknown location 'cc'", "did you mean 'c'"]),
    "duplicate id": (GOOD_MAP.replace("{id: c,", "{id: b,"), ["duplicate location id 'b'"]),
    "zero length": (GOOD_MAP.replace("length: 2.5", "length: 0"), ["length 0", "> 0"]),
    "negative length": (GOOD_MAP.replace("length: 2.5", "length: -3"), ["length -3", "> 0"]),
    "unknown area": (GOOD_MAP.replace("area: private", "area: privat"), ["locations[2].area", "'privat'",
                                                                          "did you mean 'private'", "semi-private"]),
    "unknown density": (GOOD_MAP.replace("density: dense", "density: dence"), ["corridors[0].density", "'dence'",
                                                                               "did you mean 'dense'", "sparse"]),
    "unknown key": (GOOD_MAP.replace("{from: a, to: b,", "{form: a, to: b,"), ["corridors[0]", "unknown key 'form'"]),
    "bad yaml": ("locations: [a, b\n", ["not valid YAML", "line"]),
}


def assert_one_error(load, p: Path, parts: list[str]) -> None:
    """``load(p)`` fails with one line that names the file and contains every part."""
    with pytest.raises(MapError) as err:
        load(p)
    msg = str(err.value)
    assert "\n" not in msg and str(p) in msg
    for part in parts:
        assert part in msg


@pytest.mark.parametrize("case", sorted(BAD_MAPS))
def test_bad_map_gives_one_error_naming_file_and_field(tmp_path: Path, case: str) -> None:
    text, parts = BAD_MAPS[case]
    p = write(tmp_path, "map.yaml", text)
    assert_one_error(load_map, p, parts)


def test_bad_original_map_names_the_node(tmp_path: Path) -> None:
    data = {"map": [{"node-id": "L1", "coords": {"x": 0, "y": 0}, "connected-to": ["L9"]},
                    {"node-id": "L2", "coords": {"x": 1, "y": 0}, "connected-to": ["L1"]}]}
    p = tmp_path / "m.json"
    p.write_text(json.dumps(data))
    with pytest.raises(MapError, match=r"map\[0\]\.connected-to: unknown location 'L9'"):
        load_map(p)
    data["map"][0]["connected-to"] = ["L2"]
    data["obstacles"] = [{"from-id": "L1", "to-id": "L2", "occlusion": "FOGGY"}]
    p.write_text(json.dumps(data))
    with pytest.raises(MapError, match=r"obstacles\[0\]\.occlusion: unknown name 'FOGGY'.*clear, sparse, dense"):
        load_map(p)


def _mission_error(tmp_path: Path, mission_text: str, map_text: str = GOOD_MAP) -> str:
    write(tmp_path, "map.yaml", map_text)
    mission, nav = load_mission_and_map(write(tmp_path, "mission.yaml", mission_text))
    with pytest.raises(MapError) as err:
        build(nav, mission)
    assert "\n" not in str(err.value)
    return str(err.value)


def test_unreachable_goal_is_an_error(tmp_path: Path) -> None:
    island = GOOD_MAP.replace("corridors:", "  - {id: d, x: 9, y: 9}\ncorridors:")
    msg = _mission_error(tmp_path, GOOD_MISSION.replace("goal: c", "goal: d"), island)
    assert "'d' is not reachable from 'a'" in msg and "goal" in msg and "add a corridor" in msg


def test_unknown_start_is_an_error_with_a_suggestion(tmp_path: Path) -> None:
    msg = _mission_error(tmp_path, GOOD_MISSION.replace("start: a", "start: bb"))
    assert "start: unknown location 'bb'" in msg and "did you mean 'b'" in msg


@pytest.mark.parametrize("change, parts", [
    (("mission: goal", "mission: tour"), ["mission: 'tour'", "goal or patrol"]),
    (("intrusiveness: {cost: 11, per: 1}", "intrusivenes: {cost: 11, per: 1}"), ["unknown QA 'intrusivenes'"]),
    (("    intrusiveness: {cost: 11, per: 1}\n", ""), ["no entry for intrusiveness"]),
    (("start: a\n", ""), ["missing 'start'"]),
    (("collision: {cost: 10, per: 0.1}", "collision: {cost: ten, per: 0.1}"), ["collision.cost", "'ten'"]),
])
def test_bad_mission_gives_one_error(tmp_path: Path, change: tuple[str, str], parts: list[str]) -> None:
    write(tmp_path, "map.yaml", GOOD_MAP)
    p = write(tmp_path, "mission.yaml", GOOD_MISSION.replace(*change))
    assert_one_error(load_mission, p, parts)


def test_patrol_mission_errors(tmp_path: Path) -> None:
    write(tmp_path, "map.yaml", GOOD_MAP)
    base = GOOD_MISSION.replace("mission: goal", "mission: patrol").replace("goal: c\n", "")
    with pytest.raises(MapError, match="waypoints: give a list of at least two"):
        load_mission(write(tmp_path, "p1.yaml", base + "waypoints: [a]\n"))
    with pytest.raises(MapError, match="'a' follows itself"):
        load_mission(write(tmp_path, "p2.yaml", base + "waypoints: [a, c, a]\n"))
    msg = _mission_error(tmp_path, base + "waypoints: [a, c]\nmax_steps_per_round: 3\n")
    assert "max_steps_per_round: 3 steps cannot complete a round" in msg


ENTRY = Path(sys.executable).parent / "explainable-nav"


def _cli(*args: str) -> subprocess.CompletedProcess:
    cmd = [str(ENTRY)] if ENTRY.exists() else [sys.executable, "-c",
                                               "import sys; from explainable_nav.cli import main; sys.exit(main())"]
    return subprocess.run([*cmd, *args], capture_output=True, text=True, cwd=REPO, timeout=120)


@pytest.mark.parametrize("case", ["unknown density", "duplicate id", "zero length"])
def test_cli_prints_one_error_line_for_a_bad_map(tmp_path: Path, case: str) -> None:
    write(tmp_path, "map.yaml", BAD_MAPS[case][0])
    mis = write(tmp_path, "mission.yaml", GOOD_MISSION)
    for cmd in (["explain", "--mission", str(mis)],
                ["check-preference", "--mission", str(mis), "--profile", str(mis)]):
        r = _cli(*cmd)
        assert r.returncode == 2, r.stderr
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
        assert "error:" in lines[0] and "map.yaml" in lines[0]


def test_cli_prints_one_error_line_for_an_unreachable_goal_and_a_missing_file(tmp_path: Path) -> None:
    island = GOOD_MAP.replace("corridors:", "  - {id: d, x: 9, y: 9}\ncorridors:")
    write(tmp_path, "map.yaml", island)
    mis = write(tmp_path, "mission.yaml", GOOD_MISSION.replace("goal: c", "goal: d"))
    good = write(tmp_path, "good.yaml", GOOD_MISSION)
    for cmd, part in ((["explain", "--mission", str(mis)], "not reachable"),
                      (["explain", "--mission", str(tmp_path / "nope.yaml")], "no such file"),
                      (["explain", "--mission", str(good), "--order", "travel_time,speed"], "unknown QA 'speed'")):
        r = _cli(*cmd)
        assert r.returncode == 2 and "Traceback" not in r.stderr
        assert len(r.stderr.strip().splitlines()) == 1 and part in r.stderr, r.stderr
