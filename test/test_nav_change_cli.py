"""`explainable-nav explain-change` (issue 11): the re-plan contrast offline, no ROS."""

from __future__ import annotations

import json

import pytest

from explainable_nav.cli import main
from explainable_nav.navigation.formats import dump_yaml_map
from explainable_nav.navigation.map import Density
from test_nav_change import FAST, SLOW, floor

MISSION = """mission: goal
map: old.yaml
start: h2
goal: h4
profile:
  prices:
    travel_time: {{cost: 1, per: 1}}
    collision: {{cost: {collision}, per: 1}}
    intrusiveness: {{cost: 11, per: 1}}
"""


@pytest.fixture
def files(tmp_path):
    (tmp_path / "old.yaml").write_text(dump_yaml_map(floor({"h2-h3": Density.SPARSE})))
    (tmp_path / "dense.yaml").write_text(dump_yaml_map(floor({"h2-h3": Density.SPARSE, "h3-h4": Density.DENSE})))
    (tmp_path / "cut.yaml").write_text(dump_yaml_map(floor({"h2-h3": Density.SPARSE}, drop=("h3-h4",))))
    (tmp_path / "m.yaml").write_text(MISSION.format(collision=20))
    (tmp_path / "careful.yaml").write_text(MISSION.format(collision=100))
    (tmp_path / "other_goal.yaml").write_text(MISSION.format(collision=20).replace("goal: h4", "goal: s2"))
    return tmp_path


def run(capsys, *args: str) -> tuple[int, str, str]:
    code = main(["explain-change", *map(str, args)])
    out, err = capsys.readouterr()
    return code, out, err


def test_json_gives_the_old_plan_before_and_after_and_the_new_plan(files, capsys):
    code, out, _ = run(capsys, "--mission", files / "m.yaml", "--new-map", files / "dense.yaml", "--json")
    assert code == 0
    d = json.loads(out)
    assert d["reason"] == "mask" and d["old_route"] == "h2 => h3 => h4"
    assert d["changes"] == [{"kind": "density", "element": "h3-h4", "before": "clear", "after": "dense",
                             "ends": ["h3", "h4"]}]
    # $20 a collision: full speed through both corridors (0.2 collisions; after the change 0.2 + 0.4)
    assert d["old_before"]["collision"] == pytest.approx(0.2)
    assert d["old_after"]["collision"] == pytest.approx(0.6)
    assert d["old_after"]["travel_time"] == pytest.approx(10 / FAST)
    assert d["new"]["travel_time"] < d["old_after"]["travel_time"] + 5 / SLOW
    assert "the corridor h3-h4 is now dense with obstacles" in d["explanation"]


def test_a_cut_corridor_and_the_words(files, capsys):
    code, out, _ = run(capsys, "--mission", files / "m.yaml", "--new-map", files / "cut.yaml")
    assert code == 0
    assert out.strip() == (
        "I changed my route from (h2 => h3 => h4) to (h2 => s1 => s2 => h4): the corridor h3-h4 is gone, so I can "
        "no longer follow my old route. Compared with the route I announced, the new route reduces the expected "
        "number of collisions by 0.2 but increases the expected travel time by 11 seconds.")


def test_new_prices_by_mission_or_profile_give_the_same_contrast(files, capsys):
    _, by_mission, _ = run(capsys, "--mission", files / "m.yaml", "--new-mission", files / "careful.yaml", "--json")
    _, by_profile, _ = run(capsys, "--mission", files / "m.yaml", "--new-profile", files / "careful.yaml", "--json")
    assert json.loads(by_mission) == json.loads(by_profile)
    d = json.loads(by_mission)
    assert d["reason"] == "prices" and d["changes"] == [{"kind": "price", "element": "collision", "before": "20",
                                                           "after": "100", "ends": []}]
    assert d["old_after"] == pytest.approx(d["old_before"]) and d["new"]["collision"] == 0.0
    assert "the price of a collision went from 20 to 100" in d["explanation"]


def test_the_same_plan_says_so(files, capsys):
    code, out, _ = run(capsys, "--mission", files / "m.yaml", "--new-map", files / "old.yaml")
    assert code == 0 and out.strip() == "My plan stays the same (h2 => h3 => h4)."
    _, js, _ = run(capsys, "--mission", files / "m.yaml", "--new-map", files / "old.yaml", "--json")
    assert json.loads(js)["same_plan"] is True and json.loads(js)["explanation"] == ""


@pytest.mark.parametrize("args, message", [
    ((), "nothing changed: give --new-map"),
    (("--new-mission", "other_goal.yaml"), "a new goal is a new plan"),
    (("--new-mission", "careful.yaml", "--new-profile", "careful.yaml"), "not both"),
    (("--start", "nowhere"), "start: unknown location 'nowhere'"),
    (("--new-map", "missing.yaml"), "missing.yaml"),
])
def test_bad_arguments_are_one_line(files, capsys, args, message):
    args = [files / a if a.endswith(".yaml") else a for a in args]
    code, out, err = run(capsys, "--mission", files / "m.yaml", *args)
    assert code == 2 and out == ""
    assert message in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err
