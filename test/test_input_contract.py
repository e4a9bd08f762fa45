"""Every input, a clear answer: each class of hostile input in issue 13 (list 1, items 9 and 10)
gives exit 2 and one line naming the place and the fix, never a traceback or a hang.

The CLI's main runs in-process (pytest-timeout bounds each case); the files are written by the
test from the shipped examples, with one field broken.
"""

from __future__ import annotations

import copy
import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path
from typing import Any, Callable

import pytest
import yaml

from explainable_nav.cli import main
from explainable_nav.core.documents import read_document
from explainable_nav.core.limits import LIMITS, check_number, check_prices
from explainable_nav.core.mdp_file import load_mdp
from explainable_nav.core.model import ModelError, probability_sum_error

REPO = Path(__file__).resolve().parents[1]
CORRIDOR = json.loads((REPO / "config/examples/corridor.json").read_text())
FLOOR = REPO / "config/maps/default_floor.yaml"
MISSION = yaml.safe_load((REPO / "config/missions/default.yaml").read_text())
PATROL = yaml.safe_load((REPO / "config/missions/patrol.yaml").read_text())
ORIGINAL_MAP = {"map": [{"node-id": "L1", "coords": {"x": 0, "y": 0}, "connected-to": ["L2"]},
                        {"node-id": "L2", "coords": {"x": 3, "y": 0}, "connected-to": ["L1"]}]}
ORIGINAL_MISSION = {"start-id": "L1", "goal-id": "L2", "preference-info": [
    {"objective": "travelTime", "scaling-const": 1, "min-step-value": 0},
    {"objective": "collision", "scaling-const": 1, "min-step-value": 0},
    {"objective": "intrusiveness", "scaling-const": 1, "min-step-value": 0}]}

pytestmark = pytest.mark.timeout(120)


def run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line(capsys, argv: list[str], *parts: str) -> str:
    """Exit 2, one line on stderr that holds every part, and no traceback."""
    code, _, err = run_cli(capsys, *argv)
    lines = err.strip().splitlines()
    assert code == 2, err
    assert len(lines) == 1 and "Traceback" not in err, err
    for part in parts:
        assert part in lines[0], lines[0]
    return lines[0]


def write(path: Path, data: Any) -> str:
    if isinstance(data, bytes):
        path.write_bytes(data)
    elif isinstance(data, str):
        path.write_text(data)
    else:
        path.write_text(json.dumps(data) if path.suffix == ".json" else yaml.safe_dump(data, sort_keys=False))
    return str(path)


def mdp(change: Callable[[dict], Any]) -> dict:
    d = copy.deepcopy(CORRIDOR)
    change(d)
    return d


def mission(change: Callable[[dict], Any], base: dict = MISSION) -> dict:
    d = copy.deepcopy(base)
    d["map"] = str(FLOOR)
    change(d)
    return d


# --- numbers out of range -----------------------------------------------------------------

@pytest.mark.parametrize("field, value, parts", [
    ("weight", 1e308, ["qas[0].weight", "1e+308", "beyond", "rescale"]),
    ("weight", 1.7976931348623157e308, ["qas[0].weight", "beyond"]),
    ("scale", 5e-324, ["cost", "inf", "rescale"]),
])
def test_numbers_out_of_range_are_refused(tmp_path, capsys, field, value, parts):
    f = write(tmp_path / "m.json", mdp(lambda d: d["qas"][0].update({field: value})))
    assert_one_line(capsys, ["solve", "--json", f], *parts)


@pytest.mark.parametrize("digits", [400, 5000])
@pytest.mark.parametrize("suffix", [".json", ".yaml"])
def test_huge_integers_are_refused(tmp_path, capsys, digits, suffix):
    text = (json.dumps(CORRIDOR) if suffix == ".json" else yaml.safe_dump(CORRIDOR)).replace(
        "10.0", "9" * digits, 1)
    f = write(tmp_path / f"m{suffix}", text)
    assert_one_line(capsys, ["solve", f], "integer")


def test_huge_values_under_average_are_refused_before_the_lp(tmp_path, capsys):
    text = (REPO / "config/examples/patrol_average.yaml").read_text()
    huge, n = re.subn(r"weight: [0-9.]+", "weight: 1.0e+308", text, count=1)
    assert n == 1
    f = write(tmp_path / "p.yaml", huge)
    assert_one_line(capsys, ["solve", f], "weight", "beyond")


