"""`explainable-nav solve` as a user runs it: a subprocess on the README's worked examples.

The expected numbers are the hand computation written in docs/file-format.md (section engine):

corridor.json: the corridor crossing gets through with probability 0.5, so it is made
2 times on average (geometric). Routes:
  via_corridor: time 1 + 2 x 2 = 5, collisions 2 x 0.25 = 0.5, intrusion 2 private x 3 = 6,
                cost 5 + 10 x 0.5 + 6 = 16
  via_lab:      time 2 + 4 = 6, collisions 0, intrusion 2 semi_private x 1 = 2, cost 8  <- solution
  long_way:     time 12, collisions 0, intrusion 1 public x 0 = 0, cost 12
Alternatives: time (theta = 0.99 x 6 = 5.94): only via_corridor is fast enough;
collisions: the solution's 0 is the best possible -> skipped;
intrusion (theta = 0.99 x 2 = 1.98): only long_way, which via_corridor (6) does not improve.

patrol_average.yaml (long-run average per step): "careful" leaves the dock w.p. 0.5, so
the chain spends 2/3 of the steps at the dock and 1/3 in the ward; "fast" alternates (1/2, 1/2).
  careful+around: energy 2/3 x 1 + 1/3 x 3 = 5/3, collisions 0, intrusion 0, cost 5/3  <- solution
  careful+through: energy 2/3 + 1/3 = 1, intrusion 1/3 private x 3 = 1, cost 2
  fast+through: energy (2 + 1)/2 = 1.5, collisions 0.1, intrusion 1.5, cost 4
  fast+around: energy 2.5, collisions 0.1, cost 3.5
Energy alternative (theta = 0.99 x 5/3 = 1.65, energy weight demoted to 0.1): feasible are
careful+through (0.1 + 1 = 1.1) and fast+through (0.15 + 1 + 1.5 = 2.65) -> careful+through.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "config" / "examples"
ENTRY = Path(sys.executable).parent / "explainable-nav"


def cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    cmd = [str(ENTRY)] if ENTRY.exists() else [sys.executable, "-c",
                                              "import sys; from explainable_nav.cli import main; sys.exit(main())"]
    return subprocess.run([*cmd, "solve", *args], capture_output=True, text=True, timeout=120, cwd=cwd)


def solve_json(*args: str) -> dict:
    res = cli(*args, "--json")
    assert res.returncode == 0, res.stderr
    return json.loads(res.stdout)


def approx(d: dict) -> dict:
    return {k: pytest.approx(v, abs=1e-9) for k, v in d.items()}


@pytest.fixture(scope="module")
def corridor() -> dict:
    return solve_json(str(EXAMPLES / "corridor.json"))


def test_corridor_solution_matches_the_hand_computation(corridor):
    sol = corridor["solution"]
    assert sol["policy"] == {"start": "via_lab", "lab": "cross"}
    assert sol["qa"] == approx({"time": 6.0, "collisions": 0.0, "intrusion": 2.0})
    assert sol["events"] == {"intrusion": approx({"public": 0.0, "semi_private": 2.0, "private": 0.0})}
    assert sol["cost"] == pytest.approx(8.0)


def test_corridor_alternatives_match_the_hand_computation(corridor):
    alts = {a["improves"]: a for a in corridor["alternatives"]}
    assert [a["improves"] for a in corridor["alternatives"]] == ["time", "intrusion"]
    fast = alts["time"]
    assert fast["policy"] == {"start": "via_corridor", "corridor": "cross"}
    assert fast["threshold"] == pytest.approx(5.94)
    assert fast["qa"] == approx({"time": 5.0, "collisions": 0.5, "intrusion": 6.0})
    assert fast["events"] == {"intrusion": approx({"public": 1.0, "semi_private": 0.0, "private": 2.0})}
    assert fast["cost"] == pytest.approx(16.0)  # under the original weights, not the demoted ones
    assert fast["gains"] == approx({"time": 1.0})
    assert fast["losses"] == approx({"collisions": 0.5, "intrusion": 4.0})
    quiet = alts["intrusion"]
    assert quiet["policy"] == {"start": "long_way"}  # only reached states
    assert quiet["threshold"] == pytest.approx(1.98)
    assert quiet["qa"] == approx({"time": 12.0, "collisions": 0.0, "intrusion": 0.0})
    assert quiet["cost"] == pytest.approx(12.0)
    assert quiet["gains"] == approx({"intrusion": 2.0}) and quiet["losses"] == approx({"time": 6.0})


def test_corridor_skips_collisions_as_already_best(corridor):
    assert [(s["qa"], s["reason"]) for s in corridor["skipped"]] == [("collisions", "already_best")]
    assert "constrained" not in corridor


def test_order_option_changes_the_exploration_order():
    out = solve_json(str(EXAMPLES / "corridor.json"), "--order", "intrusion,time", "--time-limit", "10")
    assert [a["improves"] for a in out["alternatives"]] == ["intrusion", "time"]


def test_average_criterion_example_matches_the_hand_computation():
    out = solve_json(str(EXAMPLES / "patrol_average.yaml"))
    assert out["criterion"] == "average"
    sol = out["solution"]
    assert sol["policy"] == {"dock": "careful", "ward": "around"}
    assert sol["qa"] == approx({"energy": 5 / 3, "collisions": 0.0, "intrusion": 0.0})
    assert sol["events"] == {"intrusion": approx({"public": 1 / 3, "private": 0.0})}
    assert sol["cost"] == pytest.approx(5 / 3)
    [alt] = out["alternatives"]
    assert alt["improves"] == "energy"
    assert alt["policy"] == {"dock": "careful", "ward": "through"}
    assert alt["qa"] == approx({"energy": 1.0, "collisions": 0.0, "intrusion": 1.0})
    assert alt["cost"] == pytest.approx(2.0)
    assert {s["qa"]: s["reason"] for s in out["skipped"]} == {"collisions": "already_best",
                                                              "intrusion": "already_best"}


def test_constraints_in_the_file_give_the_constrained_plan(tmp_path):
    data = json.loads((EXAMPLES / "corridor.json").read_text())
    data["constraints"] = [{"qa": "time", "bound": 5.5}]  # only the corridor is that fast
    f = tmp_path / "constrained.json"
    f.write_text(json.dumps(data))
    out = solve_json(str(f))
    con = out["constrained"]
    assert con["status"] == "optimal"
    assert con["plan"]["policy"] == {"start": "via_corridor", "corridor": "cross"}
    assert con["plan"]["cost"] == pytest.approx(16.0)
    assert con["constraints"] == [{"qa": "time", "bound": 5.5}]


@pytest.mark.parametrize("method", ["branch", "milp"])
def test_every_method_gives_the_same_answers(tmp_path, method):
    # the corridor is stochastic: 'auto' takes the branch-and-bound; HiGHS must agree
    data = json.loads((EXAMPLES / "corridor.json").read_text())
    data["constraints"] = [{"qa": "intrusion", "bound": 1.0, "soft": {"scale": 1.5, "kind": "quadratic"}}]
    f = tmp_path / "soft.json"
    f.write_text(json.dumps(data))
    auto, other = solve_json(str(f)), solve_json(str(f), "--method", method)
    strip = lambda alts: [(a["improves"], a["policy"], round(a["cost"], 9), a["proven_optimal"]) for a in alts]
    assert strip(other["alternatives"]) == strip(auto["alternatives"])
    assert other["constrained"]["plan"]["policy"] == auto["constrained"]["plan"]["policy"]
    assert other["constrained"]["status"] == auto["constrained"]["status"] == "optimal"


@pytest.mark.parametrize("kind,scale,policy", [
    # soft E[intrusion] <= 0: via_lab pays 8 + penalty(2), long_way 12 + 0, via_corridor 16 + penalty(6)
    ("linear", 1.0, {"start": "via_lab", "lab": "cross"}),     # 8 + 1 x 2 = 10 < 12
    ("linear", 3.0, {"start": "long_way"}),                    # 8 + 3 x 2 = 14 > 12
    ("quadratic", 0.5, {"start": "via_lab", "lab": "cross"}),  # 8 + 0.5 x 2^2 = 10 < 12
    ("quadratic", 2.0, {"start": "long_way"}),                 # 8 + 2 x 2^2 = 16 > 12
])
def test_soft_constraint_trades_violation_against_cost(tmp_path, kind, scale, policy):
    data = json.loads((EXAMPLES / "corridor.json").read_text())
    data["constraints"] = [{"qa": "intrusion", "bound": 0, "soft": {"scale": scale, "kind": kind}}]
    f = tmp_path / "soft.json"
    f.write_text(json.dumps(data))
    con = solve_json(str(f))["constrained"]
    assert con["status"] == "optimal"
    assert con["plan"]["policy"] == policy
    violation = con["plan"]["qa"]["intrusion"]
    assert con["penalty"] == pytest.approx(scale * (violation if kind == "linear" else violation ** 2))


def test_table_shows_plans_as_columns_with_units_and_skips():
    res = cli(str(EXAMPLES / "corridor.json"))
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    header = next(line for line in lines if "solution" in line and "better time" in line)
    assert header.split() == ["solution", "better", "time", "better", "intrusion"]
    row = {line.split()[0]: line.split()[-3:] for line in lines if line.split()[:1] in (["time"], ["cost"])}
    assert row["time"] == ["6", "5", "12"] and "(seconds)" not in row["time"]
    assert row["cost"] == ["8", "16", "12"]
    assert any(line.startswith("time (second)") for line in lines)
    assert any(line.strip().startswith("private (count)") for line in lines)
    assert any("collisions: the solution already has the best possible value" in line for line in lines)


@pytest.mark.parametrize("content,words", [
    ('{"criterion": "total", "initial": "s0",}', ["bad.json:1:", "invalid JSON"]),
    (None, ["transitions[3].next", "sum to 0.9"]),
])
def test_bad_file_exits_2_with_one_line(tmp_path, content, words):
    f = tmp_path / "bad.json"
    if content is None:
        data = json.loads((EXAMPLES / "corridor.json").read_text())
        data["transitions"][3]["next"] = {"goal": 0.5, "corridor": 0.4}
        content = json.dumps(data)
    f.write_text(content)
    res = cli(str(f), "--json")
    assert res.returncode == 2
    assert res.stdout == ""
    assert len(res.stderr.strip().splitlines()) == 1, res.stderr
    assert "Traceback" not in res.stderr
    for w in words:
        assert w in res.stderr


@pytest.mark.parametrize("args,words", [
    (["--order", "time,colisions"], ["--order: unknown QA 'colisions'", "did you mean 'collisions'?"]),
    (["--time-limit", "0"], ["--time-limit", "> 0"]),
])
def test_bad_options_exit_2_with_one_line(args, words):
    res = cli(str(EXAMPLES / "corridor.json"), *args)
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1, res.stderr
    for w in words:
        assert w in res.stderr


def test_missing_file_exits_2_with_one_line(tmp_path):
    res = cli(str(tmp_path / "nope.json"))
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1
    assert "nope.json" in res.stderr and "Traceback" not in res.stderr


def test_qa_improved_by_an_earlier_alternative_is_reported(tmp_path):
    data = json.loads((EXAMPLES / "corridor.json").read_text())
    # Half a semi-private area per crossing: via_corridor's intrusion becomes 2 x 0.5 = 1 < 2.
    data["transitions"][3]["qa"]["intrusion"] = {"semi_private": 0.5}
    f = tmp_path / "earlier.json"
    f.write_text(json.dumps(data))
    out = solve_json(str(f))
    assert [a["improves"] for a in out["alternatives"]] == ["time"]
    assert out["alternatives"][0]["gains"] == approx({"time": 1.0, "intrusion": 1.0})
    assert [(s["qa"], s["reason"]) for s in out["skipped"]] == [("collisions", "already_best"),
                                                               ("intrusion", "improved_by_earlier")]
    table = cli(str(f)).stdout
    assert "intrusion: the alternative for time already improves it" in table


def test_readme_shows_the_real_output_of_the_worked_example():
    root = EXAMPLES.parents[1]
    section = (root / "docs" / "file-format.md").read_text().split("<!-- section:engine -->")[1].split("<!-- /section:engine -->")[0]
    assert (EXAMPLES / "corridor.json").read_text() in section
    for args in (["config/examples/corridor.json"], ["config/examples/corridor.json", "--json"],
                 ["config/examples/patrol_average.yaml"]):
        res = cli(*args, cwd=root)
        assert res.returncode == 0, res.stderr
        assert res.stdout in section, f"docs/file-format.md engine section is out of date for: solve {' '.join(args)}"


def test_a_reader_that_leaves_early_gets_no_traceback():
    # `explainable-nav solve FILE | head -1`: the pipe closes before the report is written
    cmd = [str(ENTRY)] if ENTRY.exists() else [sys.executable, "-c",
                                              "import sys; from explainable_nav.cli import main; sys.exit(main())"]
    r, w = os.pipe()
    os.close(r)
    try:
        res = subprocess.run([*cmd, "solve", str(EXAMPLES / "corridor.json")], stdout=w,
                             stderr=subprocess.PIPE, text=True, timeout=120)
    finally:
        os.close(w)
    assert res.returncode == 141 and res.stderr == ""
