"""`explainable-nav replay`: explanations in time order, one-line errors for bad files, republishing
with the recorded QoS and timing on real DDS, and the re-plan comparison."""

from __future__ import annotations

import subprocess
import sys
import time
import types
from pathlib import Path

import pytest
from geometry_msgs.msg import PoseStamped
from mcap.writer import Writer
from nav_msgs.msg import OccupancyGrid
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSDurabilityPolicy, QoSProfile, QoSReliabilityPolicy
from std_msgs.msg import String

from explainable_nav.cli import main
from explainable_nav.ros.recording import replay
from explainable_nav.ros.recording.recorder import McapRecorder
from explainable_nav_msgs.msg import Explanation

SECOND = 1_000_000_000
T0 = 1_765_000_000 * SECOND  # 2025-12-06 05:46:40 UTC
LATCHED = QoSProfile(depth=1, durability=QoSDurabilityPolicy.TRANSIENT_LOCAL,
                     reliability=QoSReliabilityPolicy.RELIABLE)


def write(path: Path, items: list[tuple[str, object, QoSProfile | int, int]]) -> Path:
    with McapRecorder(path) as recorder:
        for topic, msg, qos, stamp in items:
            recorder.record(topic, msg, qos, stamp_ns=stamp)
    return recorder.path


def run_cli(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = main(["replay", *args])
    out, err = capsys.readouterr()
    return code, out, err


def test_prints_the_explanations_in_time_order_with_timestamps(tmp_path: Path, make_explanation, capsys) -> None:
    # Written out of order: the recorder keeps the given log times, replay sorts by them.
    log = write(tmp_path / "run.mcap", [
        (replay.EXPLANATION_TOPIC, make_explanation("Third.", plan_id=3), LATCHED, T0 + 3 * SECOND),
        (replay.EXPLANATION_TOPIC, make_explanation("First,\nin two lines.", plan_id=1), LATCHED, T0 + SECOND),
        ("/explainable_nav/plan", make_explanation("", plan_id=2), LATCHED, T0 + 2 * SECOND),  # no words: not shown
        (replay.TEXT_TOPIC, String(data="Third."), 10, T0 + 3 * SECOND + 1),  # twin of the typed one
        ("/map", OccupancyGrid(), LATCHED, T0),
    ])
    code, out, err = run_cli(capsys, str(log))
    assert (code, err) == (0, "")
    assert out.index("First,") < out.index("Third.")
    assert out.count("Third.") == 1 and "plan 2" not in out
    assert "[2025-12-06 05:46:41.000 UTC (+1.000 s)] /explainable_nav/explanation, plan 1\n" \
           "    First,\n    in two lines." in out
    assert "[2025-12-06 05:46:43.000 UTC (+3.000 s)] /explainable_nav/explanation, plan 3" in out


def test_string_explanations_are_printed_when_there_is_no_typed_one(tmp_path: Path, capsys) -> None:
    log = write(tmp_path / "strings.mcap", [
        (replay.TEXT_TOPIC, String(data="Second words."), 10, T0 + 2 * SECOND),
        (replay.TEXT_TOPIC, String(data="First words."), 10, T0 + SECOND),
        ("/other", String(data="not an explanation"), 10, T0),
    ])
    code, out, _ = run_cli(capsys, str(log))
    assert code == 0
    assert out.index("First words.") < out.index("Second words.")
    assert "not an explanation" not in out and "(+2.000 s)" in out


def test_a_rosbag2_directory_with_one_file_is_accepted(tmp_path: Path, capsys) -> None:
    write(tmp_path / "bag" / "bag_0.mcap", [(replay.TEXT_TOPIC, String(data="Inside a bag."), 10, T0)])
    code, out, _ = run_cli(capsys, str(tmp_path / "bag"))
    assert code == 0 and "Inside a bag." in out


def _non_ros_mcap(path: Path) -> Path:
    with open(path, "wb") as stream:
        writer = Writer(stream)
        writer.start(profile="", library="test")
        schema = writer.register_schema("Thing", "jsonschema", b"{}")
        channel = writer.register_channel("/json", "json", schema)
        writer.add_message(channel, log_time=1, data=b"{}", publish_time=1)
        writer.finish()
    return path


@pytest.mark.parametrize("make_bad, says", [
    (lambda d: d / "missing.mcap", "no such file"),
    (lambda d: (d / "text.mcap").write_text("hello, not mcap") and d / "text.mcap", "not an MCAP file"),
    (lambda d: (d / "empty.mcap").touch() or d / "empty.mcap", "the file is empty"),
    (lambda d: d, "a directory with no .mcap file"),
    (lambda d: _non_ros_mcap(d / "json.mcap"), "not ROS 2 cdr"),
], ids=["missing", "not-mcap", "empty", "empty-dir", "json-mcap"])
def test_a_bad_file_gives_one_clear_error_line(tmp_path: Path, capsys, make_bad, says: str) -> None:
    target = make_bad(tmp_path)
    code, out, err = run_cli(capsys, str(target))
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1, err
    assert says in err and str(target) in err


def test_a_cut_off_recording_gives_one_clear_error_line(tmp_path: Path, make_explanation, capsys) -> None:
    log = write(tmp_path / "full.mcap", [(replay.EXPLANATION_TOPIC, make_explanation(), LATCHED, T0)])
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(log.read_bytes()[:60])  # the header, then the cut inside the first chunk: nothing to salvage
    code, _, err = run_cli(capsys, str(cut))
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "not a readable MCAP file" in err and str(cut) in err


@pytest.mark.parametrize("args, says", [(["--rate", "0"], "--rate"), (["--topic", "/map"], "--publish"),
                                        (["--publish", "--wait", "-1"], "--wait")])
def test_bad_options_give_one_clear_error_line(tmp_path: Path, capsys, args: list[str], says: str) -> None:
    log = write(tmp_path / "ok.mcap", [(replay.TEXT_TOPIC, String(data="x"), 10, T0)])
    code, _, err = run_cli(capsys, str(log), *args)
    assert code == 2 and says in err and len(err.strip().splitlines()) == 1


def test_several_files_are_one_recording_in_time_order_each_message_once(tmp_path: Path, make_explanation,
                                                                         capsys) -> None:
    plan = make_explanation("", plan_id=1)  # the planner's output = the explainer's input
    planner = write(tmp_path / "planner.mcap", [
        ("/map", OccupancyGrid(), LATCHED, T0),
        ("/map", OccupancyGrid(), LATCHED, T0 + 2),  # sent twice: both kept
        ("/explainable_nav/plan", plan, LATCHED, T0 + SECOND + 5),
        (replay.EXPLANATION_TOPIC, make_explanation("Later.", plan_id=2), LATCHED, T0 + 3 * SECOND),
    ])
    explainer = write(tmp_path / "explainer.mcap", [
        ("/explainable_nav/plan", plan, LATCHED, T0 + SECOND),  # received before the publisher logged it
        (replay.EXPLANATION_TOPIC, make_explanation("Earlier.", plan_id=1), LATCHED, T0 + 2 * SECOND),
    ])
    merged = replay.merge([replay.read_recording(planner), replay.read_recording(explainer)])
    assert [(m.topic, m.stamp_ns - T0) for m in merged.messages] == [
        ("/map", 0), ("/map", 2), ("/explainable_nav/plan", SECOND), (replay.EXPLANATION_TOPIC, 2 * SECOND),
        (replay.EXPLANATION_TOPIC, 3 * SECOND)]
    code, out, err = run_cli(capsys, str(planner), str(explainer))
    assert (code, err) == (0, "")
    assert out.index("Earlier.") < out.index("Later.")
    assert "(+2.000 s)" in out and "(+3.000 s)" in out
    code, _, err = run_cli(capsys, str(planner), str(tmp_path / "missing.mcap"))
    assert code == 2 and "missing.mcap: no such file" in err and len(err.strip().splitlines()) == 1


# --- re-plan comparison -------------------------------------------------------------------------

@pytest.fixture
def two_goal_log(tmp_path: Path, make_explanation) -> Path:
    goal = PoseStamped()
    goal.header.frame_id = "map"
    return write(tmp_path / "goals.mcap", [
        ("/goal_pose", goal, 10, T0),
        (replay.EXPLANATION_TOPIC, make_explanation("Plan one.", plan_id=1), LATCHED, T0 + SECOND),
        ("/goal_pose", goal, 10, T0 + 2 * SECOND),
        (replay.EXPLANATION_TOPIC, make_explanation("Plan two.", plan_id=2), LATCHED, T0 + 3 * SECOND),
        ("/explainable_nav/answers", make_explanation("An answer.", plan_id=2), 10, T0 + 4 * SECOND),
    ])


def install_hook(monkeypatch: pytest.MonkeyPatch, texts: list[str], seen: list[replay.ReplanInputs]) -> None:
    module = types.ModuleType("explainable_nav.ros.replan")

    def replan(inputs: replay.ReplanInputs) -> list[str]:
        seen.append(inputs)
        return texts

    module.replan = replan  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "explainable_nav.ros.replan", module)


