"""McapRecorder writes rosbag2-style MCAP that independent readers decode from the embedded schemas
alone (rosbags, mcap_ros2), and nothing recorded is lost when the recording process is stopped."""

from __future__ import annotations

import array
import math
import signal
import subprocess
import sys
import textwrap
import threading
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from geometry_msgs.msg import PoseStamped
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from nav_msgs.msg import OccupancyGrid
from rclpy.qos import QoSDurabilityPolicy, QoSProfile, QoSReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.highlevel import AnyReader
from std_msgs.msg import String

from explainable_nav.ros.recording.recorder import McapRecorder, RecorderError
from explainable_nav.ros.recording.schemas import message_class

MAP_QOS = QoSProfile(depth=1, durability=QoSDurabilityPolicy.TRANSIENT_LOCAL,
                     reliability=QoSReliabilityPolicy.RELIABLE)
GOAL_QOS = QoSProfile(depth=10, reliability=QoSReliabilityPolicy.BEST_EFFORT)


def assert_same(expected: Any, actual: Any, where: str = "msg", ros_type: str = "") -> None:
    """Compare an rclpy message field by field with a message decoded by another library."""
    if hasattr(expected, "get_fields_and_field_types"):
        for field, field_type in expected.get_fields_and_field_types().items():
            assert_same(getattr(expected, field), getattr(actual, field), f"{where}.{field}", field_type)
    elif isinstance(expected, (list, tuple, array.array, np.ndarray, bytes)):
        expected_items, actual_items = list(expected), list(actual)
        assert len(actual_items) == len(expected_items), where
        element_type = ros_type.removeprefix("sequence<").rstrip(">").split("[")[0]
        for i, (e, a) in enumerate(zip(expected_items, actual_items)):
            assert_same(e, a, f"{where}[{i}]", element_type)
    elif ros_type == "float":  # rclpy keeps the Python double it was given; the wire has float32
        assert np.float32(actual) == np.float32(expected), where
    elif isinstance(expected, float):
        assert (math.isnan(expected) and math.isnan(actual)) or float(actual) == expected, where
    else:
        assert actual == expected, f"{where}: {actual!r} != {expected!r}"


def sample_messages(make_explanation) -> list[tuple[str, Any, QoSProfile]]:
    grid = OccupancyGrid()
    grid.header.frame_id = "map"
    grid.header.stamp.sec, grid.header.stamp.nanosec = 10, 500
    grid.info.resolution = 0.05
    grid.info.width, grid.info.height = 4, 3
    grid.info.origin.position.x = -1.5
    grid.info.origin.orientation.w = 1.0
    grid.data = [0, 100, -1, 50, 0, 0, 100, 100, -1, -1, 7, 0]
    goal = PoseStamped()
    goal.header.frame_id = "map"
    goal.pose.position.x, goal.pose.position.y = 2.25, -0.75
    goal.pose.orientation.z, goal.pose.orientation.w = math.sin(0.3), math.cos(0.3)
    return [
        ("/map", grid, MAP_QOS),
        ("/goal_pose", goal, GOAL_QOS),
        ("/explanation_text", String(data="Because it is the fastest route."), QoSProfile(depth=10)),
        ("/explanation", make_explanation(), MAP_QOS),
        ("/explanation", make_explanation(text="Second plan.", plan_id=43), MAP_QOS),
    ]


@pytest.fixture
def recorded(tmp_path: Path, make_explanation) -> tuple[Path, list[tuple[str, Any, QoSProfile, int]]]:
    written = []
    with McapRecorder(tmp_path) as recorder:
        for i, (topic, msg, qos) in enumerate(sample_messages(make_explanation)):
            stamp = 1_700_000_000_000_000_000 + i * 250_000_000
            assert recorder.record(topic, msg, qos, stamp_ns=stamp)
            written.append((topic, msg, qos, stamp))
    return recorder.path, written


def test_file_is_created_inside_the_directory_with_a_timestamped_name(recorded) -> None:
    path, _ = recorded
    assert path.suffix == ".mcap" and path.name.startswith("explainable_nav_")
    assert path.is_file() and path.stat().st_size > 0


