"""QoS a robot's stack meets: the pose subscription matches AMCL's publisher (reliable, transient
local) and one with rclpy's default QoS (reliable, volatile); a subscriber that joins after a
re-plan gets the plan's words and then the change's, in order."""

from __future__ import annotations

import contextlib
import time
from typing import Any, Callable, Iterator

import pytest
from geometry_msgs.msg import PoseWithCovarianceStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from explainable_nav.testing import ros_graph
from explainable_nav.navigation.domain import find_config
from explainable_nav.navigation.formats import load_map
from explainable_nav.ros import messages, names
from explainable_nav.ros.explainer_node import ExplainerNode
from explainable_nav.ros.planner_node import PlannerNode

FLOOR = find_config("maps/default_floor.yaml")
NAV = load_map(FLOOR)
#: nav2_amcl's amcl_pose publisher
AMCL = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                  durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: what `create_publisher(..., 10)` gives
DEFAULT = QoSProfile(depth=10)


@contextlib.contextmanager
def spinning(context: Any, *nodes: Any) -> Iterator[Callable[[Callable[[], Any], float, str], Any]]:
    def wait_for(what: Callable[[], Any], timeout: float, name: str) -> Any:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            got = what()
            if got:
                return got
            time.sleep(0.02)
        raise AssertionError(f"no {name} within {timeout} s")

    with ros_graph.spinning(context, *nodes, threads=4):
        yield wait_for


def _pose(x: float, y: float) -> PoseWithCovarianceStamped:
    msg = PoseWithCovarianceStamped()
    msg.header.frame_id = "map"
    msg.pose.pose = messages.goal_pose(x, y).pose
    return msg


@pytest.mark.parametrize("qos", [AMCL, DEFAULT], ids=["amcl", "default"])
def test_the_pose_subscription_matches_amcl_and_a_default_publisher(rclpy_context, qos):
    robot = Node("robot", context=rclpy_context)
    pub = robot.create_publisher(PoseWithCovarianceStamped, "/" + names.POSE, qos)
    lab, lobby = NAV.location("lab"), NAV.location("lobby")
    pub.publish(_pose(lab.x, lab.y))  # before the planner runs: AMCL's pose is latched, a default one is lost
    planner = PlannerNode(context=rclpy_context, parameter_overrides=[Parameter("map_file", value=str(FLOOR))])
    try:
        with spinning(rclpy_context, planner, robot) as wait_for:
            wait_for(lambda: pub.get_subscription_count() >= 1, 20, "a matched pose subscription")
            if qos is AMCL:  # both subscriptions match AMCL's publisher; the latched pose came
                wait_for(lambda: planner.missions.start.where == (lab.x, lab.y), 20, "the latched pose as the start")
            pub.publish(_pose(lobby.x, lobby.y))
            wait_for(lambda: planner.missions.start.where == (lobby.x, lobby.y), 20, "the pose as the next start")
    finally:
        planner.close()
        planner.destroy_node()
        robot.destroy_node()


def test_a_pose_both_subscriptions_see_is_taken_once():
    from explainable_nav.ros.localisation import AMCL_POSE_QOS, VOLATILE_POSE_QOS, SamePose, subscription_qos

    assert subscription_qos(AMCL_POSE_QOS) == (AMCL_POSE_QOS, VOLATILE_POSE_QOS)
    same = SamePose()
    first, moved = _pose(1.0, 2.0), _pose(1.5, 2.0)
    assert [same.seen(first), same.seen(first), same.seen(moved), same.seen(first)] == [False, True, False, False]


def test_a_late_joiner_gets_the_replans_words_and_then_its_change(rclpy_context):
    planner = PlannerNode(context=rclpy_context, parameter_overrides=[
        Parameter("map_file", value=str(FLOOR)), Parameter("start", value="lobby")])
    explainer = ExplainerNode(context=rclpy_context)
    seen: list[str] = []
    changes: list[Any] = []
    explainer_change: list[str] = []
    publish = explainer._change_pub.publish
    explainer._change_pub.publish = lambda m: (changes.append(m), publish(m))
    try:
        with spinning(rclpy_context, planner, explainer) as wait_for:
            lab = NAV.location("lab")
            planner._on_goal(messages.goal_pose(lab.x, lab.y))
            wait_for(lambda: explainer._latest is not None, 60, "the first plan's explanation")
            first = explainer._latest.plan_id
            # cheap collisions: the same goal re-planned to another route, with why it changed
            assert planner.set_parameters([Parameter("cost.collision", value=0.0)])[0].successful
            wait_for(lambda: any(c.new_plan_id > first and c.text for c in changes), 60, "the change's words")
            plan_words = explainer._latest.text
            explainer_change.append(changes[-1].text)
            late = Node("late_joiner", context=rclpy_context)
            qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
            late.create_subscription(String, "/" + names.TEXT, lambda m: seen.append(m.data), qos)
            executor = SingleThreadedExecutor(context=rclpy_context)
            executor.add_node(late)
            end = time.monotonic() + 20
            while len(seen) < 2 and time.monotonic() < end:
                executor.spin_once(timeout_sec=0.05)
            executor.shutdown(timeout_sec=1.0)
            late.destroy_node()
    finally:
        for n in (planner, explainer):
            n.close()
            n.destroy_node()
    assert len(seen) == 2, seen
    assert seen[0] == plan_words  # the re-plan's own words first
    assert seen[1].startswith("I changed my route from (") and seen[1] == explainer_change[0], seen[1]