def test_tiny_domain_speed_is_refused(tmp_path, capsys):
    d = write(tmp_path / "d.yaml", {"speeds": [1e-300], "start_speed": 1e-300})
    assert_one_line(capsys, ["explain", "--domain", d], "d.yaml", "speeds[0]", "1e-300", "m/s")


def test_time_limit_and_dpi_must_be_finite(tmp_path, capsys):
    example = str(REPO / "config/examples/corridor.json")
    for value in ("inf", "1e400", "nan", "-1"):
        assert_one_line(capsys, ["solve", example, "--time-limit", value], "--time-limit")
    assert_one_line(capsys, ["render", "--out", str(tmp_path / "x.png"), "--dpi", "nan"], "--dpi")


# --- nesting and aliases ------------------------------------------------------------------

def test_deep_json_attributes_are_refused_with_the_limit(tmp_path, capsys):
    deep = "[" * 1000 + "]" * 1000
    text = json.dumps(CORRIDOR).replace('"transitions": [', '"transitions": [{"state": "x", "action": "y", '
                                        f'"next": "goal", "attrs": {{"a": {deep}}}}},')
    f = write(tmp_path / "deep.json", text)
    assert_one_line(capsys, ["solve", f], "deep.json:1:", "nesting too deep", LIMITS["max_depth"].env)


def test_deep_yaml_map_description_is_refused(tmp_path, capsys):
    text = FLOOR.read_text() + "description: " + "[" * 10_000 + "]" * 10_000 + "\n"
    f = write(tmp_path / "deep.yaml", text)
    assert_one_line(capsys, ["explain", "--map", f], "deep.yaml:", "nest")


def test_depth_limit_can_be_raised(tmp_path, monkeypatch):
    f = write(tmp_path / "d.json", {"a": [[[[[[1]]]]]]})
    monkeypatch.setenv("EXPLAINABLE_NAV_MAX_DEPTH", "4")
    with pytest.raises(ModelError, match="EXPLAINABLE_NAV_MAX_DEPTH"):
        read_document(f)
    monkeypatch.setenv("EXPLAINABLE_NAV_MAX_DEPTH", "10")
    assert read_document(f) == {"a": [[[[[[1]]]]]]}


def test_billion_laughs_is_refused_quickly(tmp_path, capsys):
    bomb = "x0: &a0 [lol]\n" + "".join(f"x{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]\n" for i in range(1, 10))
    f = write(tmp_path / "bomb.yaml", yaml.safe_dump(CORRIDOR).replace("transitions:", bomb + "transitions:"))
    assert_one_line(capsys, ["solve", f], "bomb.yaml:", "alias", LIMITS["max_alias_nodes"].env)


def test_a_few_aliases_are_still_fine(tmp_path):
    f = write(tmp_path / "ok.yaml", "a: &p {cost: 1, per: 1}\nb: *p\nc: [*p, *p]\n")
    assert read_document(f) == {"a": {"cost": 1, "per": 1}, "b": {"cost": 1, "per": 1},
                                "c": [{"cost": 1, "per": 1}] * 2}


# --- encodings ----------------------------------------------------------------------------

@pytest.mark.parametrize("encode", [lambda t: t.replace("default_floor", "fl\xf6or").encode("latin-1"),
                                    lambda t: t.encode("utf-16")], ids=["latin-1", "utf-16"])
def test_a_map_that_is_not_utf8_is_refused(tmp_path, capsys, encode):
    f = write(tmp_path / "m.yaml", encode(FLOOR.read_text()))
    assert_one_line(capsys, ["explain", "--map", f], "m.yaml", "not UTF-8", "save the file as UTF-8")


def test_a_mission_that_is_not_utf8_is_refused(tmp_path, capsys):
    f = write(tmp_path / "m.yaml", yaml.safe_dump(mission(lambda d: None)).encode("utf-16"))
    assert_one_line(capsys, ["explain", "--mission", f], "not UTF-8")


