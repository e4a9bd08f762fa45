"""The CLI and file defects of issue 24's adversarial run: usage errors in one line, a 5000-digit
``--choose``, misleading messages (recover of a device, a FIFO, an empty file; a map with no
corridors), mission prices that break every plan named by file and field, a YAML document that
contains itself, and a hard link out of a profile directory."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from explainable_nav.cli import main as cli_main
from explainable_nav.core.model import MAX_MAGNITUDE
from explainable_nav.errors import InputError
from explainable_nav.navigation.builder import max_steps
from explainable_nav.navigation.domain import DomainConstants, find_config
from explainable_nav.navigation.formats import load_map

REPO = Path(__file__).resolve().parents[1]
EXAMPLE = REPO / "config" / "examples" / "corridor.json"
MISSION = REPO / "config" / "missions" / "default.yaml"
FLOOR = find_config("maps/default_floor.yaml")


def _run(capsys, *argv: str) -> tuple[int, str]:
    try:
        code = cli_main(list(argv))
    except SystemExit as exc:  # argparse's exit on a usage error
        code = exc.code
    return code, capsys.readouterr().err


# --- 6. every usage error is one line -------------------------------------------------------

@pytest.mark.parametrize("argv, words", [
    (["solve", str(EXAMPLE), "--time-limit", "abc"], "--time-limit: invalid float value: 'abc'"),
    (["solve", str(EXAMPLE), "--time-limit", ""], "--time-limit: invalid float value: ''"),
    (["solve", str(EXAMPLE), "--method", "quantum"], "--method: invalid choice: 'quantum'"),
    (["explain", "--style", "shakespeare"], "--style: invalid choice: 'shakespeare'"),
    (["render", "--dpi", "abc", "--out", "x.png"], "--dpi: invalid float value: 'abc'"),
    (["render"], "the following arguments are required: --out"),
    (["prefer"], "one of the arguments --choose --route is required"),
    (["no-such-command"], "invalid choice: 'no-such-command'"),
])
def test_usage_errors_are_one_line_and_exit_2(capsys, argv, words):
    code, err = _run(capsys, *argv)
    assert code == 2
    assert len(err.strip().splitlines()) == 1, err
    assert words in err and "usage:" not in err and "--help" in err


# --- 5. an internal error on a huge number ------------------------------------------------

def test_choose_with_5000_digits_is_a_usage_error_not_an_internal_one(capsys):
    code, err = _run(capsys, "prefer", "--choose", "9" * 5000)
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1 and "internal error" not in err
    assert "does not exist" in err and "(5000 characters in all)" in err and len(err) < 500


# --- 7. misleading messages -----------------------------------------------------------------

def test_recover_says_what_a_non_file_is_and_that_an_empty_file_is_empty(capsys, tmp_path):
    code, err = _run(capsys, "recover", "/dev/zero")
    assert code == 2 and "a device" in err and "no such file" not in err
    fifo = tmp_path / "pipe.mcap"
    os.mkfifo(fifo)
    code, err = _run(capsys, "recover", str(fifo))
    assert code == 2 and "a FIFO" in err and "no such file" not in err
    empty = tmp_path / "planner_1.mcap"
    empty.write_bytes(b"")
    code, err = _run(capsys, "recover", str(empty))
    assert code == 2 and "empty (0 bytes)" in err
    code, err = _run(capsys, "recover", str(tmp_path / "missing.mcap"))
    assert code == 2 and "no such file" in err


def _mission(tmp_path: Path, **changes) -> Path:
    data = yaml.safe_load(MISSION.read_text())
    data["map"] = str(FLOOR)
    data.update(changes)
    path = tmp_path / "mission.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_a_map_with_no_corridors_says_so_naming_the_map(capsys, tmp_path):
    floor = yaml.safe_load(FLOOR.read_text())
    floor["corridors"] = []
    floor["name"] = "m_no_corridors"
    map_file = tmp_path / "m_no_corridors.yaml"
    map_file.write_text(yaml.safe_dump(floor))
    code, err = _run(capsys, "explain", "--mission", str(_mission(tmp_path, map=str(map_file))))
    assert code == 2 and "m_no_corridors" in err and "no corridors" in err, err
    assert "max-step-value" not in err


def test_mission_prices_that_break_every_plan_name_the_file_and_field(capsys, tmp_path):
    prices = {"travel_time": {"cost": 1e12, "per": 1}, "collision": {"cost": 10, "per": 0.1},
              "intrusiveness": {"cost": 11, "per": 1}}
    hi = max_steps(load_map(FLOOR), DomainConstants())
    assert 1e12 * hi["travel_time"] > MAX_MAGNITUDE  # independently: the costliest move overflows
    mission = _mission(tmp_path, profile={"prices": prices})
    code, err = _run(capsys, "explain", "--mission", str(mission))
    assert code == 2, err
    assert f"{mission}: profile.prices.travel_time:" in err and "value in 0 .. " in err, err
    most = float(err.split("value in 0 .. ")[1].split()[0])
    assert most * hi["travel_time"] + 100 * hi["collision"] + 11 * hi["intrusiveness"] <= MAX_MAGNITUDE * 1.000001
    prices["travel_time"]["cost"] = most * 0.99  # the range it names works
    code, err = _run(capsys, "explain", "--mission", str(_mission(tmp_path, profile={"prices": prices})))
    assert code == 0, err


# --- 10. a document that contains itself ---------------------------------------------------

@pytest.mark.timeout(60)
@pytest.mark.parametrize("text", ["&a [*a]\n", "top: &a {x: [1, *a]}\n"])
def test_a_self_referencing_yaml_is_refused_at_once(tmp_path, text):
    f = tmp_path / "loop.yaml"
    f.write_text(text)
    run = subprocess.run([sys.executable, "-c", "import sys; from explainable_nav.cli import main; sys.exit(main())",
                          "solve", str(f)], capture_output=True, text=True, timeout=30)
    assert run.returncode == 2, run.stderr
    assert len(run.stderr.strip().splitlines()) == 1 and "contains itself" in run.stderr


# --- 11. the hard-link gap -----------------------------------------------------------------

def test_a_hard_link_out_of_a_profile_directory_is_refused(tmp_path):
    from explainable_nav.ros.profile_access import ProfileAccess

    outside = tmp_path / "outside"
    outside.mkdir()
    secret = outside / "secret.yaml"
    secret.write_text("not: a profile\n")
    allowed = tmp_path / "profiles"
    allowed.mkdir()
    os.link(secret, allowed / "mine.yaml")
    (allowed / "own.yaml").write_text("prices: {travel_time: {cost: 1}}\n")
    access = ProfileAccess([allowed], max_bytes=1000)
    with pytest.raises(InputError, match="2 hard links"):
        access.resolve("mine.yaml")
    assert access.resolve("own.yaml") == (allowed / "own.yaml").resolve()  # a file of its own is read