def test_replan_of_identical_explanations_reports_no_difference(two_goal_log: Path, monkeypatch, capsys) -> None:
    seen: list[replay.ReplanInputs] = []
    install_hook(monkeypatch, ["Plan one.", "Plan two.\n"], seen)
    code, out, _ = run_cli(capsys, str(two_goal_log), "--replan", "--quiet")
    assert code == 0 and "all 2 explanation(s) identical" in out
    # The hook saw the recorded inputs, decoded, in time order.
    goals = seen[0].decoded("/goal_pose")
    assert [r.stamp_ns for r, _ in goals] == [T0, T0 + 2 * SECOND]
    assert all(isinstance(m, PoseStamped) and m.header.frame_id == "map" for _, m in goals)


def test_replan_reports_each_changed_missing_or_extra_explanation(two_goal_log: Path, monkeypatch, capsys) -> None:
    install_hook(monkeypatch, ["Plan one.", "Plan two, but different."], [])
    code, out, _ = run_cli(capsys, str(two_goal_log), "--replan", "--quiet")
    assert code == 1
    assert "1 of 2 explanation(s) differ" in out
    assert "explanation 2 at 2025-12-06 05:46:43.000 UTC" in out
    assert "recorded:  Plan two." in out and "re-planned: Plan two, but different." in out

    recording = replay.read_recording(two_goal_log)
    compared, differences = replay.replan_differences(recording, lambda inputs: ["Plan one."])
    assert compared == 2 and [(d.index, d.replanned) for d in differences] == [(1, None)]
    compared, differences = replay.replan_differences(recording, lambda inputs: ["Plan one.", "Plan two.", "Three"])
    assert compared == 3 and [(d.index, d.recorded, d.replanned) for d in differences] == [(2, None, "Three")]