def test_two_runs_write_two_files(tmp_path: Path) -> None:
    with McapRecorder(tmp_path) as first, McapRecorder(tmp_path) as second:
        first.record("/a", String(data="1"))
        second.record("/a", String(data="2"))
    assert first.path != second.path
    assert sorted(tmp_path.iterdir()) == sorted([first.path, second.path])


def test_an_existing_file_is_never_overwritten(tmp_path: Path) -> None:
    target = tmp_path / "run.mcap"
    target.write_bytes(b"precious")
    with pytest.raises(RecorderError, match="exists already"):
        McapRecorder(target)
    assert target.read_bytes() == b"precious"


def test_rosbags_reads_every_message_from_the_embedded_schemas(recorded) -> None:
    path, written = recorded
    with AnyReader([path]) as reader:  # no default_typestore: the file's schemas or nothing
        decoded = [(c.topic, c.msgtype, t, reader.deserialize(raw, c.msgtype))
                   for c, t, raw in reader.messages()]
        hashes = {c.msgtype: reader.typestore.hash_rihs01(c.msgtype) for c in reader.connections}
    assert len(decoded) == len(written)
    for (topic, msgtype, stamp, msg), (w_topic, w_msg, _, w_stamp) in zip(decoded, written):
        assert (topic, stamp) == (w_topic, w_stamp)
        assert msgtype == f"{type(w_msg).__module__.split('.')[0]}/msg/{type(w_msg).__name__}"
        assert_same(w_msg, msg, topic)
    # The embedded schema describes exactly the installed type: rosbags' RIHS01 hash of what it
    # parsed equals the hash ROS computed at build time (stored in the channel metadata).
    with open(path, "rb") as stream:
        summary = make_reader(stream).get_summary()
    for channel in summary.channels.values():
        name = summary.schemas[channel.schema_id].name
        assert hashes[name] == channel.metadata["topic_type_hash"], name


def test_mcap_ros2_reads_every_message(recorded) -> None:
    path, written = recorded
    with open(path, "rb") as stream:
        decoded = list(make_reader(stream, decoder_factories=[DecoderFactory()]).iter_decoded_messages())
    assert len(decoded) == len(written)
    for (_, channel, message, ros_msg), (topic, msg, _, stamp) in zip(decoded, written):
        assert channel.topic == topic and message.log_time == stamp
        assert_same(msg, ros_msg, topic)


def test_raw_messages_round_trip_exactly_with_rclpy(recorded) -> None:
    path, written = recorded
    with open(path, "rb") as stream:
        reader = make_reader(stream)
        records = list(reader.iter_messages())
    assert len(records) == len(written)
    for (schema, channel, message), (topic, msg, _, _) in zip(records, written):
        assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
        cls = message_class(schema.name)
        # Compare decoded values, not bytes: Fast-CDR leaves alignment padding uninitialised, and
        # the wire rounds float32 fields, so the reference is the original after one round trip.
        assert cls is type(msg)
        assert deserialize_message(message.data, cls) == deserialize_message(serialize_message(msg), cls)


def test_file_header_statistics_and_qos_metadata_follow_rosbag2(recorded) -> None:
    path, written = recorded
    with open(path, "rb") as stream:
        reader = make_reader(stream)
        header = reader.get_header()
        summary = reader.get_summary()
    assert header.profile == "ros2"
    assert summary.statistics.message_count == len(written)
    assert summary.statistics.channel_count == 4
    by_topic = {c.topic: c for c in summary.channels.values()}
    map_qos = yaml.safe_load(by_topic["/map"].metadata["offered_qos_profiles"])
    assert map_qos[0]["history"] == "keep_last" and map_qos[0]["depth"] == 1
    assert map_qos[0]["reliability"] == "reliable" and map_qos[0]["durability"] == "transient_local"
    goal_qos = yaml.safe_load(by_topic["/goal_pose"].metadata["offered_qos_profiles"])
    assert goal_qos[0]["reliability"] == "best_effort" and goal_qos[0]["durability"] == "volatile"
    assert goal_qos[0]["depth"] == 10
    explanation_schema = summary.schemas[by_topic["/explanation"].schema_id]
    text = explanation_schema.data.decode()
    assert explanation_schema.name == "explainable_nav_msgs/msg/Explanation"
    for nested in ("explainable_nav_msgs/msg/Plan", "explainable_nav_msgs/msg/QAValue",
                   "explainable_nav_msgs/msg/Alternative", "std_msgs/msg/Header", "geometry_msgs/msg/Point"):
        assert f"{'=' * 80}\nMSG: {nested}\n" in text


