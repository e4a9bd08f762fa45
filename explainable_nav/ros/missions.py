"""What the planner is asked to plan and what it announced: the goal or patrol, the start, the
latest plan and its route. Every input that asks for a plan (a goal, an action goal, a pose off
the route, a parameter, a new roadmap) becomes one :class:`Request` here, through
:class:`~explainable_nav.ros.requests.Requests` (the lifecycle: plan ids, supersede, cancel,
who waits); the solver's turn (:meth:`Missions.work`) builds a due roadmap, solves the pending
request and publishes its plan.

The state is guarded by the node's lock, shared with the map (:mod:`~explainable_nav.ros.planner_map`).
"""

from __future__ import annotations

import collections
import json
import threading
import traceback
from dataclasses import dataclass
from typing import Any, Callable

from std_msgs.msg import String

from explainable_nav.errors import ExplainableNavError, OptionError, ServiceUnavailable
from explainable_nav.navigation.change import AnnouncedRoute, ReplanReason, Whereabouts, same_map
from explainable_nav.navigation.map import NavMap
from explainable_nav.ros import names, prefer
from explainable_nav.ros.common import failure_reason
from explainable_nav.ros.localisation import START_PARAMETER, Start
from explainable_nav.ros.planner_map import MapInputs
from explainable_nav.ros.planner_outputs import PlannerOutputs
from explainable_nav.ros.planner_params import replans
from explainable_nav.ros.planner_params import roadmap_of
from explainable_nav.ros.questions import saying_why_unreachable
from explainable_nav.ros.planning import Planning, Snapper, Solved, Superseded, parameter_replan_reason, start_param
from explainable_nav.ros.requests import (DONE, FAILED, INVALID_REQUEST, PREEMPTED, UNKNOWN, Outcome, Requests,
                                          failing_as, kind_of)
from explainable_nav_msgs.msg import PlannerStatus

ACTION_START = "the action goal's start"  # the start source of an action goal with use_start


@dataclass(frozen=True)
class Request:
    """One thing to solve: the latest goal (or a re-plan of it) with the start as given, or the
    patrol (``patrol`` set: its waypoints; then there is no goal and the start is the first)."""

    plan_id: int
    goal_xy: tuple[float, float] | None
    start: str | tuple[float, float] | None
    reason: str
    patrol: tuple[str, ...] = ()
    why: ReplanReason = ReplanReason.GOAL  # a new mission, or why the same one is planned again
    start_source: str = START_PARAMETER
    supersedes: int | None = None  # the plan id this request replaced before its plan was published

    def start_of(self) -> Start:
        return Start(self.start, self.start_source)


