"""The explainer node: the planner's typed result in, words and pictures out.

Subscribes to the planner's result (``explainable_nav/plan``), its typed problem context and
its status (an ERROR for a newer plan than the one shown clears the stale path and markers);
publishes the typed ``Explanation`` with its text, the text alone on a
``std_msgs/String``, the solution's ``nav_msgs/Path`` and a ``MarkerArray`` (one colour per
plan, full-speed legs wide and solid, half-speed legs thin and translucent; area kinds as
coloured shapes). Serves ``Explain`` (the current explanation, or a "why not improve QA q by
d?" answer) and ``CheckPreference``; the solving behind both is the planner's (``~/why_not``,
``~/check_preference`` of the planner node), so the problem lives in one place. All names are
relative (:mod:`~explainable_nav.ros.names`): the ``planner`` parameter, ``planner`` by default,
finds the planner of the explainer's own namespace.

    ros2 run explainable_nav explainer --ros-args --params-file config/explainer.yaml
"""

from __future__ import annotations

import copy
import threading
import time
from typing import Any

from rcl_interfaces.msg import SetParametersResult
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Header, String
from visualization_msgs.msg import MarkerArray
from nav_msgs.msg import Path

from explainable_nav.core.model import ModelError
from explainable_nav.errors import ServiceUnavailable
from explainable_nav.explain.verbalize import STYLES
from explainable_nav.ros import convert, names
from explainable_nav.ros.common import LATCHED, Recording, declare, failure_reason, run_main
from explainable_nav.ros.context import context_data
from explainable_nav_msgs.msg import Context, Explanation, PlannerStatus, PreferenceAnswer, PreferenceQuery
from explainable_nav_msgs.srv import CheckPreference, Explain

#: The explainer's status subscription: deeper than the latched depth 1 (see _on_status).
STATUS_QUEUE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=20, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)


