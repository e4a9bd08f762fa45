"""`explainable-nav explain` and `check-preference` as a user runs them, on the embedded floor."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from explainable_nav.navigation.builder import build
from explainable_nav.navigation.mission import load_mission_and_map
from explainable_nav.navigation.preference import check_preference
from explainable_nav.navigation.profiles import PriceProfile, Price

REPO = Path(__file__).resolve().parents[1]
MISSIONS = REPO / "config" / "missions"
ENTRY = Path(sys.executable).parent / "explainable-nav"


def cli(*args: str, cwd: Path = REPO) -> subprocess.CompletedProcess:
    cmd = [str(ENTRY)] if ENTRY.exists() else [sys.executable, "-c",
                                               "import sys; from explainable_nav.cli import main; sys.exit(main())"]
    return subprocess.run([*cmd, *args], capture_output=True, text=True, cwd=cwd, timeout=300)


def _check_plan(plan: dict) -> None:
    assert set(plan["qa"]) == {"travel_time", "collision", "intrusiveness"}
    assert set(plan["events"]["intrusiveness"]) == {"non-intrusive", "somewhat-intrusive", "very-intrusive"}
    assert isinstance(plan["cost"], float)
    for step in plan["policy"]:
        assert {"location", "speed", "action", "target"} <= set(step)


def test_explain_json_on_the_default_mission_without_arguments(tmp_path: Path) -> None:
    r = cli("explain", "--json", cwd=tmp_path)  # --mission omitted: the embedded default
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    _check_plan(out["solution"])
    default, _ = load_mission_and_map(MISSIONS / "default.yaml")
    steps = out["solution"]["policy"]
    assert steps[0]["location"] == default.start == out["mission"]["start"]
    moves = [s for s in steps if s["action"] == "moveTo"]
    assert moves[-1]["target"] == default.goal
    # path order: each move starts where the previous one ended
    for a, b in zip(moves, moves[1:]):
        assert b["location"] == a["target"]
    for alt in out["alternatives"]:
        _check_plan(alt)
        assert alt["improves"] in alt["gains"]
        assert alt["qa"][alt["improves"]] < out["solution"]["qa"][alt["improves"]]
    explored = {a["improves"] for a in out["alternatives"]} | {s["qa"] for s in out["skipped"]}
    assert explored == {"travel_time", "collision", "intrusiveness"}
    assert isinstance(out["explanation"], str) and out["explanation"]


def test_explain_text_and_order_on_a_named_mission() -> None:
    r = cli("explain", "--mission", str(MISSIONS / "hurry.yaml"), "--order", "intrusiveness,collision,travel_time")
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() and "Traceback" not in r.stderr
    j = json.loads(cli("explain", "--mission", str(MISSIONS / "hurry.yaml"), "--json",
                       "--order", "intrusiveness,collision,travel_time").stdout)
    assert j["order"] == ["intrusiveness", "collision", "travel_time"]


def test_explain_patrol_states_values_per_round() -> None:
    r = cli("explain", "--mission", str(MISSIONS / "patrol.yaml"), "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    sol = out["solution"]
    assert out["mission"]["criterion"] == "average" and sol["per"] == "patrol round"
    _check_plan(sol)
    mission, _ = load_mission_and_map(MISSIONS / "patrol.yaml")
    steps = sol["policy"]
    targets = [s["target"] for s in steps if s["action"] == "moveTo"]
    first = mission.waypoints[0]
    assert steps[0]["location"] == first and targets[-1] == first and set(mission.waypoints) <= set(targets)
    # per round = per step x steps per round (every round is padded to max_steps_per_round)
    L = mission.max_steps_per_round
    assert sum(s["action"] in ("moveTo", "wait") for s in steps) == L
    assert sol["qa"]["travel_time"] == pytest.approx(sol["per_step"]["qa"]["travel_time"] * L)
    assert sol["cost"] == pytest.approx(sol["per_step"]["cost"] * L)
    assert "per patrol round" in out["explanation"]


def test_check_preference_json_on_the_embedded_floor() -> None:
    r = cli("check-preference", "--mission", str(MISSIONS / "default.yaml"),
            "--profile", str(REPO / "config" / "profiles" / "safety_first.yaml"), "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert isinstance(out["aligned"], bool) and 0 < out["score"] <= 1 + 1e-12
    _check_plan(out["best"])
    assert out["best"]["cost"] <= out["robot"]["cost"] + 1e-9
    assert out["score"] == pytest.approx(out["best"]["cost"] / out["robot"]["cost"])
    assert out["gain"]["cost"] == pytest.approx(out["robot"]["cost"] - out["best"]["cost"])


def test_check_preference_with_the_robots_own_profile_is_aligned() -> None:
    mission, nav = load_mission_and_map(MISSIONS / "default.yaml")
    robot = build(nav, mission)
    res = check_preference(robot, mission.profile)
    assert res.aligned and res.score == pytest.approx(1.0)
    assert all(abs(v) < 1e-9 for v in res.gain.values())


def test_check_preference_finds_a_better_plan_for_a_different_user() -> None:
    """A user who minds collisions 50 times more than the robot's profile does."""
    mission, nav = load_mission_and_map(MISSIONS / "hurry.yaml")
    robot = build(nav, mission)
    user = PriceProfile({"travel_time": Price(1), "collision": Price(250, 0.1), "intrusiveness": Price(2)})
    res = check_preference(robot, user)
    assert res.robot.qa["collision"] > 0  # the hurried robot takes some risk
    assert not res.aligned and res.score < 1
    assert res.best.qa["collision"] < res.robot.qa["collision"] and res.gain["cost"] > 0
    assert res.score == pytest.approx(res.best.cost / res.robot.cost)


def test_check_preference_text_output() -> None:
    r = cli("check-preference", "--mission", str(MISSIONS / "default.yaml"),
            "--profile", str(MISSIONS / "default.yaml"))
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("Aligned")


def test_a_missing_domain_file_is_one_line(tmp_path):
    run = cli("explain", "--domain", str(tmp_path / "nowhere.yaml"))
    assert run.returncode == 2
    assert run.stderr.strip() == f"explainable-nav explain: error: {tmp_path / 'nowhere.yaml'}: no such file; check the path"