def test_concurrent_recording_from_many_threads_loses_nothing(tmp_path: Path) -> None:
    per_thread, threads = 200, 4
    with McapRecorder(tmp_path, flush_interval=0.01) as recorder:
        def work(k: int) -> None:
            for i in range(per_thread):
                recorder.record(f"/t{k % 2}", String(data=f"{k}:{i}"))
        pool = [threading.Thread(target=work, args=(k,)) for k in range(threads)]
        for thread in pool:
            thread.start()
        for thread in pool:
            thread.join()
    with open(recorder.path, "rb") as stream:
        records = list(make_reader(stream).iter_messages())
    payloads = sorted(deserialize_message(m.data, String).data for _, _, m in records)
    assert payloads == sorted(f"{k}:{i}" for k in range(threads) for i in range(per_thread))
    for topic in ("/t0", "/t1"):
        sequences = sorted(m.sequence for _, c, m in records if c.topic == topic)
        assert sequences == list(range(1, 2 * per_thread + 1))


def test_record_after_close_is_refused_without_touching_the_file(tmp_path: Path) -> None:
    recorder = McapRecorder(tmp_path)
    recorder.record("/a", String(data="kept"))
    recorder.close()
    size = recorder.path.stat().st_size
    assert recorder.record("/a", String(data="late")) is False
    recorder.close()
    assert recorder.path.stat().st_size == size


class _SignalAtTheEdges:
    """A lock that lets a signal handler run right after each acquire and right before each
    release: the two moments where the thread holds the lock at the edge of record()/close()."""

    def __init__(self, lock: Any, on_edge: Any) -> None:
        self.lock, self.on_edge = lock, on_edge

    def __enter__(self) -> None:
        self.lock.acquire()
        self.on_edge()

    def __exit__(self, *exc: object) -> None:
        self.on_edge()
        self.lock.release()


@pytest.mark.timeout(20)
def test_a_signal_while_the_lock_is_taken_or_given_back_is_handled_after_it(tmp_path: Path) -> None:
    # a Ctrl-C whose handler ran in those moments used to close() on the thread's own lock: a hang
    recorder = McapRecorder(tmp_path, handle_signals=False)
    chained: list[int] = []
    recorder._previous_handlers[signal.SIGINT] = lambda signum, frame: chained.append(signum)
    fired: list[bool] = []

    def signal_once() -> None:
        if not fired:
            fired.append(True)
            recorder._on_signal(signal.SIGINT, None)

    recorder._lock = _SignalAtTheEdges(recorder._lock, signal_once)
    assert recorder.record("/a", String(data="kept")) is True
    assert chained == [signal.SIGINT] and recorder.closed  # handled once record() had let go
    with open(recorder.path, "rb") as f:
        texts = [m.data for _, _, _, m in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages()]
    assert texts == ["kept"]


# A recording process: records one message per loop and prints the count only after record()
# returned, so every printed count is a message the test may demand from the file.
RECORDING_PROCESS = textwrap.dedent("""
    import sys, time
    from std_msgs.msg import String
    from explainable_nav.ros.recording.recorder import McapRecorder
    use_rclpy = sys.argv[2] == "rclpy"
    if use_rclpy:
        import rclpy
        rclpy.init()
        node = rclpy.create_node("recording_node")
    recorder = McapRecorder(sys.argv[1], flush_interval=60.0)  # never flushed by time: exit must do it
    i = 0
    def tick():
        global i
        recorder.record("/chatter", String(data=str(i)))
        print(i, flush=True)
        i += 1
    if use_rclpy:
        node.create_timer(0.01, tick)
        try:
            while rclpy.ok():
                rclpy.spin_once(node, timeout_sec=0.1)
        except Exception:
            pass
    else:
        while True:
            tick()
            time.sleep(0.01)
""")


