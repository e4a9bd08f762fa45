"""Read an MCAP recording back: the explanations in time order, republishing, re-planning.

A recording is what :class:`~explainable_nav.ros.recording.recorder.McapRecorder` (or ``ros2 bag record -s
mcap``) wrote: ``cdr`` messages with ``ros2msg`` schemas and per-channel ``offered_qos_profiles``.
Messages are decoded with ``rclpy.serialization`` into the installed Python classes, looked up by
type name with ``importlib`` (``pkg/msg/Type`` -> ``pkg.msg.Type``).

>>> import tempfile
>>> from std_msgs.msg import String
>>> from explainable_nav.ros.recording.recorder import McapRecorder
>>> with McapRecorder(tempfile.mkdtemp()) as rec:
...     _ = rec.record("/explainable_nav/explanation_text", String(data="Fast."), stamp_ns=2_000_000_000)
>>> [e.text for e in explanations(read_recording(rec.path))]
['Fast.']
"""

from __future__ import annotations

import contextlib
import dataclasses
import heapq
import importlib
import time
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Message, Schema

from explainable_nav.core.documents import is_dir, is_file
from explainable_nav.errors import InputError
from explainable_nav.ros.recording import schemas
from explainable_nav.ros.recording.recover import MCAP_MAGIC, complete_records

EXPLANATION_TYPE = "explainable_nav_msgs/msg/Explanation"
PLAN_CHANGE_TYPE = "explainable_nav_msgs/msg/PlanChange"  # why a re-plan changed the plan (with words: the explainer's)
STRING_TYPE = "std_msgs/msg/String"
QUESTION_ANSWER_TYPE = "explainable_nav_msgs/msg/QuestionAnswer"  # an Ask answer with its question
#: The explainer's typed explanations and their text twin (see ``explainable_nav.ros.common``).
EXPLANATION_TOPIC = "/explainable_nav/explanation"
CHANGE_EXPLANATION_TOPIC = "/explainable_nav/change_explanation"
TEXT_TOPIC = "/explainable_nav/explanation_text"


class ReplayError(InputError):
    """The recording cannot be read or replayed; the message says which file and why."""


@dataclass(frozen=True)
class Recorded:
    """One recorded message, still serialised; ``message()`` decodes it."""

    topic: str
    type_name: str
    stamp_ns: int  # log time, ns since the epoch
    data: bytes
    qos: str  # the channel's offered_qos_profiles YAML ("" when absent)

    def message(self) -> Any:
        from rclpy.serialization import deserialize_message

        cls = schemas.message_class(self.type_name)
        try:
            return deserialize_message(self.data, cls)
        except Exception as exc:  # rclpy raises a bare RuntimeError-like error on bad CDR
            if self.type_name.endswith("/Context"):  # recorded before Context.location_regions: none then
                from explainable_nav.ros.context import CONTEXT_TYPE, cdr_before_regions
                with contextlib.suppress(Exception):
                    if self.type_name == CONTEXT_TYPE:
                        return deserialize_message(cdr_before_regions(self.data), cls)
            raise ReplayError(f"cannot decode a {self.type_name} on {self.topic} at {self.stamp_ns} ns: {exc}") from None


@dataclass(frozen=True)
class Recording:
    """Every message of one MCAP file, in log-time order."""

    path: Path
    messages: tuple[Recorded, ...]
    truncated: bool = False  # no summary: the recorder was killed; these are the flushed messages
    merged_from: tuple[Path, ...] = ()  # the files of a :func:`merge`d recording

    @property
    def name(self) -> str:
        """The file, or the files a merged recording came from, for messages to the user."""
        return ", ".join(map(str, self.merged_from)) if self.merged_from else str(self.path)

    def on(self, topic: str) -> list[Recorded]:
        return [m for m in self.messages if m.topic == topic]

    @property
    def topics(self) -> dict[str, str]:
        """topic -> type name, in order of first appearance."""
        found: dict[str, str] = {}
        for m in self.messages:
            found.setdefault(m.topic, m.type_name)
        return found


