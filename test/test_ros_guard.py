"""A callback cut short by Ctrl-C is shutdown, not an error (ros/guard.py): rclpy's SIGINT
handler shuts the context down while a callback may still be publishing; that publish fails,
and the node must not log it as an internal error on its way out."""

from __future__ import annotations

import rclpy
from std_msgs.msg import String

from explainable_nav.ros.explainer_node import ExplainerNode
from explainable_nav.ros.guard import guarded
from explainable_nav_msgs.msg import PlannerStatus


def test_a_publish_after_shutdown_is_reported_only_without_alive():
    context = rclpy.context.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("guard_probe", context=context)
    pub = node.create_publisher(String, "guard_probe", 10)
    plain, aware = [], []
    publish_plain = guarded(plain.append, "plan", pub.publish)
    publish_aware = guarded(aware.append, "plan", pub.publish, node.context.ok)
    publish_aware(String(data="before"))
    assert aware == []  # a live context publishes
    rclpy.shutdown(context=context)
    publish_plain(String(data="after"))
    publish_aware(String(data="after"))
    # the failure this guards against is real: without alive it is an "internal error" line
    assert len(plain) == 1 and plain[0].startswith("plan: internal error:"), plain
    assert aware == []
    node.destroy_node()


def test_the_explainer_says_nothing_when_its_context_is_gone_mid_callback(capfd, make_explanation):
    # The explainer shows a plan; a newer request fails, so the status callback clears the path
    # (a publish) — but Ctrl-C has shut the context down first. Nothing is logged as an error.
    context = rclpy.context.Context()
    rclpy.init(context=context)
    node = ExplainerNode(context=context)
    try:
        node._latest = make_explanation(plan_id=1)
        [status] = [s for s in node.subscriptions if s.topic_name.endswith("/status")]
        rclpy.shutdown(context=context)
        status.callback(PlannerStatus(state=PlannerStatus.ERROR, plan_id=2, message="no route"))
        err = capfd.readouterr().err
        assert "internal error" not in err and "[ERROR]" not in err, err
        assert node._latest is None  # the callback did run: the stale plan was dropped
    finally:
        node.close()
        node.destroy_node()
