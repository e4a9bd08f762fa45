"""explainable_nav_msgs: the installed interfaces have the agreed fields, serialise, and work on
the wire between two processes (a topic and a service) on real DDS."""

from __future__ import annotations

import subprocess
import sys
import textwrap
import time

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSDurabilityPolicy, QoSProfile, QoSReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message

from explainable_nav_msgs import msg, srv

EXPECTED_FIELDS = {
    msg.QAValue: {"name": "string", "kind": "string", "noun": "string", "unit": "string", "value": "double",
                  "event_levels": "sequence<string>", "event_values": "sequence<double>"},
    msg.PolicyStep: {"state": "string", "action": "string", "location": "string", "speed": "double",
                     "action_type": "string", "target": "string", "target_speed": "double",
                     "position": "geometry_msgs/Point"},
    msg.Plan: {"policy": "sequence<explainable_nav_msgs/PolicyStep>", "qa": "sequence<explainable_nav_msgs/QAValue>",
               "cost": "double"},
    msg.Alternative: {"plan": "explainable_nav_msgs/Plan", "improves": "string",
                      "gains": "sequence<explainable_nav_msgs/QAValue>",
                      "losses": "sequence<explainable_nav_msgs/QAValue>", "proven_optimal": "boolean"},
    msg.SkippedQA: {"qa": "string", "reason": "string", "detail": "string"},
    msg.Explanation: {"header": "std_msgs/Header", "plan_id": "uint32", "criterion": "string", "start": "string",
                      "goal": "string", "solution": "explainable_nav_msgs/Plan",
                      "alternatives": "sequence<explainable_nav_msgs/Alternative>",
                      "already_best": "sequence<string>", "skipped": "sequence<explainable_nav_msgs/SkippedQA>",
                      "style": "string", "text": "string"},
    msg.PlannerStatus: {"header": "std_msgs/Header", "state": "uint8", "progress": "float", "plan_id": "uint32",
                        "message": "string"},
    srv.Explain.Request: {"why_not_qa": "string", "why_not_amount": "double", "style": "string"},
    srv.Explain.Response: {"success": "boolean", "message": "string", "explanation": "explainable_nav_msgs/Explanation"},
    srv.CheckPreference.Request: {"qa_names": "sequence<string>", "weights": "sequence<double>",
                                  "profile_file": "string"},
    srv.CheckPreference.Response: {"success": "boolean", "message": "string", "aligned": "boolean", "score": "double",
                                   "best": "explainable_nav_msgs/Plan", "robot": "explainable_nav_msgs/Plan",
                                   "gain": "double"},
}


@pytest.mark.parametrize("cls", list(EXPECTED_FIELDS), ids=lambda c: c.__qualname__)
def test_fields_are_the_agreed_ones(cls: type) -> None:
    fields = cls.get_fields_and_field_types()
    for name, type_name in EXPECTED_FIELDS[cls].items():
        assert fields.get(name) == type_name, f"{cls.__name__}.{name}"


def test_status_constants() -> None:
    assert (msg.PlannerStatus.IDLE, msg.PlannerStatus.SOLVING, msg.PlannerStatus.DONE, msg.PlannerStatus.ERROR) == (
        0, 1, 2, 3)


def test_explanation_round_trips_through_cdr(make_explanation) -> None:
    original = make_explanation()
    copy = deserialize_message(serialize_message(original), msg.Explanation)
    assert copy == original
    assert copy.alternatives[0].plan.policy[0].position.y == -1.25
    assert list(copy.solution.qa[0].event_levels) == ["none", "somewhat", "very"]


# The peer process: publishes an Explanation (transient local) and serves Explain, echoing the query
# into the explanation text, then exits once it has answered one call.
PEER = textwrap.dedent("""
    import sys, time
    import rclpy
    from rclpy.qos import QoSProfile, QoSDurabilityPolicy, QoSReliabilityPolicy
    from explainable_nav_msgs.msg import Explanation
    from explainable_nav_msgs.srv import Explain
    rclpy.init()
    node = rclpy.create_node("msgs_peer")
    qos = QoSProfile(depth=1, durability=QoSDurabilityPolicy.TRANSIENT_LOCAL,
                     reliability=QoSReliabilityPolicy.RELIABLE)
    pub = node.create_publisher(Explanation, "explanation", qos)
    served = []
    def explain(request, response):
        response.success = True
        response.explanation.plan_id = 7
        response.explanation.text = f"why not {request.why_not_qa} by {request.why_not_amount}, style {request.style}"
        served.append(1)
        return response
    node.create_service(Explain, "explain", explain)
    out = Explanation(plan_id=42, text=sys.argv[1])
    out.solution.cost = 7.75
    pub.publish(out)
    deadline = time.monotonic() + 30
    while rclpy.ok() and not served and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.1)
    for _ in range(5):  # let the response leave before the node goes away
        rclpy.spin_once(node, timeout_sec=0.05)
    node.destroy_node()
    rclpy.shutdown()
    sys.exit(0 if served else 3)
""")


@pytest.mark.timeout(60)
def test_topic_and_service_between_two_processes(ros_env: dict[str, str], rclpy_context: object) -> None:
    peer = subprocess.Popen([sys.executable, "-c", PEER, "hello from the peer"], env=ros_env)
    try:
        node = rclpy.create_node("msgs_test_client", context=rclpy_context)
        executor = SingleThreadedExecutor(context=rclpy_context)
        executor.add_node(node)
        received: list[msg.Explanation] = []
        qos = QoSProfile(depth=1, durability=QoSDurabilityPolicy.TRANSIENT_LOCAL,
                         reliability=QoSReliabilityPolicy.RELIABLE)
        node.create_subscription(msg.Explanation, "explanation", received.append, qos)
        deadline = time.monotonic() + 30
        while not received and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.1)
        assert received, "no Explanation arrived from the peer process"
        assert received[0].text == "hello from the peer"
        assert received[0].plan_id == 42 and received[0].solution.cost == 7.75

        client = node.create_client(srv.Explain, "explain")
        assert client.wait_for_service(timeout_sec=20)
        future = client.call_async(srv.Explain.Request(why_not_qa="time", why_not_amount=2.5, style="paper"))
        executor.spin_until_future_complete(future, timeout_sec=20)
        response = future.result()
        assert response is not None and response.success
        assert response.explanation.plan_id == 7
        assert response.explanation.text == "why not time by 2.5, style paper"
        executor.shutdown()
        node.destroy_node()
        assert peer.wait(timeout=20) == 0
    finally:
        if peer.poll() is None:
            peer.kill()
            peer.wait()
