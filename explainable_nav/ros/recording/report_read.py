"""Recordings -> the run report's data (:mod:`explainable_nav.report.data`), one run per robot.

The files are read as ``replay`` reads them (:func:`~explainable_nav.ros.recording.replay.read_recording`:
a cut-off file gives the messages written before the cut). Files of one robot (the planner's and
the explainer's) are merged; each namespace is a robot: ``/robot1/explainable_nav/plan`` is robot
``/robot1``'s. Two files that both hold a planner's requests under the same namespace are two
runs (two robots recorded without a namespace, or two shifts) and get a section each.

Only the topics the page shows are decoded; maps come from the planner's context (its roadmap),
not from the grids.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Sequence

from explainable_nav.report.data import (ANSWER, END, ERROR, GOAL, PLAN, PREFERENCE, QUESTION, REPLAN, STATUS,
                                          ChangeView, Event, MapData, PlanView, RouteView, Run, Segment, Summary)
from explainable_nav.ros import names
from explainable_nav.ros.context import from_msg
from explainable_nav.ros.recording.replay import Recorded, Recording, ReplayError, format_stamp, merge, read_recording

#: Our topics, relative to a robot's namespace: what makes a recording one of ours.
EXPLANATION = names.EXPLANATION
PLAN_TOPIC = names.PLAN
CHANGE = names.CHANGE_EXPLANATION
PLAN_CHANGE = names.PLAN_CHANGE
CONTEXT = names.CONTEXT
STATUS_TOPIC = names.STATUS
ANSWERS = names.ANSWERS
PREFERENCE_REQUESTS, PREFERENCE_ANSWERS = names.PREFERENCE_REQUESTS, names.PREFERENCE_ANSWERS
PREFER_REQUESTS, PREFER_ANSWERS = names.PREFER_REQUESTS, names.PREFER_ANSWERS
PARAMETERS = f"{names.PLANNER_NODE}/{names.PARAMETERS[2:]}"
REQUESTS = f"{names.PLANNER_NODE}/{names.REQUESTS[2:]}"
OURS = (EXPLANATION, PLAN_TOPIC, CHANGE, PLAN_CHANGE, CONTEXT, STATUS_TOPIC, ANSWERS, PREFERENCE_REQUESTS,
        PREFERENCE_ANSWERS, PREFER_REQUESTS, PREFER_ANSWERS, PARAMETERS, REQUESTS)
ERROR_STATE, SOLVING_STATE = 3, 1


def split_topic(topic: str) -> tuple[str, str] | None:
    """``(namespace, relative name)`` of one of our topics, None for any other topic.

    >>> split_topic("/robot1/explainable_nav/plan"), split_topic("/explainable_nav/plan"), split_topic("/map")
    (('/robot1', 'explainable_nav/plan'), ('/', 'explainable_nav/plan'), None)
    """
    for rel in OURS:
        if topic == "/" + rel:
            return "/", rel
        if topic.endswith("/" + rel):
            return topic[: -len(rel) - 1], rel
    return None


def read_runs(paths: Sequence[str | Path]) -> list[Run]:
    """One :class:`Run` per robot in the files; a file that is not one of ours raises :class:`ReplayError`."""
    if not paths:
        raise ReplayError("no recording given; give one or more .mcap files")
    recordings = [read_recording(p) for p in paths]
    spaces = []
    for r in recordings:
        found = {split_topic(t) for t in r.topics} - {None}
        if not found:
            shown = ", ".join(list(r.topics)[:4]) or "none"
            raise ReplayError(f"{r.path}: not an explainable_nav recording (none of its topics is the planner's "
                              f"or the explainer's; it has: {shown}); give a file the nodes recorded")
        spaces.append(found)
    runs = []
    for group in _groups(spaces):
        recording = merge([recordings[i] for i in group])
        for ns in sorted({ns for i in group for ns, _ in spaces[i]}):
            runs.append(_run(recording, ns, [recordings[i] for i in group]))
    clash = {r.name for r in runs if sum(o.name == r.name for o in runs) > 1}
    for r in runs:
        if r.name in clash:
            r.name = f"{r.name} ({', '.join(Path(f).name for f in r.files)})"
    return runs


def _groups(spaces: list[set[tuple[str, str]]]) -> list[list[int]]:
    """Files joined when they share a namespace, unless both hold that namespace's planner requests."""
    groups: list[list[int]] = []
    for i, mine in enumerate(spaces):
        ns_mine = {ns for ns, _ in mine}
        planner_mine = {ns for ns, rel in mine if rel == REQUESTS}
        for g in groups:
            theirs = set().union(*(spaces[j] for j in g))
            shared = ns_mine & {ns for ns, _ in theirs}
            planners = planner_mine & {ns for ns, rel in theirs if rel == REQUESTS}
            if shared and not planners:
                g.append(i)
                break
        else:
            groups.append([i])
    return groups