def test_replan_without_the_hook_is_one_error_line(two_goal_log: Path, monkeypatch, capsys) -> None:
    monkeypatch.setitem(sys.modules, "explainable_nav.ros.replan", None)  # import fails like a missing module
    code, _, err = run_cli(capsys, str(two_goal_log), "--replan")
    assert code == 2 and len(err.strip().splitlines()) == 1 and "replan" in err


# --- republishing on real DDS -------------------------------------------------------------------

CLI = "import sys; from explainable_nav.cli import main; sys.exit(main(sys.argv[1:]))"

@pytest.mark.timeout(90)
def test_publish_republishes_every_topic_with_recorded_qos_and_timing(
        tmp_path: Path, make_explanation, ros_env: dict[str, str], rclpy_context) -> None:
    import rclpy

    grid = OccupancyGrid()
    grid.header.frame_id = "map"
    grid.info.width, grid.info.height = 2, 2
    grid.data = [0, 100, -1, 50]
    goals = []
    for x in (1.0, 2.0):
        goal = PoseStamped()
        goal.header.frame_id = "map"
        goal.pose.position.x = x
        goals.append(goal)
    # Two files of one run, as two nodes write them: both have the map (publisher and subscriber).
    log = write(tmp_path / "pub.mcap", [
        ("/map", grid, LATCHED, T0),
        ("/goal_pose", goals[1], 10, T0 + SECOND),
    ])
    other = write(tmp_path / "pub_other.mcap", [
        ("/map", grid, LATCHED, T0 + 1000),
        ("/goal_pose", goals[0], 10, T0 + SECOND // 2),
        (replay.EXPLANATION_TOPIC, make_explanation("Republished."), LATCHED, T0 + 3 * SECOND // 2),
    ])
    node = rclpy.create_node("replay_listener", context=rclpy_context)
    executor = SingleThreadedExecutor(context=rclpy_context)
    executor.add_node(node)
    received: list[tuple[str, float, object]] = []

    def keep(topic: str):
        return lambda msg: received.append((topic, time.monotonic(), msg))

    # A transient-local subscriber only matches a transient-local publisher: /map and the
    # explanation arrive only if replay offers the recorded QoS.
    node.create_subscription(OccupancyGrid, "/map", keep("/map"), LATCHED)
    node.create_subscription(PoseStamped, "/goal_pose", keep("/goal_pose"), 10)
    node.create_subscription(Explanation, replay.EXPLANATION_TOPIC, keep("explanation"), LATCHED)
    process = subprocess.Popen([sys.executable, "-c", CLI, "replay", str(log), str(other), "--publish",
                                "--quiet", "--rate", "2", "--wait", "20"], env=ros_env,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        map_qos = None
        deadline = time.monotonic() + 60
        while len(received) < 4 and time.monotonic() < deadline and process.poll() in (None, 0):
            executor.spin_once(timeout_sec=0.05)
            if map_qos is None and (info := node.get_publishers_info_by_topic("/map")):
                map_qos = info[0].qos_profile
        out, err = process.communicate(timeout=30)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    assert process.returncode == 0, err
    assert "published 4 message(s)" in out
    assert [t for t, _, _ in received] == ["/map", "/goal_pose", "/goal_pose", "explanation"]
    assert list(received[0][2].data) == [0, 100, -1, 50]
    assert [m.pose.position.x for t, _, m in received if t == "/goal_pose"] == [1.0, 2.0]
    assert received[3][2].text == "Republished." and received[3][2].solution.cost == 7.75
    assert map_qos is not None and map_qos.durability == QoSDurabilityPolicy.TRANSIENT_LOCAL
    assert map_qos.reliability == QoSReliabilityPolicy.RELIABLE
    # Recorded span 1.5 s at --rate 2 = 0.75 s between the first and the last message.
    assert received[3][1] - received[0][1] >= 0.6
    executor.shutdown()
    node.destroy_node()


KILLED_RECORDER = """
import sys, time
from std_msgs.msg import String
from explainable_nav.ros.recording.recorder import McapRecorder
recorder = McapRecorder(sys.argv[1], flush_interval=0.1)
i = 0
while True:
    recorder.record("/explainable_nav/explanation_text", String(data=f"explanation {i}"))
    print(i, flush=True)
    i += 1
    time.sleep(0.02)
"""


@pytest.mark.timeout(60)
def test_a_recording_killed_with_sigkill_is_salvaged_up_to_the_last_flush(tmp_path: Path, capsys) -> None:
    process = subprocess.Popen([sys.executable, "-c", KILLED_RECORDER, str(tmp_path / "killed.mcap")],
                               stdout=subprocess.PIPE, text=True)
    assert process.stdout is not None
    for _ in range(20):
        assert process.stdout.readline().strip()
    time.sleep(1.0)  # ten flush intervals: the first 20 messages are on disk by now
    process.kill()  # SIGKILL: no handler runs, no summary is written
    process.wait()
    code, out, err = run_cli(capsys, str(tmp_path / "killed.mcap"))
    assert code == 0
    assert "has no summary" in err and len(err.strip().splitlines()) == 1
    shown = [line.strip() for line in out.splitlines() if line.strip().startswith("explanation ")]
    assert len(shown) >= 20
    assert shown == [f"explanation {i}" for i in range(len(shown))]


# --- end to end: a recording made by the real nodes (`explainable-nav demo`) -------------------

@pytest.fixture(scope="module")
def demo_recording(tmp_path_factory: pytest.TempPathFactory, ros_env: dict[str, str]) -> tuple[Path, str]:
    out_dir = tmp_path_factory.mktemp("demo")
    done = subprocess.run([sys.executable, "-c", CLI, "demo", "--record-dir", str(out_dir), "--timeout", "60"],
                          env=ros_env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    files = list(out_dir.glob("*.mcap"))
    assert len(files) == 1
    return files[0], done.stdout


@pytest.mark.timeout(300)
def test_replay_of_a_demo_recording_prints_its_explanation_and_replans_identically(demo_recording, capsys) -> None:
    log, demo_output = demo_recording
    code, out, _ = run_cli(capsys, str(log))
    assert code == 0
    recording = replay.read_recording(log)
    texts = [e.text for e in replay.explanations(recording)]
    assert len(texts) == 1 and texts[0].split("\n")[0] in demo_output  # the words the demo printed
    assert texts[0].split("\n")[0] in out
    code, out, _ = run_cli(capsys, str(log), "--replan", "--quiet")
    assert (code, out.strip()) == (0, "re-plan: all 1 explanation(s) identical to the recording")


@pytest.mark.timeout(300)
def test_replan_detects_an_explanation_that_differs_from_what_the_inputs_give(
        demo_recording, tmp_path: Path, capsys) -> None:
    from explainable_nav.ros.recording.schemas import qos_from_yaml

    log, _ = demo_recording
    original = replay.explanations(replay.read_recording(log))[0].text
    forged = tmp_path / "forged.mcap"
    with McapRecorder(forged) as recorder:
        for m in replay.read_recording(log).messages:
            if m.topic == replay.EXPLANATION_TOPIC:
                msg = m.message()
                msg.text = "I went the long way round."
                recorder.record(m.topic, msg, qos_from_yaml(m.qos), stamp_ns=m.stamp_ns)
            else:
                recorder.record_serialized(m.topic, m.type_name, m.data, qos_from_yaml(m.qos), stamp_ns=m.stamp_ns)
    code, out, _ = run_cli(capsys, str(forged), "--replan", "--quiet")
    assert code == 1
    assert "1 of 1 explanation(s) differ" in out and "recorded:  I went the long way round." in out
    assert "re-planned: " + original.split("\n")[0] in out  # the inputs still give the true words
