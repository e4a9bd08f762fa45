"""Crash-safe recordings (issue 13): a write error stops the recording and is reported once, never
raised; `explainable-nav recover` makes a cut-off file whole for `mcap` and `rosbags`; over DDS,
`bringup --record-dir` killed with SIGKILL loses nothing older than the flush interval, and
on a full disk (a 200 KiB tmpfs) keeps planning and says so once on the status topic."""

from __future__ import annotations

import errno
import io
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import rclpy
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader
from std_msgs.msg import String

from explainable_nav.cli import main
from explainable_nav.ros.recording.recorder import McapRecorder
from explainable_nav.ros.recording.recover import complete_records, has_summary, recover
from explainable_nav_msgs.msg import PlannerStatus
from explainable_nav.testing.ros_graph import GOAL, START, Client, floor, kill

pytestmark = pytest.mark.timeout(180)
CLI = [sys.executable, "-c", "import sys; from explainable_nav.cli import main; sys.exit(main())"]


class FillingDisk(io.BytesIO):
    """A file that takes ``room`` bytes, then fails every write with ENOSPC, as a full disk does."""

    def __init__(self, room: int) -> None:
        super().__init__()
        self.room = room

    def write(self, b) -> int:
        if self.tell() + len(b) > self.room:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return super().write(b)


def test_a_full_disk_stops_the_recording_reports_once_and_never_raises(tmp_path):
    errors: list[str] = []
    disk = FillingDisk(room=4000)
    rec = McapRecorder(tmp_path / "full.mcap", stream=disk, flush_interval=0,
                       handle_signals=False, on_error=errors.append)
    results = [rec.record("/chatter", String(data="x" * 200), 10) for _ in range(100)]
    assert results[0] and not results[-1]
    assert results == sorted(results, reverse=True)  # recorded until the disk filled, then nothing
    assert len(errors) == 1 and "No space left on device" in errors[0] and "recording stopped" in errors[0]
    rec.close()  # no summary can be written either: no exception, no second report
    assert len(errors) == 1 and rec.closed


def test_the_flush_thread_reports_a_full_disk_once(tmp_path):
    errors: list[str] = []
    rec = McapRecorder(tmp_path / "full.mcap", stream=FillingDisk(room=600),
                       flush_interval=0.05, handle_signals=False, on_error=errors.append)
    for _ in range(20):
        rec.record("/chatter", String(data="y" * 100), 10)
    deadline = time.monotonic() + 10
    while not errors and time.monotonic() < deadline:
        time.sleep(0.05)
    assert len(errors) == 1 and "No space left on device" in errors[0]
    assert rec.record("/chatter", String(data="late"), 10) is False
    rec.close()
    assert len(errors) == 1


def _cut_copy(tmp_path: Path, count: int) -> tuple[Path, list[str]]:
    """A recording as a SIGKILL leaves it: flushed chunks, no summary (copied while still open)."""
    sent = [f"message {i}" for i in range(count)]
    rec = McapRecorder(tmp_path / "live.mcap", flush_interval=0, handle_signals=False)
    for text in sent:
        rec.record("/chatter", String(data=text), 10)
    cut = tmp_path / "cut.mcap"
    shutil.copyfile(rec.path, cut)
    rec.close()
    return cut, sent