class ExplainerNode(Node):
    def __init__(self, recording: Recording | None = None, record_inputs: bool = True, **kwargs: Any) -> None:
        super().__init__("explainer", **kwargs)
        declare(self, "style", "paper", f"Wording of the explanations: {' | '.join(STYLES)}")
        declare(self, "planner", names.PLANNER_NODE, "Name of the planner node whose ~/why_not and "
                "~/check_preference services solve the queries; relative: the planner in this node's namespace", True)
        declare(self, "service_timeout", 60.0, "Seconds to wait for the planner's answer to a query")
        declare(self, "markers.line_width", 0.15, "Width in metres of a full-speed leg in the plan markers")
        declare(self, "markers.location_size", 0.3, "Size in metres of a location's area-kind shape")
        declare(self, "record", False, "Record inputs and outputs to MCAP", True)
        declare(self, "record_dir", "explainable_nav_logs", "Directory of the MCAP files (one per run)", True)
        if self._p("style") not in STYLES:
            raise ModelError(f"style: '{self._p('style')}' is not one of {', '.join(STYLES)}")
        self.recording = recording or Recording.open(self._p("record"), self._p("record_dir"), "explainer")
        self._record_inputs = record_inputs
        self._lock = threading.Lock()
        self._context: dict[str, Any] | None = None
        self._pending: Explanation | None = None
        self._latest: Explanation | None = None
        self._query_id = 0

        group = ReentrantCallbackGroup()
        self._explanation_pub = self.create_publisher(Explanation, names.EXPLANATION, LATCHED)
        self._text_pub = self.create_publisher(String, names.TEXT, LATCHED)
        self._path_pub = self.create_publisher(Path, names.PATH, LATCHED)
        self._markers_pub = self.create_publisher(MarkerArray, names.MARKERS, LATCHED)
        # Service traffic goes out on topics too, so a recording (and any tool) sees it.
        self._answers_pub = self.create_publisher(Explanation, names.ANSWERS, 10)
        self._preference_requests_pub = self.create_publisher(PreferenceQuery, names.PREFERENCE_REQUESTS, 10)
        self._preference_answers_pub = self.create_publisher(PreferenceAnswer, names.PREFERENCE_ANSWERS, 10)
        # A plan's words need the context published before it (the planner waits for its delivery):
        # the context subscription first and one exclusive group make them be handled in that order.
        inputs = MutuallyExclusiveCallbackGroup()
        self._context_sub = self.create_subscription(Context, names.CONTEXT, self._on_context, LATCHED,
                                                     callback_group=inputs)
        self._plan_sub = self.create_subscription(Explanation, names.PLAN, self._on_plan, LATCHED,
                                                  callback_group=inputs)
        # Deeper than the latched depth 1: an ERROR followed at once by the next SOLVING must not be lost.
        self.create_subscription(PlannerStatus, names.STATUS, self._on_status, STATUS_QUEUE, callback_group=group)
        planner = self._p("planner").rstrip("/")
        self._why_not = self.create_client(Explain, f"{planner}/why_not", callback_group=group)
        self._check = self.create_client(CheckPreference, f"{planner}/check_preference", callback_group=group)
        self.create_service(Explain, names.EXPLAIN_SERVICE, self._on_explain, callback_group=group)
        self.create_service(CheckPreference, names.CHECK_PREFERENCE_SERVICE, self._on_check_preference,
                            callback_group=group)
        self.add_on_set_parameters_callback(self._validate)
        if self.recording.path:
            self.get_logger().info(f"recording to {self.recording.path}")

    def _p(self, name: str) -> Any:
        return self.get_parameter(name).value

    def _validate(self, params: list) -> SetParametersResult:
        for p in params:
            if p.name == "style" and p.value not in STYLES:
                reason = f"style: '{p.value}' is not one of {', '.join(STYLES)}"
                self.get_logger().error(reason)
                return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    # --- inputs -----------------------------------------------------------------------------
    def _on_context(self, msg: Context) -> None:
        if self._record_inputs:
            self.recording.record(self._context_sub.topic_name, msg, LATCHED)
        try:
            context = convert.parse_context(context_data(msg))
        except Exception as exc:  # noqa: BLE001 - a bad message is one log line; the node keeps serving
            self.get_logger().error(f"context: not a planner context ({type(exc).__name__}: {exc}); ignored")
            return
        with self._lock:
            self._context = context
            pending, self._pending = self._pending, None
        if pending is not None:
            self._explain_and_publish(pending)

    def _on_status(self, msg: PlannerStatus) -> None:
        """The planner failed a request newer than the plan shown: that plan is stale; clear it."""
        with self._lock:
            shown = self._latest
            stale = msg.state == PlannerStatus.ERROR and shown is not None and msg.plan_id > shown.plan_id
            if stale:
                self._latest = None
        if stale:
            header = Header(frame_id=shown.header.frame_id or "map", stamp=msg.header.stamp)
            self._publish(self._path_pub, names.PATH, Path(header=header), LATCHED)
            self._publish(self._markers_pub, names.MARKERS, convert.clear_markers(header), LATCHED)
            self.get_logger().info(f"plan {shown.plan_id} cleared: plan {msg.plan_id} failed: {msg.message}")

    def _on_plan(self, msg: Explanation) -> None:
        if self._record_inputs:
            self.recording.record(self._plan_sub.topic_name, msg, LATCHED)
        with self._lock:
            if self._context is None:
                self._pending = msg  # the latched context is on its way
                return
        self._explain_and_publish(msg)

    # --- words and pictures --------------------------------------------------------------------
    def _words(self, msg: Explanation, style: str, thresholds: dict[str, float] | None = None) -> str:
        with self._lock:
            ctx = self._context
        if ctx is None:
            raise ServiceUnavailable("no problem context from the planner yet; is the planner running?")
        return convert.explanation_text(msg, ctx, style, thresholds)

    def _explain_and_publish(self, msg: Explanation) -> None:
        style = self._p("style")
        try:
            out = copy.copy(msg)
            out.style, out.text = style, self._words(msg, style)
        except Exception as exc:  # noqa: BLE001 - a bad message is one log line; the node keeps serving
            self.get_logger().error(f"plan {msg.plan_id}: cannot explain it: {type(exc).__name__}: {exc}")
            return
        with self._lock:
            self._latest = out
            positions = {loc["id"]: (loc["x"], loc["y"]) for loc in self._context.get("locations", ())}
            locations = self._context.get("locations", ())
        self._publish(self._explanation_pub, names.EXPLANATION, out, LATCHED)
        self._publish(self._text_pub, names.TEXT, String(data=out.text), LATCHED)
        header = Header(frame_id=out.header.frame_id or "map", stamp=out.header.stamp)
        self._publish(self._path_pub, names.PATH, convert.path_msg(out.solution, positions, header), LATCHED)
        markers = convert.plan_markers(out, positions, float(self._p("markers.line_width")))
        markers.markers += convert.area_markers(locations, header, float(self._p("markers.location_size")))
        self._publish(self._markers_pub, names.MARKERS, markers, LATCHED)
        self.get_logger().info(f"plan {out.plan_id}: {out.text.splitlines()[0] if out.text else ''}")

    def _publish(self, pub: Any, topic: str, msg: Any, qos: Any) -> None:
        pub.publish(msg)
        self.recording.record(pub.topic_name, msg, qos)  # resolved: the namespace is in the recording

    # --- services --------------------------------------------------------------------------------
    def _call(self, client: Any, request: Any) -> Any:
        """Call a planner service from inside a service callback (another thread answers it)."""
        # Poll: Client.wait_for_service() of the Jazzy wheels fails inside a callback (its context is None).
        deadline = time.monotonic() + min(5.0, float(self._p("service_timeout")))
        while not client.service_is_ready():
            if time.monotonic() > deadline:
                raise ServiceUnavailable(f"{client.srv_name}: the planner does not answer; is it running?")
            time.sleep(0.02)
        done = threading.Event()
        future = client.call_async(request)
        future.add_done_callback(lambda _: done.set())
        if not done.wait(float(self._p("service_timeout"))):
            client.remove_pending_request(future)
            raise ServiceUnavailable(f"{client.srv_name}: no answer within service_timeout = {self._p('service_timeout')} s")
        return future.result()

    def _on_explain(self, request: Any, response: Any) -> Any:
        style = request.style or self._p("style")
        try:
            if style not in STYLES:
                raise ModelError(f"style: '{style}' is not one of {', '.join(STYLES)}")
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
                values = {v.name: v.value for v in out.solution.qa}
                theta = {request.why_not_qa: values.get(request.why_not_qa, 0.0) - float(request.why_not_amount)}
                out.style, out.text = style, self._words(out, style, thresholds=theta)
                response.message = answer.message
            response.explanation, response.success = out, True
            self._publish(self._answers_pub, names.ANSWERS, out, 10)
        except Exception as exc:  # noqa: BLE001 - a service must answer; the reason goes back to the caller
            response.success, response.message = False, failure_reason(exc)
            self.get_logger().warning(f"explain: {response.message}")
        return response

    def _on_check_preference(self, request: Any, response: Any) -> Any:
        with self._lock:
            self._query_id += 1
            query_id = self._query_id
        self._publish(self._preference_requests_pub, names.PREFERENCE_REQUESTS, PreferenceQuery(
            header=self._stamp(), query_id=query_id, qa_names=list(request.qa_names), weights=list(request.weights),
            profile_file=request.profile_file), 10)
        try:
            answer = self._call(self._check, request)
            for field in ("success", "message", "aligned", "score", "best", "robot", "gain"):
                setattr(response, field, getattr(answer, field))
        except Exception as exc:  # noqa: BLE001 - a service must answer; the reason goes back to the caller
            response.success, response.message = False, failure_reason(exc)
            self.get_logger().warning(f"check_preference: {response.message}")
        # Every answer, a refusal too: its message says why, and it pairs with the recorded request.
        record = PreferenceAnswer(header=self._stamp(), query_id=query_id)
        for field in ("success", "message", "aligned", "score", "best", "robot", "gain"):
            setattr(record, field, getattr(response, field))
        self._publish(self._preference_answers_pub, names.PREFERENCE_ANSWERS, record, 10)
        return response

    def _stamp(self) -> Header:
        return Header(stamp=self.get_clock().now().to_msg())

    def close(self) -> None:
        self.recording.close()


def main(args: list[str] | None = None) -> int:
    return run_main(lambda: [ExplainerNode()], args)


if __name__ == "__main__":
    raise SystemExit(main())
