"""The planner's action ``compute_explained_path`` (``ComputeExplainedPath``): goal handles in,
results with Nav2-style error codes out.

This class only translates: a goal becomes a request through the node's ``submit`` (the same
path ``goal_pose`` takes, :class:`~explainable_nav.ros.requests.Requests` holds the lifecycle),
the request's stages become feedback, and its :class:`~explainable_nav.ros.requests.Outcome`
becomes the result (``fill`` puts the path and the explanation in). A newer goal, from the
action or from ``goal_pose``, aborts the older one with ``PREEMPTED``, as Nav2's planner server
does; a cancel stops the solve at its next stage and the goal ends ``CANCELED``. "Newer" is the
order the goals arrived in: the executor runs each goal on a thread of its own, so two goals of
a burst could otherwise reach ``submit`` the other way round and the older one preempt the newer.
"""

from __future__ import annotations

import collections
import itertools
import math
import threading
import time
from typing import Any, Callable

from rclpy.action import ActionServer, CancelResponse, GoalResponse

from explainable_nav.errors import OptionError
from explainable_nav.explain.verbalize import STYLES
from explainable_nav.ros import names, requests
from explainable_nav.ros.guard import failure_reason
from explainable_nav.ros.services import SERVICE_QOS
from explainable_nav_msgs.action import ComputeExplainedPath

Result = ComputeExplainedPath.Result

#: A failure kind (:mod:`~explainable_nav.ros.requests`) -> the result's error code.
ERROR_CODES = {
    requests.NO_MAP: Result.NO_MAP,
    requests.START_OUTSIDE_MAP: Result.START_OUTSIDE_MAP,
    requests.GOAL_OUTSIDE_MAP: Result.GOAL_OUTSIDE_MAP,
    requests.NO_VALID_PATH: Result.NO_VALID_PATH,
    requests.TIMEOUT: Result.TIMEOUT,
    requests.INVALID_REQUEST: Result.INVALID_REQUEST,
    requests.UNKNOWN: Result.UNKNOWN,
}

#: The planner_id values a goal may name ("" is the default), in the manner of Nav2's plugins.
PLANNER_IDS = ("", "explainable")


def check_action_goal(goal: Any) -> None:
    """Refuse a goal whose planner_id, style or time_limit is not one this planner knows."""
    if goal.planner_id not in PLANNER_IDS:
        raise OptionError(f"planner_id: '{goal.planner_id}' is not a planner here; use '' or 'explainable'")
    if goal.style and goal.style not in STYLES:
        raise OptionError(f"style: '{goal.style}' is not one of {', '.join(STYLES)}; or '' for no words")
    if not (math.isfinite(goal.time_limit) and goal.time_limit >= 0):
        raise OptionError(f"time_limit: {goal.time_limit!r} must be a number of seconds >= 0 (0: no limit)")


#: How often a waiting goal looks at its cancel flag and its time limit (seconds).
POLL = 0.05

Submit = Callable[[Any, Callable[[requests.Outcome], Any], Callable[[float, str], Any]], int]
Fill = Callable[[requests.Outcome, Any, Any], None]


class ArrivalOrderServer(ActionServer):
    """rclpy's action server, numbering each goal request as it is taken from DDS (one take at a
    time, in the order the requests came), so a goal's handler can tell whether a newer one
    overtook it on its way to ``submit``."""

    KEEP = 10_000  # numbers of goals refused before their handler ran (the planner inactive) are dropped

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self.arrival: collections.OrderedDict[bytes, int] = collections.OrderedDict()
        self._taken = itertools.count(1)
        super().__init__(*args, **kwargs)

    def take_data(self) -> Any:
        data = super().take_data()
        if "goal" in data:
            self.arrival[bytes(data["goal"][1].goal_id.uuid)] = next(self._taken)
            while len(self.arrival) > self.KEEP:
                self.arrival.popitem(last=False)
        return data


