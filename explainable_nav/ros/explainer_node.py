"""The explainer node: the planner's typed result in, words and pictures out.

Subscribes to the planner's result (:data:`~explainable_nav.ros.common.PLAN_TOPIC`), its re-plan
contrasts (:data:`~explainable_nav.ros.common.PLAN_CHANGE_TOPIC`: why the plan changed, said after the
new plan's explanation, on the text topic too, with the old route greyed in the markers) and the
problem context; publishes the typed ``Explanation`` with its text, the text alone on a
``std_msgs/String``, the solution's ``nav_msgs/Path`` and a ``MarkerArray`` (one colour per
plan, full-speed legs wide and solid, half-speed legs thin and translucent; area kinds as
coloured shapes). Serves ``Explain`` (the current explanation, or a "why not improve QA q by
d?" answer) and ``CheckPreference``; the solving behind both is the planner's (``~/why_not``,
``~/check_preference`` of the planner node), so the problem lives in one place.

    ros2 run explainable_nav explainer --ros-args --params-file config/explainer.yaml
"""

from __future__ import annotations

import copy
import json
import threading
import time
from typing import Any

from rcl_interfaces.msg import SetParametersResult
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from std_msgs.msg import Header, String
from visualization_msgs.msg import MarkerArray
from nav_msgs.msg import Path

from explainable_nav.core.model import ModelError
from explainable_nav.errors import ServiceUnavailable
from explainable_nav.explain.verbalize import STYLES
from explainable_nav.ros import convert
from explainable_nav.ros.plan_change import change_markers, change_text
from explainable_nav.ros.common import (ANSWERS_TOPIC, CHANGE_EXPLANATION_TOPIC, CHECK_PREFERENCE_SERVICE,
                                        CONTEXT_TOPIC, EXPLAIN_SERVICE, EXPLANATION_TOPIC, LATCHED, MARKERS_TOPIC,
                                        PATH_TOPIC, PLAN_CHANGE_TOPIC, PLAN_TOPIC,
                                        PREFERENCE_ANSWERS_TOPIC, PREFERENCE_REQUESTS_TOPIC, TEXT_TOPIC, Recording,
                                        declare, failure_reason, run_main)
from explainable_nav_msgs.msg import Explanation, PlanChange
from explainable_nav_msgs.srv import CheckPreference, Explain


