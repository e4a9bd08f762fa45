"""`explainable-nav demo` and `explainable-nav bringup` as a user runs them (separate processes,
the run's isolated ROS domain), and `replay --replan` over the demo's recording."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from rosbags.highlevel import AnyReader

pytestmark = pytest.mark.timeout(120)
REPO = Path(__file__).resolve().parents[1]
CLI = [sys.executable, "-c", "import sys; from explainable_nav.cli import main; sys.exit(main())"]


def _mcap(directory):
    files = sorted(directory.glob("*.mcap"))
    assert len(files) == 1, files
    return files[0]


def _read(path):
    with AnyReader([path]) as reader:
        out = {}
        for conn, _, raw in reader.messages():
            out.setdefault(conn.topic, []).append(reader.deserialize(raw, conn.msgtype))
        return out


@pytest.mark.parametrize("source", ["topics", "file"])
def test_demo_prints_the_explanation_records_it_and_replans_the_same(tmp_path, ros_env, source):
    run = subprocess.run(CLI + ["demo", "--source", source, "--record-dir", str(tmp_path)], env=ros_env,
                         capture_output=True, text=True, timeout=90)
    assert run.returncode == 0, run.stderr[-2000:]
    out = run.stdout
    mission = yaml.safe_load((REPO / "config" / "missions" / "default.yaml").read_text())
    assert out.startswith(f"# {mission['start']} -> {mission['goal']} (goal sent on /goal_pose")
    assert "I'm planning to follow this policy" in out and "I decided not to do that because" in out
    path = _mcap(tmp_path)
    assert f"# recorded to {path}" in out
    topics = _read(path)
    [explanation] = topics["/explainable_nav/explanation"]
    assert explanation.text in out and explanation.style == "paper"
    assert len(topics["/goal_pose"]) == 1 and topics["/goal_pose"][0].header.frame_id == "map"
    assert ("/map" in topics) == (source == "topics")
    assert len(topics["/explainable_nav/plan"]) == 1  # one shared recorder: recorded once
    replan = subprocess.run(CLI + ["replay", str(path), "--replan", "--quiet"], env=ros_env, capture_output=True,
                            text=True, timeout=90)
    assert replan.returncode == 0, replan.stdout + replan.stderr
    assert "identical to the recording" in replan.stdout


def test_demo_bad_mission_is_one_line(tmp_path, ros_env):
    bad = tmp_path / "m.yaml"
    bad.write_text("mission: goal\nmap: nowhere.yaml\nstart: a\ngoal: b\nprofile: {prices: {travel_time: 1, "
                   "collision: 1, intrusiveness: 1}}\n")
    run = subprocess.run(CLI + ["demo", "--mission", str(bad), "--no-record"], env=ros_env, capture_output=True,
                         text=True, timeout=60)
    assert run.returncode == 2
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("explainable-nav demo: error:"), run.stderr


def test_bringup_runs_both_nodes_and_stops_cleanly_on_ctrl_c(tmp_path, ros_env):
    proc = subprocess.Popen(CLI + ["bringup", "--params-file", "config/planner.yaml", "--params-file",
                                   "config/explainer.yaml", "--record-dir", str(tmp_path)],
                            env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            cwd=str(REPO))
    try:
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and not list(tmp_path.glob("*.mcap")):
            time.sleep(0.1)
        time.sleep(1.0)
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, out[-2000:]
    assert "recording both nodes to" in out
    topics = _read(_mcap(tmp_path))
    [initial] = topics["/planner/parameter_changes"]
    assert '"initial": true' in initial.data and '"cost.collision": 100.0' in initial.data
    assert topics["/explainable_nav/status"][0].message.startswith("waiting for a goal on /goal_pose")