def test_a_lone_surrogate_in_a_state_name_is_refused_at_its_place(tmp_path, capsys):
    f = write(tmp_path / "s.json", json.dumps(CORRIDOR).replace('"lab"', '"l\\ud800b"'))
    assert_one_line(capsys, ["solve", f], "transitions[", "surrogate")


# --- wrong types in the original's formats ------------------------------------------------

@pytest.mark.parametrize("change, parts", [
    (lambda d: d["map"][0].update({"connected-to": 5}), ["map[0].connected-to", "list"]),
    (lambda d: d.update(obstacles=5), ["obstacles", "list"]),
    (lambda d: d.update(obstacles=[5]), ["obstacles[0]", "from-id"]),
])
def test_original_map_with_wrong_types(tmp_path, capsys, change, parts):
    m = copy.deepcopy(ORIGINAL_MAP)
    change(m)
    argv = ["explain", "--mission", write(tmp_path / "mi.json", ORIGINAL_MISSION), "--map", write(tmp_path / "m.json", m)]
    assert_one_line(capsys, argv, "m.json", *parts)


@pytest.mark.parametrize("key", ["locations", "corridors"])
def test_yaml_map_with_a_number_for_a_list(tmp_path, capsys, key):
    m = yaml.safe_load(FLOOR.read_text())
    m[key] = 5
    assert_one_line(capsys, ["explain", "--map", write(tmp_path / "m.yaml", m)], f"{key}: expected a list")


def test_profile_order_that_is_a_number(tmp_path, capsys):
    f = write(tmp_path / "o.yaml", mission(lambda d: d["profile"].update(order=5)))
    assert_one_line(capsys, ["explain", "--mission", f], "profile.order", "list of QA names")


def test_min_step_value_that_is_not_a_number(tmp_path, capsys):
    mi = copy.deepcopy(ORIGINAL_MISSION)
    mi["preference-info"][0]["min-step-value"] = "abc"
    argv = ["explain", "--mission", write(tmp_path / "mi.json", mi), "--map", write(tmp_path / "m.json", ORIGINAL_MAP)]
    assert_one_line(capsys, argv, "preference-info[0].min-step-value", "'abc'", "not a number")


# --- the file system ----------------------------------------------------------------------

def test_a_path_through_a_file(capsys):
    assert_one_line(capsys, ["solve", str(REPO / "README.md" / "x.json")], "not a folder")


def test_a_symlink_loop(tmp_path, capsys):
    loop = tmp_path / "loop.json"
    loop.symlink_to(loop)
    assert_one_line(capsys, ["solve", str(loop)], "symbolic links")


def test_a_name_too_long(tmp_path, capsys):
    assert_one_line(capsys, ["solve", str(tmp_path / ("x" * 300 + ".json"))], "too long")


@pytest.mark.parametrize("argv", [["replay"], ["recover"], ["bringup", "--map-file"], ["bringup", "--params-file"],
                                  ["explain", "--mission", str(REPO / "config/missions/default.yaml"), "--map"]])
def test_a_name_too_long_for_every_command_that_takes_a_path(tmp_path, capsys, argv):
    # the OS refuses the name before any file is looked at: still "no such file" with the fix
    line = assert_one_line(capsys, [*argv, str(tmp_path / ("x" * 300 + ".mcap"))])
    assert "xxxxx" in line


def test_render_out_with_a_name_too_long(tmp_path, capsys):
    assert_one_line(capsys, ["render", "--mission", str(REPO / "config/missions/default.yaml"),
                             "--out", str(tmp_path / ("x" * 300) / "plan.png")], "--out")


@pytest.mark.parametrize("ref, parts", [({"a": None}, ["map:", "not a file name", "as a string"]),
                                        ("", ["map:", "not a file name"]),
                                        (7, ["map:", "7", "not a file name"]),
                                        ("x" * 400, ["not found", "--map"]),
                                        ("a\0b", ["not found", "--map"])])
def test_a_mission_whose_map_is_not_a_file_name(tmp_path, capsys, ref, parts):
    # found by the property test: a mapping under "map" went to the file system as its repr
    f = write(tmp_path / "mission.json", mission(lambda d: d.update(map=ref)))
    assert_one_line(capsys, ["explain", "--mission", f], *parts)