class ExplainerNode(Node):
    def __init__(self, recording: Recording | None = None, record_inputs: bool = True, **kwargs: Any) -> None:
        super().__init__("explainer", **kwargs)
        declare(self, "style", "paper", f"Wording of the explanations: {' | '.join(STYLES)}")
        declare(self, "planner", "/planner", "Name of the planner node whose ~/why_not and ~/check_preference "
                "services solve the queries", True)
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
        self._change: PlanChange | None = None  # the latest re-plan contrast, said once its plan is explained
        self._said: tuple[int, int] | None = None  # (previous, new) plan ids of the change last said

        group = ReentrantCallbackGroup()
        self._explanation_pub = self.create_publisher(Explanation, EXPLANATION_TOPIC, LATCHED)
        self._text_pub = self.create_publisher(String, TEXT_TOPIC, LATCHED)
        self._path_pub = self.create_publisher(Path, PATH_TOPIC, LATCHED)
        self._markers_pub = self.create_publisher(MarkerArray, MARKERS_TOPIC, LATCHED)
        self._change_pub = self.create_publisher(PlanChange, CHANGE_EXPLANATION_TOPIC, LATCHED)
        # Service traffic goes out on topics too, so a recording (and any tool) sees it.
        self._answers_pub = self.create_publisher(Explanation, ANSWERS_TOPIC, 10)
        self._preference_requests_pub = self.create_publisher(String, PREFERENCE_REQUESTS_TOPIC, 10)
        self._preference_answers_pub = self.create_publisher(String, PREFERENCE_ANSWERS_TOPIC, 10)
        self.create_subscription(Explanation, PLAN_TOPIC, self._on_plan, LATCHED, callback_group=group)
        self.create_subscription(String, CONTEXT_TOPIC, self._on_context, LATCHED, callback_group=group)
        self.create_subscription(PlanChange, PLAN_CHANGE_TOPIC, self._on_change, LATCHED, callback_group=group)
        planner = self._p("planner").rstrip("/")
        self._why_not = self.create_client(Explain, f"{planner}/why_not", callback_group=group)
        self._check = self.create_client(CheckPreference, f"{planner}/check_preference", callback_group=group)
        self.create_service(Explain, EXPLAIN_SERVICE, self._on_explain, callback_group=group)
        self.create_service(CheckPreference, CHECK_PREFERENCE_SERVICE, self._on_check_preference, callback_group=group)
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
    def _on_context(self, msg: String) -> None:
        if self._record_inputs:
            self.recording.record(CONTEXT_TOPIC, msg, LATCHED)
        try:
            context = convert.parse_context(msg.data)
        except Exception as exc:  # noqa: BLE001 - a bad message is one log line; the node keeps serving
            self.get_logger().error(f"context: not a planner context ({type(exc).__name__}: {exc}); ignored")
            return
        with self._lock:
            self._context = context
            pending, self._pending = self._pending, None
        if pending is not None:
            self._explain_and_publish(pending)

    def _on_plan(self, msg: Explanation) -> None:
        if self._record_inputs:
            self.recording.record(PLAN_TOPIC, msg, LATCHED)
        with self._lock:
            # No context yet, or the last one is of the other criterion (a patrol's plan overtook its
            # new context, which comes on another topic): the fitting context is on its way.
            if self._context is None or (msg.criterion == "average") != bool(self._context.get("per")):
                self._pending = msg
                return
        self._explain_and_publish(msg)

    def _on_change(self, msg: PlanChange) -> None:
        if self._record_inputs:
            self.recording.record(PLAN_CHANGE_TOPIC, msg, LATCHED)
        with self._lock:
            self._change = msg
            ready = self._latest is not None and self._latest.plan_id == msg.new_plan_id
        if ready:  # else said right after its plan's explanation
            self._say_change(msg)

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
        self._publish(self._explanation_pub, EXPLANATION_TOPIC, out, LATCHED)
        self._publish(self._text_pub, TEXT_TOPIC, String(data=out.text), LATCHED)
        header = Header(frame_id=out.header.frame_id or "map", stamp=out.header.stamp)
        self._publish(self._path_pub, PATH_TOPIC, convert.path_msg(out.solution, positions, header), LATCHED)
        with self._lock:
            change = self._change if self._change is not None and self._change.new_plan_id == out.plan_id else None
        self._publish_markers(out, change)
        self.get_logger().info(f"plan {out.plan_id}: {out.text.splitlines()[0] if out.text else ''}")
        if change is not None:
            self._say_change(change, markers=False)

    def _publish_markers(self, out: Explanation, change: PlanChange | None) -> None:
        """The plans and area kinds; with a change of plan, the old route greyed and the corridors
        that changed on it highlighted (one array: the plan markers start with DELETEALL)."""
        with self._lock:
            positions = {loc["id"]: (loc["x"], loc["y"]) for loc in self._context.get("locations", ())}
            locations = self._context.get("locations", ())
        header = Header(frame_id=out.header.frame_id or "map", stamp=out.header.stamp)
        width = float(self._p("markers.line_width"))
        markers = convert.plan_markers(out, positions, width)
        markers.markers += convert.area_markers(locations, header, float(self._p("markers.location_size")))
        if change is not None and not change.same_plan:
            markers.markers += change_markers(change, width, lambda: header).markers
        self._publish(self._markers_pub, MARKERS_TOPIC, markers, LATCHED)

    def _say_change(self, msg: PlanChange, markers: bool = True) -> None:
        """Why the plan changed, after the new plan's own explanation; nothing when it stayed the same."""
        style = self._p("style")
        with self._lock:  # the plan and its change arrive on two topics: say it once, whichever is last
            if self._said == (msg.previous_plan_id, msg.new_plan_id):
                return
            self._said = (msg.previous_plan_id, msg.new_plan_id)
        try:
            with self._lock:
                ctx = self._context
            if ctx is None:
                raise ModelError("no problem context from the planner yet")
            text = change_text(msg, ctx, style)
        except Exception as exc:  # noqa: BLE001 - a bad message is one log line; the node keeps serving
            self.get_logger().error(f"plan change {msg.previous_plan_id} -> {msg.new_plan_id}: cannot explain it: "
                                    f"{type(exc).__name__}: {exc}")
            return
        out = copy.copy(msg)
        out.style, out.text = style, text
        self._publish(self._change_pub, CHANGE_EXPLANATION_TOPIC, out, LATCHED)
        if text:
            self._publish(self._text_pub, TEXT_TOPIC, String(data=text), LATCHED)
            self.get_logger().info(f"plan {msg.new_plan_id} (was {msg.previous_plan_id}): {text}")
        with self._lock:
            latest = self._latest
        if markers and latest is not None:
            self._publish_markers(latest, msg)

    def _publish(self, pub: Any, topic: str, msg: Any, qos: Any) -> None:
        pub.publish(msg)
        self.recording.record(topic, msg, qos)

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
                    raise ServiceUnavailable("no explanation yet; send a goal on /goal_pose first")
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
            self._publish(self._answers_pub, ANSWERS_TOPIC, out, 10)
        except Exception as exc:  # noqa: BLE001 - a service must answer; the reason goes back to the caller
            response.success, response.message = False, failure_reason(exc)
            self.get_logger().warning(f"explain: {response.message}")
        return response

    def _on_check_preference(self, request: Any, response: Any) -> Any:
        self._publish(self._preference_requests_pub, PREFERENCE_REQUESTS_TOPIC, _as_json(request), 10)
        try:
            answer = self._call(self._check, request)
            for field in ("success", "message", "aligned", "score", "best", "robot", "gain"):
                setattr(response, field, getattr(answer, field))
        except Exception as exc:  # noqa: BLE001 - a service must answer; the reason goes back to the caller
            response.success, response.message = False, failure_reason(exc)
            self.get_logger().warning(f"check_preference: {response.message}")
        # Every answer, a refusal too: its message says why, and it pairs with the recorded request.
        self._publish(self._preference_answers_pub, PREFERENCE_ANSWERS_TOPIC, _as_json(response), 10)
        return response

    def close(self) -> None:
        self.recording.close()


def _as_json(msg: Any) -> String:
    return String(data=json.dumps(convert.message_dict(msg), sort_keys=True))


def main(args: list[str] | None = None) -> int:
    return run_main(lambda: [ExplainerNode()], args)


if __name__ == "__main__":
    raise SystemExit(main())