class Missions:
    """``param(name)`` and ``topic(name)`` read the node's parameters and resolve its names;
    ``wake()`` asks for the solver's turn; ``log`` is the node's logger; ``planning`` is set when
    the node is configured."""

    def __init__(self, lock: threading.Lock, requests: Requests[Request], maps: MapInputs, outputs: PlannerOutputs,
                 param: Callable[[str], Any], topic: Callable[[str], str], wake: Callable[[], None], log: Any) -> None:
        self._lock, self.requests, self.maps, self._out = lock, requests, maps, outputs
        self._p, self._topic, self._wake, self._log = param, topic, wake, log
        self.planning: Planning | None = None
        self.forget(None, ())

    def forget(self, start: str | tuple[float, float] | None, patrol: tuple[str, ...]) -> None:
        """The state a configure starts from (and a cleanup returns to)."""
        self.start = Start(start)
        self.goal: tuple[float, float] | None = None
        self.patrol: tuple[str, ...] = tuple(patrol)
        self.solved: Solved | None = None
        self.route: AnnouncedRoute | None = None  # where the announced goal plan may take the robot
        self.arrived = False  # a followed pose reached the goal: the mission is done, poses re-plan nothing
        self.earlier: collections.deque[Solved] = collections.deque(maxlen=prefer.HISTORY)  # for Prefer.earlier

    # --- the plans the queries are about -------------------------------------------------------
    def latest(self) -> Solved:
        with self._lock:
            solved = self.solved
        if solved is None:
            raise ServiceUnavailable(f"no plan yet; send a goal on {self._topic('goal_topic')} first")
        return solved

    def history(self) -> tuple[Solved | None, list[Solved]]:
        with self._lock:
            return self.solved, list(self.earlier)

    # --- what asks for a plan ------------------------------------------------------------------
    def new_request(self, goal: tuple[float, float] | None, reason: str, why: ReplanReason,
                    start: tuple[float, float] | None = None, on_end: Any = None, on_progress: Any = None) -> Request:
        """Caller holds the lock. A new plan id supersedes whatever is being solved; while a patrol
        is set, the request is the patrol. Each request starts from ``start`` or else the latest
        start; ``why``: a new mission, or why the same one is planned again."""
        where, source = (start, ACTION_START) if start is not None else (self.start.where, self.start.source)
        r = self.requests.submit(lambda plan_id, superseded: Request(
            plan_id, None if self.patrol else goal, where, reason, self.patrol, why, source,
            supersedes=superseded), on_end, on_progress)
        self._out.recording.record(self._topic(names.REQUESTS), String(data=json.dumps(
            {"plan_id": r.plan_id, "goal": list(r.goal_xy) if r.goal_xy else None, "start": r.start,
             "start_source": r.start_source, "patrol": list(r.patrol), "reason": reason, "why": why.value,
             "replan": why.value if why.is_replan else ""})), 10)
        return r

    def accept_goal(self, xy: tuple[float, float], start: tuple[float, float] | None = None,
                    on_end: Any = None, on_progress: Any = None) -> Request:
        """A goal from ``goal_pose`` or the action: the new request (it supersedes the one before);
        ``start`` for this goal only (else the latest start); refused while on a patrol."""
        with self._lock:
            patrol = self.patrol
            if not patrol:
                self.goal, self.arrived = xy, False
                req = self.new_request(xy, f"goal ({xy[0]:.2f}, {xy[1]:.2f})", ReplanReason.GOAL, start,
                                       on_end, on_progress)
        if patrol:
            with failing_as(INVALID_REQUEST):
                raise OptionError(f"goal_pose: the planner is on a patrol ({', '.join(patrol)}); set the parameter "
                                  "patrol to [] to send goals")
        # A burst of goals: say which plan this one replaces before it was published.
        note = f"; supersedes plan {req.supersedes} (not published)" if req.supersedes else ""
        self._out.status(PlannerStatus.SOLVING, f"received {req.reason}; start: {req.start_of().describe()}{note}",
                         0.0, req.plan_id)
        self._wake()
        return req

    def pose(self, xy: tuple[float, float], topic: str) -> None:
        """The robot's pose: the start of the next goal, and a re-plan of the current goal from
        here when the robot left its announced route (:meth:`off_route`)."""
        with self._lock:
            self.start = Start(xy, topic)
            off = self.off_route(xy)
            req = None if off is None else self.new_request(
                self.goal, f"re-plan from {off}, off the announced route", ReplanReason.POSE)
        if req is not None:
            self._out.status(PlannerStatus.SOLVING, f"received {req.reason}; start: {req.start_of().describe()}",
                             0.0, req.plan_id)
            self._wake()

    def off_route(self, xy: tuple[float, float]) -> str | None:
        """Caller holds the lock. The location the robot is at when it left the announced goal route
        (pushed off it), else None. Only the route announced for the current goal and roadmap
        counts: nothing re-plans on a patrol, while a request waits or is solved (the route being
        planned is not announced yet: one re-plan per excursion), before a pending rebuild, or once
        the robot reached the goal. The re-plan's own route starts here, so the poses after it are on it."""
        tolerance = min(float(self._p("off_route_tolerance")), float(self._p("snap_tolerance")))
        route, solved = self.route, self.solved
        if (tolerance <= 0 or route is None or solved is None or self.patrol or self.goal is None
                or self.arrived or self.requests.busy or self.maps.dirty or self.maps.rebuilding):
            return None
        where, here = route.locate(*xy, tolerance)
        if where is Whereabouts.AT_GOAL:
            self.arrived = True
        return here if where is Whereabouts.OFF_ROUTE else None

    def replan_on_new_roadmap(self, before: NavMap | None, changed: set[str]) -> Request | None:
        """Caller holds the lock. The active mission (a patrol, or the last goal) planned again on a
        roadmap that really differs from ``before`` (a republished identical map re-plans nothing).
        On the first roadmap it is planned anew (a goal that came before any map failed), not a re-plan."""
        if not self.patrol and self.goal is None:
            return None
        if before is not None and same_map(before, self.maps.navmap):
            return None
        what = f"patrol {', '.join(self.patrol)}" if self.patrol else \
            f"goal ({self.goal[0]:.2f}, {self.goal[1]:.2f})"
        if before is None:
            why = ReplanReason.PATROL if self.patrol else ReplanReason.GOAL
        else:
            # only masks received: a mask change; the floor map (or a rebuild with no new grid): the map
            why = ReplanReason.MASK if changed and "map" not in changed else ReplanReason.MAP
        return self.new_request(self.goal, f"{what} on the new roadmap", why)

    def parameters_set(self, changes: dict[str, Any]) -> bool:
        """Parameters rclpy has set: a new start or patrol taken, and the mission re-planned if
        they change its plan. True: the solver has work (a request or a roadmap to build)."""
        with self._lock:
            if "start" in changes:
                start = Start(start_param(changes["start"]))
                if start.where is not None or self.start.source == START_PARAMETER:
                    self.start = start  # an emptied start keeps the pose that came after it
            if "patrol" in changes:
                self.patrol = tuple(changes["patrol"])
            if any(n.startswith("roadmap.") for n in changes) and self.maps.grids:
                self.maps.dirty = True
            replan = bool(self.patrol or self.goal is not None) and replans(changes)
            if replan:
                self.new_request(self.goal, f"re-plan after setting {', '.join(sorted(changes))}",
                                 parameter_replan_reason(changes, bool(self.patrol)))
            elif "patrol" in changes:
                self.requests.next_id()  # a patrol still being solved is not published any more
                self._out.status(PlannerStatus.IDLE,
                                 f"patrol cleared: waiting for a goal on {self._topic('goal_topic')}")
            return replan or self.maps.dirty

    # --- the solver's turn (its own callback group) ---------------------------------------------
    def work(self) -> None:
        with self._lock:
            rebuild, changed, grids, had_map = self.maps.take_rebuild()
            if not rebuild and self.requests.peek() is not None and self.maps.waiting_for_masks():
                req = None  # left pending: planned once the masks (or the end of mask_wait) build the roadmap
            else:
                req = self.requests.take()
        replan = None
        if rebuild and self.maps.rebuild(grids) and req is None:
            with self._lock:
                if not self.requests.pending():
                    req = replan = self.replan_on_new_roadmap(had_map, changed)
                    self.requests.take()  # taken here, not by the next turn
        if rebuild:
            with self._lock:
                self.maps.rebuilding = False
        if replan is not None:
            self._out.status(PlannerStatus.SOLVING, f"re-planning {req.reason}", 0.0, req.plan_id)
        if req is not None:
            self.solve(req)

    def solve(self, req: Request) -> None:
        """Solve ``req`` and publish its plan; whatever happens, its waiter hears the outcome."""
        outcome = Outcome(PREEMPTED, req.plan_id, "a newer request replaced it")
        try:
            outcome = self._solve_and_publish(req)
        finally:
            self.requests.finish(req.plan_id, outcome)

    def _solve_and_publish(self, req: Request) -> Outcome:
        nav, snapper = self.maps.current()

        def progress(fraction: float, text: str) -> None:
            self._out.status(PlannerStatus.SOLVING, text, fraction, req.plan_id)
            self.requests.progress(req.plan_id, fraction, text)

        def cancelled() -> bool:
            return self.requests.stopped(req.plan_id)

        stopped = Outcome(PREEMPTED, req.plan_id, "a newer request replaced it")
        try:
            if nav is None:
                raise ServiceUnavailable(f"no map yet: publish {self._topic('map_topic')} (and the masks) or set map_file")
            if req.patrol:
                solved = self.planning.solve_patrol(nav, req.patrol, req.plan_id, progress, cancelled)
                what = "patrol " + " -> ".join(req.patrol + req.patrol[:1])
            else:
                solved = self._solve_goal(nav, snapper, req, progress, cancelled)
                what = f"{solved.mission.start} -> {solved.mission.goal}"
        except Superseded:
            return stopped
        except ExplainableNavError as exc:
            self._failed(req, str(exc))
            return Outcome(FAILED, req.plan_id, str(exc), kind_of(exc))
        except Exception as exc:  # noqa: BLE001 - the node must keep serving; one line says what broke
            self._log.debug(traceback.format_exc())
            message = f"internal error while planning: {type(exc).__name__}: {exc}"
            self._failed(req, message)
            return Outcome(FAILED, req.plan_id, message, UNKNOWN)
        if not self.requests.claim(req.plan_id):  # from here its waiter hears how the publish went
            return stopped
        route = None if req.patrol else self._announced_route(solved)
        with self._lock:
            if self.solved is not None:
                self.earlier.append(self.solved)
            announced, self.solved, self.route = self.solved, solved, route
        if req.why.is_replan and announced is not None:
            self._out.change(announced, solved, req.why)
        replanned = f" (re-planned: {req.why.says})" if req.why.is_replan else ""
        c = solved.contrast
        msg = self._out.plan(solved, f"{what}: {len(c.alternatives)} alternatives in {solved.seconds * 1000:.0f} ms; "
                             f"start: {req.start_of().describe()}{replanned}")
        return Outcome(DONE, req.plan_id, solved=solved, explanation=msg)

    def _solve_goal(self, nav: NavMap, snapper: Snapper, req: Request, progress: Any, cancelled: Any) -> Solved:
        def around(start: str, goal: str) -> Any:
            return saying_why_unreachable(dict(self.maps.grids), roadmap_of(self._p), self.planning, start, goal)

        return self.planning.solve_joined(snapper, req.start, req.goal_xy, float(self._p("snap_tolerance")),
                                          self._topic("initialpose_topic"), req.plan_id, progress, cancelled, around)

    def _announced_route(self, solved: Solved) -> AnnouncedRoute | None:
        """Where the plan may take the robot, for :meth:`off_route`; None (no pose re-plans) if it
        cannot be told: the plan is published all the same."""
        try:
            return AnnouncedRoute.of(solved.problem, solved.contrast.solution)
        except Exception as exc:  # noqa: BLE001 - a plan without this check still is a plan
            self._log.error(f"plan {solved.plan_id}: its route cannot be followed for poses off it, "
                            f"so none re-plans: {failure_reason(exc)}")
            return None

    def _failed(self, req: Request, message: str) -> None:
        """The current request has no plan: the last one is stale (the explainer clears its path on
        this ERROR, whose plan id is newer than the plan it shows)."""
        if self.requests.stopped(req.plan_id):
            return
        with self._lock:
            self.solved, self.route = None, None
        self._out.error(f"{req.reason}: {message}" if req.why in (ReplanReason.MAP, ReplanReason.MASK) else message,
                        req.plan_id)