@dataclass
class _Context:
    stamp_ns: int
    plan_id: int
    data: dict[str, Any]
    map: MapData


def _map_of(data: dict[str, Any]) -> MapData:
    return MapData(tuple((str(d["id"]), float(d["x"]), float(d["y"]), str(d["area"])) for d in data["locations"]),
                   tuple((str(d["a"]), str(d["b"]), float(d["length"]), str(d["density"]))
                         for d in data["corridors"]),
                   bool(data.get("lattice")))


class _Reader:
    """One robot's messages, in time order, into the page's data."""

    def __init__(self, ns: str, messages: list[Recorded]) -> None:
        self.ns = ns
        self.messages = messages
        self.contexts: list[_Context] = []
        self.events: list[Event] = []
        self.plans: list[PlanView] = []
        self.changes: list[ChangeView] = []
        self.plan_recs: list[Recorded] = []  # planner -> explainer plans (no words)
        self.change_msgs: list[tuple[Recorded, Any]] = []
        self.explained: dict[int, Any] = {}  # plan id -> the Explanation message (words or not)
        self.plan_maps: dict[int, str | None] = {}
        self.goals = 0
        self.replans: set[int] = set()  # plan ids solved for a re-plan of the same mission
        self.corrections = 0
        self.errors = 0
        self.last_status: Any = None
        self.maps: dict[str, MapData] = {}  # by key: each distinct map once

    def read(self) -> None:
        for rec in self.messages:
            rel = split_topic(rec.topic)
            if rel is None:
                continue
            if rel[1] == PLAN_TOPIC:
                self._on_explainable_nav_plan(rec)
                continue
            handler = getattr(self, "_on_" + rel[1].replace("/", "_"), None)
            if handler is None:
                continue
            try:
                handler(rec, rec.message())
            except (ReplayError, ValueError, KeyError, TypeError, AttributeError) as exc:
                # A damaged message costs its own line, not the report (JSON errors are ValueErrors).
                reason = str(exc).split(": ", 1)[-1] if isinstance(exc, ReplayError) else f"{type(exc).__name__}: {exc}"
                self.events.append(Event(rec.stamp_ns, ERROR, f"a {rec.type_name} on {rec.topic} cannot be read "
                                         f"({reason}); skipped"))
        # The planner's plans the explainer did not record (its file not given): shown without words.
        if len(self.plan_recs) > len(self.explained):
            for rec in self.plan_recs:
                msg = rec.message()
                if int(msg.plan_id) not in self.explained:
                    self._plan(rec, msg, answer=False)
        told = {(c.previous_plan_id, c.new_plan_id) for c in self.changes}
        for rec, msg in self.change_msgs:
            if (msg.previous_plan_id, msg.new_plan_id) not in told and not msg.same_plan:
                self._change(rec, msg)
        self.plans.sort(key=lambda p: p.stamp_ns)
        self.changes.sort(key=lambda c: c.stamp_ns)
        # A link only to a section the page has (a refused goal has no plan to show).
        shown = {p.anchor for p in self.plans} | {c.anchor for c in self.changes}
        self.events = sorted((e if not e.anchor or e.anchor in shown else Event(e.stamp_ns, e.kind, e.text)
                              for e in self.events), key=lambda e: e.stamp_ns)

    # --- contexts and plans ------------------------------------------------------------------
    def _on_explainable_nav_context(self, rec: Recorded, msg: Any) -> None:
        data = from_msg(msg).to_json()
        self.contexts.append(_Context(rec.stamp_ns, int(data.get("plan_id", 0)), data, _map_of(data)))

    def context_for(self, plan_id: int) -> _Context | None:
        """The context in force for a plan: the latest one for this plan or an earlier one."""
        chosen = [c for c in self.contexts if c.plan_id <= plan_id]
        return (chosen or self.contexts or [None])[-1]

    def _on_explainable_nav_plan(self, rec: Recorded) -> None:
        self.plan_recs.append(rec)  # decoded only if the explainer's words for it are missing

    def _on_explainable_nav_explanation(self, rec: Recorded, msg: Any) -> None:
        if msg.text:
            self._plan(rec, msg, answer=False)

    def _on_explainable_nav_answers(self, rec: Recorded, msg: Any) -> None:
        self._plan(rec, msg, answer=True)

    def _plan(self, rec: Recorded, msg: Any, answer: bool) -> None:
        plan_id = int(msg.plan_id)
        ctx = self.context_for(plan_id)
        m = ctx.map if ctx else None
        qas = {q["name"]: q for q in (ctx.data.get("qas", ()) if ctx else ())}
        fastest = ctx.data.get("fastest") if ctx else None
        routes = [RouteView(f"answer for plan {plan_id}" if answer else f"plan {plan_id}", _route_text(msg.solution, fastest, m),
                            _segments(msg.solution, m, fastest))]
        for i, alt in enumerate(msg.alternatives, 1):
            noun = (qas.get(alt.improves) or {}).get("noun") or alt.improves
            routes.append(RouteView(f"alternative {i}: better {noun}", _route_text(alt.plan, fastest, m),
                                    _segments(alt.plan, m, fastest), bool(alt.proven_optimal), float(alt.gap)))
        plans = [msg.solution] + [a.plan for a in msg.alternatives]
        names_ = tuple(v.name for v in msg.solution.qa)
        rows = tuple(tuple(_value(_qa_of(p, n), qas.get(n)) for p in plans) for n in names_)
        labels = tuple(_qa_label(n, qas.get(n)) for n in names_)
        notes = [f"already the best possible: {', '.join(msg.already_best)}"] if msg.already_best else []
        notes += [f"{s.qa} not explored: {s.detail or s.reason}" for s in msg.skipped
                  if not (s.reason == "already_best" and s.qa in msg.already_best)]
        view = PlanView(plan_id, rec.stamp_ns, msg.start, msg.goal, msg.criterion or "total",
                        m.key if m else None, msg.text, tuple(routes), labels, rows,
                        _distance(msg.solution, m), _ends(msg, m), tuple(notes), answer)
        if m is not None:
            self.maps[m.key] = m
        self.plans.append(view)
        if answer:
            self.events.append(Event(rec.stamp_ns, ANSWER, f"explain service answered for plan {plan_id}: "
                                     f"{_first_line(msg.text)}", view.anchor))
        else:
            self.explained[plan_id] = msg
            self.plan_maps[plan_id] = view.map_key
            words = _first_line(msg.text) if msg.text else "(no words recorded: give the explainer's file too)"
            self.events.append(Event(rec.stamp_ns, PLAN, f"plan {plan_id} {msg.start} → {msg.goal or 'patrol'}: "
                                     f"{words}", view.anchor))

    # --- changes -----------------------------------------------------------------------------
    def _on_explainable_nav_change_explanation(self, rec: Recorded, msg: Any) -> None:
        if msg.text and not msg.same_plan:
            self._change(rec, msg)

    def _on_explainable_nav_plan_change(self, rec: Recorded, msg: Any) -> None:
        self.change_msgs.append((rec, msg))

    def _change(self, rec: Recorded, msg: Any) -> None:
        old_ctx, new_ctx = self.context_for(int(msg.previous_plan_id)), self.context_for(int(msg.new_plan_id))
        for ctx in (old_ctx, new_ctx):
            if ctx is not None:
                self.maps[ctx.map.key] = ctx.map
        view = ChangeView(rec.stamp_ns, int(msg.previous_plan_id), int(msg.new_plan_id), msg.reason,
                          msg.text, msg.old_route, msg.new_route, old_ctx.map.key if old_ctx else None,
                          new_ctx.map.key if new_ctx else None, _polyline(msg.old_route_points),
                          _polyline(msg.new_route_points), _pairs(msg.changed_segments))
        self.changes.append(view)
        words = _first_line(msg.text) if msg.text else "(no words recorded: give the explainer's file too)"
        self.events.append(Event(rec.stamp_ns, REPLAN, f"plan {msg.previous_plan_id} → {msg.new_plan_id} "
                                 f"({msg.reason}): {words}", view.anchor))

    # --- the planner's requests, parameters and status ---------------------------------------
    def _on_planner_requests(self, rec: Recorded, msg: Any) -> None:
        r = json.loads(msg.data)
        plan_id = int(r["plan_id"])
        if r.get("replan"):
            self.replans.add(plan_id)
            self.events.append(Event(rec.stamp_ns, REPLAN, f"re-plan ({r['replan']}) as plan {plan_id}"))
            return
        self.goals += 1
        if r.get("patrol"):
            what = "patrol " + " → ".join(r["patrol"])
        elif r.get("goal"):
            what = f"goal at ({r['goal'][0]:.2f}, {r['goal'][1]:.2f})"
        else:
            what = "goal"
        start = f" from {r['start']}" if isinstance(r.get("start"), str) and r.get("start") else ""
        self.events.append(Event(rec.stamp_ns, GOAL, f"{what}{start}: plan {plan_id}", f"plan-{plan_id}"))

    def _on_planner_parameter_changes(self, rec: Recorded, msg: Any) -> None:
        data = json.loads(msg.data)
        if data.get("initial"):
            return
        changes = data.get("parameters", {})
        prices = {k: v for k, v in changes.items() if k.startswith("cost.")}
        if prices:
            said = ", ".join(f"{k[5:]} {v:g}" for k, v in sorted(prices.items()))
            self.events.append(Event(rec.stamp_ns, PREFERENCE, f"priorities changed: cost per unit of {said}"))
        others = {k: v for k, v in changes.items() if not k.startswith("cost.")}
        if others:
            said = ", ".join(f"{k} = {v}" for k, v in sorted(others.items()))
            self.events.append(Event(rec.stamp_ns, STATUS, f"parameters changed: {said}"))

    def _on_explainable_nav_status(self, rec: Recorded, msg: Any) -> None:
        self.last_status = (rec, msg)
        if msg.state == ERROR_STATE:
            self.errors += 1
            self.events.append(Event(rec.stamp_ns, ERROR, f"plan {msg.plan_id}: {msg.message}"))

    # --- questions and answers ---------------------------------------------------------------
    def _on_explainable_nav_preference_requests(self, rec: Recorded, msg: Any) -> None:
        if isinstance(getattr(msg, "data", None), str):  # an old recording: the request as JSON
            d = json.loads(msg.data)
            weights = ", ".join(f"{n} {w:g}" for n, w in zip(d.get("qa_names", ()), d.get("weights", ())))
        else:
            weights = ", ".join(f"{n} {w:g}" for n, w in zip(msg.qa_names, msg.weights)) or msg.profile_file
        self.events.append(Event(rec.stamp_ns, QUESTION, f"is the plan right for these priorities? ({weights})"))

    def _on_explainable_nav_preference_answers(self, rec: Recorded, msg: Any) -> None:
        if isinstance(getattr(msg, "data", None), str):
            d = json.loads(msg.data)
            ok, message, aligned, gain = d.get("success", True), d.get("message", ""), d.get("aligned"), d.get("gain", 0)
        else:
            ok, message, aligned, gain = msg.success, msg.message, msg.aligned, msg.gain
        if not ok:
            self.errors += 1
            self.events.append(Event(rec.stamp_ns, ERROR, f"preference check refused: {message}"))
            return
        said = "yes, the plan is also the best for them" if aligned else \
            f"no: another plan would save {float(gain):.4g} in their cost"
        self.events.append(Event(rec.stamp_ns, ANSWER, f"preference check: {said}"))

    def _on_explainable_nav_prefer_requests(self, rec: Recorded, msg: Any) -> None:
        what = f"alternative {msg.alternative}" if msg.alternative else "the route " + " → ".join(msg.route)
        apply = " and apply it" if msg.apply else ""
        self.events.append(Event(rec.stamp_ns, QUESTION, f"prefer {what} of plan {msg.plan_id}{apply}",
                                 f"plan-{msg.plan_id}"))

    def _on_explainable_nav_prefer_answers(self, rec: Recorded, msg: Any) -> None:
        if not msg.success:
            self.errors += 1
            self.events.append(Event(rec.stamp_ns, ERROR, f"prefer refused: {msg.message}"))
            return
        if msg.applied and msg.status == "changed":
            self.corrections += 1
            kind = PREFERENCE
        else:
            kind = ANSWER
        self.events.append(Event(rec.stamp_ns, kind, f"prefer ({msg.status}): {_first_line(msg.text or msg.message)}"))

    # --- the figures of the summary ----------------------------------------------------------
    def summary(self) -> Summary:
        explained = [p for p in self.plans if not p.answer]
        replaced = {c.previous_plan_id for c in self.changes} | {m.previous_plan_id for _, m in self.change_msgs}
        # A re-plan request replaces the plan announced before it, changed or not.
        for before, after in zip(explained, explained[1:]):
            if after.plan_id in self.replans:
                replaced.add(before.plan_id)
        distance = sum(p.distance or 0.0 for p in explained if p.plan_id not in replaced)
        goals = self.goals or sum(p.plan_id not in self.replans for p in explained)
        return Summary(goals=goals, distance=distance,
                       explanations=sum(bool(p.text) for p in self.plans) + sum(bool(c.text) for c in self.changes),
                       changes=len(self.changes), corrections=self.corrections,
                       unproven=sum(p.unproven for p in self.plans), errors=self.errors)