def test_an_original_mission_whose_map_file_is_not_a_file_name(tmp_path, capsys):
    f = write(tmp_path / "mission.json", {**ORIGINAL_MISSION, "map-file": ["m.json"]})
    assert_one_line(capsys, ["explain", "--mission", f], "map-file", "not a file name")


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/urandom"])
def test_a_device_under_a_json_name_is_refused_before_reading(tmp_path, capsys, device):
    link = tmp_path / "model.json"
    link.symlink_to(device)
    assert_one_line(capsys, ["solve", str(link)], "character device", "not a regular file")


@pytest.mark.parametrize("argv", [["solve", "{f}.json"], ["explain", "--mission", "{f}.yaml"],
                                  ["explain", "--map", "{f}.yaml"], ["explain", "--domain", "{f}.yaml"],
                                  ["check-preference", "--profile", "{f}.yaml"]])
def test_a_fifo_without_writer_is_refused_not_waited_for(tmp_path, capsys, argv):
    base = tmp_path / "fifo"
    for suffix in (".json", ".yaml"):
        os.mkfifo(f"{base}{suffix}")
    assert_one_line(capsys, [a.format(f=base) for a in argv], "FIFO", "not a regular file")


def test_render_refuses_to_write_into_a_fifo(tmp_path, capsys):
    out = tmp_path / "picture.png"
    os.mkfifo(out)
    assert_one_line(capsys, ["render", "--out", str(out)], "--out", "not a regular file")


def test_a_directory_is_refused(tmp_path, capsys):
    d = tmp_path / "dir.json"
    d.mkdir()
    assert_one_line(capsys, ["solve", str(d)], "is a directory")


def test_an_unreadable_file(tmp_path, capsys, monkeypatch):
    f = write(tmp_path / "m.json", CORRIDOR)
    real_open = os.open

    def denied(path, *args, **kwargs):  # as root chmod 000 still reads, so the refusal is simulated
        if str(path) == f:
            raise PermissionError(13, "Permission denied", path)
        return real_open(path, *args, **kwargs)

    monkeypatch.setattr(os, "open", denied)
    assert_one_line(capsys, ["solve", f], "permission denied")


def test_a_file_over_the_size_limit(tmp_path, capsys, monkeypatch):
    f = write(tmp_path / "big.json", json.dumps(CORRIDOR) + " " * (2 * 1024 * 1024))
    monkeypatch.setenv("EXPLAINABLE_NAV_MAX_FILE_MB", "1")
    assert_one_line(capsys, ["solve", f], "big.json", "EXPLAINABLE_NAV_MAX_FILE_MB")
    monkeypatch.setenv("EXPLAINABLE_NAV_MAX_FILE_MB", "3")
    assert load_mdp(f).mdp.n_states == 4


