"""The explainer node: the planner's typed result in, words and pictures out.

Subscribes to the planner's result (``explainable_nav/plan``), its typed problem context, its
re-plan contrasts (``explainable_nav/plan_change``: why the plan changed, said after the new
plan's explanation, on the text topic too, with the old route greyed in the markers) and its
status (an ERROR for a newer plan than the one shown clears the stale path and markers);
publishes the typed ``Explanation`` with its text, the text alone on a
``std_msgs/String``, the solution's ``nav_msgs/Path`` and a ``MarkerArray`` (one colour per
plan, full-speed legs wide and solid, half-speed legs thin and translucent; area kinds as
coloured shapes). Serves ``Explain`` (the current explanation, or a "why not improve QA q by
d?" answer), ``CheckPreference`` and ``Prefer`` (make an alternative the plan, see
:mod:`explainable_nav.ros.prefer`); the solving behind them is the planner's (``~/why_not``,
``~/check_preference``, ``~/prefer`` of the planner node), so the problem lives in one place. All
names are relative (:mod:`~explainable_nav.ros.names`): the ``planner`` parameter, ``planner`` by
default, finds the planner of the explainer's own namespace.

    ros2 run explainable_nav explainer --ros-args --params-file config/explainer.yaml
"""

from __future__ import annotations

import copy
import threading
from typing import Any

from rcl_interfaces.msg import SetParametersResult
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Header, String
from visualization_msgs.msg import MarkerArray
from nav_msgs.msg import Path

from explainable_nav.core.limits import clip
from explainable_nav.core.model import ModelError
from explainable_nav.errors import OptionError, ServiceUnavailable
from explainable_nav.explain.verbalize import STYLES
from explainable_nav.navigation.problem_context import ProblemContext
from explainable_nav.ros import names
from explainable_nav.ros.markers import clear_markers
from explainable_nav.ros.common import LATCHED, Recording, failure_reason, run_main
from explainable_nav.ros.context import from_msg
from explainable_nav.ros.guard import guarded, guarded_service
from explainable_nav.ros.lifecycle import ManagedNode
from explainable_nav.ros.outputs import Outputs, explanation_markers
from explainable_nav.ros.param_table import PARAMETERS
from explainable_nav.ros.params import declare_row, report_out_of_range
from explainable_nav.ros.path import route_msgs
from explainable_nav.ros.plan_change import change_text
from explainable_nav.ros.prefer import PreferService
from explainable_nav.ros.questions import AskService
from explainable_nav.ros.services import SERVICE_QOS, call, query_group
from explainable_nav.ros.words import explanation_text
from explainable_nav_msgs.msg import Context, Explanation, LegSpeeds, PlanChange, PlannerStatus, PreferenceAnswer, PreferenceQuery
from explainable_nav_msgs.srv import CheckPreference, Explain

#: The explainer's status and plan-change subscriptions: deeper than the latched depth 1, so that
#: none is lost while the node is busy (an ERROR followed at once by the next SOLVING; two re-plans
#: 30 ms apart, the first change still waiting behind its plan in the exclusive input group).
DEEP_QUEUE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=20, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: The text topic keeps the last two lines: a re-plan's words and then the words of its change come
#: as two samples, and a subscriber that joins late must get both, in order, not only the change.
TEXT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=2, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