def _run(recording: Recording, ns: str, files: Sequence[Recording]) -> Run:
    mine = [m for m in recording.messages if (split_topic(m.topic) or ("", ""))[0] == ns
            or (split_topic(m.topic) is None and _namespace_of(m.topic) == ns)]
    reader = _Reader(ns, mine)
    reader.read()
    start = mine[0].stamp_ns if mine else 0
    end = mine[-1].stamp_ns if mine else 0
    truncated = any(f.truncated for f in files)
    ending = _ending(files, reader, start, end)
    reader.events.append(Event(end, END, ending))
    run = Run(ns, tuple(str(f.path) for f in files), start, end, len(mine), truncated, ending,
              reader.events, reader.plans, reader.changes, reader.maps)
    run.summary = reader.summary()
    return run


def _namespace_of(topic: str) -> str:
    """An input topic's namespace (``/robot1/map`` -> ``/robot1``): its path without the last name."""
    head = topic.rsplit("/", 1)[0]
    return head or "/"


def _ending(files: Sequence[Recording], reader: _Reader, start: int, end: int) -> str:
    words = f"the recording ends at {format_stamp(end, start)}"
    cut = [f for f in files if f.truncated]
    if cut:
        words += (f"; {', '.join(str(f.path) for f in cut)} was cut off (no summary: the recorder was killed?), "
                  f"this report shows the messages written before the cut")
    if reader.last_status is not None:
        _, status = reader.last_status
        if status.state == SOLVING_STATE:
            words += f"; it stops while plan {status.plan_id} was being solved (its result is not in it)"
    return words


