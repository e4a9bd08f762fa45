"""A recording of a run made by the nodes' own code, without DDS: for the report's tests, its
benchmark and its documentation.

Each goal is solved by :class:`~explainable_nav.ros.planning.Planning` (as the planner node does),
put in messages by :mod:`~explainable_nav.ros.messages` and worded as the explainer words it; a
re-plan after a corridor's obstacles change goes through
:func:`~explainable_nav.ros.planning.plan_change_of` and
:func:`~explainable_nav.ros.plan_change.change_text`; a Prefer question is answered by
:func:`explainable_nav.ros.prefer.answer`, the planner's half of that service. Messages are written
on the topics and with the QoS the nodes use, under ``namespace``. Identical missions are solved
once (``cache``): a one-hour run repeats its goals.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

from std_msgs.msg import Header, String

from explainable_nav.navigation.change import ReplanReason
from explainable_nav.navigation.map import Density, NavMap
from explainable_nav.navigation.problem_context import ProblemContext
from explainable_nav.ros import names
from explainable_nav.ros.common import LATCHED
from explainable_nav.ros.context import context_of, to_msg
from explainable_nav.ros.messages import solved_msg
from explainable_nav.ros.words import explanation_text
from explainable_nav.ros.plan_change import change_text, plan_change_msg
from explainable_nav.ros.planning import Planning, Solved, plan_change_of, user_profile
from explainable_nav.ros.recording.recorder import McapRecorder
from explainable_nav_msgs.msg import PlannerStatus, PreferAnswer, PreferenceAnswer, PreferenceQuery, PreferQuery
from explainable_nav_msgs.srv import Prefer

SECOND = 1_000_000_000
T0 = 1_765_000_000 * SECOND  # 2025-12-06 05:46:40 UTC
#: A user who weighs collisions heavily (scaling constants per QA, as CheckPreference takes them).
SAFETY_FIRST = {"travel_time": 1.0, "collision": 500.0, "intrusiveness": 1.0}


@dataclass
class SampleRun:
    """What :func:`write_sample_run` wrote, for a test to check the report against."""

    path: Path
    solved: list[Solved] = field(default_factory=list)  # every plan announced, in order
    texts: list[str] = field(default_factory=list)  # the explanations, in order
    change_texts: list[str] = field(default_factory=list)
    replaced: set[int] = field(default_factory=set)  # plan ids a re-plan replaced
    errors: int = 0
    corrections: int = 0
    answers: list[str] = field(default_factory=list)  # the Explain service's answers' words
    aligned: list[bool] = field(default_factory=list)  # each CheckPreference answer


def write_sample_run(path: str | Path, nav: NavMap, start: str, goals: Sequence[str | tuple[str, ...]], *,
                     namespace: str = "/", seconds_per_goal: float = 10.0, replan_at: Sequence[int] = (),
                     prefer_at: Sequence[int] = (), error_at: Sequence[int] = (), explain_at: Sequence[int] = (),
                     check_at: Sequence[int] = (), lattice: bool = False,
                     planning: Planning | None = None, recorder: McapRecorder | None = None,
                     stamp0: int = T0) -> SampleRun:
    """Drive through ``goals`` from ``start``, one every ``seconds_per_goal``, recording as the nodes do.

    ``replan_at``: goal indices after whose plan the densest-free corridor on the route turns dense
    and the planner re-plans (a PlanChange and its words); ``prefer_at``: a user asks to prefer the
    plan's first alternative, applied; ``error_at``: the goal is refused (an ERROR status);
    ``explain_at``: the Explain service is asked about the plan (its answer recorded);
    ``check_at``: CheckPreference is asked with a safety-first user's weights. A goal written as
    a tuple of location ids is a patrol of them (long-run average cost per round).
    """
    planning = planning or Planning()
    out = SampleRun(Path(path))
    rec = recorder or McapRecorder(path, handle_signals=False)
    ns = "/" + namespace.strip("/")

    def topic(name: str) -> str:
        return names.absolute(name, ns)

    cache: dict[tuple[int, str, str], Solved] = {}
    plan_id = 0
    here = start
    last_context: ProblemContext | None = None
    t = stamp0

    def record(name: str, msg: object, qos: object, at: int) -> None:
        rec.record(topic(name), msg, qos, stamp_ns=at)

    def announce(solved: Solved, at: int) -> None:
        nonlocal last_context
        context = context_of(solved, lattice=lattice)
        # As the planner does: the context again only when the map or the settings changed
        if not context.same_as(last_context):
            last_context = context
            record(names.CONTEXT, to_msg(context, Header(frame_id="map")), LATCHED, at + 2)
        plan = solved_msg(solved, header=Header(frame_id="map"))
        record(names.PLAN, plan, LATCHED, at + 3)
        record(names.STATUS, PlannerStatus(state=PlannerStatus.DONE, plan_id=solved.plan_id, progress=1.0,
                                           message=f"plan {solved.plan_id} done"), LATCHED, at + 4)
        plan.style = "paper"
        plan.text = explanation_text(plan, context, "paper")
        record(names.EXPLANATION, plan, LATCHED, at + SECOND // 5)
        record(names.TEXT, String(data=plan.text), 10, at + SECOND // 5 + 1)
        out.solved.append(solved)
        out.texts.append(plan.text)

    def solve(current: NavMap, a: str, b: str, pid: int) -> Solved:
        key = (id(current), a, b)
        if key not in cache:
            cache[key] = planning.solve(current, a, b, plan_id=pid)
        return dataclasses.replace(cache[key], plan_id=pid)

    def request(pid: int, goal: str | tuple[str, ...], current: NavMap, why: str, at: int) -> None:
        patrol = list(goal) if isinstance(goal, tuple) else []
        loc = None if patrol else current.location(goal)
        record(names.REQUESTS, String(data=json.dumps(
            {"plan_id": pid, "goal": [loc.x, loc.y] if loc else None, "start": here, "start_source": "pose",
             "patrol": patrol, "reason": why, "why": why, "replan": "" if why in ("goal", "patrol") else why})),
            10, at)
        record(names.STATUS, PlannerStatus(state=PlannerStatus.SOLVING, plan_id=pid, message="solving"), LATCHED,
               at + 1)

    current = nav
    try:
        record(names.PARAMETERS, String(data=json.dumps({"initial": True, "parameters": {
            f"cost.{q}": float(v) for q, v in planning.settings.prices.items()}})), 10, t)
        for i, goal in enumerate(goals):
            t = stamp0 + int(i * seconds_per_goal * SECOND) + 1
            plan_id += 1
            if i in error_at:
                request(plan_id, goal, current, "goal", t)
                record(names.STATUS, PlannerStatus(state=PlannerStatus.ERROR, plan_id=plan_id,
                                                   message=f"goal_pose: no route from {here} to {goal} right now"),
                       LATCHED, t + SECOND // 10)
                out.errors += 1
                continue
            if isinstance(goal, tuple):  # a patrol: solved anew (the cache is for goals)
                request(plan_id, goal, current, "patrol", t)
                solved = planning.solve_patrol(current, goal, plan_id)
                announce(solved, t)
                here = goal[0]
                continue
            request(plan_id, goal, current, "goal", t)
            solved = solve(current, here, goal, plan_id)
            announce(solved, t)
            if i in explain_at:
                answered = solved_msg(solved, header=Header(frame_id="map"))
                context = context_of(solved, lattice=lattice)
                answered.style, answered.text = "paper", explanation_text(answered, context, "paper")
                record(names.ANSWERS, answered, 10, t + 2 * SECOND)
                out.answers.append(answered.text)
            if i in check_at:
                record(names.PREFERENCE_REQUESTS, PreferenceQuery(query_id=100 + i, qa_names=list(SAFETY_FIRST),
                                                                  weights=list(SAFETY_FIRST.values())), 10,
                       t + 2 * SECOND + 1)
                check = planning.check_preference(solved, user_profile(list(SAFETY_FIRST),
                                                                       list(SAFETY_FIRST.values())))
                out.aligned.append(bool(check.aligned))
                record(names.PREFERENCE_ANSWERS, PreferenceAnswer(
                    query_id=100 + i, success=True, aligned=bool(check.aligned),
                    score=float(check.user.cost(check.robot)), gain=max(0.0, float(check.gain["cost"])),
                    message="aligned" if check.aligned else "not aligned"), 10, t + 2 * SECOND + 2)
            if i in prefer_at and solved.contrast.alternatives:
                asked = Prefer.Request(plan_id=plan_id, alternative=1, apply=True)
                record(names.PREFER_REQUESTS, PreferQuery(query_id=i + 1, plan_id=plan_id, alternative=1, apply=True),
                       10, t + SECOND)
                from explainable_nav.ros.prefer import answer

                got = answer(solved, asked, Prefer.Response())
                got.applied = bool(got.success and got.status == "changed")
                out.corrections += int(got.applied)
                reply = PreferAnswer(query_id=i + 1)
                for name in ("success", "message", "status", "qa_names", "prices", "previous_prices", "distance",
                             "applied", "changed_plans", "text"):
                    setattr(reply, name, getattr(got, name))
                record(names.PREFER_ANSWERS, reply, 10, t + SECOND + SECOND // 2)
            if i in replan_at:
                changed = _denser(current, solved)
                if changed is not None:
                    t2 = t + 3 * SECOND
                    plan_id += 1
                    request(plan_id, goal, changed, ReplanReason.MAP.value, t2)
                    again = solve(changed, here, goal, plan_id)
                    change = plan_change_of(solved, again, ReplanReason.MAP)
                    announce(again, t2)
                    if change is not None and not change.same_plan:
                        msg = plan_change_msg(change, again.mdp.qas, solved.navmap, again.navmap,
                                              criterion=again.mdp.criterion.value, per=again.problem.per)
                        record(names.PLAN_CHANGE, msg, LATCHED, t2 + 5)
                        context = context_of(again, lattice=lattice)
                        msg.style, msg.text = "paper", change_text(msg, context, "paper")
                        record(names.CHANGE_EXPLANATION, msg, LATCHED, t2 + SECOND // 5 + 2)
                        out.change_texts.append(msg.text)
                    out.replaced.add(solved.plan_id)
                    current = changed
            here = goal
    finally:
        if recorder is None:
            rec.close()
    out.path = rec.path
    return out


def _denser(nav: NavMap, solved: Solved) -> NavMap | None:
    """The map with the first clear corridor of the plan's route made dense (a crowd gathered)."""
    from explainable_nav.navigation.policy_io import plan_steps

    legs = [(s["location"], s["target"]) for s in plan_steps(solved.mdp, solved.contrast.solution.policy)
            if s.get("action") == "moveTo"]
    for a, b in legs:
        c = nav.corridor(a, b)
        if c.density is not Density.DENSE:
            corridors = [dataclasses.replace(k, density=Density.DENSE) if {k.a, k.b} == {a, b} else k
                         for k in nav.corridors]
            return NavMap.build(nav.locations, corridors, name=nav.name)
    return None