def read_recording(path: str | Path) -> Recording:
    """Load a recording; a missing, non-MCAP, truncated or non-ROS file raises :class:`ReplayError`."""
    path = _resolve(Path(path))
    with open(path, "rb") as stream:
        head = stream.read(len(MCAP_MAGIC))
    if not head:
        raise ReplayError(f"{path}: the file is empty (the recorder was killed before it wrote anything?)")
    if head != MCAP_MAGIC:
        raise ReplayError(f"{path}: not an MCAP file (it does not start with the MCAP magic bytes)")
    try:
        with open(path, "rb") as stream:
            messages = _read_indexed(path, stream)
        truncated = False
    except ReplayError:
        raise
    except (McapError, EOFError, OSError, ValueError, KeyError, AssertionError) as exc:
        # No footer or summary: a recorder killed with SIGKILL. Salvage the chunks it flushed.
        messages = _salvage(path)
        if not messages:
            detail = str(exc) or type(exc).__name__
            raise ReplayError(f"{path}: not a readable MCAP file ({detail}); was the recording cut off?") from None
        truncated = True
    return Recording(path, tuple(messages), truncated)


def merge(recordings: Sequence[Recording]) -> Recording:
    """The files of one run as one recording, in log-time order, each message once.

    With planner and explainer in separate processes each writes its own file, and a topic
    between them (the typed plan, the context) is in both: the publisher's copy and the
    subscriber's. Such a copy is recognised by its content (decoded: CDR alignment padding is
    not initialised, so equal messages can differ in their bytes): a message on a topic several
    files have is kept unless another file already gave as many equal ones as this file has so
    far, so a message one file recorded twice (a map sent twice) is kept twice.
    """
    if len(recordings) == 1:
        return recordings[0]
    files_of: dict[tuple[str, str], set[int]] = {}
    for i, r in enumerate(recordings):
        for m in r.messages:
            files_of.setdefault((m.topic, m.type_name), set()).add(i)
    seen: dict[tuple[str, str, str], list[int]] = {}
    kept: list[Recorded] = []
    tagged = [[(m.stamp_ns, i, m) for m in r.messages] for i, r in enumerate(recordings)]
    for _, i, m in heapq.merge(*tagged, key=lambda t: (t[0], t[1])):
        if len(files_of[(m.topic, m.type_name)]) == 1:
            kept.append(m)
            continue
        counts = seen.setdefault((m.topic, m.type_name, repr(m.message())), [0] * len(recordings))
        counts[i] += 1
        if counts[i] > max(c for j, c in enumerate(counts) if j != i):
            kept.append(m)
    return Recording(recordings[0].path, tuple(kept), any(r.truncated for r in recordings),
                     tuple(r.path for r in recordings))


def _resolve(path: Path) -> Path:
    """The .mcap file itself, or the single .mcap inside a rosbag2 directory."""
    if is_dir(path):
        found = sorted(path.glob("*.mcap"))
        if len(found) == 1:
            return found[0]
        what = "no .mcap file" if not found else f"{len(found)} .mcap files"
        raise ReplayError(f"{path}: a directory with {what}; give one .mcap file")
    if not is_file(path):
        raise ReplayError(f"{path}: no such file (give the .mcap file a recorder wrote)")
    return path


def _recorded(path: Path, schema: Any, channel: Any, message: Any) -> Recorded:
    if channel.message_encoding != schemas.MESSAGE_ENCODING:
        raise ReplayError(f"{path}: topic {channel.topic} is {channel.message_encoding!r}, "
                          f"not ROS 2 cdr; this is not a ROS 2 recording")
    if schema is None or not schema.name:
        raise ReplayError(f"{path}: topic {channel.topic} has no message type (schema)")
    return Recorded(channel.topic, schema.name, message.log_time, message.data,
                    channel.metadata.get("offered_qos_profiles", ""))


def _read_indexed(path: Path, stream: Any) -> list[Recorded]:
    reader = make_reader(stream)
    return [_recorded(path, schema, channel, message)
            for schema, channel, message in reader.iter_messages(log_time_order=True)]