# --- helpers ---------------------------------------------------------------------------------

def _first_line(text: str, limit: int = 160) -> str:
    line = text.strip().split("\n", 1)[0]
    return line if len(line) <= limit else line[: limit - 1] + "…"


def _moves(plan: Any) -> list[Any]:
    return [s for s in plan.policy if s.action_type == "moveTo" and s.target]


def _route_text(plan: Any, fastest: float | None, m: MapData | None) -> str:
    """The route as the words tell it (``=>`` at full speed; a lattice's straight runs as one leg)."""
    from explainable_nav.ros.words import describe_route

    positions = {i: (x, y) for i, x, y, _ in m.locations} if m is not None and m.lattice else None
    text = describe_route(plan, fastest if fastest is not None and math.isfinite(fastest) else None, positions)
    return text if len(text) <= 400 else text[:399] + "…"


def _segments(plan: Any, m: MapData | None, fastest: float | None) -> tuple[Segment, ...]:
    moves = _moves(plan)
    top = fastest if fastest is not None and math.isfinite(fastest) else max((s.speed for s in moves), default=0.0)
    out = []
    for s in moves:
        a = (m.position(s.location) if m else None) or (s.position.x, s.position.y)
        b = m.position(s.target) if m else None
        if b is None:
            continue  # a target the map does not have: nothing to draw it to
        out.append(Segment(a[0], a[1], b[0], b[1], s.speed >= top - 1e-9))
    return tuple(out)


