"""The README's example, run as written: a robot brought up in a namespace records, and
`replay --replan` re-plans that recording (the namespace is in it) to the same words; a
recording with nothing to compare fails the check instead of passing it."""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import rclpy
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from explainable_nav.navigation.domain import find_config
from explainable_nav.navigation.formats import load_map
from explainable_nav.ros import messages
from explainable_nav.ros.common import EVENTS
from explainable_nav.ros.recording.recorder import McapRecorder

pytestmark = pytest.mark.timeout(240)
REPO = Path(__file__).resolve().parents[1]
README = (REPO / "README.md").read_text()
CLI = [sys.executable, "-c", "import sys; from explainable_nav.cli import main; sys.exit(main())"]


def readme_command(prefix: str) -> list[str]:
    """The README's `explainable-nav <prefix> ...` line (continued with backslashes), as arguments."""
    m = re.search(rf"^explainable-nav {prefix}(?:[^\n]*\\\n)*[^\n]*", README, re.M)
    assert m, f"the README has no 'explainable-nav {prefix}' line"
    text = re.sub(r"\\\n\s*", " ", m.group(0)).split("#")[0]
    return text.split()[1:]


def test_the_readme_bringup_in_a_namespace_records_and_replan_reproduces_it(tmp_path, ros_env):
    bringup = readme_command("bringup --namespace")
    assert bringup[:3] == ["bringup", "--namespace", "robot1"] and "--record-dir" in bringup
    ns = "/" + bringup[2]
    logs = bringup[bringup.index("--record-dir") + 1]
    (tmp_path / "config").symlink_to(REPO / "config")
    proc = subprocess.Popen(CLI + bringup, env=ros_env, cwd=tmp_path, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    context = rclpy.context.Context()
    rclpy.init(context=context)
    node = Node("readme_user", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    texts: list[str] = []
    latched = QoSProfile(depth=5, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    node.create_subscription(String, f"{ns}/explainable_nav/explanation_text", lambda m: texts.append(m.data), latched)
    start = node.create_publisher(PoseWithCovarianceStamped, f"{ns}/initialpose", EVENTS)
    goal = node.create_publisher(PoseStamped, f"{ns}/goal_pose", EVENTS)

    def spin_until(what, timeout: float, name: str):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if what():
                return
            assert proc.poll() is None, proc.stdout.read()[-2000:]
            executor.spin_once(timeout_sec=0.05)
        raise AssertionError(f"no {name} within {timeout} s")

    try:
        nav = load_map(find_config("maps/default_floor.yaml"))
        spin_until(lambda: goal.get_subscription_count() and start.get_subscription_count(), 60, "planner")
        lobby, lab = nav.location("lobby"), nav.location("lab")
        msg = PoseWithCovarianceStamped()
        msg.header.frame_id = "map"
        msg.pose.pose = messages.goal_pose(lobby.x, lobby.y).pose
        start.publish(msg)
        time.sleep(0.5)  # the start before the goal: two topics, no order between them
        goal.publish(messages.goal_pose(lab.x, lab.y))
        spin_until(lambda: texts, 60, "explanation")
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=30)
        assert proc.returncode == 0, out[-2000:]
    finally:
        if proc.poll() is None:
            proc.kill()
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
        rclpy.shutdown(context=context)
    replay = readme_command("replay")
    assert replay == ["replay", "logs/*.mcap", "--replan"] and logs == "logs"
    files = sorted(str(p) for p in (tmp_path / logs).glob("*.mcap"))  # the shell's glob
    assert files
    run = subprocess.run(CLI + ["replay", *files, "--replan"], env=ros_env, cwd=tmp_path, capture_output=True,
                         text=True, timeout=120)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    assert "re-plan: all 1 explanation(s) identical to the recording" in run.stdout
    assert texts[0].split("\n\n")[0].split(". ")[0] in run.stdout  # the recorded words, printed


def test_a_recording_with_nothing_to_compare_fails_the_replan_check(tmp_path, ros_env):
    path = tmp_path / "empty.mcap"
    recorder = McapRecorder(path)
    recorder.record("/robot1/chatter", String(data="hello"), EVENTS)
    recorder.close()
    run = subprocess.run(CLI + ["replay", str(path), "--replan", "--quiet"], env=ros_env, capture_output=True,
                         text=True, timeout=120)
    assert run.returncode == 1, run.stdout + run.stderr
    assert "re-plan: compared nothing" in run.stdout