def _salvage(path: Path) -> list[Recorded]:
    """Every complete message before the point where the file stops, in log-time order."""
    found: list[Recorded] = []
    schemas_by_id: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    for record in complete_records(path):
        if isinstance(record, Schema):
            schemas_by_id[record.id] = record
        elif isinstance(record, Channel):
            channels[record.id] = record
        elif isinstance(record, Message) and record.channel_id in channels:
            channel = channels[record.channel_id]
            found.append(_recorded(path, schemas_by_id.get(channel.schema_id), channel, record))
    return sorted(found, key=lambda m: m.stamp_ns)


@dataclass(frozen=True)
class RecordedExplanation:
    stamp_ns: int
    topic: str
    text: str
    plan_id: int | None  # None for a std_msgs/String explanation


def explanations(recording: Recording, text_topic: str = TEXT_TOPIC) -> list[RecordedExplanation]:
    """The recorded explanations in time order: every Explanation message with a text, every
    PlanChange with a text (why a re-plan changed the plan, under its new plan's id), and every
    answer of the Ask service with its question (:func:`question_answer_text`); the String
    messages on ``text_topic`` only when the recording has no typed explanation (they are the same
    words twice otherwise)."""
    typed = [m for m in recording.messages if m.type_name in (EXPLANATION_TYPE, PLAN_CHANGE_TYPE)]
    found: list[RecordedExplanation] = []
    for recorded in typed:
        msg = recorded.message()
        if msg.text:  # the planner's result for the explainer has no words yet
            plan_id = msg.plan_id if recorded.type_name == EXPLANATION_TYPE else msg.new_plan_id
            found.append(RecordedExplanation(recorded.stamp_ns, recorded.topic, msg.text, int(plan_id)))
    if not found:
        found = [RecordedExplanation(m.stamp_ns, m.topic, m.message().data, None)
                 for m in recording.messages if m.topic == text_topic and m.type_name == STRING_TYPE]
    answers = []
    for recorded in recording.messages:
        if recorded.type_name == QUESTION_ANSWER_TYPE:
            msg = recorded.message()
            answers.append(RecordedExplanation(recorded.stamp_ns, recorded.topic, question_answer_text(msg),
                                               int(msg.plan_id) or None))
    # the messages are in time order; sorted() is stable, so equal stamps keep their recorded order
    return sorted(found + answers, key=lambda e: e.stamp_ns) if answers else found


def question_answer_text(msg: Any) -> str:
    """A recorded Ask answer as replay shows it: the question on the first line, then what was said
    (or why it was refused)."""
    parts = [f"{name} {', '.join(values)}" for name, values in
             (("via", msg.via), ("avoid", msg.avoid), ("route", msg.route)) if values]
    if msg.goal:
        parts.append(f"goal {msg.goal}")
    asked = f"asked {msg.kind or '(no kind)'}" + (f": {'; '.join(parts)}" if parts else "")
    said = msg.text if msg.success else f"refused: {msg.message}"
    return f"{asked}\n{said}"


def format_stamp(stamp_ns: int, start_ns: int) -> str:
    """``2026-12-14 18:10:01.123 UTC (+1.250 s)``: wall time and offset from the recording's start."""
    wall = datetime.fromtimestamp(stamp_ns / 1e9, tz=timezone.utc).strftime("%Y-%m-%d %H:%M:%S.%f")[:-3]
    return f"{wall} UTC (+{(stamp_ns - start_ns) / 1e9:.3f} s)"


def format_explanations(recording: Recording, found: Sequence[RecordedExplanation]) -> str:
    if not found:
        return f"{recording.name}: no explanations recorded ({len(recording.messages)} messages)"
    start = recording.messages[0].stamp_ns
    blocks = []
    for item in found:
        plan = f", plan {item.plan_id}" if item.plan_id is not None else ""
        text = "\n".join("    " + line if line else "" for line in item.text.splitlines())
        blocks.append(f"[{format_stamp(item.stamp_ns, start)}] {item.topic}{plan}\n{text}")
    return "\n\n".join(blocks)