def _distance(plan: Any, m: MapData | None) -> float | None:
    if m is None:
        return None
    total = 0.0
    for s in _moves(plan):
        length = m.length(s.location, s.target)
        if length is None:
            return None
        total += length
    return total


def _ends(msg: Any, m: MapData | None) -> tuple[tuple[str, float, float], ...]:
    if m is None:
        return ()
    marks = []
    for label, loc in (("Start", msg.start), ("Goal", msg.goal)):
        where = m.position(loc) if loc else None
        if where is not None:
            marks.append((label, where[0], where[1]))
    return tuple(marks)


def _qa_of(plan: Any, name: str) -> Any:
    return next((v for v in plan.qa if v.name == name), None)


def _qa_label(name: str, q: dict[str, Any] | None) -> str:
    if not q:
        return name
    noun = q.get("noun") or name
    if q.get("kind") == "count":
        return f"{q.get('event') or noun}s (expected)" if q.get("event") else noun
    unit = q.get("unit_plural") or (f"{q['unit']}s" if q.get("unit") else None)
    return f"{noun} ({unit})" if unit else noun


def _value(v: Any, q: dict[str, Any] | None) -> str:
    if v is None:
        return "–"
    text = f"{float(v.value):.4g}"
    if v.event_levels:
        levels = ", ".join(f"{n} {float(x):.3g}" for n, x in zip(v.event_levels, v.event_values))
        text += f" ({levels})"
    return text


def _polyline(points: Iterable[Any]) -> tuple[Segment, ...]:
    pts = [(p.x, p.y) for p in points]
    return tuple(Segment(a[0], a[1], b[0], b[1]) for a, b in zip(pts, pts[1:]))


def _pairs(points: Sequence[Any]) -> tuple[Segment, ...]:
    pts = list(points)
    return tuple(Segment(pts[i].x, pts[i].y, pts[i + 1].x, pts[i + 1].y) for i in range(0, len(pts) - 1, 2))