class ExplainerNode(ManagedNode):
    """A managed node (:mod:`~explainable_nav.ros.lifecycle`): configure checks the parameters and
    creates the outputs, activate subscribes to the planner and serves; ``autostart`` walks both."""

    def __init__(self, recording: Recording | None = None, record_inputs: bool = True, **kwargs: Any) -> None:
        super().__init__("explainer", **kwargs)
        for name in PARAMETERS["explainer"]:  # type, default, range, description: declared once, there
            declare_row(self, "explainer", name)
        self._given_recording = recording
        self.recording = Recording(None)  # nothing is recorded until configured
        self._record_inputs = record_inputs
        self._lock = threading.Lock()
        self.outputs = Outputs(self)  # the door PreferService publishes through too
        self._forget()
        self.add_pre_set_parameters_callback(report_out_of_range(self.get_logger().error))
        self.add_on_set_parameters_callback(self._validate)
        self.autostart()

    def _forget(self) -> None:
        """The state a configure starts from (and a cleanup returns to)."""
        # the planner's problem context (not _context: that is rclpy's Node.context)
        self._problem: ProblemContext | None = None
        self._pending: Explanation | None = None
        self._latest: Explanation | None = None
        self._changes: dict[int, PlanChange] = {}  # re-plan contrasts by new plan id, said after that plan's words
        self._said: tuple[int, int] | None = None  # (previous, new) plan ids of the change last said
        self._failed_id = 0  # the newest failed request whose ERROR cleared the path

    # --- lifecycle ------------------------------------------------------------------------
    def _configure(self) -> None:
        if self._p("style") not in STYLES:
            raise OptionError(f"style: '{clip(self._p('style'))}' is not one of {', '.join(STYLES)}")
        self._forget()
        self.recording = self._given_recording or Recording.open(self._p("record"), self._p("record_dir"), "explainer")
        self.recording.report_errors_to(self.get_logger().error)
        self._outputs = {name: self.create_publisher(kind, name, qos) for name, kind, qos in (
            (names.EXPLANATION, Explanation, LATCHED), (names.TEXT, String, TEXT_QOS), (names.PATH, Path, LATCHED),
            (names.PATH_SPEEDS, LegSpeeds, LATCHED), (names.MARKERS, MarkerArray, LATCHED),
            (names.CHANGE_EXPLANATION, PlanChange, LATCHED),
            # Service traffic goes out on topics too, so a recording (and any tool) sees it.
            (names.ANSWERS, Explanation, 10), (names.PREFERENCE_REQUESTS, PreferenceQuery, 10),
            (names.PREFERENCE_ANSWERS, PreferenceAnswer, 10))}
        p = self._outputs
        self._explanation_pub, self._text_pub, self._path_pub = p[names.EXPLANATION], p[names.TEXT], p[names.PATH]
        self._speeds_pub, self._markers_pub = p[names.PATH_SPEEDS], p[names.MARKERS]
        self._change_pub, self._answers_pub = p[names.CHANGE_EXPLANATION], p[names.ANSWERS]
        self._preference_requests_pub = p[names.PREFERENCE_REQUESTS]
        self._preference_answers_pub = p[names.PREFERENCE_ANSWERS]
        if self.recording.path:
            self.get_logger().info(f"recording to {self.recording.path}")

    def _activate(self) -> None:
        group = ReentrantCallbackGroup()
        log_error = self.get_logger().error  # the explainer has no status topic: one log line per failure
        alive = self.context.ok  # a callback cut short by Ctrl-C is shutdown, not an error
        # A plan's words need the context, and its change of plan is said after them: the planner
        # publishes both before the plan and waits for their delivery, and one exclusive group
        # handles the three one at a time. Plan ids, not arrival order, pair a change with its plan.
        inputs = MutuallyExclusiveCallbackGroup()
        self._context_sub = self.serve(self.create_subscription(
            Context, names.CONTEXT, guarded(log_error, "context", self._on_context, alive), LATCHED,
            callback_group=inputs))
        self._change_sub = self.serve(self.create_subscription(
            PlanChange, names.PLAN_CHANGE, guarded(log_error, "plan change", self._on_change, alive), DEEP_QUEUE,
            callback_group=inputs))
        self._plan_sub = self.serve(self.create_subscription(
            Explanation, names.PLAN, guarded(log_error, "plan", self._on_plan, alive), LATCHED, callback_group=inputs))
        # Deeper than the latched depth 1: an ERROR followed at once by the next SOLVING must not be lost.
        self.serve(self.create_subscription(PlannerStatus, names.STATUS,
                                            guarded(log_error, "status", self._on_status, alive), DEEP_QUEUE,
                                            callback_group=group))
        planner = self._p("planner").rstrip("/")
        # The clients' answers come in on the reentrant group while a query waits in its own group.
        self._why_not = self.serve(self.create_client(Explain, f"{planner}/why_not", qos_profile=SERVICE_QOS,
                                                      callback_group=group))
        self._check = self.serve(self.create_client(CheckPreference, f"{planner}/check_preference",
                                                    qos_profile=SERVICE_QOS, callback_group=group))
        warn = self.get_logger().warning
        self.serve(self.create_service(Explain, names.EXPLAIN_SERVICE,
                                       guarded_service(warn, "explain", self._on_explain, alive),
                                       qos_profile=SERVICE_QOS, callback_group=query_group()))
        self.serve(self.create_service(CheckPreference, names.CHECK_PREFERENCE_SERVICE,
                                       guarded_service(warn, "check_preference", self._on_check_preference, alive),
                                       qos_profile=SERVICE_QOS, callback_group=query_group()))
        self._prefer = self.serve(PreferService(self, planner, group, self._call, self.outputs))
        self.serve(AskService(self, planner, group, self._call, self.outputs.publish, self.outputs.stamp,
                              self.outputs.next_query_id))
        self.announce(
            f"active: explaining the plans of {self.resolve_topic_name(names.PLAN)} in style "
            f"'{self._p('style')}' on {self.resolve_topic_name(names.TEXT)}, {self.resolve_topic_name(names.PATH)}, "
            f"{self.resolve_topic_name(names.MARKERS)}; services {self.resolve_service_name(names.EXPLAIN_SERVICE)}, "
            f"check_preference, prefer, ask (solved by {planner})")

    def _cleanup(self) -> None:
        for pub in getattr(self, "_outputs", {}).values():
            self.destroy_publisher(pub)
        self._outputs = {}
        self.recording.close()
        self.recording = Recording(None)
        self._forget()

    def _p(self, name: str) -> Any:
        return self.get_parameter(name).value

    def _validate(self, params: list) -> SetParametersResult:
        for p in params:
            if p.name == "style" and p.value not in STYLES:
                reason = f"style: '{clip(p.value)}' is not one of {', '.join(STYLES)}"
                self.get_logger().error(reason)
                return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    # --- inputs -----------------------------------------------------------------------------
    def _on_context(self, msg: Context) -> None:
        if self._record_inputs:
            self.recording.record(self._context_sub.topic_name, msg, LATCHED)
        try:
            context = from_msg(msg)
        except Exception as exc:  # noqa: BLE001 - a bad message is one log line; the node keeps serving
            self.get_logger().error(f"context: not a planner context ({type(exc).__name__}: {exc}); ignored")
            return
        with self._lock:
            self._problem = context
            pending, self._pending = self._pending, None
        if pending is not None:
            self._explain_and_publish(pending)

    def _on_status(self, msg: PlannerStatus) -> None:
        """The planner failed a request newer than the plan shown: that plan is stale; clear it."""
        with self._lock:
            if msg.plan_id == 0:
                # A planner that has had no request yet: one (re)started. Its plan ids begin at 1
                # again, so a failure of the last run must not hide its plans (plan 1 < plan 40).
                self._failed_id = 0
            shown = self._latest
            stale = msg.state == PlannerStatus.ERROR and shown is not None and msg.plan_id > shown.plan_id
            if stale:
                self._latest, self._failed_id = None, max(self._failed_id, msg.plan_id)
        if stale:
            header = Header(frame_id=shown.header.frame_id or "map", stamp=msg.header.stamp)
            self._publish(self._path_pub, Path(header=header), LATCHED)
            self._publish(self._markers_pub, clear_markers(header), LATCHED)
            self.get_logger().info(f"plan {shown.plan_id} cleared: plan {msg.plan_id} failed: {msg.message}")

    def _on_plan(self, msg: Explanation) -> None:
        if self._record_inputs:
            self.recording.record(self._plan_sub.topic_name, msg, LATCHED)
        with self._lock:
            # No context yet, or the last one is of the other criterion (a patrol's plan overtook its
            # new context, which comes on another topic): the fitting context is on its way.
            if self._problem is None or (msg.criterion == "average") != bool(self._problem.per):
                self._pending = msg
                return
        self._explain_and_publish(msg)

    def _on_change(self, msg: PlanChange) -> None:
        if self._record_inputs:
            self.recording.record(self._change_sub.topic_name, msg, LATCHED)
        with self._lock:
            ready = self._latest is not None and self._latest.plan_id == msg.new_plan_id
            if not ready:  # said right after its plan's explanation
                self._changes[msg.new_plan_id] = msg
        if ready:  # its plan overtook it
            self._say_change(msg)

    # --- words and pictures --------------------------------------------------------------------
    def _words(self, msg: Explanation, style: str) -> str:
        with self._lock:
            ctx = self._problem
        if ctx is None:
            raise ServiceUnavailable("no problem context from the planner yet; is the planner running?")
        return explanation_text(msg, ctx, style)

    def _explain_and_publish(self, msg: Explanation) -> None:
        with self._lock:
            failed = self._failed_id
        if msg.plan_id < failed:  # it waited in the queue while a newer request failed: not the plan now
            self.get_logger().info(f"plan {msg.plan_id}: not shown: plan {failed} failed after it")
            return
        style = self._p("style")
        try:
            out = copy.copy(msg)
            out.style, out.text = style, self._words(msg, style)
        except Exception as exc:  # noqa: BLE001 - a bad message is one log line; the node keeps serving
            self.get_logger().error(f"plan {msg.plan_id}: cannot explain it: {type(exc).__name__}: {exc}")
            return
        with self._lock:
            self._latest = out
            positions = self._problem.positions
        self._publish(self._explanation_pub, out, LATCHED)
        self._publish(self._text_pub, String(data=out.text), TEXT_QOS)
        header = Header(frame_id=out.header.frame_id or "map", stamp=out.header.stamp)
        path, speeds = route_msgs(out.solution, positions, header, out.plan_id, float(self._p("path_resolution")))
        self._publish(self._speeds_pub, speeds, LATCHED)
        self._publish(self._path_pub, path, LATCHED)
        with self._lock:
            change = self._changes.pop(out.plan_id, None)
            # a change whose plan was superseded before it came (latched depth 1) is never said
            self._changes = {k: v for k, v in self._changes.items() if k > out.plan_id}
        self._publish_markers(out, change)
        self.get_logger().info(f"plan {out.plan_id}: {out.text.splitlines()[0] if out.text else ''}")
        if change is not None:
            self._say_change(change, markers=False)

    def _publish_markers(self, out: Explanation, change: PlanChange | None) -> None:
        with self._lock:
            context = self._problem
        self._publish(self._markers_pub, explanation_markers(out, context, change, float(self._p("markers.line_width")),
                                                             float(self._p("markers.location_size"))), LATCHED)

    def _say_change(self, msg: PlanChange, markers: bool = True) -> None:
        """Why the plan changed, after the new plan's own explanation; nothing when it stayed the same."""
        style = self._p("style")
        with self._lock:  # the plan and its change arrive on two topics: say it once, whichever is last
            if self._said == (msg.previous_plan_id, msg.new_plan_id):
                return
            self._said = (msg.previous_plan_id, msg.new_plan_id)
        try:
            with self._lock:
                ctx = self._problem
            if ctx is None:
                raise ModelError("no problem context from the planner yet")
            text = change_text(msg, ctx, style)
        except Exception as exc:  # noqa: BLE001 - a bad message is one log line; the node keeps serving
            self.get_logger().error(f"plan change {msg.previous_plan_id} -> {msg.new_plan_id}: cannot explain it: "
                                    f"{type(exc).__name__}: {exc}")
            return
        out = copy.copy(msg)
        out.style, out.text = style, text
        self._publish(self._change_pub, out, LATCHED)
        if text:
            self._publish(self._text_pub, String(data=text), TEXT_QOS)
            self.get_logger().info(f"plan {msg.new_plan_id} (was {msg.previous_plan_id}): {text}")
        with self._lock:
            latest = self._latest
        if markers and latest is not None:
            self._publish_markers(latest, msg)

    def _publish(self, pub: Any, msg: Any, qos: Any) -> None:
        self.outputs.publish(pub, msg, qos)

    # --- services --------------------------------------------------------------------------------
    def _call(self, client: Any, request: Any) -> Any:
        return call(client, request, float(self._p("service_timeout")))

    def _on_explain(self, request: Any, response: Any) -> Any:
        style = request.style or self._p("style")
        try:
            if style not in STYLES:
                raise OptionError(f"style: '{style}' is not one of {', '.join(STYLES)}")
            if not request.why_not_qa:
                with self._lock:
                    latest = self._latest
                if latest is None:
                    raise ServiceUnavailable(f"no explanation yet; send a goal on {self.resolve_topic_name(names.GOAL)} first")
                out = copy.copy(latest)
                if style != latest.style:
                    out.style, out.text = style, self._words(latest, style)
                response.message = f"plan {out.plan_id}"
            else:
                answer = self._call(self._why_not, request)
                if not answer.success:
                    raise ModelError(answer.message)
                out = answer.explanation
                out.style, out.text = style, self._words(out, style)
                response.message = answer.message
            response.explanation, response.success = out, True
            self._publish(self._answers_pub, out, 10)
        except Exception as exc:  # noqa: BLE001 - a service must answer; the reason goes back to the caller
            response.success, response.message = False, failure_reason(exc)
            self.get_logger().warning(f"explain: {response.message}")
        return response

    def _on_check_preference(self, request: Any, response: Any) -> Any:
        query_id = self.outputs.next_query_id()
        self._publish(self._preference_requests_pub, PreferenceQuery(
            header=self.outputs.stamp(), query_id=query_id, qa_names=list(request.qa_names), weights=list(request.weights),
            profile_file=request.profile_file), 10)
        try:
            answer = self._call(self._check, request)
            for field in ("success", "message", "aligned", "score", "best", "robot", "gain"):
                setattr(response, field, getattr(answer, field))
        except Exception as exc:  # noqa: BLE001 - a service must answer; the reason goes back to the caller
            response.success, response.message = False, failure_reason(exc)
            self.get_logger().warning(f"check_preference: {response.message}")
        # Every answer, a refusal too: its message says why, and it pairs with the recorded request.
        record = PreferenceAnswer(header=self.outputs.stamp(), query_id=query_id)
        for field in ("success", "message", "aligned", "score", "best", "robot", "gain"):
            setattr(record, field, getattr(response, field))
        self._publish(self._preference_answers_pub, record, 10)
        return response

    def close(self) -> None:
        self.recording.close()


def main(args: list[str] | None = None) -> int:
    return run_main(lambda: [ExplainerNode()], args)


if __name__ == "__main__":
    raise SystemExit(main())