# --- republishing ------------------------------------------------------------------------------

def publish(recording: Recording, rate: float = 1.0, topics: Iterable[str] | None = None,
            linger: float = 1.0, wait_for_subscribers: float = 0.0,
            on_publish: Callable[[Recorded], None] | None = None) -> int:
    """Republish the recorded topics with their recorded QoS, spaced as recorded / ``rate``.

    Needs ``rclpy.init()`` done by the caller. Returns the number of messages published.
    ``wait_for_subscribers``: up to this many seconds for every topic to have a subscriber first.
    ``linger``: seconds to stay on the graph afterwards, so reliable subscribers get the tail.
    """
    import rclpy

    if not rate > 0:
        raise ReplayError(f"--rate {rate}: must be > 0 (1 = recorded speed, 2 = twice as fast)")
    wanted = set(topics) if topics else None
    selected = [m for m in recording.messages if wanted is None or m.topic in wanted]
    if wanted is not None and (missing := wanted - {m.topic for m in selected}):
        raise ReplayError(f"topics not in {recording.name}: {', '.join(sorted(missing))} "
                          f"(recorded: {', '.join(recording.topics)})")
    node = rclpy.create_node("explainable_nav_replay")
    try:
        publishers: dict[tuple[str, str], Any] = {}
        for m in selected:
            if (m.topic, m.type_name) not in publishers:
                cls = schemas.message_class(m.type_name)
                publishers[(m.topic, m.type_name)] = node.create_publisher(cls, m.topic, schemas.qos_from_yaml(m.qos))
        decoded = [(m, m.message()) for m in selected]  # decode first: a bad message fails before any output
        # Give subscribers' discovery a moment before the first message (0.1-0.4 s on localhost).
        _spin_for(node, 0.5)
        deadline = time.monotonic() + wait_for_subscribers
        while time.monotonic() < deadline and any(p.get_subscription_count() == 0 for p in publishers.values()):
            _spin_for(node, 0.05)
        if not decoded:
            return 0
        start_wall, start_log = time.monotonic(), decoded[0][0].stamp_ns
        for recorded, msg in decoded:
            due = start_wall + (recorded.stamp_ns - start_log) / 1e9 / rate
            _spin_for(node, due - time.monotonic())
            publishers[(recorded.topic, recorded.type_name)].publish(msg)
            if on_publish:
                on_publish(recorded)
        _spin_for(node, linger)
        return len(decoded)
    finally:
        node.destroy_node()


def _spin_for(node: Any, seconds: float) -> None:
    import rclpy

    deadline = time.monotonic() + max(0.0, seconds)
    while rclpy.ok(context=node.context):
        remaining = deadline - time.monotonic()
        if remaining <= 0:
            return
        rclpy.spin_once(node, timeout_sec=min(remaining, 0.1))
    raise KeyboardInterrupt  # the context was shut down (Ctrl-C / SIGTERM)


# --- re-planning -------------------------------------------------------------------------------

@dataclass(frozen=True)
class ReplanInputs:
    """What a re-plan gets: the whole recording (inputs and outputs, log-time order).

    The hook picks what it acts on — ``/map`` and mask grids, ``/goal_pose``, ``/initialpose``,
    parameter changes, the planner's context — via :meth:`on` / :meth:`decoded`.
    """

    recording: Recording

    def on(self, topic: str) -> list[Recorded]:
        return self.recording.on(topic)

    def decoded(self, topic: str | None = None) -> list[tuple[Recorded, Any]]:
        """``(recorded, message)`` for every message (on ``topic``, when given), in time order."""
        chosen = self.recording.messages if topic is None else self.recording.on(topic)
        return [(m, m.message()) for m in chosen]


Replan = Callable[[ReplanInputs], "list[str]"]


def load_replan_hook() -> Replan:
    """``explainable_nav.ros.replan.replan``, the planner's re-solve of recorded inputs."""
    try:
        module = importlib.import_module("explainable_nav.ros.replan")
    except ModuleNotFoundError as exc:
        if exc.name and exc.name.startswith("explainable_nav"):
            raise ReplayError("--replan is not available in this build (explainable_nav.ros.replan is missing)") from None
        raise
    return module.replan


