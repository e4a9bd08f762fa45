"""Recordings made before the context and the preference records were typed: the context as JSON
in a std_msgs/String, preference requests and answers as JSON, absolute topic names in the
parameters. `replay` still prints them and `replay --replan` still re-plans them (here with the
map file gone, so the roadmap comes from the old JSON context itself)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from std_msgs.msg import Header, String

from explainable_nav.cli import main
from explainable_nav.navigation.domain import DomainConstants, find_config
from explainable_nav.navigation.formats import load_map
from explainable_nav.ros import messages, words
from explainable_nav.ros.recording import replay
from explainable_nav.ros.common import LATCHED
from explainable_nav.ros.context import context_of, from_msg, to_msg
from explainable_nav.ros.planning import Planning, check_settings
from explainable_nav.ros.recording.recorder import McapRecorder
from explainable_nav_msgs.msg import PlannerStatus

SECOND = 1_000_000_000
T0 = 1_765_000_000 * SECOND
PARAMETERS = {"map_file": "/gone/default_floor.yaml", "map_topic": "/map", "goal_topic": "/goal_pose",
              "initialpose_topic": "/initialpose", "frame_id": "map", "domain_file": "", "snap_tolerance": 1.5,
              "cost.travel_time": 1.0, "cost.collision": 100.0, "cost.intrusiveness": 11.0,
              "alternatives.order": "travel_time,collision,intrusiveness", "alternatives.time_limit": 30.0}


def _old_recording(path: Path) -> tuple[Path, str]:
    nav = load_map(find_config("maps/default_floor.yaml"))
    settings = check_settings({q: PARAMETERS[f"cost.{q}"] for q in ("travel_time", "collision", "intrusiveness")},
                              PARAMETERS["alternatives.order"], PARAMETERS["alternatives.time_limit"])
    solved = Planning(DomainConstants.load(None), settings).solve(nav, "lobby", "lab", plan_id=1)
    context_json = json.dumps(context_of(solved).to_json())  # the JSON form old recordings hold
    explanation = messages.solved_msg(solved, header=Header(frame_id="map"))
    explanation.style = "paper"
    explanation.text = words.explanation_text(explanation, context_of(solved), "paper")
    lab = nav.location("lab")
    request = {"plan_id": 1, "goal": [lab.x, lab.y], "start": "lobby", "patrol": [], "reason": "goal"}
    with McapRecorder(path) as rec:
        rec.record("/planner/parameter_changes", String(data=json.dumps({"initial": True, "parameters": PARAMETERS})),
                   10, stamp_ns=T0)
        rec.record("/planner/requests", String(data=json.dumps(request)), 10, stamp_ns=T0 + 1)
        rec.record("/explainable_nav/context", String(data=context_json), LATCHED, stamp_ns=T0 + 2)
        rec.record("/explainable_nav/plan", messages.solved_msg(solved), LATCHED, stamp_ns=T0 + 3)
        rec.record("/explainable_nav/status", PlannerStatus(state=PlannerStatus.DONE, plan_id=1), LATCHED,
                   stamp_ns=T0 + 4)
        rec.record(replay.EXPLANATION_TOPIC, explanation, LATCHED, stamp_ns=T0 + SECOND)
        rec.record("/explainable_nav/preference_requests",
                   String(data=json.dumps({"qa_names": ["travel_time"], "weights": [1.0], "profile_file": ""})), 10,
                   stamp_ns=T0 + 2 * SECOND)
    return rec.path, explanation.text


def test_an_old_json_recording_is_printed_and_replanned_identically(tmp_path, capsys):
    log, text = _old_recording(tmp_path / "old.mcap")
    assert main(["replay", str(log)]) == 0
    out, _ = capsys.readouterr()
    assert text.splitlines()[0] in out
    assert main(["replay", str(log), "--replan", "--quiet"]) == 0
    out, _ = capsys.readouterr()
    assert out.strip() == "re-plan: all 1 explanation(s) identical to the recording"


def test_the_typed_context_carries_what_the_old_json_did(tmp_path):
    log, _ = _old_recording(tmp_path / "old.mcap")
    [(_, old)] = replay.ReplanInputs(replay.read_recording(log)).decoded("/explainable_nav/context")
    context = from_msg(old)  # the old String
    assert from_msg(to_msg(context)) == context  # ... and the typed message hold the same
    assert context.to_json() == json.loads(old.data)  # one JSON form: the old recordings' own
    assert len(context.locations) == len(load_map(find_config("maps/default_floor.yaml")).locations)


def test_a_typed_context_recorded_before_its_regions_field_still_decodes():
    # The CDR of a Context as recorded before location_regions, written by an independent encoder
    # (rosbags, from the message definitions of then: the Context without its last field).
    from rosbags.typesys import Stores, get_typestore, get_types_from_msg

    msg_dir = Path(__file__).resolve().parents[1] / "msg_defs" / "msg"
    then = "\n".join(line for line in (msg_dir / "Context.msg").read_text().splitlines()
                     if not line.startswith("string[] location_regions"))
    store = get_typestore(Stores.ROS2_JAZZY)
    types = get_types_from_msg(then, "explainable_nav_msgs/msg/Context")
    for name in ("QADefinition", "Location", "Corridor"):
        types.update(get_types_from_msg((msg_dir / f"{name}.msg").read_text(), f"explainable_nav_msgs/msg/{name}"))
    store.register(types)
    T = {n: store.types[f"explainable_nav_msgs/msg/{n}"] for n in ("Context", "QADefinition", "Location", "Corridor")}
    header = store.types["std_msgs/msg/Header"](stamp=store.types["builtin_interfaces/msg/Time"](sec=1, nanosec=2),
                                                  frame_id="map")
    qa = T["QADefinition"](name="travel_time", kind="standard", unit="second", unit_plural="seconds",
                           noun="travel time", event="", level_names=[], level_penalties=np.zeros(0), scale=1.0,
                           has_improvement=True, improvement_relative=0.01, improvement_absolute=0.0)
    old = T["Context"](header=header, plan_id=7, fastest=0.7, lattice=True, per="", tolerance=1e-6, time_limit=30.0,
                       qas=[qa], locations=[T["Location"](id="(0, 0)", x=0.0, y=0.0, area="public"),
                                            T["Location"](id="(1, 0)", x=1.0, y=0.0, area="private")],
                       corridors=[T["Corridor"](a="(0, 0)", b="(1, 0)", length=1.0, density="dense")])
    data = bytes(store.serialize_cdr(old, "explainable_nav_msgs/msg/Context"))
    from rclpy.serialization import deserialize_message

    from explainable_nav_msgs.msg import Context

    with pytest.raises(Exception):  # the type of now cannot read it as it is: the field is missing
        deserialize_message(data, Context)
    got = from_msg(replay.Recorded("/explainable_nav/context", "explainable_nav_msgs/msg/Context", T0, data,
                                   "").message())
    assert (got.plan_id, got.lattice, got.fastest, got.frame_id, got.regions) == (7, True, 0.7, "map", {})
    assert [(loc.id, loc.area.value) for loc in got.locations] == [("(0, 0)", "public"), ("(1, 0)", "private")]
    assert [q.name for q in got.qas] == ["travel_time"] and got.improvement == {"travel_time": (0.01, 0.0)}
    assert [(c.a, c.b, c.density.value) for c in got.corridors] == [("(0, 0)", "(1, 0)", "dense")]
