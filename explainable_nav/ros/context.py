"""The problem context on the wire: ``explainable_nav_msgs/Context`` <-> the context data.

The planner builds the context as plain data (:func:`~explainable_nav.ros.convert.context_json`
gives it as JSON, the form replay compares); the topic carries it typed, so any ROS tool and
``rosbags`` read it from the MCAP's embedded schema. Recordings made before the type existed
hold the same data as JSON in a ``std_msgs/String``: :func:`context_data` reads both.

>>> import json
>>> data = {"plan_id": 3, "frame_id": "map", "fastest": 0.7, "lattice": False, "per": None,
...         "qas": [{"name": "travel_time", "kind": "standard", "weight": 1.0, "unit": "second",
...                  "levels": [], "noun": "travel time", "event": None, "unit_plural": "seconds",
...                  "scale": 1.0}],
...         "tolerance": 1e-6, "time_limit": 30.0, "improvement": {"travel_time": [0.01, 0.0]},
...         "locations": [{"id": "a", "x": 0.0, "y": 1.0, "area": "public"}],
...         "corridors": [{"a": "a", "b": "b", "length": 7.0, "density": "dense"}]}
>>> context_data(context_msg(data)) == data
True
"""

from __future__ import annotations

import json
import math
from typing import Any, Mapping

from std_msgs.msg import Header

from explainable_nav_msgs import msg as xmsg


def _text(value: Any) -> str:
    return "" if value is None else str(value)


def _optional(value: str) -> str | None:
    return value or None


def _number(value: Any) -> float:
    return math.nan if value is None else float(value)


def _maybe(value: float) -> float | None:
    return None if math.isnan(value) else float(value)


def context_msg(data: Mapping[str, Any], header: Header | None = None) -> "xmsg.Context":
    """The typed context of the data :func:`~explainable_nav.ros.convert.context_json` writes."""
    improvement = data.get("improvement", {})
    qas = []
    for q in data.get("qas", ()):
        rule = improvement.get(q["name"])
        qas.append(xmsg.QADefinition(
            name=q["name"], kind=str(q["kind"]), unit=_text(q.get("unit")), unit_plural=_text(q.get("unit_plural")),
            noun=_text(q.get("noun")), event=_text(q.get("event")),
            level_names=[str(n) for n, _ in q.get("levels", ())],
            level_penalties=[float(p) for _, p in q.get("levels", ())], scale=float(q.get("scale", 1.0)),
            has_improvement=rule is not None, improvement_relative=float(rule[0]) if rule else 0.0,
            improvement_absolute=float(rule[1]) if rule else 0.0))
    msg = xmsg.Context(
        header=header or Header(), plan_id=int(data["plan_id"]), fastest=_number(data.get("fastest")),
        lattice=bool(data.get("lattice")), per=_text(data.get("per")), tolerance=float(data.get("tolerance", 1e-6)),
        time_limit=_number(data.get("time_limit")), qas=qas,
        locations=[xmsg.Location(id=str(d["id"]), x=float(d["x"]), y=float(d["y"]), area=str(d["area"]))
                   for d in data.get("locations", ())],
        corridors=[xmsg.Corridor(a=str(d["a"]), b=str(d["b"]), length=float(d["length"]), density=str(d["density"]))
                   for d in data.get("corridors", ())])
    msg.header.frame_id = str(data.get("frame_id", msg.header.frame_id or "map"))
    return msg


def context_data(msg: Any) -> dict[str, Any]:
    """The context data of a typed ``Context`` or of an old recording's ``std_msgs/String`` JSON."""
    if isinstance(getattr(msg, "data", None), str):  # std_msgs/String: a recording from before the type
        return json.loads(msg.data)
    return {
        "plan_id": int(msg.plan_id), "frame_id": msg.header.frame_id, "fastest": _maybe(msg.fastest),
        "lattice": bool(msg.lattice), "per": _optional(msg.per),
        "qas": [{"name": q.name, "kind": q.kind, "weight": 1.0, "unit": _optional(q.unit),
                 "levels": [[n, float(p)] for n, p in zip(q.level_names, q.level_penalties)],
                 "noun": _optional(q.noun), "event": _optional(q.event), "unit_plural": _optional(q.unit_plural),
                 "scale": float(q.scale)} for q in msg.qas],
        "tolerance": float(msg.tolerance), "time_limit": _maybe(msg.time_limit),
        "improvement": {q.name: [float(q.improvement_relative), float(q.improvement_absolute)]
                        for q in msg.qas if q.has_improvement},
        "locations": [{"id": d.id, "x": float(d.x), "y": float(d.y), "area": d.area} for d in msg.locations],
        "corridors": [{"a": d.a, "b": d.b, "length": float(d.length), "density": d.density} for d in msg.corridors],
    }