def test_recover_rewrites_a_cut_file_that_mcap_and_rosbags_then_open(tmp_path):
    cut, sent = _cut_copy(tmp_path, 25)
    assert not has_summary(cut)
    with pytest.raises(Exception):  # what a killed recorder's file does to the standard reader
        with open(cut, "rb") as f:
            list(make_reader(f).iter_messages())
    result = recover(cut)
    assert result.output == tmp_path / "cut.recovered.mcap" and result.messages == 25 and not result.was_complete
    assert has_summary(result.output)
    with open(result.output, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary.statistics.message_count == 25 and summary.chunk_indexes
        [(_, channel, first), *_] = list(reader.iter_messages())
        assert channel.topic == "/chatter" and "offered_qos_profiles" in channel.metadata
    with AnyReader([result.output]) as reader:
        got = [reader.deserialize(raw, conn.msgtype).data for conn, _, raw in reader.messages()]
    assert got == sent


def test_recover_keeps_every_complete_message_before_a_cut_in_the_middle_of_a_record(tmp_path):
    cut, sent = _cut_copy(tmp_path, 10)
    with open(cut, "ab") as f:
        f.write(b"\x05\xff\xff\xff")  # a record begun and never finished
    out = recover(cut, tmp_path / "out.mcap")
    assert out.messages == 10
    with AnyReader([out.output]) as reader:
        assert [reader.deserialize(raw, c.msgtype).data for c, _, raw in reader.messages()] == sent


def test_recover_of_a_complete_file_copies_it_and_says_so(tmp_path):
    with McapRecorder(tmp_path / "whole.mcap", handle_signals=False) as rec:
        rec.record("/chatter", String(data="hi"), 10)
    out = recover(rec.path)
    assert out.was_complete and out.messages == 1 and "was complete" in str(out)


@pytest.mark.parametrize("case", ["missing", "not mcap", "output exists", "same file"])
def test_recover_refuses_with_one_line_and_exit_2(tmp_path, capsys, case):
    cut, _ = _cut_copy(tmp_path, 2)
    args = [str(cut)]
    if case == "missing":
        args, expected = [str(tmp_path / "nope.mcap")], "no such file"
    elif case == "not mcap":
        (tmp_path / "text.mcap").write_text("hello")
        args, expected = [str(tmp_path / "text.mcap")], "not an MCAP file"
    elif case == "output exists":
        (tmp_path / "taken.mcap").write_bytes(b"")
        args, expected = [str(cut), str(tmp_path / "taken.mcap")], "exists already"
    else:
        args, expected = [str(cut), str(cut)], "must be a new file"
    assert main(["recover", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("explainable-nav recover: error:") and expected in err[0], err


def _bringup(record_dir: Path, log: Path, env: dict) -> subprocess.Popen:
    return subprocess.Popen(CLI + ["bringup", "--record-dir", str(record_dir), "--ros-args",
                                   "-p", "snap_tolerance:=0.75"],
                            env=env, stdout=log.open("w"), stderr=subprocess.STDOUT)


@pytest.fixture
def client():
    context = rclpy.context.Context()
    rclpy.init(context=context)
    c = Client(context)
    try:
        yield c
    finally:
        c.close()


def _plan_first_goal(c: Client) -> None:
    c.wait_for_subscribers()
    c.publish_floor(floor())
    c.wait_roadmap()
    c.set_start(START)


def test_bringup_killed_with_sigkill_loses_nothing_older_than_a_second_and_recover_makes_it_whole(
        tmp_path, ros_env, client):
    proc = _bringup(tmp_path / "rec", tmp_path / "bringup.log", ros_env)
    try:
        _plan_first_goal(client)
        for _ in range(3):
            last = client.last_plan_id
            client.send_goal(GOAL)
            client.next_explanation(last)
        time.sleep(1.5)  # longer than the recorder's flush interval (1 s)
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
    finally:
        kill([proc])
    [cut] = list((tmp_path / "rec").glob("*.mcap"))
    assert not has_summary(cut)
    assert main(["recover", str(cut), str(tmp_path / "whole.mcap")]) == 0
    with open(tmp_path / "whole.mcap", "rb") as f:
        assert make_reader(f).get_summary().statistics.message_count == sum(
            1 for r in complete_records(cut) if type(r).__name__ == "Message")
    with AnyReader([tmp_path / "whole.mcap"]) as reader:
        texts = [reader.deserialize(raw, conn.msgtype).text for conn, _, raw in reader.messages()
                 if conn.topic == "/explainable_nav/explanation"]
    assert texts == [e.text for e in client.explanations] and len(texts) == 3


def _tmpfs(path: Path, size: str) -> bool:
    path.mkdir()
    if os.geteuid() != 0 or not shutil.which("mount"):
        return False
    return subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)],
                          capture_output=True).returncode == 0


def test_bringup_on_a_full_disk_keeps_planning_and_reports_the_error_once(tmp_path, ros_env, client):
    disk = tmp_path / "tiny"
    if not _tmpfs(disk, "200k"):
        pytest.skip("needs root and mount to make a 200 KiB tmpfs (the ENOSPC unit tests above run anyway)")
    proc = _bringup(disk, tmp_path / "bringup.log", ros_env)
    try:
        _plan_first_goal(client)
        full = None
        deadline = time.monotonic() + 90
        while full is None and time.monotonic() < deadline:  # goals until the recorder hits the limit
            last = client.last_plan_id
            client.send_goal(GOAL)
            client.next_explanation(last)
            full = next((s for s in client.statuses if s.state == PlannerStatus.ERROR), None)
        assert full is not None, "the disk never filled"
        assert "No space left on device" in full.message and "recording stopped" in full.message
        for _ in range(3):  # planning goes on, the error is not repeated
            last = client.last_plan_id
            client.send_goal(GOAL)
            client.next_explanation(last)
        errors = [s for s in client.statuses if s.state == PlannerStatus.ERROR]
        assert [s.message for s in errors] == [full.message]
        assert proc.poll() is None
        proc.send_signal(signal.SIGINT)
        assert proc.wait(20) == 0, (tmp_path / "bringup.log").read_text()[-2000:]
        assert "Traceback" not in (tmp_path / "bringup.log").read_text()
    finally:
        kill([proc])
        subprocess.run(["umount", str(disk)], capture_output=True)
