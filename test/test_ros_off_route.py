"""A robot pushed off its announced route, over DDS with the nodes in separate processes (issue 11).

The test plays AMCL on ``/amcl_pose`` (its QoS: reliable, transient local, depth 1). On the floor
of ros_graph the goal (8, 0) is planned from (0, 0) along the lower corridor; the robot drives on
it (no re-plan), is pushed to (4, 4) on the upper corridor and stays there while AMCL publishes at
20 Hz: the planner re-plans once from there, the explainer says why, and the poses after it (on
the new route) re-plan nothing. The planner's recording counts its requests exactly (the status
and explanation topics keep one sample and may skip one), and ``replay --replan`` reproduces the words.
"""

from __future__ import annotations

import json
import time

import pytest
import rclpy
from geometry_msgs.msg import PoseWithCovarianceStamped

from explainable_nav.ros import names

from explainable_nav.ros.recording import replay
from explainable_nav.ros.common import CHANGE_EXPLANATION_TOPIC, REQUESTS_TOPIC
from explainable_nav.ros.localisation import AMCL_POSE_QOS
from explainable_nav.ros.names import absolute
from explainable_nav_msgs.msg import PlanChange, PlannerStatus
from explainable_nav.testing.ros_graph import (GOAL, Client, assert_replan_reproduces, hear_all, recorded, start_recording_nodes,
                       stop_node, tear_down)

pytestmark = pytest.mark.timeout(150)

SAID = ("I changed my route from ((0, 0) -> (8, 0)) to ((4, 4) => (8, 4) => (8, 0)): I am now at (4, 4), off the "
        "route I announced. Compared with following my old plan from here, the new route is as good on every count.")


def _stream(client: Client, pub, xy: tuple[float, float], n: int, frame: str = "map") -> None:
    """``n`` poses at about 20 Hz, as AMCL publishes them; the client keeps spinning meanwhile."""
    for _ in range(n):
        m = PoseWithCovarianceStamped()
        m.header.frame_id = frame
        m.header.stamp = client.node.get_clock().now().to_msg()
        m.pose.pose.position.x, m.pose.pose.position.y = xy
        m.pose.pose.orientation.w = 1.0
        pub.publish(m)
        deadline = time.monotonic() + 0.05
        while time.monotonic() < deadline:
            client.executor.spin_once(timeout_sec=0.01)


def test_over_dds_a_robot_pushed_off_its_route_replans_once_and_says_why(tmp_path, ros_env):
    procs = start_recording_nodes(tmp_path, ros_env)
    context = rclpy.context.Context()
    rclpy.init(context=context)
    client = Client(context)
    amcl = client.node.create_publisher(PoseWithCovarianceStamped, absolute(names.POSE), AMCL_POSE_QOS)
    changes: list[PlanChange] = hear_all(client.node, PlanChange, CHANGE_EXPLANATION_TOPIC)
    try:
        first = client.first_plan(GOAL)
        assert (first.start, first.goal) == ("(0, 0)", "(8, 0)")
        client.spin_until(lambda: amcl.get_subscription_count(), 20, "the planner on amcl_pose")
        for xy in ((1.0, 0.0), (2.5, 0.1), (3.0, 0.1)):  # driving along the announced route
            _stream(client, amcl, xy, 5)
        _stream(client, amcl, (4.1, 4.1), 40)  # pushed to the upper corridor, and it stays there
        change = client.spin_until(lambda: next((c for c in changes if c.text), None), 60, "the change explanation")
        assert change.reason == PlanChange.REASON_POSE and change.previous_plan_id == first.plan_id
        assert [(c.kind, c.before, c.after) for c in change.changes] == [("start", "(0, 0)", "(4, 4)")]
        assert change.text == SAID
        client.spin_until(lambda: SAID in client.texts, 10, "the change on the text topic")
        second = client.next_explanation(first.plan_id)
        assert second.plan_id == change.new_plan_id and (second.start, second.goal) == ("(4, 4)", "(8, 0)")
        done = client.spin_until(lambda: next((s for s in client.statuses if s.state == PlannerStatus.DONE
                                               and s.plan_id == second.plan_id), None), 10, "the re-plan's status")
        assert done.message.endswith("start: (4.10, 4.10) from /amcl_pose (re-planned: the start changed)")
        _stream(client, amcl, (4.1, 4.1), 20)  # still there: on the new route now
        _stream(client, amcl, (6.0, 4.0), 10)  # and on along it
        # A pose in another frame is the last message: its ERROR says the planner took the poses before it.
        mark = len(client.statuses)
        _stream(client, amcl, (6.0, 4.0), 1, frame="odom")
        assert "frame 'odom' is not 'map'" in client.next_error(mark).message
        assert all(stop_node(p) == 0 for p in procs.values())
    finally:
        tear_down(procs, client)
    rec = recorded(tmp_path)
    requests = [json.loads(m.message().data) for m in rec.on(REQUESTS_TOPIC)]
    assert [(r["why"], r["start"]) for r in requests] == [("goal", [0.0, 0.0]), ("pose", [4.1, 4.1])]
    assert SAID in [e.text for e in replay.explanations(rec)]
    assert_replan_reproduces(rec, 3)