def test_a_bad_limit_value_is_named(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("EXPLAINABLE_NAV_MAX_FILE_MB", "lots")
    assert_one_line(capsys, ["solve", str(REPO / "config/examples/corridor.json")], "EXPLAINABLE_NAV_MAX_FILE_MB")


# --- sizes --------------------------------------------------------------------------------

@pytest.mark.parametrize("pieces, part", [(100_000, "EXPLAINABLE_NAV_MAX_PIECES"), (10_000_000, "limit"),
                                          (1e300, "beyond")])
def test_soft_constraint_pieces(tmp_path, capsys, pieces, part):
    f = write(tmp_path / "p.json", mdp(lambda d: d.update(
        constraints=[{"qa": "time", "bound": 5, "soft": {"scale": 1, "pieces": pieces}}])))
    assert_one_line(capsys, ["solve", f], "constraints[0].soft.pieces", part)


@pytest.mark.parametrize("steps", [500, 100_000])
def test_a_long_round_bound_is_planned_on_the_round_graph_not_refused(tmp_path, capsys, steps):
    # Past the clocked model's size a patrol is planned on the round graph (navigation/rounds.py),
    # which honours any bound exactly: a bound the floor's round never reaches changes nothing.
    f = write(tmp_path / "pt.yaml", mission(lambda d: d.update(max_steps_per_round=steps), PATROL))
    code, out, err = run_cli(capsys, "explain", "--json", "--mission", f)
    assert code == 0, err
    plain = write(tmp_path / "plain.yaml", mission(lambda d: None, PATROL))
    code, base, err = run_cli(capsys, "explain", "--json", "--mission", plain)
    assert code == 0, err
    got, want = json.loads(out), json.loads(base)
    assert got["solution"]["qa"] == pytest.approx(want["solution"]["qa"])
    assert len(got["alternatives"]) == len(want["alternatives"])
    for a, b in zip(got["alternatives"], want["alternatives"]):
        assert a["qa"] == pytest.approx(b["qa"])


# --- exact or refused ---------------------------------------------------------------------

def test_a_probability_too_small_to_solve_exactly_is_refused(tmp_path, capsys):
    f = write(tmp_path / "c.json", mdp(lambda d: d["transitions"][3].update(next={"goal": 1e-300, "corridor": 1.0})))
    assert_one_line(capsys, ["solve", f], "transitions[3].next.goal", "1e-300", "use 0")


def test_the_smallest_allowed_probability_is_solved_exactly(tmp_path, capsys):
    # leaving the corridor w.p. 1e-9 makes it ~1e9 crossings: via_lab (cost 8) stays the optimum
    f = write(tmp_path / "c.json", mdp(lambda d: d["transitions"][3].update(
        next={"goal": 1e-9, "corridor": 1 - 1e-9})))
    code, out, err = run_cli(capsys, "solve", "--json", f)
    assert code == 0, err
    report = json.loads(out)
    assert report["solution"]["policy"]["start"] == "via_lab"
    assert report["solution"]["cost"] == pytest.approx(8.0, rel=1e-9)


@pytest.mark.parametrize("probs", [[0.5, 0.499999], [0.999999], [1.000001], [0.5, 0.500001],
                                   [0.25, 0.25, 0.25, 0.249999]])
def test_the_probability_sum_tolerance_is_the_same_for_every_shape(probs):
    assert probability_sum_error(probs) is None
    assert probability_sum_error([p * (1 - 3e-6) for p in probs]) is not None


def test_yaml_and_json_refuse_a_repeated_map_key(tmp_path, capsys):
    f = write(tmp_path / "dup.yaml", FLOOR.read_text() + "scale: 2.0\n")
    assert_one_line(capsys, ["explain", "--map", f], "dup.yaml:", "'scale' appears twice")
    g = write(tmp_path / "dup.json", json.dumps(ORIGINAL_MAP)[:-1] + ', "mur": 1, "mur": 2}')
    argv = ["explain", "--mission", write(tmp_path / "mi.json", ORIGINAL_MISSION), "--map", g]
    assert_one_line(capsys, argv, "dup.json", "'mur' appears twice")


# --- one validation table -----------------------------------------------------------------

def test_all_prices_zero_are_refused_in_the_cli_as_in_the_node(tmp_path, capsys):
    f = write(tmp_path / "p0.yaml", mission(lambda d: d["profile"].update(
        prices={"travel_time": 0, "collision": 0, "intrusiveness": 0})))
    assert_one_line(capsys, ["explain", "--mission", f], "p0.yaml", "every cost is 0")
    with pytest.raises(ModelError, match="every price is 0"):
        check_prices({"travel_time": 0, "collision": 0.0})


@pytest.mark.parametrize("kind, bad", [("price", [-1, math.nan, math.inf, 1e13, True, "1"]),
                                       ("time_limit", [0, -1, math.inf, 1e7]),
                                       ("service_timeout", [0, -1, math.nan, math.inf]),
                                       ("marker_size", [0, -0.1, math.nan]),
                                       ("snap_tolerance", [0, math.inf])])
def test_the_numeric_table_refuses_by_name(kind, bad):
    for value in bad:
        with pytest.raises(ModelError, match=r"^opt: "):
            check_number(kind, value, "opt")
    assert check_number(kind, 1, "opt") == 1.0


def test_the_installed_command_refuses_a_fifo_in_a_real_process(tmp_path):
    # one subprocess, to see the contract where a user meets it: exit status, stderr, no hang
    fifo = tmp_path / "model.json"
    os.mkfifo(fifo)
    run = subprocess.run([sys.executable, "-c", "import sys; from explainable_nav.cli import main; sys.exit(main())",
                          "solve", str(fifo)], capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and run.stdout == ""
    assert run.stderr.count("\n") == 1 and "FIFO" in run.stderr and "Traceback" not in run.stderr