@pytest.mark.timeout(240)  # a limit on a hang, not a speed check: colcon test under load took > 30 s
@pytest.mark.parametrize("mode", ["plain", "rclpy"])
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_stopping_the_process_with_a_signal_keeps_every_recorded_message(
        tmp_path: Path, ros_env: dict[str, str], mode: str, signum: int) -> None:
    process = subprocess.Popen([sys.executable, "-c", RECORDING_PROCESS, str(tmp_path), mode], env=ros_env,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert process.stdout is not None
    acknowledged = [process.stdout.readline() for _ in range(20)]
    assert all(line.strip() for line in acknowledged), process.stderr.read() if process.stderr else ""
    process.send_signal(signum)
    rest, errors = process.communicate(timeout=180)
    acknowledged += rest.split()
    count = len([line for line in acknowledged if line.strip()])
    files = list(tmp_path.glob("*.mcap"))
    assert len(files) == 1, errors
    with AnyReader(files) as reader:
        data = [reader.deserialize(raw, c.msgtype).data for c, _, raw in reader.messages()]
    assert data[:count] == [str(i) for i in range(count)]
    assert len(data) >= count
    if signum == signal.SIGINT and mode == "plain":
        assert "KeyboardInterrupt" in errors  # the previous handler still ran after closing
    if signum == signal.SIGTERM and mode == "plain":
        assert process.returncode == -signal.SIGTERM  # the process still dies of SIGTERM


@pytest.mark.parametrize("ament_prefix_path", [None, "/nonexistent/ros/prefix"], ids=["unset", "elsewhere"])
def test_schemas_are_found_in_the_venv_whatever_ament_prefix_path_says(
        tmp_path: Path, ros_env: dict[str, str], ament_prefix_path: str | None) -> None:
    env = {k: v for k, v in ros_env.items() if k != "AMENT_PREFIX_PATH"}
    if ament_prefix_path:
        env["AMENT_PREFIX_PATH"] = ament_prefix_path
    script = textwrap.dedent("""
        import os, sys
        from explainable_nav_msgs.msg import Explanation
        from explainable_nav.ros.recording.recorder import McapRecorder
        with McapRecorder(sys.argv[1]) as recorder:
            recorder.record("/explanation", Explanation(text="found"))
        assert os.environ.get("AMENT_PREFIX_PATH") == (sys.argv[2] or None)  # the env is left alone
    """)
    subprocess.run([sys.executable, "-c", script, str(tmp_path / "run.mcap"), ament_prefix_path or ""],
                   env=env, check=True, timeout=60)
    with AnyReader([tmp_path / "run.mcap"]) as reader:
        texts = [reader.deserialize(raw, c.msgtype).text for c, _, raw in reader.messages()]
    assert texts == ["found"]


@pytest.mark.parametrize("frame_id,qa_names,weights,profile_file", [
    ("", [], [], "safety_first.yaml"),  # a CheckPreference by profile file, as the explainer records it
    ("ab", [], [], ""),
    ("", ["collision"], [2.0], ""),
])
def test_rosbags_reads_a_record_whose_size_rmw_overestimates(tmp_path: Path, frame_id, qa_names, weights,
                                                             profile_file) -> None:
    # rclpy's serialize_message returns rmw's *estimated* size: after an empty float64[] it counts
    # alignment that is never written, so the bytes end in 4 stray ones, which rosbags refuses
    # ("CDR message size mismatch"). A recording must hold the exact CDR bytes.
    from explainable_nav_msgs.msg import PreferenceQuery

    msg = PreferenceQuery(query_id=7, qa_names=qa_names, weights=weights, profile_file=profile_file)
    msg.header.frame_id = frame_id
    with McapRecorder(tmp_path) as recorder:
        assert recorder.record("/explainable_nav/preference_requests", msg, 10)
    with AnyReader([recorder.path]) as reader:
        [(connection, _, raw)] = list(reader.messages())
        assert_same(msg, reader.deserialize(raw, connection.msgtype))