class ExplainedPathServer:
    """``submit(goal, on_end, on_progress) -> plan id`` (raises a refusal), ``cancel(plan_id)``,
    ``fill(outcome, goal, result)`` for a solved goal; ``alive()`` False: the node is not serving
    (inactive or closing): new goals are rejected, a waiting one is aborted."""

    def __init__(self, node: Any, submit: Submit, cancel: Callable[[int], Any], fill: Fill,
                 alive: Callable[[], bool], callback_group: Any) -> None:
        self._submit, self._cancel, self._fill, self._alive = submit, cancel, fill, alive
        self._order_lock = threading.Lock()
        self._newest = 0  # the arrival number of the newest goal submitted
        self._server = ArrivalOrderServer(node, ComputeExplainedPath, names.COMPUTE_EXPLAINED_PATH,
                                    execute_callback=self._execute, goal_callback=self._accept,
                                    cancel_callback=lambda handle: CancelResponse.ACCEPT,
                                    callback_group=callback_group,
                                    # queued, never overwritten: rclpy's default (KEEP_LAST 10) drops all
                                    # but the last 10 goals of a burst, and their callers wait forever
                                    goal_service_qos_profile=SERVICE_QOS, result_service_qos_profile=SERVICE_QOS,
                                    cancel_service_qos_profile=SERVICE_QOS)

    def destroy(self) -> None:
        self._server.destroy()

    def _accept(self, goal: Any) -> GoalResponse:
        """Every goal while the planner is active (a bad one is aborted with its code, Nav2's way)."""
        return GoalResponse.ACCEPT if self._alive() else GoalResponse.REJECT

    def _execute(self, handle: Any) -> Any:
        goal, t0 = handle.request, time.monotonic()
        ended = threading.Event()
        box: list[requests.Outcome] = []
        plan_id = 0

        def on_end(outcome: requests.Outcome) -> None:
            box.append(outcome)
            ended.set()

        def on_progress(fraction: float, text: str) -> None:
            handle.publish_feedback(ComputeExplainedPath.Feedback(stage=text, progress=float(fraction),
                                                                  plan_id=plan_id))

        if handle.is_cancel_requested:
            return self._end(handle, requests.Outcome(requests.CANCELLED, 0, "cancelled before it started"), goal, t0)
        arrived = self._server.arrival.pop(bytes(handle.goal_id.uuid), None)
        with self._order_lock:  # submitted in the order the goals came
            if arrived is not None and arrived < self._newest:
                return self._end(handle, requests.Outcome(requests.PREEMPTED, 0, "a newer goal came before it "
                                                          "was taken on"), goal, t0)
            self._newest = max(self._newest, arrived or 0)
            try:
                plan_id = self._submit(goal, on_end, on_progress)
            except Exception as exc:  # noqa: BLE001 - a refused goal is a result with its code, never a crash
                return self._end(handle, requests.Outcome(requests.FAILED, 0, failure_reason(exc),
                                                          requests.kind_of(exc)), goal, t0)
        limit = float(goal.time_limit) if goal.time_limit > 0 else None
        timed_out = False
        while not ended.wait(POLL):
            if handle.is_cancel_requested:
                self._cancel(plan_id)
            elif limit is not None and time.monotonic() - t0 > limit:
                timed_out = True
                self._cancel(plan_id)
            elif not self._alive():
                self._cancel(plan_id)
                return self._end(handle, requests.Outcome(requests.CLOSED, plan_id, "the planner stopped serving "
                                                          "(deactivated or shutting down)"), goal, t0)
        outcome = box[0]
        if timed_out and outcome.code == requests.CANCELLED:
            outcome = requests.Outcome(requests.FAILED, plan_id, f"no plan within time_limit = {limit:g} s; "
                                       "raise the goal's time_limit (0: no limit)", requests.TIMEOUT)
        return self._end(handle, outcome, goal, t0)

    def _end(self, handle: Any, outcome: requests.Outcome, goal: Any, t0: float) -> Any:
        result = Result()
        seconds = time.monotonic() - t0
        result.planning_time.sec = int(seconds)
        result.planning_time.nanosec = int((seconds - int(seconds)) * 1e9)
        if outcome.code == requests.DONE:
            try:
                self._fill(outcome, goal, result)
            except Exception as exc:  # noqa: BLE001 - the plan is published; the result says what broke
                result.error_code, result.error_msg = Result.UNKNOWN, failure_reason(exc)
                handle.abort()
                return result
            handle.succeed()
            return result
        if outcome.code == requests.CANCELLED and handle.is_cancel_requested:
            result.error_code, result.error_msg = Result.CANCELLED, outcome.message
            handle.canceled()
            return result
        if outcome.code == requests.PREEMPTED:
            result.error_code = Result.PREEMPTED
        elif outcome.code == requests.FAILED:
            result.error_code = ERROR_CODES.get(outcome.kind, Result.UNKNOWN)
        else:
            result.error_code = Result.UNKNOWN
        result.error_msg = f"plan {outcome.plan_id}: {outcome.message}" if outcome.plan_id else outcome.message
        handle.abort()
        return result