@dataclass(frozen=True)
class Difference:
    index: int  # 0-based position among the recorded explanations
    recorded: RecordedExplanation | None  # None: the re-plan produced more explanations
    replanned: str | None  # None: the re-plan produced fewer explanations


def replan_differences(recording: Recording, replan: Replan | None = None) -> tuple[int, list[Difference]]:
    """Re-solve the recorded inputs; returns (explanations compared, differences).

    The recorded side is the explainer's output on :data:`EXPLANATION_TOPIC` (one per solved
    goal, in order) and on :data:`CHANGE_EXPLANATION_TOPIC` (why a re-plan changed the plan, right
    after its new plan's); the hook returns the texts it would have published, in the same order.
    """
    recording = without_namespace(recording)
    recorded = [e for e in explanations(recording)
                if e.topic in (EXPLANATION_TOPIC, CHANGE_EXPLANATION_TOPIC) or e.plan_id is None]
    replanned = list((replan or load_replan_hook())(ReplanInputs(recording)))
    differences = []
    for i in range(max(len(recorded), len(replanned))):
        old = recorded[i] if i < len(recorded) else None
        new = replanned[i] if i < len(replanned) else None
        if old is None or new is None or old.text.strip() != new.strip():
            differences.append(Difference(i, old, new))
    return max(len(recorded), len(replanned)), differences


#: Topics whose name tells a recording's namespace: ``/robot1/explainable_nav/explanation`` -> ``/robot1``.
_NAMESPACE_MARKS = ("/explainable_nav/explanation", "/explainable_nav/plan", "/planner/requests",
                    "/planner/parameter_changes")


def namespace_of(recording: Recording) -> str:
    """The one robot namespace of a recording ("" for none); two robots' files mixed are refused."""
    found = {t[:-len(mark)] for t in recording.topics for mark in _NAMESPACE_MARKS if t.endswith(mark)}
    if len(found) > 1:
        raise ReplayError(f"{recording.name}: recordings of {len(found)} robots ({', '.join(sorted(n or '/' for n in found))});"
                          " re-plan one robot's files at a time")
    return found.pop() if found else ""


def without_namespace(recording: Recording) -> Recording:
    """The recording as if its robot had no namespace (``/robot1/map`` -> ``/map``), so a re-plan
    reads a namespaced robot's recording as it reads one without."""
    ns = namespace_of(recording)
    if not ns:
        return recording
    strip = len(ns)
    messages = tuple(dataclasses.replace(m, topic=m.topic[strip:]) if m.topic.startswith(ns + "/") else m
                     for m in recording.messages)
    return dataclasses.replace(recording, messages=messages)


def format_differences(recording: Recording, compared: int, differences: Sequence[Difference]) -> str:
    recording = without_namespace(recording)
    if not compared:
        return (f"re-plan: compared nothing: {recording.name} holds no explanation and no planner request "
                "to re-plan (record the planner, and the explainer, with record:=true)")
    if not differences:
        return f"re-plan: all {compared} explanation(s) identical to the recording"
    start = recording.messages[0].stamp_ns if recording.messages else 0
    lines = [f"re-plan: {len(differences)} of {compared} explanation(s) differ from the recording"]
    if not recording.on(EXPLANATION_TOPIC) and not recording.on(TEXT_TOPIC):
        lines.append(f"  ({recording.name} has no explainer output on {EXPLANATION_TOPIC}: with the nodes in "
                     "separate processes, give the explainer's file too)")
    for d in differences:
        where = f"at {format_stamp(d.recorded.stamp_ns, start)}" if d.recorded else "(not in the recording)"
        lines.append(f"- explanation {d.index + 1} {where}:")
        lines.append("    recorded:  " + (d.recorded.text if d.recorded else "(none)").replace("\n", "\n               "))
        lines.append("    re-planned: " + (d.replanned if d.replanned is not None else "(none)").replace(
            "\n", "\n                "))
    return "\n".join(lines)
